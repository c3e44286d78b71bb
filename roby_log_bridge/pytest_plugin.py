# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The pytest plugin (entry point ``pytest11``): the ``roby_rig`` and ``roby_interface`` fixtures.

pytest loads it into every test run of a workspace where the package is
installed, so it imports nothing of its own until a test asks for a rig:
an unrelated package's tests neither pay for rclpy nor fail without rosbags.
"""

from typing import Any, Callable, Iterator, TYPE_CHECKING

import pytest

if TYPE_CHECKING:   # imported by the fixtures only when a test asks for them
    from .errors import StrPath
    from .testing import RobyInterface, RobyRig


@pytest.fixture
def roby_rig() -> Iterator[Callable[..., 'RobyRig']]:
    """Give a factory of started ``RobyRig``s (``roby_log_bridge.testing``), stopped after."""
    from .testing import RobyRig
    rigs: list[RobyRig] = []

    def make(source: 'StrPath', mode: str = 'tail', **kwargs: Any) -> RobyRig:
        rig = RobyRig(source, mode, **kwargs).start()
        rigs.append(rig)
        return rig
    yield make
    for rig in rigs:
        rig.stop()


@pytest.fixture
def roby_interface() -> Iterator[Callable[..., 'RobyInterface']]:
    """Give a factory of connected ``RobyInterface``s (roby_log_bridge.testing), closed after."""
    from .testing import RobyInterface
    interfaces: list[RobyInterface] = []

    def make(address: str = 'localhost', **kwargs: Any) -> RobyInterface:
        roby = RobyInterface(address, **kwargs).connect()
        interfaces.append(roby)
        return roby
    yield make
    for roby in interfaces:
        roby.close()
