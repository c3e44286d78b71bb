# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The rosbag2 writer of a bag: rosbags' own, or rosbags' with a compiled MCAP storage.

An MCAP bag is written by the Foxglove SDK's compiled MCAP writer when
``foxglove-sdk`` is installed (``foxglove.py``): rosbags' MCAP storage does a
dozen Python calls per message. rosbags' ``Writer`` still does the rest
(connections, type hashes, QoS, ``metadata.yaml``), so both give the same
rosbag2 bag (``rosbag2.py``: what both writers share). sqlite3 is always
rosbags'. ``ROBY_LOG_BRIDGE_MCAP_WRITER=rosbags`` (or ``foxglove``) forces
one MCAP writer.
"""

import os
import pathlib
from typing import Union

from rosbags.rosbag2.enums import StoragePlugin

from . import foxglove
from .mcap_options import DEFAULT, McapOptions
from .rosbag2 import RosbagsWriter

__all__ = ['MCAP_WRITERS', 'mcap_writer', 'open_writer', 'RosbagsWriter']

MCAP_WRITERS = ('foxglove', 'rosbags')
_VARIABLE = 'ROBY_LOG_BRIDGE_MCAP_WRITER'


def mcap_writer() -> str:
    """Return the MCAP writer to use: the environment's choice, else the fastest installed."""
    chosen = os.environ.get(_VARIABLE)
    if chosen:
        if chosen not in MCAP_WRITERS:
            raise ValueError(f'{_VARIABLE}={chosen!r}: expected foxglove or rosbags')
        if chosen == 'foxglove' and not foxglove.AVAILABLE:
            raise ValueError(f'{_VARIABLE}=foxglove: foxglove-sdk is not installed')
        return chosen
    return 'foxglove' if foxglove.AVAILABLE else 'rosbags'


def open_writer(path: pathlib.Path, storage_plugin: StoragePlugin, mcap: McapOptions = DEFAULT
                ) -> Union['RosbagsWriter', foxglove.FoxgloveWriter]:
    """Return the (unopened) rosbag2 writer of a bag at ``path``; ``mcap``: how MCAP is written."""
    if storage_plugin == StoragePlugin.MCAP and mcap_writer() == 'foxglove':
        return foxglove.FoxgloveWriter(path, storage_plugin=storage_plugin, mcap=mcap)
    return RosbagsWriter(path, storage_plugin=storage_plugin, mcap=mcap)
