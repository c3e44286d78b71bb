# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""launch.substitutions: the substitutions roby_log_bridge uses."""

from typing import Optional

from launch import LaunchContext, SomeSubstitutionsType, Substitution

class LaunchConfiguration(Substitution):
    def __init__(self, variable_name: SomeSubstitutionsType, *,
                 default: Optional[SomeSubstitutionsType] = None) -> None: ...

    def perform(self, context: LaunchContext) -> str: ...
