# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge tail``: the tail node with command-line options."""

from ..mapping import Contract
from . import usage_error
from .rosargs import add_contract_options, contract_parameters, ros_parameters, yaml_string


def add_parser(subparsers):
    """Register the sub-command."""
    p = subparsers.add_parser(
        'tail', help='publish a log while Roby writes it (the tail node)',
        description='Follow a log file, the newest *-events.log of a Roby log '
                    'directory, or (--server) Roby\'s log server, and publish every cycle '
                    'as soon as it is complete. ROS arguments may follow: --ros-args '
                    '-r __node:=NAME --params-file FILE. Needs rclpy (the ros extra).')
    p.add_argument('path', nargs='?', default='', help='log file or log directory')
    p.add_argument('--server', default='', metavar='HOST:PORT',
                   help="connect to Roby's log server (default port 20200)")
    add_contract_options(p, 'reading')
    p.set_defaults(run=run, takes_ros_args=True)


def server_address(server):
    """Return ``HOST:PORT`` (default port 20200), '' for none."""
    return server + ':20200' if server and ':' not in server else server


def ros_arguments(args):
    """Return the ``--ros-args`` list of the options given (the others keep the defaults)."""
    server = server_address(args.server)
    params = {'path': yaml_string(args.path) if args.path else None,
              'server': yaml_string(server) if server else None}
    params.update(contract_parameters(args))
    return ros_parameters(params)


def run(args):
    """Run the node (rclpy is imported only here)."""
    if not args.path and not args.server and not args.ros_args:
        return usage_error('tail: give a PATH or --server HOST:PORT')
    host, _, port = server_address(args.server).rpartition(':')
    if args.server and (not host or not port.isdigit()):
        return usage_error(f'tail: --server must be HOST[:PORT], got {args.server!r}')
    try:
        Contract(args.prefix, args.topics)
    except ValueError as exc:
        return usage_error(f'tail: {exc}')
    from ..ros.tail import main
    return main(['roby-log-bridge-tail', *ros_arguments(args), *args.ros_args])
