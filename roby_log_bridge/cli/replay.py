# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge replay``: the replay node with command-line options."""

import argparse
from typing import Optional

from ..logfile import LogReader
from ..mapping import Contract
from . import SUB_COMMANDS, INTERRUPTED, Subparsers, usage_error
from .rosargs import (
    add_contract_options, check_options, CONTRACT_RANGED, contract_parameters, node_arguments,
    Param, ros_parameters, yaml_string,
)

# the options that set a ranged parameter: {parameter: option}
RANGED = {'rate': '--rate', 'start_offset': '--start-offset', 'delay': '--delay',
          'playback_duration': '--playback-duration', 'playback_until': '--playback-until',
          'min_spacing': '--min-spacing', 'clock_frequency': '--clock', **CONTRACT_RANGED}


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'replay', help=SUB_COMMANDS['replay'].help,
        description='Run the replay node (the same as `ros2 run roby_log_bridge replay '
                    '--ros-args -p log_file:=LOG ...`). Options left out keep the node\'s '
                    'defaults; ROS arguments may follow: LOG --ros-args -r __node:=NAME '
                    '--params-file FILE. Needs rclpy (the ros extra).')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('-r', '--rate', type=float, help='playback rate (default 1.0; 0 = as '
                   'fast as possible)')
    p.add_argument('-l', '--loop', action='store_true', default=None,
                   help='restart at the end')
    p.add_argument('--start-offset', type=float, metavar='S',
                   help='start S seconds into the log')
    p.add_argument('--start-paused', action='store_true', default=None, help='start paused')
    p.add_argument('-d', '--delay', type=float, metavar='S',
                   help='wait S wall seconds before playing (each loop)')
    p.add_argument('--playback-duration', type=float, metavar='S',
                   help='play S log seconds from the start offset')
    p.add_argument('--playback-until', '--playback-until-sec', type=float, metavar='SEC',
                   help='play until log time SEC (seconds since the epoch)')
    p.add_argument('--min-spacing', type=float, metavar='S',
                   help='at a rate > 0, at least S wall seconds between two messages '
                        '(default 0.0005; 0: exactly at the log times)')
    p.add_argument('--clock', type=float, nargs='?', const=100.0, default=None,
                   metavar='HZ', help='publish /clock (default 100 Hz)')
    p.add_argument('--disable-keyboard-controls', action='store_true', default=None,
                   help='no SPACE / arrow keys controls on a terminal')
    add_contract_options(p, 'playing')
    p.set_defaults(run=run, takes_ros_args=True)


def parameters(args: argparse.Namespace) -> dict[str, Param]:
    """Return {parameter: value} of the options (None: not given)."""
    log: str = args.log
    clock: Optional[float] = args.clock
    params: dict[str, Param] = {
        'log_file': yaml_string(log), 'rate': args.rate, 'loop': args.loop,
        'start_offset': args.start_offset, 'start_paused': args.start_paused,
        'delay': args.delay, 'playback_duration': args.playback_duration,
        'playback_until': args.playback_until, 'min_spacing': args.min_spacing,
        'disable_keyboard_controls': args.disable_keyboard_controls}
    if clock is not None:
        params.update(publish_clock=True, clock_frequency=clock)
    params.update(contract_parameters(args))
    return params


def ros_arguments(args: argparse.Namespace) -> list[str]:
    """Return the ``--ros-args`` list of the options given (the others keep the defaults)."""
    return ros_parameters(parameters(args))


def run(args: argparse.Namespace) -> int:
    """Check the log and options, then run the node (rclpy is imported only here)."""
    log: str = args.log
    prefix: Optional[str] = args.prefix
    topics: Optional[list[str]] = args.topics
    ros_args: list[str] = args.ros_args
    from ..ros.replay import main, PARAMETERS
    try:
        Contract(prefix, topics)
        check_options(parameters(args), PARAMETERS, RANGED)
        params = ros_arguments(args)
    except ValueError as exc:
        return usage_error(f'replay: {exc}')
    LogReader(log)   # a bad header (or a FIFO) is refused before ROS starts
    status: int = main(['roby-log-bridge-replay', *node_arguments(ros_args, params)],
                       interrupted=INTERRUPTED)
    return status
