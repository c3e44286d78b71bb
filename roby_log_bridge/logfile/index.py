# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Roby's ``.idx`` index files: read, validate, rebuild and write.

Layout (lib/roby/droby/logfile/index.rb): u64 LE size and u32 LE mtime
seconds and nanoseconds of the indexed log, then one size-prefixed Marshal
Hash per cycle: the cycle_end info plus ``event_count`` (messages whose name
does not start with ``timepoint``) and ``pos`` (offset of the cycle's size
prefix in the log).
"""

import os
import re
import stat
import struct
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Optional

from ..droby import REGISTRY
from ..errors import DecodeError, IndexFileError, MessageWarning, StrPath
from ..output_path import OutputKind, plan_output, Target
from ..ruby_marshal import dumps, make_loads
from ..ruby_marshal.expansion import EXPANSION
from ..ruby_marshal.types import Symbol
from ..ruby_marshal.shapes import describe
from .reader import Cycle, is_log_time, LogReader, open_regular

# an index entry: the cycle_end info Hash, with event_count and pos
Entry = dict[Any, Any]

_HEADER = struct.Struct('<QLL')
_SIZE = struct.Struct('<I')
_MARSHAL = b'\x04\x08'
# An entry is a cycle's cycle_end info, which the cycle's chunk holds, plus
# its count and offset: an index larger than twice its log is not its index
# (and would cost memory in proportion to what it claims, not to the log).
_MAX_RATIO = 2


def index_path_for(log_path: StrPath) -> str:
    """Roby's default index path: the log path with ``.log`` replaced by ``.idx``."""
    return re.sub(r'\.log$', '', os.fspath(log_path)) + '.idx'


@dataclass
class LogIndex:
    """An index: the size and mtime of the log it was made for, and entries."""

    file_size: int
    mtime_sec: int
    mtime_nsec: int
    entries: list[Entry] = field(default_factory=list)

    def valid_for(self, log_path: StrPath) -> bool:
        """Whether the log file still has the size and mtime recorded here."""
        st = os.stat(log_path)
        return (st.st_size == self.file_size
                and st.st_mtime_ns == self.mtime_sec * 1_000_000_000 + self.mtime_nsec)

    def positions(self) -> list[int]:
        """File position of every cycle."""
        return [entry[Symbol('pos')] for entry in self.entries]

    def cycle_at_time(self, time: float) -> int:
        """
        Return the number of the first cycle starting at or after ``time`` (float s).

        First in log order: cycle starts may go backwards (a clock set back).
        """
        starts = (sec + usec / 1e6 for sec, usec in
                  (entry[Symbol('start')] for entry in self.entries))
        return next((i for i, start in enumerate(starts) if start >= time), len(self.entries))


def read_index(path: StrPath, log_path: Optional[StrPath] = None) -> LogIndex:
    """
    Read an index file; raise IndexFileError naming the offset when malformed.

    With ``log_path``, an index whose header is not that log's is returned
    without its entries (it is stale): its size costs nothing, whatever it is.
    """
    path = os.fspath(path)
    try:
        with open_regular(path, 'index', IndexFileError) as io:
            data = io.read(_HEADER.size)
            if len(data) < _HEADER.size:
                raise IndexFileError('index file shorter than its 16-byte header', path, 0)
            index = LogIndex(*_HEADER.unpack_from(data))
            if log_path is not None and not index.valid_for(log_path):
                return index
            size = os.fstat(io.fileno()).st_size
            if size > _HEADER.size + _MAX_RATIO * index.file_size:
                raise IndexFileError(f'{size} bytes of index for a log of {index.file_size} '
                                     'bytes: more than its cycles can need', path, 0)
            data += io.read()
    except OSError as exc:
        raise IndexFileError(f'cannot read index: {exc.strerror}', path) from None
    # one decoder for every entry, bounded as the log's chunks are (an untrusted file)
    loads = make_loads(REGISTRY, expansion=EXPANSION)
    pos = _HEADER.size
    after = 0   # where the next cycle may start: cycles are in log order, apart
    while pos < len(data):
        if pos + 4 > len(data):
            raise IndexFileError('index ends inside an entry size', path, pos)
        (length,) = _SIZE.unpack_from(data, pos)
        if pos + 4 + length > len(data):
            raise IndexFileError('index ends inside an entry', path, pos)
        try:
            entry = loads(data[pos + 4:pos + 4 + length])
        except DecodeError as exc:
            raise IndexFileError(f'index entry cannot be decoded: {exc.message}',
                                 path, pos) from None
        if not isinstance(entry, dict) or 'pos' not in entry:
            raise IndexFileError('index entry is not a cycle Hash', path, pos)
        at = entry['pos']
        if type(at) is not int or not after <= at <= index.file_size - _SIZE.size:
            raise IndexFileError('index entry whose pos is not a cycle offset after the '
                                 "previous one's, within the log", path, pos)
        after = at + _SIZE.size + 1
        index.entries.append(entry)
        pos += 4 + length
    return index


