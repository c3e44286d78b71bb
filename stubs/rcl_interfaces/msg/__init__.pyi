# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""rcl_interfaces/msg: the messages roby_log_bridge uses."""

import array
from typing import ClassVar, Sequence

class ParameterType:
    PARAMETER_NOT_SET: ClassVar[int]
    PARAMETER_BOOL: ClassVar[int]
    PARAMETER_INTEGER: ClassVar[int]
    PARAMETER_DOUBLE: ClassVar[int]
    PARAMETER_STRING: ClassVar[int]
    PARAMETER_BYTE_ARRAY: ClassVar[int]
    PARAMETER_BOOL_ARRAY: ClassVar[int]
    PARAMETER_INTEGER_ARRAY: ClassVar[int]
    PARAMETER_DOUBLE_ARRAY: ClassVar[int]
    PARAMETER_STRING_ARRAY: ClassVar[int]

    def __init__(self) -> None: ...

class FloatingPointRange:
    from_value: float
    to_value: float
    step: float

    def __init__(self, *, from_value: float = 0.0, to_value: float = 0.0,
                 step: float = 0.0) -> None: ...

class IntegerRange:
    from_value: int
    to_value: int
    step: int

    def __init__(self, *, from_value: int = 0, to_value: int = 0, step: int = 0) -> None: ...

class ParameterDescriptor:
    name: str
    type: int
    description: str
    additional_constraints: str
    read_only: bool
    dynamic_typing: bool
    floating_point_range: list[FloatingPointRange]
    integer_range: list[IntegerRange]

    def __init__(self, *, name: str = '', type: int = 0, description: str = '',
                 additional_constraints: str = '', read_only: bool = False,
                 dynamic_typing: bool = False,
                 floating_point_range: Sequence[FloatingPointRange] = (),
                 integer_range: Sequence[IntegerRange] = ()) -> None: ...

class ParameterValue:
    type: int
    bool_value: bool
    integer_value: int
    double_value: float
    string_value: str
    byte_array_value: list[bytes]
    bool_array_value: list[bool]
    integer_array_value: array.array[int]
    double_array_value: array.array[float]
    string_array_value: list[str]

    def __init__(self, *, type: int = 0, bool_value: bool = False, integer_value: int = 0,
                 double_value: float = 0.0, string_value: str = '',
                 byte_array_value: Sequence[bytes] = (), bool_array_value: Sequence[bool] = (),
                 integer_array_value: Sequence[int] = (),
                 double_array_value: Sequence[float] = (),
                 string_array_value: Sequence[str] = ()) -> None: ...

class Parameter:
    name: str
    value: ParameterValue

    def __init__(self, *, name: str = '', value: ParameterValue = ...) -> None: ...

class SetParametersResult:
    successful: bool
    reason: str

    def __init__(self, *, successful: bool = False, reason: str = '') -> None: ...
