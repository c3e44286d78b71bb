# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The interface node: ``ros2 launch roby_log_bridge interface.launch.py port:=20203``.

Also ``host:=``, ``commands:=true`` (the ~/start_job and ~/kill_job
services; off by default: anyone on the DDS domain could command Roby),
``node_name:=``, ``namespace:=`` and ``params_file:=`` (e.g. the installed
config/interface.yaml, edited).
"""

from roby_log_bridge.ros.launch import node_launch

# the node's parameters: name -> (kind, description); none of the log nodes' COMMON ones
# (test_launch.py checks that they are all the node's)
PARAMETERS = {
    'host': ('string', "host of Roby's remote interface (V2)"),
    'port': ('yaml', "port of Roby's V2 interface (roby run --v2: 20203)"),
    'timeout': ('yaml', 'longest wait for a connection or a reply from Roby (s)'),
    'reconnect_period': ('yaml', 'wait between two connection attempts (s)'),
    'commands': ('yaml', 'true: offer ~/start_job and ~/kill_job to the whole DDS domain'),
    'wait_for_subscribers': ('yaml', 'before connecting, wait for this many subscribers'),
    'topic_prefix': ('string', 'prefix of the topics'),
    'use_sim_time': ('yaml', 'ROS time from /clock (stamps only)'),
}


def generate_launch_description():
    """Return the interface node with its arguments."""
    return node_launch('interface', 'roby_interface', PARAMETERS, common={})
