# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Streaming reader of Roby event logs.

A log is ``ROBYLOG``, a u32 LE format version, a size-prefixed Marshal dump
of the options Hash, then one size-prefixed Marshal dump per execution cycle:
a flat Array of ``name, sec, usec, args`` quadruples. Cycles are read one at
a time, so memory does not depend on the size of the file.
"""

import os
import stat
import struct
from dataclasses import dataclass
from typing import Any, BinaryIO, Callable, Iterator, Optional

from ..droby import REGISTRY, v5
from ..errors import (
    Location, ContentWarning, CorruptChunk, DecodeError, NotARobyLog, RobyLogError, TruncatedLog,
    UnsupportedVersion,
)
from ..ruby_marshal import ClassRegistry, compiled, default_implementation, loads, make_loads
from ..ruby_marshal.expansion import EXPANSION
from ..ruby_marshal.shapes import describe

MAGIC = b'ROBYLOG'
FORMAT_VERSION = 5
PROLOGUE_SIZE = len(MAGIC) + 4
_SIZE = struct.Struct('<I')
# The log times that both a bag timestamp (uint64 ns) and a builtin_interfaces/Time
# (int32 s, uint32 ns) can hold: 0 <= sec <= MAX_SEC, 0 <= usec < 10^6.
MAX_SEC = 2**31 - 1


def out_of_range(raw_time: tuple[int, int]) -> str:
    """Say what the time rule did with a log time out of range."""
    shown = ', '.join(str(n) if abs(n) < 10**20 else f'a {n.bit_length()}-bit Integer'
                      for n in raw_time)
    return (f'the log time [{shown}] is out of range (0 <= sec <= {MAX_SEC}, '
            '0 <= usec < 1000000): stamped with the time before it')


def is_log_time(value: object) -> bool:
    """Whether value is a ``[sec, usec]`` Array of a log time in range (cycle_end's start)."""
    return type(value) is list and len(value) == 2 and type(value[0]) is int \
        and type(value[1]) is int and 0 <= value[0] <= MAX_SEC and 0 <= value[1] < 1_000_000


@dataclass(slots=True)
class Message:
    """
    One logged call: ``name`` (a Symbol), its log time and its arguments.

    A logged time out of range (see ``MAX_SEC``) is kept in ``raw_time``, and
    ``sec``, ``usec`` are then those of the message before it in the log
    (0, 0 for the first), so stamps stay valid and in order.
    """

    name: str
    sec: int
    usec: int
    args: list[Any]
    raw_time: Optional[tuple[int, int]] = None

    @property
    def time(self) -> float:
        """Log time in float seconds."""
        return self.sec + self.usec / 1e6

    @property
    def stamp_ns(self) -> int:
        """Log time in integer nanoseconds."""
        return self.sec * 1_000_000_000 + self.usec * 1000


@dataclass(slots=True)
class Cycle:
    """One execution cycle: chunk number, file position of its size prefix."""

    index: int
    pos: Optional[int]   # None: not read from a file (Roby's log server)
    size: int
    messages: list[Message]
    models: bool = True   # False: the chunk holds no model dump (``holds_models``)


# The Ruby classes of the dumps of models that are registered by droby id.
# Marshal writes a class's name in full once in every dump that holds an
# instance, so a chunk without any of these names holds no such model: most
# chunks, which the plan model then need not search for models.
_MODEL_CLASS_NAMES = tuple(c.RUBY_CLASS.encode() for c in (
    v5.DRobyModel, v5.DRobyClass, v5.TaskModelDump))


def holds_models(payload: bytes) -> bool:
    """Return whether a chunk may hold a model dump (see ``Cycle.models``)."""
    return any(name in payload for name in _MODEL_CLASS_NAMES)


def open_regular(path: str, what: str = 'log',
                 error: type[RobyLogError] = RobyLogError) -> BinaryIO:
    """
    Open a regular file for reading, refusing anything else at once.

    A FIFO, a socket or a device is refused before reading: opening a FIFO
    would wait for a writer forever (``tail`` is the command for live data).
    The file is opened non-blocking, checked, then read normally.
    """
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as exc:
        raise error(f'cannot read {what}: {exc.strerror}', path) from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            hint = ' (use `tail` for a log being written)' if what == 'log' else ''
            raise error(f'not a regular file ({_file_type(mode)}): give the {what} '
                        f'file itself{hint}', path)
        os.set_blocking(fd, True)
        return os.fdopen(fd, 'rb')
    except BaseException:
        os.close(fd)
        raise


def _file_type(mode: int) -> str:
    kinds = ((stat.S_ISDIR, 'a directory'), (stat.S_ISFIFO, 'a FIFO'),
             (stat.S_ISSOCK, 'a socket'), (stat.S_ISCHR, 'a character device'),
             (stat.S_ISBLK, 'a block device'))
    return next((name for test, name in kinds if test(mode)), 'not a file')


ChunkDecoder = Callable[[int, Optional[int], bytes], Cycle]   # (index, pos, payload) -> Cycle


def cycle_decoder(registry: ClassRegistry = REGISTRY) -> ChunkDecoder:
    """
    Return ``decode(index, pos, payload)``: one cycle chunk into its Cycle.

    A decoder belongs to one log: it remembers the last valid log time, which
    stamps a message whose own time is out of range. With the compiled
    decoder, the Messages are built by its compiled ``messages_of``. Used by
    the reader, the file follower and the log server's client alike.
    """
    implementation = default_implementation()
    loads_chunk = make_loads(registry, implementation=implementation, expansion=EXPANSION)
    build: Callable[[object, list[int]], list[Message]] = messages_of
    if implementation == 'c':
        build = compiled.message_builder(Message, MAX_SEC)
    last = [0, 0]

    def decode(index: int, pos: Optional[int], payload: bytes) -> Cycle:
        return Cycle(index, pos, len(payload), build(loads_chunk(payload), last),
                     holds_models(payload))
    return decode


def messages_of(value: object, last: Optional[list[int]] = None) -> list[Message]:
    """
    Check a decoded cycle chunk and return its list of Messages.

    ``last`` ([sec, usec], updated) is the last valid log time before the chunk.
    """
    if not isinstance(value, list) or len(value) % 4:
        raise DecodeError('chunk is not a flat array of name, sec, usec, args')
    if last is None:
        last = [0, 0]
    messages: list[Message] = []
    add = messages.append
    for name, sec, usec, args in zip(value[::4], value[1::4], value[2::4], value[3::4]):
        if not isinstance(name, str) or type(sec) is not int \
                or type(usec) is not int or not isinstance(args, list):
            raise DecodeError(f'message {len(messages)} is not name, sec, usec, args')
        if 0 <= sec <= MAX_SEC and 0 <= usec < 1_000_000:
            last[0] = sec
            last[1] = usec
            add(Message(name, sec, usec, args))
        else:
            add(Message(name, last[0], last[1], args, (sec, usec)))
    return messages


class LogReader:
    """
    Reads the header of a Roby log, then streams its cycles.

    ``skip_corrupt``: a chunk that fails to decode is recorded in ``errors``
    and skipped instead of ending the iteration. ``warnings`` holds the
    ContentWarnings of the header.
    """

    def __init__(self, path: 'str | os.PathLike[str]', registry: ClassRegistry = REGISTRY,
                 skip_corrupt: bool = False) -> None:
        self.path = os.fspath(path)
        self._decode = cycle_decoder(registry)
        self.skip_corrupt = skip_corrupt
        self.errors: list[CorruptChunk] = []
        with open_regular(self.path) as io:
            try:
                self.version, self.options, self.data_pos = read_header(io, self.path)
            except OSError as exc:
                raise RobyLogError(f'cannot read log: {exc.strerror}', self.path) from None
        plugins = self.options.get('plugins')
        self.warnings: list[ContentWarning] = []
        if plugins is not None and not isinstance(plugins, list):
            self.warnings.append(ContentWarning(
                f'the header\'s plugins is {describe(plugins)}, not an Array: read as none',
                self.path, PROLOGUE_SIZE + 4))

    @property
    def plugins(self) -> list[Any]:
        """Return the Roby plugins the log was written with."""
        plugins = self.options.get('plugins')
        return list(plugins) if isinstance(plugins, list) else []

    def file_size(self) -> int:
        """Return the current size of the log file."""
        return os.stat(self.path).st_size

    def chunks(self, start_pos: Optional[int] = None,
               start_index: int = 0) -> Iterator[tuple[int, int, bytes]]:
        """
        Yield ``(index, pos, payload)`` for every complete chunk.

        Raises TruncatedLog, after the last complete chunk, when the file ends
        inside a chunk.
        """
        pos = self.data_pos if start_pos is None else start_pos
        index = start_index
        with open_regular(self.path) as io:
            io.seek(pos)
            while True:
                head = io.read(4)
                if not head:
                    return
                if len(head) < 4:
                    raise TruncatedLog(
                        f'file ends inside the size prefix of cycle {index}',
                        self.path, pos)
                (size,) = _SIZE.unpack(head)
                payload = io.read(size)
                if len(payload) < size:
                    raise TruncatedLog(
                        f'file ends inside cycle {index} ({len(payload)} of '
                        f'{size} bytes)', self.path, pos)
                yield index, pos, payload
                index += 1
                pos += 4 + size

    def cycles(self, start_pos: Optional[int] = None,
               start_index: int = 0) -> Iterator[Cycle]:
        """Yield every complete cycle, decoded, in file order."""
        for index, pos, payload in self.chunks(start_pos, start_index):
            try:
                cycle = self._decode(index, pos, payload)
            except DecodeError as exc:
                err = CorruptChunk.undecodable(exc, self.path, pos, index)
                if not self.skip_corrupt:
                    raise err from None
                self.errors.append(err)
                continue
            yield cycle


def read_header(io: BinaryIO, path: Location) -> tuple[int, dict[Any, Any], int]:
    """
    Read and check the prologue and options chunk of an open log file.

    Returns ``(version, options, position of the first cycle)``.
    """
    prologue = io.read(PROLOGUE_SIZE)
    if prologue[:len(MAGIC)] != MAGIC[:len(prologue)] or not prologue:
        raise NotARobyLog('not a Roby event log (no ROBYLOG magic)', path, 0)
    if len(prologue) < PROLOGUE_SIZE:
        raise TruncatedLog('file ends inside the log prologue', path, 0)
    (version,) = _SIZE.unpack_from(prologue, len(MAGIC))
    if version < FORMAT_VERSION:
        raise UnsupportedVersion(
            f'log format version {version} is older than {FORMAT_VERSION}; '
            'convert it with `roby-log upgrade-format`', path, len(MAGIC))
    if version > FORMAT_VERSION:
        raise UnsupportedVersion(
            f'log format version {version} is newer than {FORMAT_VERSION}, '
            'the only one this reader knows', path, len(MAGIC))
    head = io.read(4)
    if len(head) < 4:
        raise TruncatedLog('file ends before the options header', path,
                           PROLOGUE_SIZE)
    (size,) = _SIZE.unpack(head)
    payload = io.read(size)
    if len(payload) < size:
        raise TruncatedLog('file ends inside the options header', path,
                           PROLOGUE_SIZE)
    try:
        options = loads(payload, expansion=EXPANSION)
    except DecodeError as exc:
        raise exc.located(path, PROLOGUE_SIZE + 4) from None
    if not isinstance(options, dict):
        raise RobyLogError('the options header is not a Hash', path,
                           PROLOGUE_SIZE + 4)
    return version, options, PROLOGUE_SIZE + 4 + size
