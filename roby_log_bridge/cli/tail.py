# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge tail``: the tail node with command-line options."""

from ..live.server import DEFAULT_PORT
from ..mapping import Contract
from . import usage_error
from .replay import _yaml_string


def add_parser(subparsers):
    """Register the sub-command."""
    p = subparsers.add_parser(
        'tail', help='publish a log while Roby writes it (the tail node)',
        description='Follow a log file, the newest *-events.log of a Roby log '
                    'directory, or (--server) Roby\'s log server, and publish every cycle '
                    'as soon as it is complete. Needs rclpy (the ros extra).')
    p.add_argument('path', nargs='?', default='', help='log file or log directory')
    p.add_argument('--server', default='', metavar='HOST:PORT',
                   help=f"connect to Roby's log server (default port {DEFAULT_PORT})")
    p.add_argument('--prefix', default='/roby', help='topic prefix (default /roby)')
    p.add_argument('--topics', nargs='+', metavar='T', help='only these topics')
    p.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N',
                   help='wait for N subscribers on <prefix>/events before reading')
    p.set_defaults(run=run)


def server_address(server):
    """Return ``HOST:PORT`` (DEFAULT_PORT if none is given), '' for no server."""
    return f'{server}:{DEFAULT_PORT}' if server and ':' not in server else server


def ros_arguments(args):
    """Return the ``--ros-args`` list equivalent to the options."""
    server = server_address(args.server)
    out = ['--ros-args', '-p', f'path:={_yaml_string(args.path)}',
           '-p', f'server:={_yaml_string(server)}',
           '-p', f'topic_prefix:={_yaml_string(args.prefix)}',
           '-p', f'wait_for_subscribers:={args.wait_for_subscribers}']
    if args.topics:
        out += ['-p', 'topics:=[' + ','.join(_yaml_string(t) for t in args.topics) + ']']
    return out


def run(args):
    """Run the node (rclpy is imported only here)."""
    if not args.path and not args.server:
        return usage_error('tail: give a PATH or --server HOST:PORT')
    host, _, port = server_address(args.server).rpartition(':')
    if args.server and (not host or not port.isdigit()):
        return usage_error(f'tail: --server must be HOST[:PORT], got {args.server!r}')
    try:
        Contract(args.prefix, args.topics)
    except ValueError as exc:
        return usage_error(f'tail: {exc}')
    from ..ros.tail import main
    return main(['roby-log-bridge-tail', *ros_arguments(args)])
