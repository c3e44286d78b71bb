# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""launch (ROS 2's launch system): the part roby_log_bridge uses.

No wheel of it is on PyPI, so these stubs also keep mypy from taking the
repository's launch/ folder (the launch files) for the package.
"""

from typing import Iterable, Optional, Union

class LaunchDescriptionEntity: ...

class LaunchContext: ...

class Substitution: ...

SomeSubstitutionsType = Union[str, Substitution, Iterable[Union[str, Substitution]]]

class LaunchDescription(LaunchDescriptionEntity):
    def __init__(
        self, initial_entities: Optional[Iterable[LaunchDescriptionEntity]] = None) -> None: ...
