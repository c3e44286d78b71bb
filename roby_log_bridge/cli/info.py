# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge info``: what ``roby-log stats`` and ``ros2 bag info`` show."""

import collections
import json
import os
import sys

from ..errors import IndexFileError, MessageWarning, RobyLogError
from ..logfile import LogReader, index_path_for, read_index
from ..logfile.reader import FORMAT_VERSION, out_of_range
from ..plan import PlanModel
from ..plan.model import serving
from .report import add_strict, warner, when


def add_parser(subparsers):
    """Register the sub-command."""
    p = subparsers.add_parser('info', help='summarize a log',
                              description='Summarize a Roby event log.')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--json', action='store_true', help='print the summary as JSON')
    add_strict(p)
    p.set_defaults(run=run)


def index_status(path):
    """Tell whether a log's index is ``valid``, ``stale``, ``missing`` or ``invalid``."""
    idx_path = index_path_for(path)
    if not os.path.exists(idx_path):
        return 'missing'
    try:
        index = read_index(idx_path, path)
    except IndexFileError as exc:
        return f'invalid: {exc}'
    return 'valid' if index.valid_for(path) else 'stale'


def summarize(path, on_warning=None):
    """
    Read the whole log once and return the summary as a dict.

    ``on_warning(ContentWarning)`` gets what the plan model could not apply.
    A log damaged after its header (truncated, a corrupt cycle, a warning made
    an error by ``--strict``) is summarized up to its last complete cycle, as
    ``convert`` keeps it: the error that ended it is in ``error`` (else None).
    """
    reader = LogReader(path)
    warned = 0

    def warn(warning):
        nonlocal warned
        warned += 1
        if on_warning is not None:
            on_warning(warning)
    for warning in reader.warnings:
        warn(warning)
    plan = PlanModel()
    counts = collections.Counter()
    per_cycle = []
    first = last = None
    tasks_seen = unknown_refs = 0
    error = None
    try:
        for cycle in reader.cycles():
            counted = collections.Counter()   # a cycle counts once complete
            plan.begin_cycle(cycle.index, cycle.models)
            for i, msg in enumerate(cycle.messages):
                counted[str(msg.name)] += 1
                rec = plan.apply(msg)
                for problem in (msg.raw_time and serving(out_of_range(msg.raw_time),
                                                         rec.name, msg.args), rec.problem):
                    if problem:
                        warn(MessageWarning(problem, reader.path, cycle.pos, cycle.index, i,
                                            str(msg.name)))
            plan.end_cycle()
            per_cycle.append(len(cycle.messages))
            counts.update(counted)
            tasks_seen, unknown_refs = plan.tasks_seen, plan.unknown_refs
            if cycle.messages:
                if first is None:
                    first = cycle.messages[0].time
                last = cycle.messages[-1].time
    except RobyLogError as exc:
        error = exc
    return {
        'file': path, 'format_version': FORMAT_VERSION, 'plugins': reader.plugins,
        'file_size': reader.file_size(), 'cycles': len(per_cycle),
        'messages': sum(per_cycle),
        'start': first, 'end': last,
        'duration': (last - first) if first is not None else 0.0,
        'messages_by_name': dict(sorted(counts.items())),
        'messages_per_cycle': {
            'min': min(per_cycle, default=0), 'max': max(per_cycle, default=0),
            'mean': sum(per_cycle) / len(per_cycle) if per_cycle else 0.0},
        'tasks_seen': tasks_seen,
        'unknown_references': unknown_refs,
        'warnings': warned,
        'index': index_status(path),
        'error': error,
    }


def run(args):
    """
    Print the summary, as text or JSON; a damaged log's, then its error (exit 1).

    The JSON names that error in ``error`` (null for a sound log), so a script
    reading only stdout knows the figures stop before the damage.
    """
    s = summarize(args.log, warner(args.strict))
    error = s['error']
    if args.json:
        print(json.dumps({**s, 'error': None if error is None else str(error)}, indent=2))
    else:
        _print_text(s)
    if error is None:
        return 0
    print(f'roby-log-bridge: error: {error}; the summary is of the {s["cycles"]} complete '
          'cycles before it', file=sys.stderr)
    return 1


def _print_text(s):
    mpc = s['messages_per_cycle']
    lines = [
        ('File', s['file']), ('Format version', s['format_version']),
        ('Plugins', ', '.join(map(str, s['plugins'])) or 'none'),
        ('Size', f"{s['file_size']} bytes"), ('Cycles', s['cycles']),
        ('Messages', s['messages']), ('Start', when(s['start'])),
        ('End', when(s['end'])), ('Duration', f"{s['duration']:.3f} s"),
        ('Per cycle', f"min {mpc['min']} / mean {mpc['mean']:.1f} / max {mpc['max']}"),
        ('Tasks seen', s['tasks_seen']),
        ('Unknown refs', s['unknown_references']), ('Warnings', s['warnings']),
        ('Index', s['index']),
    ]
    for key, value in lines:
        print(f'{key + ":":<16}{value}')
    print('Messages by name:')
    for name, count in s['messages_by_name'].items():
        print(f'  {name:<44}{count}')
