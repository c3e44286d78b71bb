# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The ``roby-log-bridge`` command line: one sub-command per module.

Exit status: 0 on success, 1 on bad input or output (one line on stderr
naming the file and byte offset), 2 on usage errors (argparse).
"""

import argparse
import sys

from ..errors import RobyLogError
from . import (
    convert, current, decode, echo, index, info, replay, stats, tail, timeline, timepoints,
)
from .rosargs import split_ros_args

COMMANDS = (info, decode, echo, convert, index, replay, tail, stats, timepoints, current,
            timeline)


def build_parser():
    """Build the argument parser with every sub-command."""
    parser = argparse.ArgumentParser(
        prog='roby-log-bridge',
        description='Read Roby event logs (DRoby format 5) and bridge them to ROS 2.')
    subparsers = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for module in COMMANDS:
        module.add_parser(subparsers)
    return parser


def main(argv=None):
    """Run the command line; return the exit status."""
    argv, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args = parser.parse_args(argv)
    if ros_args and not getattr(args, 'takes_ros_args', False):
        parser.error('--ros-args: only replay and tail are ROS nodes')
    args.ros_args = ros_args
    try:
        return args.run(args) or 0
    except RobyLogError as exc:
        print(f'roby-log-bridge: error: {exc}', file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 0


def convert_main():
    """``ros2 run roby_log_bridge convert``: the convert sub-command as an executable."""
    return main(['convert', *sys.argv[1:]])
