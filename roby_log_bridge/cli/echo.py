# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge echo``: what the bridge would publish, as JSON Lines."""

import argparse
import sys
from typing import Optional

from ..escape import json_line
from ..logfile import LogReader
from ..mapping import Contract, Mapper
from . import SUB_COMMANDS, Subparsers
from .report import add_strict, warner


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'echo', help=SUB_COMMANDS['echo'].help,
        description='Print one JSON object per ROS message the bridge would publish '
                    '(like `ros2 topic echo`, without ROS): topic, type, stamp_ns, msg.')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--topic', action='append', dest='topics', metavar='T',
                   help='only this topic (repeatable), e.g. /roby/events')
    p.add_argument('--prefix', default=None, help='topic prefix (default /roby)')
    add_strict(p)
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Map every cycle and print its messages."""
    log: str = args.log
    topics: Optional[list[str]] = args.topics
    prefix: Optional[str] = args.prefix
    strict: bool = args.strict
    try:
        contract = Contract(prefix, topics)
    except ValueError as exc:
        print(f'roby-log-bridge: error: {exc}', file=sys.stderr)
        return 2
    reader = LogReader(log)
    warn = warner(strict)
    for warning in reader.warnings:
        warn(warning)
    mapper = Mapper(contract, source=reader.path)
    out = sys.stdout
    for cycle in reader.cycles():
        messages = mapper.map_cycle(cycle)
        for warning in mapper.take_warnings():
            warn(warning)
        for m in messages:
            out.write(json_line(m.to_json()))
            out.write('\n')
    return 0
