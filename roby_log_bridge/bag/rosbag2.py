# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
What both rosbag2 writers of a bag share: loggers, totals, MCAP options, the distribution named.

rosbags' ``Writer`` names itself (``ros_distro: rosbags``) in the metadata it
hands its storage, which keeps a copy inside the bag file (the MCAP
``rosbag2`` metadata record, the sqlite3 ``metadata`` table). Its storages
are a class attribute (``STORAGE_PLUGINS``): ours pass the copy on with the
distribution of the typestore instead, as rosbag2 writes it; the MCAP one
takes the bag's ``McapOptions`` (rosbags' own: the zstd level only).
"""

import functools
import pathlib
import re
import sys
from typing import Callable, Optional, Union

from rosbags.interfaces import Connection
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import CompressionMode, StoragePlugin
from rosbags.rosbag2.storage_mcap import McapWriter
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer

from .mcap_options import DEFAULT, McapOptions

if sys.version_info >= (3, 14):   # the zstd rosbags compresses with
    from compression import zstd
else:
    from backports import zstd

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
    def __init__(self, path: pathlib.Path, compression: CompressionMode,
                 options: McapOptions = DEFAULT) -> None:
        super().__init__(path, compression)
        if options.compressed:
            self.compression = 'zstd'
            self.compressor = functools.partial(zstd.compress, level=options.level)

    def close(self, version: int, metadata: str) -> None:
        super().close(version, naming_the_distro(metadata))


class RosbagsWriter(Writer):
    """rosbags' rosbag2 ``Writer`` as the bag sink uses it: loggers, the distribution named."""

    STORAGE_PLUGINS = {StoragePlugin.SQLITE3: _Sqlite3Storage,
                       StoragePlugin.MCAP: _McapStorage}

    def __init__(self, path: Union[str, pathlib.Path], *, storage_plugin: StoragePlugin,
                 mcap: McapOptions = DEFAULT) -> None:
        super().__init__(path, version=9, storage_plugin=storage_plugin)
        # the storages rosbags' open() makes: the MCAP one with the bag's options
        mcap_storage = functools.partial(self.STORAGE_PLUGINS[StoragePlugin.MCAP], options=mcap)
        self.STORAGE_PLUGINS = {
            **self.STORAGE_PLUGINS,
            StoragePlugin.MCAP: mcap_storage,  # type: ignore[dict-item]  # - called as the class
        }

    def logger(self, connection: Connection) -> Callable[[bytes, int], None]:
        """
        Return the ``log(data, stamp_ns)`` of a connection's messages: its storage's write.

        Not ``write``, which counts and stamps each message too: the sink
        counts and stamps once for every writer (``set_totals``). As ``write``,
        per-message compression (sqlite3's) is zstd's default level.
        """
        assert self.storage is not None   # open by now
        write = self.storage.write
        if self.compression_mode == CompressionMode.MESSAGE:
            compress = zstd.compress

            def log(data: bytes, stamp: int) -> None:
                write(connection, stamp, compress(data))
        else:
            def log(data: bytes, stamp: int) -> None:
                write(connection, stamp, data)
        return log

    def check(self) -> None:
        """Raise a failure of the output kept for later: none, rosbags' storages raise at once."""

    def set_totals(self, counts: dict[int, int], first: Optional[int],
                   last: Optional[int]) -> None:
        """
        Set what ``metadata.yaml`` says of the messages: counts by connection id, stamps.

        The sink's, kept as it logs: no logger goes through ``write``, which
        would count them.
        """
        self.counts.update(counts)
        if first is not None and last is not None:
            self.min_timestamp, self.max_timestamp = first, last
