# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge replay``: the replay node with command-line options."""

from ..logfile import LogReader
from ..mapping import Contract
from . import usage_error


def add_parser(subparsers):
    """Register the sub-command."""
    p = subparsers.add_parser(
        'replay', help='publish a log on ROS topics (the replay node)',
        description='Run the replay node (the same as `ros2 run roby_log_bridge replay '
                    '--ros-args -p log_file:=LOG ...`). Needs rclpy (the ros extra).')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('-r', '--rate', type=float, default=1.0,
                   help='playback rate (default 1.0; 0 = as fast as possible)')
    p.add_argument('-l', '--loop', action='store_true', help='restart at the end')
    p.add_argument('--start-offset', type=float, default=0.0, metavar='S',
                   help='start S seconds into the log')
    p.add_argument('--start-paused', action='store_true', help='start paused')
    p.add_argument('--clock', type=float, nargs='?', const=100.0, default=None,
                   metavar='HZ', help='publish /clock (default 100 Hz)')
    p.add_argument('--prefix', default='/roby', help='topic prefix (default /roby)')
    p.add_argument('--topics', nargs='+', metavar='T', help='only these topics')
    p.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N',
                   help='wait for N subscribers on <prefix>/events before playing')
    p.set_defaults(run=run)


def _yaml_string(text):
    return "'" + str(text).replace("'", "''") + "'"


def ros_arguments(args):
    """Return the ``--ros-args`` list equivalent to the options."""
    params = {
        'log_file': _yaml_string(args.log), 'rate': repr(float(args.rate)),
        'loop': str(args.loop).lower(), 'start_offset': repr(float(args.start_offset)),
        'start_paused': str(args.start_paused).lower(),
        'publish_clock': str(args.clock is not None).lower(),
        'topic_prefix': _yaml_string(args.prefix),
        'wait_for_subscribers': str(args.wait_for_subscribers),
    }
    if args.clock is not None:
        params['clock_frequency'] = repr(float(args.clock))
    if args.topics:
        params['topics'] = '[' + ','.join(_yaml_string(t) for t in args.topics) + ']'
    out = ['--ros-args']
    for key, value in params.items():
        out += ['-p', f'{key}:={value}']
    return out


def run(args):
    """Check the log and options, then run the node (rclpy is imported only here)."""
    try:
        Contract(args.prefix, args.topics)
    except ValueError as exc:
        return usage_error(f'replay: {exc}')
    LogReader(args.log)   # a bad header (or a FIFO) is refused before ROS starts
    from ..ros.replay import main
    return main(['roby-log-bridge-replay', *ros_arguments(args)])
