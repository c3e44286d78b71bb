# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A bag as a sink for mapped messages, never half-written.

The bag is written under a temporary directory beside the output and moved
to its name only once closed, so an existing output is never replaced by a
partial one, and a closed bag (also after an interruption) is always valid.
Its metadata names the ROS distribution as rosbag2 does (``ros_distro``) and
the source logs in ``custom_data``.
"""

import hashlib
import os
import pathlib
import re
import shutil
import tempfile

from rosbags.interfaces import (
    Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime,
)
from rosbags.rosbag2 import Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin

from ..errors import OutputError
from ..ros_types import RosbagsBuilder

STORAGES = {'mcap': StoragePlugin.MCAP, 'sqlite3': StoragePlugin.SQLITE3}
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
    """Writes OutMessages of the contract's topics into one bag."""

    def __init__(self, path, contract, storage='mcap', compress=False, overwrite=False,
                 sources=()):
        self.path = pathlib.Path(path)
        self.contract = contract
        self.sources = list(sources)
        if self.path.exists() and not overwrite:
            raise OutputError('output exists (use --overwrite to replace it)', self.path)
        parent = self.path.parent
        if not parent.is_dir():
            raise OutputError('output directory does not exist or is not a directory', parent)
        try:
            self._tmp = pathlib.Path(tempfile.mkdtemp(prefix=f'.{self.path.name}.',
                                                      suffix='.partial', dir=parent))
        except OSError as exc:
            raise OutputError(f'cannot write here: {exc.strerror}', parent) from None
        self.builder = RosbagsBuilder()
        self.writer = Writer(self._tmp / self.path.name, version=9,
                             storage_plugin=STORAGES[storage])
        if compress:
            mode = CompressionMode.STORAGE if storage == 'mcap' else CompressionMode.MESSAGE
            self.writer.set_compression(mode, CompressionFormat.ZSTD)
        self.storage = storage
        self.counts = {}
        self._connections = {}
        self._open()

    def _open(self):
        try:
            self.writer.open()
        except (WriterError, OSError) as exc:
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise OutputError(f'cannot create bag: {exc}', self.path) from None
        for topic in self.contract:
            self._connections[topic.name] = self.writer.add_connection(
                topic.name, topic.type, typestore=self.builder.typestore,
                offered_qos_profiles=[rosbags_qos(topic.qos)])
            self.counts[topic.name] = 0

    def write(self, messages):
        """Write OutMessages, each at its log time."""
        serialize = self.builder.serialize
        write = self.writer.write
        connections = self._connections
        counts = self.counts
        for out in messages:
            write(connections[out.topic], out.stamp_ns, serialize(out.type, out.msg))
            counts[out.topic] += 1

    def close(self):
        """Close the bag and move it to its name (replacing an old one if allowed)."""
        for key, value in source_data(self.sources).items():
            self.writer.set_custom_data(key, value)
        self.writer.close()
        metadata = self._tmp / self.path.name / 'metadata.yaml'
        metadata.write_text(_ROSBAGS_DISTRO.sub(rf'\1 {ROS_DISTRO}', metadata.read_text()))
        if self.path.exists():
            shutil.rmtree(self.path) if self.path.is_dir() else self.path.unlink()
        os.replace(self._tmp / self.path.name, self.path)
        shutil.rmtree(self._tmp, ignore_errors=True)
