# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The timepoint messages of a log, in file order."""

import codecs
from dataclasses import dataclass
from typing import Hashable, Iterable, Iterator

from ...droby.v5 import DRobyID
from ...logfile import Cycle, LogReader
from ...ruby_marshal.types import EncodedStr

# Integers Python writes in decimal: at most 4300 digits (its default limit; a
# larger one is in hex, as canonical JSON writes it)
_HUGE = 10 ** 4300

KINDS = {'timepoint': 'point', 'timepoint_group_start': 'start',
         'timepoint_group_end': 'end'}


@dataclass(frozen=True, slots=True)
class Timepoint:
    """One timepoint message; ``time`` in integer microseconds since the epoch."""

    kind: str          # 'point', 'start' or 'end'
    time: int
    thread_id: Hashable   # as logged, or its text when it cannot be a key
    thread_name: object
    name: object


def ruby_to_s(value: object) -> str:
    """Return what Ruby's ``to_s`` (string interpolation) gives for a decoded value."""
    if value is None:
        return ''
    if isinstance(value, DRobyID):
        return f'#<DRobyID:{value.id}>'
    if isinstance(value, bytes):
        return value.decode('utf-8', 'replace')
    if type(value) is int and not -_HUGE < value < _HUGE:
        return hex(value)
    return str(value)


def ruby_to_s_bytes(value: object) -> bytes:
    """
    Return the bytes Ruby's ``to_s`` gives for a decoded value, as ``puts`` writes them.

    A String is its own bytes, whatever they are (binary, invalid in its
    encoding, or text in an encoding other than UTF-8), not a decoding of them.
    """
    if isinstance(value, bytes):
        return bytes(value)
    if type(value) is EncodedStr:   # decoded with that codec: encoding it gives the bytes back
        return str(value).encode(codecs.lookup(value.encoding).name)
    return ruby_to_s(value).encode('utf-8', 'surrogateescape')


def timepoints_of(cycles: Iterable[Cycle]) -> Iterator[Timepoint]:
    """Yield the Timepoints of decoded cycles; other messages are skipped."""
    for cycle in cycles:
        for msg in cycle.messages:
            kind = KINDS.get(msg.name)
            if kind is None:
                continue
            thread_id, thread_name, name = (list(msg.args) + [None] * 3)[:3]
            try:
                hash(thread_id)
            except TypeError:   # a thread is told apart by its id: keep it a key
                thread_id = ruby_to_s(thread_id)
            yield Timepoint(kind, msg.sec * 1_000_000 + msg.usec, thread_id, thread_name, name)


def read_timepoints(reader: LogReader) -> Iterator[Timepoint]:
    """Yield the Timepoints of an open LogReader (errors end the iteration)."""
    yield from timepoints_of(reader.cycles())
