# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge stats``: ``roby-log stats``, byte for byte."""

import argparse
import json
import os
import re
import stat
import sys
from typing import Iterable, Optional, TextIO

from ..errors import RobyLogError, StrPath
from ..logfile.index import Entry
from ..output_path import OutputKind, plan_output, Target
from ..robylog.stats import (
    as_json, COLUMNS, csv_row, CSV_HEADER, cycle_infos, CycleInfos, sound_prefix, summary_lines,
)
from . import SUB_COMMANDS, Subparsers

# a line of ours: Roby's local time of day, a space, then the columns
_ROW = re.compile(r'\d\d:\d\d:\d\d\.\d{3} ' + ','.join([r'[^,\s]*'] * len(COLUMNS)) + '$')


def not_stats_csv(path: StrPath) -> Optional[str]:
    """Return None when ``path`` holds CSV lines of ``stats --save`` (or nothing)."""
    if not stat.S_ISREG(os.lstat(path).st_mode):
        return 'not a regular file'
    with open(path, 'rb') as io:
        first = io.readline(4096).decode('utf-8', 'replace').rstrip('\n')
    return None if not first or _ROW.match(first) else 'a file that is not a stats CSV'


# --save replaces the lines of an earlier run, as Roby's does, and nothing else
STATS_CSV = OutputKind('CSV', not_stats_csv)


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'stats', help=SUB_COMMANDS['stats'].help,
        description='Print the cycle count and time span, CPU use, log events per '
                    'cycle and one CSV line per cycle, as `roby-log stats` does. A '
                    'missing or stale index is rebuilt in memory, never written.')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--save', metavar='CSV',
                   help='write the CSV lines to this file (the header stays on stdout, '
                        'as with Roby)')
    p.add_argument('--json', action='store_true', help='print the figures as JSON')
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """
    Print the report; a damaged log is reported up to its last complete cycle.

    So is a log whose timings are bad: up to the cycle before the first bad
    one, which the error names (the same in text and JSON).
    """
    log: str = args.log
    save_path: Optional[str] = args.save
    json_out: bool = args.json
    save = None if save_path is None else plan_output(save_path, [log], STATS_CSV,
                                                      overwrite=True)
    infos: CycleInfos = cycle_infos(log)
    entries: list[Entry]
    bad: Optional[RobyLogError]
    entries, bad = sound_prefix(infos.entries)   # the cycles before the first bad one
    if infos.bad_index is not None:
        print(f'roby-log-bridge: warning: {infos.bad_index}: the log was read instead',
              file=sys.stderr)
    try:
        if json_out:
            print(json.dumps({'file': log, **as_json(entries)}, indent=2))
        else:
            _report(entries, save)
        if bad is not None:
            raise bad
    except RobyLogError as exc:
        if exc.path is None:
            exc = exc.located(log)
        raise exc from None
    if infos.error is not None:
        raise infos.error
    return 0


def _report(entries: list[Entry], save: Optional[Target]) -> None:
    out = sys.stdout
    for line in summary_lines(entries):
        out.write(line + '\n')
    if not entries:
        return
    out.write(CSV_HEADER + '\n')   # on stdout even with --save, as Roby does
    if save is None:
        _rows(entries, out)
        return
    error = None
    with save.stage() as staged, open(staged, 'w') as io:
        try:
            _rows(entries, io)
        except RobyLogError as exc:   # bad input: the file keeps the lines before it
            error = exc
    if error is not None:
        raise error


def _rows(entries: Iterable[Entry], io: TextIO) -> None:
    """Write the lines one by one: a bad cycle keeps the lines before it."""
    for entry in entries:
        io.write(csv_row(entry) + '\n')
