# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge rebuild-index``: write a Roby-compatible ``.idx``."""

import argparse
from typing import Optional

from ..logfile import LogReader, build_index, index_path_for, write_index
from ..logfile.index import plan_index_output
from . import SUB_COMMANDS, Subparsers
from .report import add_strict, warner


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'rebuild-index', help=SUB_COMMANDS['rebuild-index'].help,
        description="Rebuild the index file of a log, as `roby-log rebuild-index` does. "
                    "An existing index file is replaced; anything else (the log, a "
                    "directory, another file) is refused.")
    p.add_argument('log', help='Roby event log file')
    p.add_argument('-o', '--output', help='index path (default: LOG with .log -> .idx)')
    add_strict(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Check the output path, then index the log (a damaged log: an error, no index)."""
    log: str = args.log
    output: Optional[str] = args.output
    strict: bool = args.strict
    reader = LogReader(log)
    path = output or index_path_for(log)
    plan_index_output(path, [log])   # refuse before reading the whole log
    warn = warner(strict)
    for warning in reader.warnings:
        warn(warning)
    index = build_index(reader, warn)
    write_index(index, path, [log])
    print(f'{path}: {len(index.entries)} cycles indexed')
    return 0
