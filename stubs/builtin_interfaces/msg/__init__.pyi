# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""builtin_interfaces/msg: the messages roby_log_bridge uses."""

class Time:
    sec: int
    nanosec: int

    def __init__(self, *, sec: int = 0, nanosec: int = 0) -> None: ...
