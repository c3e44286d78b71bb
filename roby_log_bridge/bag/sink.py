# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A bag as a sink for mapped messages, never half-written.

The output path follows the rule of ``output_path`` (only an earlier bag is
replaced, and only with ``overwrite``). The bag is written in a staging
directory beside it and moved to its name only once closed cleanly; a write
or close that fails (a full disk, ...) or an ``abort()`` leaves nothing.
Its metadata names the ROS distribution as rosbag2 does (``ros_distro``) and
the source logs in ``custom_data``.
"""

import contextlib
import hashlib
import os
import re
import sqlite3

from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime,
)
from rosbags.rosbag2 import WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin

from ..errors import OutputError
from ..output_path import plan_output
from ..ros_types import RosbagsBuilder
from .earlier import bag_output
from .writers import open_writer

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
# what the writer raises when the output fails (a full disk, a vanished directory)
_OUTPUT_ERRORS = (OSError, sqlite3.Error, WriterError)
_INFINITE = QosTime(9223372036, 854775807)
_RELIABILITY = {'reliable': QosReliability.RELIABLE, 'best_effort': QosReliability.BEST_EFFORT}
_DURABILITY = {'volatile': QosDurability.VOLATILE,
               'transient_local': QosDurability.TRANSIENT_LOCAL}
_HISTORY = {'keep_last': QosHistory.KEEP_LAST, 'keep_all': QosHistory.KEEP_ALL}
# the distribution of the typestore; rosbags writes its own name there
ROS_DISTRO = 'jazzy'
_ROSBAGS_DISTRO = re.compile(r'^(\s*ros_distro:) rosbags$', re.MULTILINE)


def source_data(logs):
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


def rosbags_qos(spec):
    """Return the rosbags Qos of a msg_defs QoS profile."""
    return Qos(_HISTORY[spec['history']], spec['depth'], _RELIABILITY[spec['reliability']],
               _DURABILITY[spec['durability']], _INFINITE, _INFINITE,
               QosLiveliness.AUTOMATIC, _INFINITE, False)


class BagSink:
    """
    Writes OutMessages of the contract's topics into one bag.

    ``inputs``: the files being converted, which the output may never be
    (and which ``custom_data`` names). Every failure of the output raises
    OutputError with nothing left behind.
    """

    def __init__(self, path, contract, storage='mcap', compress=False, overwrite=False,
                 inputs=()):
        self.target = plan_output(path, inputs, bag_output(storage), overwrite)
        self.path = self.target.given
        self.contract = contract
        self.inputs = list(inputs)
        self.storage = storage
        self.counts = {}
        self.builder = RosbagsBuilder()
        self._connections = {}
        self._staging = self.target.stage()
        self.writer = None
        with self._or_abort('cannot create the bag'):
            self._open(compress)

    def _open(self, compress):
        self.writer = open_writer(self._staging.path, STORAGES[self.storage])
        if compress:
            mode = CompressionMode.STORAGE if self.storage == 'mcap' \
                else CompressionMode.MESSAGE
            self.writer.set_compression(mode, CompressionFormat.ZSTD)
        self.writer.open()
        for topic in self.contract:
            self._connections[topic.name] = self.writer.add_connection(
                topic.name, topic.type, typestore=self.builder.typestore,
                offered_qos_profiles=[rosbags_qos(topic.qos)])
            self.counts[topic.name] = 0

    @contextlib.contextmanager
    def _or_abort(self, what):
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

    def write(self, messages):
        """Write OutMessages, each at its log time."""
        serialize = self.builder.serialize
        connections = self._connections
        counts = self.counts
        with self._or_abort('cannot write the bag'):
            batch = [(connections[out.topic], out.stamp_ns, serialize(out.type, out.msg))
                     for out in messages]
            self.writer.write_many(batch)
            for out in messages:
                counts[out.topic] += 1

    def close(self):
        """Close the bag and move it to its name (replacing an earlier bag if allowed)."""
        with self._or_abort('cannot close the bag'):
            for key, value in source_data(self.inputs).items():
                self.writer.set_custom_data(key, value)
            self.writer.close()
            metadata = self._staging.path / 'metadata.yaml'
            metadata.write_text(_ROSBAGS_DISTRO.sub(rf'\1 {ROS_DISTRO}', metadata.read_text()))
        self.writer = None
        self._staging.commit()

    def abort(self):
        """Drop the bag being written: nothing is left behind (safe to call twice)."""
        writer, self.writer = self.writer, None
        if writer is not None:
            with contextlib.suppress(Exception):
                writer.abort()
        self._staging.discard()
