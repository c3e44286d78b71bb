# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""launch_ros.actions: the Node action (the keyword arguments roby_log_bridge gives)."""

from typing import Any, Iterable, Optional

from launch import SomeSubstitutionsType
from launch.actions import Action

class Node(Action):
    def __init__(self, *, executable: SomeSubstitutionsType,
                 package: Optional[SomeSubstitutionsType] = None,
                 name: Optional[SomeSubstitutionsType] = None,
                 namespace: Optional[SomeSubstitutionsType] = None,
                 parameters: Optional[Iterable[Any]] = None,
                 output: SomeSubstitutionsType = 'log') -> None: ...
