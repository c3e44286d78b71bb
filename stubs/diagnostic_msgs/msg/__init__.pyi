# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""diagnostic_msgs/msg: the messages roby_log_bridge uses."""

from typing import ClassVar, Sequence

from std_msgs.msg import Header

class KeyValue:
    key: str
    value: str

    def __init__(self, *, key: str = '', value: str = '') -> None: ...

class DiagnosticStatus:
    # the levels are one byte (octet fields are bytes of length 1 in rclpy)
    OK: ClassVar[bytes]
    WARN: ClassVar[bytes]
    ERROR: ClassVar[bytes]
    STALE: ClassVar[bytes]
    level: bytes
    name: str
    message: str
    hardware_id: str
    values: list[KeyValue]

    def __init__(self, *, level: bytes = ..., name: str = '', message: str = '',
                 hardware_id: str = '', values: Sequence[KeyValue] = ()) -> None: ...

class DiagnosticArray:
    header: Header
    status: list[DiagnosticStatus]

    def __init__(self, *, header: Header = ...,
                 status: Sequence[DiagnosticStatus] = ()) -> None: ...
