# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The channels that got no message, added to an MCAP file the Foxglove SDK wrote.

The SDK writes a channel and its schema with the channel's first message: a
topic the bag lists but that got none would be missing from the file
(rosbags' AnyReader finds no type definitions in a bag with no message at
all; players list topics from the summary). rosbag2 writes every topic it
creates. So once the SDK has closed the file, the missing schemas and
channels are written at the end of the data section (before DataEnd) and
the summary after them again, with them: the chunks stay as they are, only
the file's tail (the summary: kilobytes) is read and rewritten.
"""

from dataclasses import dataclass
import pathlib
import struct
from typing import Iterator, Sequence
import zlib

MAGIC = b'\x89MCAP0\r\n'
_FOOTER, _SCHEMA, _CHANNEL, _STATISTICS, _SUMMARY_OFFSET, _DATA_END = 0x02, 0x03, 0x04, 0x0B, \
    0x0E, 0x0F
_RECORD = struct.Struct('<BQ')          # opcode, content length
_FOOTER_SIZE = _RECORD.size + 20        # summary start, summary offset start, CRC
_DATA_END_SIZE = _RECORD.size + 4       # data section CRC
_IDS = struct.Struct('<HH')             # a channel's id and schema id
_COUNTS = struct.Struct('<QHI')         # Statistics: messages, schemas, channels


@dataclass(frozen=True)
class Declared:
    """A channel the bag has, as the SDK would have written it."""

    topic: str
    schema_name: str
    schema_encoding: str
    schema_data: bytes
    message_encoding: str
    metadata: dict[str, str]


def _string(data: bytes) -> bytes:
    return struct.pack('<I', len(data)) + data


def _record(opcode: int, content: bytes) -> bytes:
    return _RECORD.pack(opcode, len(content)) + content


def _records(data: bytes) -> Iterator[tuple[int, bytes]]:
    """Yield ``(opcode, the whole record)`` of consecutive records."""
    pos = 0
    while pos < len(data):
        opcode, length = _RECORD.unpack_from(data, pos)
        end = pos + _RECORD.size + length
        if end > len(data):
            raise ValueError(f'a record at {pos} of the summary runs past it')
        yield opcode, data[pos:end]
        pos = end


def _name(record: bytes, at: int) -> str:
    (length,) = struct.unpack_from('<I', record, at)
    return record[at + 4:at + 4 + length].decode()


def add_channels(path: pathlib.Path, declared: Sequence[Declared]) -> None:
    """
    Add to the MCAP file at ``path`` the declared channels it lacks.

    Raise ValueError if the file does not end as the SDK ends it (a summary,
    a footer).
    """
    with open(path, 'r+b') as f:
        size = f.seek(0, 2)
        f.seek(size - _FOOTER_SIZE - len(MAGIC))
        footer = f.read()
        opcode, length = _RECORD.unpack_from(footer)
        if opcode != _FOOTER or length != 20 or footer[_FOOTER_SIZE:] != MAGIC:
            raise ValueError(f'{path}: no MCAP footer at its end')
        summary_start, offsets_start, summary_crc = struct.unpack_from('<QQI', footer,
                                                                       _RECORD.size)
        data_end = summary_start - _DATA_END_SIZE
        f.seek(data_end)
        tail = f.read(size - _FOOTER_SIZE - len(MAGIC) - data_end)
        if summary_start == 0 or _RECORD.unpack_from(tail) != (_DATA_END, 4):
            raise ValueError(f'{path}: no summary after the data section')
        (data_crc,) = struct.unpack_from('<I', tail, _RECORD.size)
        end = offsets_start - data_end if offsets_start else len(tail)
        summary = list(_records(tail[_DATA_END_SIZE:end]))
        added = _missing(summary, declared)
        if not added:
            return
        new = b''.join(record for _, record in added)
        summary = _with(summary, added)
        # the data section's CRC (0: not computed) goes on over what is added
        data_crc = zlib.crc32(new, data_crc) if data_crc else 0
        start = data_end + len(new) + _DATA_END_SIZE
        body, offsets = b''.join(record for _, record in summary), b''
        if offsets_start:
            offsets = _summary_offsets(summary, start)
        head = _RECORD.pack(_FOOTER, 20) + struct.pack(
            '<QQ', start, start + len(body) if offsets_start else 0)
        crc = zlib.crc32(body + offsets + head) if summary_crc else 0
        f.seek(data_end)
        f.write(new + _record(_DATA_END, struct.pack('<I', data_crc)) + body + offsets + head
                + struct.pack('<I', crc) + MAGIC)
        f.truncate()


def _missing(summary: list[tuple[int, bytes]],
             declared: Sequence[Declared]) -> list[tuple[int, bytes]]:
    """Return the schema and channel records of the declared channels the summary lacks."""
    schemas = {_name(r, _RECORD.size + 2): struct.unpack_from('<H', r, _RECORD.size)[0]
               for op, r in summary if op == _SCHEMA}
    channels = [_IDS.unpack_from(r, _RECORD.size) + (_name(r, _RECORD.size + 4),)
                for op, r in summary if op == _CHANNEL]
    topics = {topic for _, _, topic in channels}
    next_schema = max(schemas.values(), default=0) + 1
    next_channel = max((cid for cid, _, _ in channels), default=-1) + 1
    added = []
    for channel in declared:
        if channel.topic in topics:
            continue
        if channel.schema_name not in schemas:
            schemas[channel.schema_name] = next_schema
            added.append((_SCHEMA, _record(_SCHEMA, struct.pack('<H', next_schema) + _string(
                channel.schema_name.encode()) + _string(channel.schema_encoding.encode())
                + _string(channel.schema_data))))
            next_schema += 1
        metadata = b''.join(_string(k.encode()) + _string(v.encode())
                            for k, v in channel.metadata.items())
        added.append((_CHANNEL, _record(_CHANNEL, _IDS.pack(
            next_channel, schemas[channel.schema_name]) + _string(channel.topic.encode())
            + _string(channel.message_encoding.encode()) + _string(metadata))))
        topics.add(channel.topic)
        next_channel += 1
    return added


def _with(summary: list[tuple[int, bytes]],
          added: list[tuple[int, bytes]]) -> list[tuple[int, bytes]]:
    """Return the summary records with the added ones after their kind, the counts updated."""
    result = list(summary)
    for opcode, after in ((_SCHEMA, _SCHEMA), (_CHANNEL, _SCHEMA)):
        kinds = [op for op, _ in result]
        kind = opcode if opcode in kinds else after   # schemas first, channels after them
        at = len(kinds) - kinds[::-1].index(kind) if kind in kinds else 0
        result[at:at] = [a for a in added if a[0] == opcode]
    schemas = sum(op == _SCHEMA for op, _ in added)
    channels = sum(op == _CHANNEL for op, _ in added)
    for i, (opcode, record) in enumerate(result):
        if opcode == _STATISTICS:
            messages, schema_count, channel_count = _COUNTS.unpack_from(record, _RECORD.size)
            result[i] = (opcode, record[:_RECORD.size] + _COUNTS.pack(
                messages, schema_count + schemas, channel_count + channels)
                + record[_RECORD.size + _COUNTS.size:])
    return result


def _summary_offsets(summary: list[tuple[int, bytes]], start: int) -> bytes:
    """Return the Summary Offset records of the summary's groups (runs of one opcode)."""
    out, pos, i = b'', start, 0
    while i < len(summary):
        opcode, j, length = summary[i][0], i, 0
        while j < len(summary) and summary[j][0] == opcode:
            length += len(summary[j][1])
            j += 1
        out += _record(_SUMMARY_OFFSET, struct.pack('<BQQ', opcode, pos, length))
        pos, i = pos + length, j
    return out
