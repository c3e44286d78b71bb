# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
rosbags' rosbag2 ``Writer`` with the Foxglove SDK's compiled MCAP writer as its storage.

rosbags still makes the connections, type hashes, QoS and ``metadata.yaml``;
the SDK writes the MCAP file: profile ``ros2``, ``ros2msg`` schemas of the
full definitions, channel metadata ``offered_qos_profiles`` and
``topic_type_hash`` (as rosbag2 writes them), the ``rosbag2`` metadata record,
zstd chunks by default (``mcap_options``), and every channel of the bag,
messages or not (``mcap_channels``). Each bag has a ``foxglove.Context`` of
its own with the file as its only sink: no server is started, no socket opened.
"""

import pathlib
from types import ModuleType
from typing import Any, Callable, cast, Optional

from rosbags.interfaces import Connection, ConnectionExtRosbag2
from rosbags.rosbag2 import WriterError
from rosbags.rosbag2.enums import CompressionMode, StoragePlugin

from .mcap_channels import add_channels, Declared
from .mcap_options import DEFAULT, McapOptions
from .rosbag2 import naming_the_distro, RosbagsWriter

foxglove: Optional[ModuleType]
try:
    import foxglove
    from foxglove.mcap import MCAPCompression, MCAPWriteOptions
except ImportError:  # not installed (no wheel for this platform): rosbags writes MCAP
    foxglove = None

AVAILABLE = foxglove is not None


class _Output:
    """
    The MCAP file as the SDK writes to it: the first failure is kept, not raised.

    The SDK logs a failed write to stderr, once per message after it, and goes
    on; so the first OSError is kept, later writes dropped (the bag is going to
    be discarded) and the error raised by the writer between batches. A
    dropped write still moves the file position, as the SDK's checks expect.
    """

    def __init__(self, path: pathlib.Path) -> None:
        self.file = open(path, 'xb', buffering=0)   # the SDK buffers: chunks
        self.error: Optional[OSError] = None

    def write(self, data: bytes) -> int:
        if self.error is None:
            try:
                return self.file.write(data) or 0
            except OSError as exc:
                self.error = exc
        self.file.seek(len(data), 1)   # past the end: no space taken
        return len(data)

    def seek(self, offset: int, whence: int = 0) -> int:
        return self.file.seek(offset, whence)

    def flush(self) -> None:
        """Do nothing: the file is unbuffered."""

    def check(self) -> None:
        """Raise the first failure of a write."""
        if self.error is not None:
            raise self.error


class FoxgloveMcapStorage:
    """The MCAP storage of rosbags' ``Writer`` (its StorageWriter protocol), through the SDK."""

    def __init__(self, path: pathlib.Path, _compression: CompressionMode,
                 options: McapOptions = DEFAULT) -> None:
        assert foxglove is not None   # chosen only when the SDK is installed
        self.path = path / f'{path.name}.mcap'   # the name rosbags and rosbag2 give it
        self.output = _Output(self.path)
        # the CRCs rosbag2 writes: the summary's, not the chunks'
        # (rosbag2_storage_mcap sets noChunkCRC) nor the data section's (off by
        # default in mcap's C++ writer), which rosbags' writer leaves out too;
        # the chunk CRCs cost a fifth of the SDK's time
        writer_options = MCAPWriteOptions(
            compression=MCAPCompression.Zstd if options.compressed else None,
            compression_level=options.level, compression_threads=options.threads,
            use_chunks=options.chunked, chunk_size=options.chunk_size, profile='ros2',
            calculate_chunk_crcs=False, calculate_data_section_crc=False,
            calculate_summary_section_crc=options.summary_crc)
        self.context = foxglove.Context()
        self.writer = foxglove.open_mcap(self.output, context=self.context,
                                         writer_options=writer_options)
        self.schemas: dict[str, Any] = {}
        self.channels: dict[int, Any] = {}
        self.declared: list[Declared] = []

    def add_msgtype(self, connection: Connection) -> None:
        """Keep the schema of a message type (written with its first channel)."""
        assert foxglove is not None
        self.schemas[connection.msgtype] = foxglove.Schema(
            name=connection.msgtype, encoding='ros2msg',
            data=connection.msgdef.data.encode())

    def add_connection(self, connection: Connection, offered_qos_profiles: str) -> None:
        """Add the channel of a connection (the SDK writes it with its first message)."""
        encoding = cast(ConnectionExtRosbag2, connection.ext).serialization_format
        metadata = {'offered_qos_profiles': offered_qos_profiles,
                    'topic_type_hash': connection.digest}
        self.channels[connection.id] = self.context._create_channel(
            connection.topic, message_encoding=encoding,
            schema=self.schemas[connection.msgtype], metadata=metadata)
        self.declared.append(Declared(connection.topic, connection.msgtype, 'ros2msg',
                                      connection.msgdef.data.encode(), encoding, metadata))

    def write(self, connection: Connection, timestamp: int, data: bytes) -> None:
        """Write one message."""
        self.channels[connection.id].log(data, log_time=timestamp)

    def close(self, _version: int, metadata: str) -> None:
        """Write the ``rosbag2`` metadata record and the summary, then close the file."""
        try:
            self.writer.write_metadata('rosbag2',
                                       {'serialized_metadata': naming_the_distro(metadata)})
            self.writer.close()
        except RuntimeError as exc:   # the SDK's FoxgloveError
            self.output.check()
            raise WriterError(str(exc)) from None
        finally:
            self.output.file.close()
        self.output.check()
        try:
            add_channels(self.path, self.declared)   # those without a message
        except ValueError as exc:
            raise WriterError(str(exc)) from None

    def abort(self) -> None:
        """Drop what is left to write and close the file (the staging directory goes)."""
        self.output.error = self.output.error or OSError('aborted')
        try:
            self.writer.close()
        except RuntimeError:
            pass
        finally:
            self.output.file.close()


class FoxgloveWriter(RosbagsWriter):
    """rosbags' rosbag2 ``Writer`` with the SDK's MCAP storage, whose channels the sink logs to."""

    STORAGE_PLUGINS = {
        StoragePlugin.MCAP: FoxgloveMcapStorage,
    }

    def logger(self, connection: Connection) -> Callable[[bytes, int], None]:
        """
        Return the ``log(data, stamp_ns)`` of a connection's messages: its SDK channel's.

        The channel's own bound ``log``, called positionally: the storage's
        ``write`` that the base's logger calls names ``log_time``, which
        costs more. The sink counts and stamps, as for the base.
        """
        log: Callable[[bytes, int], None] = self._storage().channels[connection.id].log
        return log

    def check(self) -> None:
        """Raise the output's first failure (the SDK only logs it)."""
        self._storage().output.check()

    def _storage(self) -> FoxgloveMcapStorage:
        return cast(FoxgloveMcapStorage, self.storage)   # ours, open by now
