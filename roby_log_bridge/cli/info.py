# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge info``: what ``roby-log stats`` and ``ros2 bag info`` show."""

import argparse
import collections
import json
import os
import sys
from typing import Any, Callable, Optional, TypedDict

from ..errors import ContentWarning, IndexFileError, MessageWarning, RobyLogError
from ..logfile import LogReader, index_path_for, read_index
from ..logfile.reader import FORMAT_VERSION, out_of_range
from ..plan import PlanModel
from ..plan.model import serving
from . import SUB_COMMANDS, Subparsers
from .report import add_strict, warner, when


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser('info', help=SUB_COMMANDS['info'].help,
                              description='Summarize a Roby event log.')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--json', action='store_true', help='print the summary as JSON')
    add_strict(p)
    p.set_defaults(run=run)


class PerCycle(TypedDict):
    """How many messages the cycles hold."""

    min: int
    max: int
    mean: float


class Summary(TypedDict):
    """What ``info`` prints (the keys of its JSON; ``error`` as a string there)."""

    file: str
    format_version: int
    plugins: list[Any]   # the header's plugin names, as Marshal decoded them
    file_size: int
    cycles: int
    messages: int
    start: Optional[float]   # None: no message
    end: Optional[float]
    duration: float
    messages_by_name: dict[str, int]
    messages_per_cycle: PerCycle
    tasks_seen: int
    unknown_references: int
    warnings: int
    index: str
    error: Optional[RobyLogError]


def index_status(path: str) -> str:
    """Tell whether a log's index is ``valid``, ``stale``, ``missing`` or ``invalid``."""
    idx_path = index_path_for(path)
    if not os.path.exists(idx_path):
        return 'missing'
    try:
        index = read_index(idx_path, path)
    except IndexFileError as exc:
        return f'invalid: {exc}'
    return 'valid' if index.valid_for(path) else 'stale'


def summarize(path: str,
              on_warning: Optional[Callable[[ContentWarning], None]] = None) -> Summary:
    """
    Read the whole log once and return the summary as a dict.

    ``on_warning(ContentWarning)`` gets what the plan model could not apply.
    A log damaged after its header (truncated, a corrupt cycle, a warning made
    an error by ``--strict``) is summarized up to its last complete cycle, as
    ``convert`` keeps it: the error that ended it is in ``error`` (else None).
    """
    reader = LogReader(path)
    warned = 0

    def warn(warning: ContentWarning) -> None:
        nonlocal warned
        warned += 1
        if on_warning is not None:
            on_warning(warning)
    for warning in reader.warnings:
        warn(warning)
    plan = PlanModel()
    counts: collections.Counter[str] = collections.Counter()
    per_cycle: list[int] = []
    first: Optional[float] = None
    last: Optional[float] = None
    tasks_seen = unknown_refs = 0
    error: Optional[RobyLogError] = None
    try:
        for cycle in reader.cycles():
            counted: collections.Counter[str] = collections.Counter()   # once complete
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
        'duration': (last - first) if first is not None and last is not None else 0.0,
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


def run(args: argparse.Namespace) -> int:
    """
    Print the summary, as text or JSON; a damaged log's, then its error (exit 1).

    The JSON names that error in ``error`` (null for a sound log), so a script
    reading only stdout knows the figures stop before the damage.
    """
    log: str = args.log
    as_json: bool = args.json
    strict: bool = args.strict
    s = summarize(log, warner(strict))
    error = s['error']
    if as_json:
        print(json.dumps({**s, 'error': None if error is None else str(error)}, indent=2))
    else:
        _print_text(s)
    if error is None:
        return 0
    print(f'roby-log-bridge: error: {error}; the summary is of the {s["cycles"]} complete '
          'cycles before it', file=sys.stderr)
    return 1


def _print_text(s: Summary) -> None:
    mpc = s['messages_per_cycle']
    lines: list[tuple[str, object]] = [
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
