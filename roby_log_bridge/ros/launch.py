# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
What the launch files share: a bridge node with one launch argument per parameter.

Each launch file lists its node's parameters literally (a test holds them to
the node's), so ``ros2 launch roby_log_bridge replay.launch.py --show-args``
documents them. An argument left empty keeps the node's default, or the
value of ``params_file``; string parameters stay strings (a log named
``2024.log`` is not a number).
"""

from typing import Any, Mapping

from launch import LaunchContext, LaunchDescription, LaunchDescriptionEntity
from launch.actions import DeclareLaunchArgument, OpaqueFunction
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue
import yaml

# the parameters both log nodes have (replay, tail): name -> (kind, description)
COMMON = {
    'wait_for_subscribers': ('yaml', 'wait for this many subscribers on <prefix>/events'),
    'discovery_wait': ('yaml', 'wait up to this many seconds for DDS discovery (0: no wait)'),
    'quiet': ('yaml', 'no start line, discovery line nor end summary'),
    'topic_prefix': ('string', 'prefix of the contract topics'),
    'topics': ('yaml', "only these topics, a YAML list: ['/roby/events']"),
    'exclude_topics': ('yaml', 'not these topics, a YAML list'),
    'topics_regex': ('string', 'only the topics matching this regular expression'),
    'qos_profile_overrides_path': ('string', 'QoS overrides file (ros2 bag play format)'),
    'use_sim_time': ('yaml', 'ROS time from /clock (the bridge keeps the steady clock)'),
}


def node_launch(executable: str, node_name: str, parameters: Mapping[str, tuple[str, str]],
                common: Mapping[str, tuple[str, str]] = COMMON) -> LaunchDescription:
    """
    Return the LaunchDescription of a bridge node.

    ``parameters``: {name: (kind, description)}, its own besides ``common``
    (the log nodes': ``COMMON``); kind 'string' or 'yaml' (the argument's
    text is read as YAML: numbers, booleans, lists).
    """
    parameters = {**parameters, **common}
    declared = [
        DeclareLaunchArgument('node_name', default_value=node_name, description='node name'),
        DeclareLaunchArgument('namespace', default_value='', description='node namespace'),
        DeclareLaunchArgument('params_file', default_value='',
                              description='parameter file (YAML), under the arguments given'),
    ] + [DeclareLaunchArgument(name, default_value='',
                               description=f'{description} (empty: the default)')
         for name, (_, description) in parameters.items()]

    def node(context: LaunchContext) -> list[LaunchDescriptionEntity]:
        given: dict[str, Any] = {}
        for name, (kind, _) in parameters.items():
            text = LaunchConfiguration(name).perform(context)
            if text:
                given[name] = ParameterValue(text, value_type=str) if kind == 'string' \
                    else yaml.safe_load(text)
        params_file = LaunchConfiguration('params_file').perform(context)
        return [Node(package='roby_log_bridge', executable=executable,
                     name=LaunchConfiguration('node_name'),
                     namespace=LaunchConfiguration('namespace'),
                     parameters=[params_file, given] if params_file else [given],
                     output='screen')]

    return LaunchDescription([*declared, OpaqueFunction(function=node)])
