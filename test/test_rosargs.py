# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Command-line values as ``-p name:=value`` parameters, read back by rcl's own parser."""

import pytest

from roby_log_bridge.cli.rosargs import yaml_string

pytestmark = pytest.mark.ros

# what YAML reads specially (flow, comments, quotes, indicators, escapes, types,
# line breaks of every kind, surrounding blanks), and characters outside ASCII
TEXTS = ['a\nb', 'a\r\nb', 'x: y', 'x:y', '#c', 'a #c', "it's", '"q"', "'", '"', '-x', '- x',
         '[a]', '{a: b}', '&a', '*a', '!a', '%a', '@a', '`a', '|a', '>a', '?a', ',a', 'a,b',
         '~', 'null', 'true', 'no', '1', '0x10', '1e3', '.inf', ' lead', 'trail ', '\t',
         'a\\nb', '\\', 'a\\', '\x7f', '\x85', '\u2028', '\ufeff', 'é', '\U0001f600', 'a:=b',
         '-p', '--ros-args', '']


def parameter_read_back(text):
    """Return the value a node gets for ``--ros-args -p value:=yaml_string(text)``."""
    import rclpy
    from rclpy.node import Node
    context = rclpy.Context()
    rclpy.init(args=['--ros-args', '-p', f'value:={yaml_string(text)}'], context=context,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        node = Node('rosargs', context=context)
        node.declare_parameter('value', 'unset')
        value = node.get_parameter('value').value
        node.destroy_node()
        return value
    finally:
        rclpy.try_shutdown(context=context)


@pytest.mark.parametrize('text', TEXTS)
def test_any_text_round_trips_through_rcl(text):
    assert parameter_read_back(text) == text


def test_a_name_that_is_not_utf8_is_refused():
    """A file name of bytes that are not UTF-8: no ROS string parameter can hold it."""
    with pytest.raises(ValueError, match=r"'x\\udcff.log' is not valid UTF-8"):
        yaml_string('x\udcff.log')
