# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""launch_ros.parameter_descriptions: a parameter value of a stated type."""

from typing import Any, Optional

class ParameterValue:
    def __init__(self, value: Any, *, value_type: Optional[type] = None) -> None: ...
