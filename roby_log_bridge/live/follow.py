# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Follow a Roby log while Roby writes it.

Roby flushes after every cycle, but a reader can still see a chunk half
written: only complete chunks are decoded, the rest is read again once the
file has grown. A file that shrinks, is replaced (new inode) or deleted and
recreated is a new log: its header is read again and the plan rebuilt, and
nothing of the old file is yielded twice. Given a directory, the newest
``*-events.log`` in it is followed, switching when Roby starts a newer one.
"""

import os
import pathlib

from ..errors import CorruptChunk, DecodeError, RobyLogError, TruncatedLog
from ..logfile.reader import Cycle, cycle_decoder, PROLOGUE_SIZE, read_header
from .framing import complete_chunks
from .items import NewLog, Status
from .watch import DirectoryWatch


def newest_log(directory):
    """Return the newest ``*-events.log`` of a directory (by mtime), or None."""
    logs = [p for p in pathlib.Path(directory).glob('*-events.log') if p.is_file()]
    return max(logs, key=lambda p: (p.stat().st_mtime_ns, p.name), default=None)


class LogFollower:
    """Yields NewLog, Status and Cycle items from a growing log or log directory."""

    def __init__(self, path, poll=0.05, use_inotify=True):
        self.path = pathlib.Path(path)
        self.directory_mode = self.path.is_dir()
        self.poll = poll
        self.watch = DirectoryWatch(self.path if self.directory_mode else self.path.parent,
                                    use_inotify)
        self.errors = []
        self._decode = cycle_decoder()
        self._file = None
        self._ident = None
        self._pos = None
        self._index = 0
        self._bad = None

    def items(self, stop):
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

    def _target(self):
        if self.directory_mode:
            return newest_log(self.path)
        return self.path if self.path.exists() else None

    def _step(self):
        target = self._target()
        if target is None:
            if self._file is not None:
                yield Status('waiting', f'{self._file} is gone')
                self._file = self._ident = None
            return
        try:
            st = os.stat(target)
        except FileNotFoundError:
            return
        ident = (st.st_dev, st.st_ino)
        if target != self._file or ident != self._ident or st.st_size < (self._pos or 0):
            reason = ('first log' if self._file is None else
                      'switched to a newer log' if target != self._file else
                      'file replaced' if ident != self._ident else 'file truncated')
            self._file, self._ident, self._pos, self._index = target, ident, None, 0
            yield NewLog(str(target), reason)
        if self._pos is None:
            if st.st_size < PROLOGUE_SIZE:
                return   # just created or truncated: the header is still coming
            try:
                with open(target, 'rb') as io:
                    _, _, self._pos = read_header(io, str(target))
            except TruncatedLog:
                return   # the header is still being written
            except RobyLogError as exc:
                if self._bad != (ident, st.st_size):   # say it once, then wait
                    self._bad = (ident, st.st_size)
                    self.errors.append(exc)
                    yield Status('error', str(exc))
                return
        yield from self._read_cycles(target, st.st_size)

    def _read_cycles(self, target, size):
        if size <= self._pos:
            return
        with open(target, 'rb') as io:
            io.seek(self._pos)
            data = io.read(size - self._pos)
        base = self._pos
        for end, payload in complete_chunks(data):
            pos, index = self._pos, self._index
            self._pos, self._index = base + end, index + 1
            try:
                cycle = Cycle(index, pos, len(payload), self._decode(payload))
            except DecodeError as exc:
                err = CorruptChunk(f'cycle {index} cannot be decoded: {exc.message}',
                                   str(target), pos + 4 + (exc.offset or 0), index)
                self.errors.append(err)
                yield Status('error', str(err))
                continue
            yield cycle


__all__ = ['LogFollower', 'newest_log']
