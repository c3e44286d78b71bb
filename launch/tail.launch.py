# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The tail node: ``ros2 launch roby_log_bridge tail.launch.py path:=LOG_OR_DIR``.

Or ``server:=HOST:PORT``; also ``node_name:=``, ``namespace:=`` and
``params_file:=`` (e.g. the installed config/tail.yaml, edited).
"""

from roby_log_bridge.ros.launch import node_launch

# the node's parameters: name -> (kind, description); test_launch.py checks them
PARAMETERS = {
    'path': ('string', 'log file or Roby log directory to follow'),
    'server': ('string', "Roby log server HOST:PORT (instead of 'path')"),
    'poll_period': ('yaml', 'longest wait between two looks at the file (s)'),
    'wait_for_subscribers': ('yaml', 'wait for this many subscribers on <prefix>/events'),
    'topic_prefix': ('string', 'prefix of the contract topics'),
    'topics': ('yaml', "only these topics, a YAML list: ['/roby/events']"),
    'exclude_topics': ('yaml', 'not these topics, a YAML list'),
    'topics_regex': ('string', 'only the topics matching this regular expression'),
    'qos_profile_overrides_path': ('string', 'QoS overrides file (ros2 bag play format)'),
    'use_sim_time': ('yaml', 'ROS time from /clock (the bridge keeps the steady clock)'),
}


def generate_launch_description():
    """Return the tail node with its arguments."""
    return node_launch('tail', 'roby_tail', PARAMETERS)
