# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Follow a Roby log while Roby writes it.

Roby flushes after every cycle, but a reader can still see a chunk half
written: only complete chunks are decoded, and a chunk still being written is
not read again until the file holds all of it. A file that shrinks, is
replaced (new inode), deleted and recreated, or rewritten (the bytes before
the follower's position changed) is a new log: its header is read again and
the plan rebuilt, and nothing of the old file is yielded twice. Given a
directory, the newest ``*-events.log`` in it is followed, switching when Roby
starts a newer one.

Damage: a complete chunk that does not decode is reported and skipped (its
size prefix still tells where the next one starts). A size prefix that cannot
be a chunk's (past ``MAX_CHUNK``, or a payload not starting with Marshal's
version) means the chunk boundaries are lost: the follower reports it once,
naming the file and offset, and stops following that file (state
``damaged``) until the file is truncated, replaced, rewritten, or the damage
is cut or overwritten, or (directory) Roby starts a newer log. It does not
scan for a plausible next chunk: a Roby log is a stream of plan changes, so
the cycles skipped in between would leave every task state published
afterwards silently wrong, and a scan over arbitrary bytes can lock onto a
false chunk. Roby never writes such bytes itself; the complete log up to the
damage has been published.

Each look at the file costs one ``stat`` when nothing changed, and reads at
most ``READ_BUDGET`` bytes of complete chunks (plus one chunk of at most
``MAX_CHUNK``), whatever was appended.
"""

import os
import pathlib
from typing import BinaryIO, Callable, Iterator, Optional, Union

from ..errors import CorruptChunk, DecodeError, one_line, RobyLogError, StrPath, TruncatedLog
from ..logfile.reader import (
    Cycle, cycle_decoder, MAGIC, open_regular, PROLOGUE_SIZE, read_header,
)
from .framing import check_frame
from .items import Item, NewLog, Status
from .watch import DirectoryWatch

READ_BUDGET = 16 << 20
_MARK = 16   # bytes compared to tell a rewritten file or removed damage


def newest_log(directory: StrPath) -> Optional[pathlib.Path]:
    """Return the newest ``*-events.log`` of a directory (by mtime), or None."""
    logs = [p for p in pathlib.Path(directory).glob('*-events.log') if p.is_file()]
    return max(logs, key=lambda p: (p.stat().st_mtime_ns, p.name), default=None)


def _read_at(io: BinaryIO, offset: int, size: int) -> bytes:
    io.seek(offset)
    return io.read(size)


class LogFollower:
    """Yields NewLog, Status and Cycle items from a growing log or log directory."""

    def __init__(self, path: StrPath, poll: float = 0.05, use_inotify: bool = True) -> None:
        self.path = pathlib.Path(path)
        self.directory_mode = self.path.is_dir()
        self.poll = poll
        self.watch = DirectoryWatch(self.path if self.directory_mode else self.path.parent,
                                    use_inotify)
        self._decode = cycle_decoder()
        self._file: Optional[pathlib.Path] = None
        self._ident: Optional[tuple[int, int]] = None
        self._refused: Optional[str] = None   # why the target could not be opened, once reported
        self._first_look = True   # a missing target is reported at the first look only
        self._reset()

    def _reset(self) -> None:
        # where the next chunk starts; None: header not read yet
        self._pos: Optional[int] = None
        self._index = 0
        # (size, mtime) of the file when the last look finished
        self._seen: Optional[tuple[int, int]] = None
        self._need = 0        # the file size the next read needs (a chunk being written)
        # (offset, bytes) before _pos: changed means rewritten
        self._mark: Optional[tuple[int, bytes]] = None
        # (offset, bytes) of the damage while following is stopped
        self._damage: Optional[tuple[int, bytes]] = None

    def items(self, stop: Callable[[], bool]) -> Iterator[Item]:
        """Yield items until ``stop()`` is true; waits on change notification."""
        try:
            while not stop():
                produced = False
                for item in self._step():
                    produced = True
                    yield item
                if not produced:
                    self.watch.wait(self.poll)
        finally:
            self.watch.close()

    def _target(self) -> Optional[pathlib.Path]:
        if self.directory_mode:
            return newest_log(self.path)
        return self.path if os.path.lexists(self.path) else None

    def _step(self) -> Iterator[Item]:
        target = self._target()
        first, self._first_look = self._first_look, False
        if target is None:
            if self._file is not None:
                yield Status('waiting', one_line(f'{self._file} is gone'))
                self._file = self._ident = None
            elif first:
                yield Status('waiting', self._missing())
            return
        try:   # never blocks (a FIFO), refuses what is not a regular file
            io = open_regular(str(target), 'Roby log')
        except RobyLogError as exc:
            if os.path.lexists(target) and str(exc) != self._refused:
                self._refused = str(exc)   # reported once, until it changes
                yield Status('damaged', f'{exc}; waiting until it is a log file')
            return
        self._refused = None
        with io:
            yield from self._look(io, target, os.fstat(io.fileno()))

    def _missing(self) -> str:
        """Say what a first look did not find: tail is often started before Roby."""
        if self.directory_mode:
            return one_line(f'{self.path} holds no *-events.log yet: waiting for one to appear')
        return one_line(f'{self.path} does not exist yet: waiting for it to appear')

    def _look(self, io: BinaryIO, target: pathlib.Path,
              st: os.stat_result) -> Iterator[Item]:
        ident = (st.st_dev, st.st_ino)
        size = st.st_size
        reason = ('first log' if self._file is None else
                  'switched to a newer log' if target != self._file else
                  'file replaced' if ident != self._ident else
                  'file truncated' if size < (self._pos or 0) else None)
        if reason is None and self._seen == (size, st.st_mtime_ns):
            return   # nothing changed since the last look
        if reason is None and self._mark is not None \
                and _read_at(io, self._mark[0], _MARK) != self._mark[1]:
            reason = 'file rewritten'
        if reason is not None:
            self._file, self._ident = target, ident
            self._reset()
            yield NewLog(str(target), reason)
        self._seen = (size, st.st_mtime_ns)
        if self._damage is not None:
            offset, damaged = self._damage
            if _read_at(io, offset, len(damaged)) == damaged:
                return   # still there: wait for a truncation or a new log
            self._damage = None
            yield Status('following', f'{target}: the damage at byte {offset} is gone, '
                                      'following again')
        if size < self._need:
            return   # the chunk at _pos is still being written
        if self._pos is None:
            yield from self._read_header(io, target, size)
        if self._pos is not None and self._damage is None:
            yield from self._read_cycles(io, target, size)

    def _damaged(self, io: BinaryIO, err: RobyLogError, size: int) -> Status:
        """Stop following at err.offset until the bytes there change; report it once."""
        offset = err.offset or 0
        self._damage = (offset, _read_at(io, offset, min(_MARK, size - offset)))
        return Status('damaged', f'{err}; following stopped until the file is truncated, '
                                 'replaced or rewritten')

    def _read_header(self, io: BinaryIO, target: pathlib.Path, size: int) -> Iterator[Status]:
        head = _read_at(io, 0, PROLOGUE_SIZE + 6)
        try:
            if len(head) < PROLOGUE_SIZE + 4 and MAGIC.startswith(head[:len(MAGIC)]):
                return   # just created or truncated: the header is still coming
            if head.startswith(MAGIC):
                length = check_frame(head[PROLOGUE_SIZE:], PROLOGUE_SIZE)
                if size < PROLOGUE_SIZE + 4 + length:
                    self._need = PROLOGUE_SIZE + 4 + length
                    return   # the header is still being written
            io.seek(0)
            _, _, pos = read_header(io, str(target))
        except TruncatedLog:
            return   # the file shrank meanwhile: the next look tells
        except DecodeError as exc:
            yield self._damaged(io, exc.located(str(target)), size)
            return
        except RobyLogError as exc:
            yield self._damaged(io, exc, size)
            return
        self._pos = pos
        self._mark = (pos - _MARK, _read_at(io, pos - _MARK, _MARK))

    def _read_cycles(self, io: BinaryIO, target: pathlib.Path,
                     size: int) -> Iterator[Union[Cycle, Status]]:
        budget = READ_BUDGET
        pos = self._pos
        while pos is not None and budget > 0 and size - pos >= 4:
            index = self._index
            head = _read_at(io, pos, min(6, size - pos))
            try:
                length = check_frame(head, pos)
            except DecodeError as exc:
                yield self._damaged(io, CorruptChunk(
                    f'cycle {index}: {exc.message}', str(target), pos, index), size)
                return
            end = pos + 4 + length
            if end > size:   # being written: read once complete (checked once started)
                self._need = end if len(head) == 6 else min(end, pos + 6)
                return
            io.seek(pos + 4)
            payload = io.read(length)
            if len(payload) < length:
                return   # the file shrank meanwhile: the next look tells
            self._pos, self._index, self._need = end, index + 1, 0
            tail = payload[-_MARK:]
            self._mark = (end - len(tail), tail)
            budget -= 4 + length
            try:
                cycle = self._decode(index, pos, payload)
            except DecodeError as exc:
                yield Status('error', str(CorruptChunk.undecodable(exc, str(target), pos, index)))
                continue
            finally:
                pos = end
            yield cycle
        if budget <= 0:
            self._seen = None   # more to read: look again at once


__all__ = ['LogFollower', 'newest_log']
