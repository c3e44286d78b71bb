# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Run a bridge node's entry point the way ``ros2 run roby_log_bridge NODE`` does."""

import subprocess
import sys


def node_main(node, *ros_args):
    """Start ``roby_log_bridge.ros.NODE.main`` with ``--ros-args ROS_ARGS`` (a process)."""
    code = f'import sys; from roby_log_bridge.ros.{node} import main; sys.exit(main(sys.argv))'
    return subprocess.Popen([sys.executable, '-c', code, '--ros-args', *ros_args],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
