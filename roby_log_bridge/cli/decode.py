# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge decode``: every message as one JSON line."""

import argparse
import sys

from ..droby.canonical import to_canonical
from ..escape import json_line
from ..logfile import LogReader
from . import SUB_COMMANDS, Subparsers
from .report import add_strict, warner


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'decode', help=SUB_COMMANDS['decode'].help,
        description='Print one JSON object per message: cycle, name, time '
                    '[sec, usec] and args in the canonical JSON form (see README).')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--skip-corrupt', action='store_true',
                   help='report a corrupt cycle on stderr and go on with the next')
    add_strict(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Decode and print; errors in the log end the output after the good cycles."""
    log: str = args.log
    skip_corrupt: bool = args.skip_corrupt
    strict: bool = args.strict
    reader = LogReader(log, skip_corrupt=skip_corrupt)
    for warning in reader.warnings:
        warner(strict)(warning)
    out = sys.stdout
    for cycle in reader.cycles():
        for msg in cycle.messages:
            out.write(json_line({
                'cycle': cycle.index, 'name': str(msg.name),
                'time': to_canonical(list(msg.raw_time or (msg.sec, msg.usec))),
                'args': to_canonical(msg.args)}))
            out.write('\n')
    for err in reader.errors:
        print(f'roby-log-bridge: skipped: {err}', file=sys.stderr)
    return 1 if reader.errors else 0
