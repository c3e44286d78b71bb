# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge tail``: the tail node with command-line options."""

import argparse
from typing import Optional

from ..live.address import parse_address, server_address
from ..live.server import DEFAULT_PORT
from ..mapping import Contract
from . import SUB_COMMANDS, INTERRUPTED, Subparsers, usage_error
from .rosargs import (
    add_contract_options, check_options, CONTRACT_RANGED, contract_parameters, node_arguments,
    Param, ros_parameters, yaml_string,
)


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'tail', help=SUB_COMMANDS['tail'].help,
        description='Follow a log file, the newest *-events.log of a Roby log '
                    'directory, or (--server) Roby\'s log server, and publish every cycle '
                    'as soon as it is complete. ROS arguments may follow: --ros-args '
                    '-r __node:=NAME --params-file FILE. Needs rclpy (the ros extra).')
    p.add_argument('path', nargs='?', default='', help='log file or log directory')
    p.add_argument('--server', default='', metavar='HOST[:PORT]',
                   help=f"connect to Roby's log server (default port {DEFAULT_PORT}; "
                        'IPv6: [ADDRESS]:PORT or ADDRESS)')
    add_contract_options(p, 'reading')
    p.set_defaults(run=run, takes_ros_args=True)


def ros_arguments(args: argparse.Namespace) -> list[str]:
    """Return the ``--ros-args`` list of the options given (the others keep the defaults)."""
    path: str = args.path
    given: str = args.server
    server = server_address(*parse_address(given, DEFAULT_PORT)) if given else ''
    params: dict[str, Param] = {'path': yaml_string(path) if path else None,
                                'server': yaml_string(server) if server else None}
    params.update(contract_parameters(args))
    return ros_parameters(params)


def run(args: argparse.Namespace) -> int:
    """Run the node (rclpy is imported only here)."""
    path: str = args.path
    server: str = args.server
    prefix: Optional[str] = args.prefix
    topics: Optional[list[str]] = args.topics
    ros_args: list[str] = args.ros_args
    if not path and not server and not ros_args:
        return usage_error('tail: give a PATH or --server HOST[:PORT]')
    if path and server:
        return usage_error(f'tail: give a PATH or --server, not both (PATH {path!r}, '
                           f'--server {server!r})')
    if server:
        try:
            parse_address(server, DEFAULT_PORT)
        except ValueError as exc:
            return usage_error(f'tail: --server: {exc}')
    from ..ros.tail import main, PARAMETERS
    try:
        Contract(prefix, topics)
        check_options(contract_parameters(args), PARAMETERS,
                      CONTRACT_RANGED)
        params = ros_arguments(args)
    except ValueError as exc:
        return usage_error(f'tail: {exc}')
    status: int = main(['roby-log-bridge-tail', *node_arguments(ros_args, params)],
                       interrupted=INTERRUPTED)
    return status
