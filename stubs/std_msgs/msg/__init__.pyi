# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""std_msgs/msg: the messages roby_log_bridge uses."""

from builtin_interfaces.msg import Time

class Header:
    stamp: Time
    frame_id: str

    def __init__(self, *, stamp: Time = ..., frame_id: str = '') -> None: ...

class Float64:
    data: float

    def __init__(self, *, data: float = 0.0) -> None: ...
