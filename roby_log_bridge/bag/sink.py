# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A bag as a sink for mapped messages, never half-written.

The output path follows the rule of ``output_path`` (only an earlier bag is
replaced, and only with ``overwrite``). The bag is written in a staging
directory beside it and moved to its name only once closed cleanly; a write
or close that fails (a full disk, ...) or an ``abort()`` leaves nothing.
Its metadata names the ROS distribution as rosbag2 does (``ros_distro``) and
the source logs in ``custom_data``. Compressed as rosbag2 compresses: MCAP
in zstd chunks unless told otherwise (``mcap_options``), sqlite3 only when
asked (zstd per message).
"""

import contextlib
import hashlib
import os
import sqlite3
from types import TracebackType
from typing import Any, Iterable, Iterator, Literal, Optional, Union

from rosbags.interfaces import (
    Connection, Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime,
)
from rosbags.rosbag2 import WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin

from ..errors import OutputError, StrPath
from ..mapping import Contract, OutMessage
from ..mapping.contract import QosSpec, qos_policies
from ..output_path import plan_output
from ..mapping.messages import RosbagsBuilder
from .earlier import bag_output
from .foxglove import FoxgloveWriter
from .mcap_options import mcap_options
from .rosbag2 import naming_the_distro
from .writers import open_writer, RosbagsWriter

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
# a topic's route: [serializer, the writer's log(data, stamp), messages written]
Route = list[Any]
# what the writer raises when the output fails (a full disk, a vanished directory)
_OUTPUT_ERRORS = (OSError, sqlite3.Error, WriterError)
_INFINITE = QosTime(9223372036, 854775807)


def source_data(logs: Iterable[StrPath]) -> dict[str, str]:
    """Return the ``custom_data`` of source logs: ``roby_log.N.name``, ``.size``, ``.sha256``."""
    data = {}
    for i, log in enumerate(logs):
        digest = hashlib.sha256()
        size = 0
        with open(log, 'rb') as f:
            while block := f.read(1 << 20):
                digest.update(block)
                size += len(block)
        data.update({f'roby_log.{i}.name': os.path.basename(log),
                     f'roby_log.{i}.size': str(size), f'roby_log.{i}.sha256': digest.hexdigest()})
    return data


def rosbags_qos(spec: QosSpec) -> Qos:
    """Return the rosbags Qos of a msg_defs QoS profile."""
    history, reliability, durability = qos_policies(
        spec, QosHistory, QosReliability, QosDurability)
    return Qos(history, spec['depth'], reliability, durability, _INFINITE, _INFINITE,
               QosLiveliness.AUTOMATIC, _INFINITE, False)


def log_messages(messages: Iterable[OutMessage],
                 routes: dict[str, Route]) -> Optional[tuple[int, int]]:
    """
    Serialize and log each message by the route of its topic, in one pass.

    Return the lowest and highest stamps (None: no message). A route counts
    the messages it logged, exactly even if one fails. (The same loop in C
    measured 2-5% less time for the sink: not worth it.)
    """
    first: Optional[int] = None
    last = 0
    for out in messages:
        route = routes[out.topic]
        stamp = out.stamp_ns
        route[1](route[0](out.msg), stamp)
        route[2] += 1
        if first is None:
            first = last = stamp
        elif stamp < first:
            first = stamp
        elif stamp > last:
            last = stamp
    return None if first is None else (first, last)


class BagSink:
    """
    Writes OutMessages of the contract's topics into one bag (a Sink).

    ``inputs``: the files being converted, which the output may never be
    (and which ``custom_data`` names). ``compress``: None for the storage's
    default (MCAP: zstd chunks; sqlite3: none), True or False to ask;
    ``preset``: one of rosbag2's MCAP storage preset profiles (ValueError for
    sqlite3, an unknown one, or one that contradicts ``compress``). Every
    failure of the output raises OutputError with nothing left behind. As a
    context manager, the bag is closed when the block ends normally and
    aborted (nothing left) when it raises.
    """

    def __init__(self, path: StrPath, contract: Contract, storage: str = 'mcap',
                 compress: Optional[bool] = None, preset: Optional[str] = None,
                 overwrite: bool = False, inputs: Iterable[StrPath] = ()) -> None:
        if preset is not None and storage != 'mcap':
            raise ValueError(f'storage preset profile {preset}: for MCAP bags only')
        mcap = mcap_options(compress, preset)
        self.target = plan_output(path, inputs, bag_output(storage), overwrite)
        self.path = self.target.given
        self.contract = contract
        self.inputs = list(inputs)
        self.storage = storage
        self.builder = RosbagsBuilder()
        self._connections: dict[str, Connection] = {}
        self._routes: dict[str, Route] = {}
        # the lowest and highest stamps written (None: no message yet)
        self.first_ns: Optional[int] = None
        self.last_ns: Optional[int] = None
        self._staging = self.target.stage()
        self.writer: Optional[Union[RosbagsWriter, FoxgloveWriter]] = None
        with self._or_abort('cannot create the bag'):
            self._open(open_writer(self._staging.path, STORAGES[storage], mcap),
                       compress is True and storage == 'sqlite3')

    def __enter__(self) -> 'BagSink':
        return self

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> Literal[False]:
        if kind is None:
            self.close()
        else:
            self.abort()
        return False

    def _open(self, writer: Union[RosbagsWriter, FoxgloveWriter], per_message: bool) -> None:
        self.writer = writer
        if per_message:   # sqlite3's (MCAP's is the storage's own, in its options)
            writer.set_compression(CompressionMode.MESSAGE, CompressionFormat.ZSTD)
        writer.open()
        for topic in self.contract:
            connection = self._connections[topic.name] = writer.add_connection(
                topic.name, topic.type, typestore=self.builder.typestore,
                offered_qos_profiles=[rosbags_qos(topic.qos)])
            self._routes[topic.name] = [self.builder.serializer(topic.type),
                                        writer.logger(connection), 0]

    @property
    def counts(self) -> dict[str, int]:
        """Return the number of messages written on each topic of the contract."""
        return {topic: route[2] for topic, route in self._routes.items()}

    @contextlib.contextmanager
    def _or_abort(self, what: str) -> Iterator[None]:
        """Abort the bag on any exception; a writer failure becomes one OutputError."""
        try:
            yield
        except _OUTPUT_ERRORS as exc:
            self.abort()
            reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
            raise OutputError(f'{what}: {reason}; nothing was left in its place',
                              self.path) from None
        except BaseException:
            self.abort()
            raise

    def write(self, messages: Iterable[OutMessage]) -> None:
        """Write OutMessages, each at its log time."""
        with self._or_abort('cannot write the bag'):
            writer = self._open_writer()
            stamps = log_messages(messages, self._routes)
            writer.check()
            if stamps is not None:
                first, last = stamps
                self.first_ns = first if self.first_ns is None else min(self.first_ns, first)
                self.last_ns = last if self.last_ns is None else max(self.last_ns, last)

    def close(self) -> None:
        """Close the bag and move it to its name (replacing an earlier bag if allowed)."""
        with self._or_abort('cannot close the bag'):
            writer = self._open_writer()
            writer.set_totals({self._connections[topic].id: count
                               for topic, count in self.counts.items()},
                              self.first_ns, self.last_ns)
            for key, value in source_data(self.inputs).items():
                writer.set_custom_data(key, value)
            writer.close()
            metadata = self._staging.path / 'metadata.yaml'
            metadata.write_text(naming_the_distro(metadata.read_text()))
        self.writer = None
        self._staging.commit()

    def _open_writer(self) -> Union[RosbagsWriter, FoxgloveWriter]:
        if self.writer is None:
            raise OutputError('the bag is already closed or aborted', self.path)
        return self.writer

    def abort(self) -> None:
        """Drop the bag being written: nothing is left behind (safe to call twice)."""
        writer, self.writer = self.writer, None
        if writer is not None:
            with contextlib.suppress(Exception):
                writer.abort()
        self._staging.discard()
