# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""rosgraph_msgs/msg: the messages roby_log_bridge uses."""

from builtin_interfaces.msg import Time

class Clock:
    clock: Time

    def __init__(self, *, clock: Time = ...) -> None: ...
