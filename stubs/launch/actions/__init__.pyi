# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""launch.actions: the actions roby_log_bridge uses."""

from typing import Any, Callable, Iterable, Optional

from launch import LaunchDescriptionEntity, SomeSubstitutionsType

class Action(LaunchDescriptionEntity): ...

class DeclareLaunchArgument(Action):
    def __init__(self, name: str, *, default_value: Optional[SomeSubstitutionsType] = None,
                 description: Optional[str] = None,
                 choices: Optional[Iterable[str]] = None) -> None: ...

class OpaqueFunction(Action):
    def __init__(self, *,
                 function: Callable[..., Optional[list[LaunchDescriptionEntity]]],
                 args: Optional[Iterable[Any]] = None,
                 kwargs: Optional[dict[str, Any]] = None) -> None: ...
