# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The tail node: ``ros2 launch roby_log_bridge tail.launch.py path:=LOG_OR_DIR``.

Or ``server:=HOST[:PORT]`` (IPv6: ``[ADDR]:PORT``); also ``node_name:=``, ``namespace:=`` and
``params_file:=`` (e.g. the installed config/tail.yaml, edited).
"""

from roby_log_bridge.ros.launch import node_launch

# the node's own parameters: name -> (kind, description), with the helper's COMMON
# ones (test_launch.py checks that they are all the node's)
PARAMETERS = {
    'path': ('string', 'log file or Roby log directory to follow'),
    'server': ('string', "Roby log server HOST[:PORT], [IPV6][:PORT] or IPV6 (instead of 'path')"),
    'poll_period': ('yaml', 'longest wait between two looks at the file (s)'),
}


def generate_launch_description():
    """Return the tail node with its arguments."""
    return node_launch('tail', 'roby_tail', PARAMETERS)