def index_entry(cycle: Cycle, warn: Optional[Callable[[str], None]] = None) -> Entry:
    """
    Return the index entry of a decoded cycle, as Roby's Index.process_one_cycle.

    What an index cannot hold is reported to ``warn(problem)``: a ``start``
    that is not a [sec, usec] log time (the entry gets the time of the
    cycle's first message), info values that cannot be written (left out).
    """
    last = cycle.messages[-1] if cycle.messages else None
    info = last.args[0] if last is not None and last.args \
        and isinstance(last.args[0], dict) else {}
    entry = dict(info)
    entry[Symbol('event_count')] = sum(
        1 for m in cycle.messages if not m.name.startswith('timepoint'))
    entry[Symbol('pos')] = cycle.pos
    start = entry.get('start')
    if info and not is_log_time(start):
        first = cycle.messages[0]
        _report(warn, f'the cycle_end start is {describe(start)}, not [sec, usec] in range: '
                      "indexed at the time of the cycle's first message")
        entry[Symbol('start')] = [first.sec, first.usec]
    try:
        dumps(entry)
    except TypeError:
        for key, value in list(entry.items()):
            try:
                dumps({key: value})
            except TypeError as exc:
                _report(warn, f'the cycle_end {key} cannot be indexed ({exc}): left out')
                del entry[key]
    return entry


def _report(warn: Optional[Callable[[str], None]], problem: str) -> None:
    if warn is not None:
        warn(problem)


def build_index(reader: LogReader,
                on_warning: Optional[Callable[[MessageWarning], None]] = None) -> LogIndex:
    """
    Index every complete cycle of an open LogReader (file size and mtime now).

    ``on_warning(MessageWarning)`` gets what the index could not hold as logged.
    """
    st = os.stat(reader.path)
    index = LogIndex(st.st_size, st.st_mtime_ns // 1_000_000_000,
                     st.st_mtime_ns % 1_000_000_000)
    for cycle in reader.cycles():
        def warn(problem: str, cycle: Cycle = cycle) -> None:
            if on_warning is not None:
                last = cycle.messages[-1]
                on_warning(MessageWarning(f'{problem} while serving {last.name}',
                                          reader.path, cycle.pos, cycle.index,
                                          len(cycle.messages) - 1, str(last.name)))
        index.entries.append(index_entry(cycle, warn))
    return index


def not_an_index(path: StrPath) -> Optional[str]:
    """Return None when ``path`` is an index file (safe to rebuild), else why it is not."""
    if not stat.S_ISREG(os.lstat(path).st_mode):
        return 'not a regular file'
    with open(path, 'rb') as io:
        head = io.read(_HEADER.size + _SIZE.size + 2)
    # the 16-byte header, then nothing or a size-prefixed Marshal 4.8 entry
    entry = _HEADER.size + _SIZE.size
    if len(head) == _HEADER.size or head[entry:] == _MARSHAL:
        return None
    return 'a file that is not a Roby index'


INDEX = OutputKind('index', not_an_index)


def plan_index_output(path: StrPath, inputs: Iterable[StrPath] = ()) -> Target:
    """
    Check where an index may be written (see ``output_path``); return the Target.

    An index is derived from its log: an existing index file is replaced (as
    Roby's rebuild-index does), anything else is refused.
    """
    return plan_output(path, inputs, INDEX, overwrite=True)


def write_index(index: LogIndex, path: StrPath, inputs: Iterable[StrPath] = ()) -> None:
    """
    Write an index file that Roby's Index.read accepts, never half-written.

    The file is written beside its name and moved there once complete; on
    any failure nothing is left. ``inputs``: files it may never replace.
    """
    with plan_index_output(path, inputs).stage() as staged, open(staged, 'wb') as io:
        io.write(_HEADER.pack(index.file_size, index.mtime_sec, index.mtime_nsec))
        for entry in index.entries:
            data = dumps(entry)
            io.write(_SIZE.pack(len(data)))
            io.write(data)
