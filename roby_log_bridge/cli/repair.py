# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge repair``: ``roby-log repair``, and corrupt cycles dropped."""

import argparse
from typing import Optional

from ..errors import CorruptChunk
from ..output_path import Target
from ..robylog.repair import end_time, examine, plan_in_place, plan_to, repair_in_place, repair_to
from . import SUB_COMMANDS, Subparsers, usage_error


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'repair', help=SUB_COMMANDS['repair'].help,
        description='As `roby-log repair`: a log whose last chunk(s) were only partly '
                    'written is truncated at the end of its last complete cycle, the '
                    'original kept as LOG.broken (never replaced), and its index '
                    'rebuilt. With --skip-corrupt -o OUT, complete cycles that do not '
                    'decode are dropped too and the result goes to OUT (the log is '
                    'left as it is).')
    p.add_argument('log', metavar='LOG', help='Roby event log file')
    p.add_argument('-o', '--output', metavar='OUT',
                   help='write the repaired log here instead of truncating LOG')
    p.add_argument('--skip-corrupt', action='store_true',
                   help='drop complete cycles that cannot be decoded (needs -o)')
    p.add_argument('--overwrite', action='store_true',
                   help='replace an earlier Roby log at OUT (never LOG itself)')
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Repair; print what was removed, as Roby does; return the exit status."""
    log: str = args.log
    output: Optional[str] = args.output
    skip_corrupt: bool = args.skip_corrupt
    overwrite: bool = args.overwrite
    if skip_corrupt and not output:
        return usage_error('--skip-corrupt writes to another file: give -o OUT')
    try:
        found = examine(log, skip_corrupt=skip_corrupt)
    except CorruptChunk as exc:
        raise CorruptChunk(f'{exc.message} (`repair --skip-corrupt -o OUT` drops it)',
                           exc.path, exc.offset, exc.cycle) from None
    if not found.damaged:
        print(f'{found.path}: every cycle is complete, nothing to repair')
        return 0
    # where it writes is checked before anything is printed or written
    target: Target = plan_to(found, output, overwrite) if output else plan_in_place(found)
    for err in found.dropped:
        print(f'dropping corrupt {err}')
    if found.truncated is not None:
        print('last chunk(s) in the file seem to have only been partially written.')
        print(f'truncating at {found.end} out of {found.size} '
              f'(removing {found.size - found.end} bytes)')
    when = end_time(found.last_info)
    if when is not None:
        print(f'the repaired file ends at {when:%Y-%m-%d %H:%M:%S %z}')
    elif not found.kept:
        print('there are no valid cycles in the truncated file')
    index: str
    cycles: int
    if output:
        index, cycles = repair_to(found, target)
        print(f'the repaired log is {target.given} ({len(found.kept)} cycles); the original '
              'is unchanged')
    else:
        index, cycles = repair_in_place(found, target)
        print(f"the original has been saved as '{target.given}'")
    print(f'{index}: {cycles} cycles indexed')
    return 0
