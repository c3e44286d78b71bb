# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The replay node: ``ros2 launch roby_log_bridge replay.launch.py log_file:=LOG``.

Also ``node_name:=``, ``namespace:=`` (two replays side by side) and
``params_file:=`` (e.g. the installed config/replay.yaml, edited).
"""

from roby_log_bridge.ros.launch import node_launch

# the node's own parameters: name -> (kind, description), with the helper's COMMON
# ones (test_launch.py checks that they are all the node's)
PARAMETERS = {
    'log_file': ('string', 'Roby event log to play'),
    'rate': ('yaml', 'log seconds per wall second, 0 = as fast as possible'),
    'loop': ('yaml', 'restart at the end of the log'),
    'start_offset': ('yaml', 'seconds into the log to start at'),
    'start_paused': ('yaml', 'start paused'),
    'delay': ('yaml', 'wall seconds to wait before playing'),
    'playback_duration': ('yaml', 'log seconds to play (negative: to the end)'),
    'playback_until': ('yaml', 'log time to play until, seconds (negative: to the end)'),
    'min_spacing': ('yaml', 'at a rate > 0, fewest wall seconds between two messages'),
    'disable_keyboard_controls': ('yaml', 'no keyboard controls'),
    'publish_clock': ('yaml', 'publish log time on /clock'),
    'clock_frequency': ('yaml', '/clock frequency (Hz)'),
}


def generate_launch_description():
    """Return the replay node with its arguments."""
    return node_launch('replay', 'roby_replay', PARAMETERS)
