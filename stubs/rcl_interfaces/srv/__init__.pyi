# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""rcl_interfaces/srv: the services roby_log_bridge uses."""

from typing import Sequence, TypeAlias

from rcl_interfaces.msg import Parameter, SetParametersResult

class SetParameters_Request:
    parameters: list[Parameter]

    def __init__(self, *, parameters: Sequence[Parameter] = ()) -> None: ...

class SetParameters_Response:
    results: list[SetParametersResult]

    def __init__(self, *, results: Sequence[SetParametersResult] = ()) -> None: ...

class SetParameters:
    Request: TypeAlias = SetParameters_Request
    Response: TypeAlias = SetParameters_Response
