# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge stats``: ``roby-log stats``, byte for byte."""

import json
import sys

from ..errors import OutputError, RobyLogError
from ..stats import as_json, csv_row, CSV_HEADER, cycle_infos, summary_lines


def add_parser(subparsers):
    """Register the sub-command."""
    p = subparsers.add_parser(
        'stats', help='timing statistics, as `roby-log stats`',
        description='Print the cycle count and time span, CPU use, log events per '
                    'cycle and one CSV line per cycle, as `roby-log stats` does. A '
                    'missing or stale index is rebuilt in memory, never written.')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--save', metavar='CSV',
                   help='write the CSV lines to this file (the header stays on stdout, '
                        'as with Roby)')
    p.add_argument('--json', action='store_true', help='print the figures as JSON')
    p.set_defaults(run=run)


def run(args):
    """Print the report; a damaged log is reported up to its last complete cycle."""
    infos = cycle_infos(args.log)
    try:
        if args.json:
            print(json.dumps({'file': args.log, **as_json(infos.entries)}, indent=2))
        else:
            _report(infos.entries, args.save)
    except RobyLogError as exc:
        if exc.path is None:
            exc = exc.located(args.log)
        raise exc from None
    if infos.error is not None:
        raise infos.error
    return 0


def _report(entries, save):
    out = sys.stdout
    for line in summary_lines(entries):
        out.write(line + '\n')
    if not entries:
        return
    out.write(CSV_HEADER + '\n')   # on stdout even with --save, as Roby does
    if save is None:
        _rows(entries, out)
        return
    try:
        with open(save, 'w') as io:
            _rows(entries, io)
    except OSError as exc:
        raise OutputError(f'cannot write the CSV: {exc.strerror}', save) from None


def _rows(entries, io):
    """Write the lines one by one: a bad cycle keeps the lines before it."""
    for entry in entries:
        io.write(csv_row(entry) + '\n')
