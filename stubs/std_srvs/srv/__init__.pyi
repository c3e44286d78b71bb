# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""std_srvs/srv: the services roby_log_bridge uses."""

from typing import TypeAlias

class Trigger_Request:
    def __init__(self) -> None: ...

class Trigger_Response:
    success: bool
    message: str

    def __init__(self, *, success: bool = False, message: str = '') -> None: ...

class Trigger:
    Request: TypeAlias = Trigger_Request
    Response: TypeAlias = Trigger_Response
