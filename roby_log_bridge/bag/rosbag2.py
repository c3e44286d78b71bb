# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
What both rosbag2 writers of a bag share: batch writes, and the ROS distribution named.

rosbags' ``Writer`` names itself (``ros_distro: rosbags``) in the metadata it
hands its storage, which keeps a copy inside the bag file (the MCAP
``rosbag2`` metadata record, the sqlite3 ``metadata`` table). Its storages
are a class attribute (``STORAGE_PLUGINS``): ours pass the copy on with the
distribution of the typestore instead, as rosbag2 writes it.
"""

import re
from typing import Sequence

from rosbags.interfaces import Connection
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

# the distribution of the typestore (ros_types.TYPESTORE)
ROS_DISTRO = 'jazzy'
_ROSBAGS_DISTRO = re.compile(r'^(\s*ros_distro:) rosbags$', re.MULTILINE)


def naming_the_distro(metadata: str) -> str:
    """Return rosbag2 metadata (YAML) with ROS_DISTRO where rosbags wrote its own name."""
    return _ROSBAGS_DISTRO.sub(rf'\1 {ROS_DISTRO}', metadata)


class _Sqlite3Storage(Sqlite3Writer):
    def close(self, version: int, metadata: str) -> None:
        super().close(version, naming_the_distro(metadata))


class _McapStorage(McapWriter):
    def close(self, version: int, metadata: str) -> None:
        super().close(version, naming_the_distro(metadata))


class RosbagsWriter(Writer):
    """rosbags' rosbag2 ``Writer`` as the bag sink uses it: batches, the distribution named."""

    STORAGE_PLUGINS = {StoragePlugin.SQLITE3: _Sqlite3Storage,
                       StoragePlugin.MCAP: _McapStorage}

    def write_many(self, batch: Sequence[tuple[Connection, int, bytes]]) -> None:
        """Write ``(connection, stamp_ns, data)`` triples in order (a writer may batch them)."""
        write = self.write
        for connection, stamp, data in batch:
            write(connection, stamp, data)
