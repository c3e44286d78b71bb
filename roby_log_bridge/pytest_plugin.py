# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The pytest plugin (entry point ``pytest11``): the ``roby_rig`` and ``roby_interface`` fixtures.

pytest loads it into every test run of a workspace where the package is
installed, so it imports nothing of its own until a test asks for a rig:
an unrelated package's tests neither pay for rclpy nor fail without rosbags.
"""

import pytest


@pytest.fixture
def roby_rig():
    """Give a factory of started ``RobyRig``s (``roby_log_bridge.testing``), stopped after."""
    from .testing import RobyRig
    rigs = []

    def make(source, mode='tail', **kwargs):
        rig = RobyRig(source, mode, **kwargs).start()
        rigs.append(rig)
        return rig
    yield make
    for rig in rigs:
        rig.stop()


@pytest.fixture
def roby_interface():
    """Give a factory of connected ``RobyInterface``s (roby_log_bridge.testing), closed after."""
    from .testing import RobyInterface
    interfaces = []

    def make(address='localhost', **kwargs):
        roby = RobyInterface(address, **kwargs).connect()
        interfaces.append(roby)
        return roby
    yield make
    for roby in interfaces:
        roby.close()
