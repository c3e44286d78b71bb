# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Repair a damaged log as ``roby-log repair`` does, never losing the original.

Roby's repair truncates a log whose last chunk(s) were only partly written
at the end of its last complete cycle, after copying it to ``LOG.broken``.
So does ``repair_in_place`` (refusing when ``LOG.broken`` exists rather than
replacing it). ``repair_to`` also drops complete chunks that do not decode,
in the middle too, and writes the result to another file. Both rebuild the
index of the repaired log.
"""

import datetime
import os
import re
import shutil
from dataclasses import dataclass, field
from typing import List, Optional, Sequence

from ..errors import CorruptChunk, OutputError, RobyLogError, StrPath, TruncatedLog
from ..logfile import build_index, index_path_for, LogReader, write_index
from ..logfile.index import plan_index_output
from ..logfile.reader import MAGIC
from .open_writers import open_writers
from ..output_path import beginning_as, plan_output, Target

# an earlier output is a file that begins as a Roby log
ROBY_LOG = beginning_as('Roby log', re.escape(MAGIC))
BROKEN_COPY = beginning_as('copy of the broken log', re.escape(MAGIC))


@dataclass
class Examined:
    """What a log holds that a repair keeps, and what it would remove."""

    path: str
    size: int
    header_end: int
    mtime_ns: int
    kept: List[range] = field(default_factory=list)    # byte ranges of the kept chunks
    dropped: List[CorruptChunk] = field(default_factory=list)
    truncated: Optional[TruncatedLog] = None
    last_info: object = None    # the cycle_end info of the last kept cycle

    @property
    def end(self) -> int:
        """Return where the last kept chunk ends (the header's end if none)."""
        return self.kept[-1].stop if self.kept else self.header_end

    @property
    def damaged(self) -> bool:
        """Return whether there is anything to repair."""
        return self.truncated is not None or bool(self.dropped)


def examine(path: StrPath, skip_corrupt: bool = False) -> Examined:
    """
    Read a log through; return what a repair keeps.

    A corrupt complete chunk raises CorruptChunk unless ``skip_corrupt``; a
    damaged header raises too (there is nothing a repair could keep).
    """
    reader = LogReader(path, skip_corrupt=skip_corrupt)
    before = os.stat(reader.path)
    found = Examined(reader.path, before.st_size, reader.data_pos, before.st_mtime_ns)
    not_being_written(found)
    try:
        for cycle in reader.cycles():
            assert cycle.pos is not None   # read from a file: every cycle has its offset
            found.kept.append(range(cycle.pos, cycle.pos + 4 + cycle.size))
            last = cycle.messages[-1] if cycle.messages else None
            found.last_info = last.args[0] if last is not None and \
                last.name == 'cycle_end' and last.args else None
    except TruncatedLog as exc:
        found.truncated = exc
    found.dropped = list(reader.errors)
    not_being_written(found)
    return found


def not_being_written(found: Examined) -> None:
    """
    Refuse a log that is still being written: it is unfinished, not damaged.

    Cut under its writer, it would get a hole of zeros where the writer goes
    on at its own offset. Told by a process that holds it open for writing,
    or by its size or mtime not being those it had when it was examined.
    """
    writers = open_writers(found.path)
    if writers:
        raise RobyLogError(f'is open for writing by process {writers[0]}: a log still '
                           'being written is not repaired', found.path)
    try:
        now = os.stat(found.path)
    except OSError as exc:
        raise RobyLogError(f'cannot read log: {exc.strerror}', found.path) from None
    if (now.st_size, now.st_mtime_ns) != (found.size, found.mtime_ns):
        raise RobyLogError(f'changed while it was read ({found.size} bytes, now '
                           f'{now.st_size}): a log still being written is not repaired',
                           found.path)


def end_time(info: object) -> Optional[datetime.datetime]:
    """Return when a cycle ended from its cycle_end info, as Roby computes it (local time)."""
    if not isinstance(info, dict):
        return None
    start, end = info.get('start'), info.get('end')
    if not (isinstance(start, list) and len(start) == 2 and all(
            isinstance(v, int) for v in start) and isinstance(end, (int, float))):
        return None
    try:
        return datetime.datetime.fromtimestamp(start[0] + start[1] / 1e6 + end).astimezone()
    except (OverflowError, OSError, ValueError):
        return None


def _index(path: StrPath, inputs: Sequence[StrPath]) -> tuple[str, int]:
    """Write the index of a repaired log; return its path and cycle count."""
    idx = index_path_for(path)
    index = build_index(LogReader(path))
    write_index(index, idx, inputs)
    return idx, len(index.entries)


def plan_in_place(found: Examined) -> Target:
    """Check, before any change, where an in-place repair writes; return the copy's Target."""
    if found.dropped:
        raise found.dropped[0]
    copy = found.path + '.broken'
    if os.path.lexists(copy):   # it may be all that is left of an earlier damage
        raise OutputError('exists: move it away first, it is never replaced', copy)
    plan_index_output(index_path_for(found.path), [found.path])
    return plan_output(copy, [found.path], BROKEN_COPY, overwrite=False)


def repair_in_place(found: Examined, broken: Target) -> tuple[str, int]:
    """
    Truncate a log after its last complete cycle, its original kept as ``broken``.

    ``broken`` is the Target of ``plan_in_place``. The copy is made whole
    (staged, synced, moved to its name) before the log is touched. Returns
    (index path, indexed cycles).
    """
    with broken.stage() as staged:
        shutil.copyfile(found.path, staged)
        with open(staged, 'rb') as io:
            os.fsync(io.fileno())
    try:   # once more, just before the cut: never past what was read
        not_being_written(found)
    except RobyLogError:
        os.unlink(broken.path)   # the copy just made: a later repair must not be refused
        raise
    try:
        os.truncate(found.path, found.end)
    except OSError as exc:
        raise OutputError(f'cannot truncate: {exc.strerror} (the original is kept as '
                          f'{broken.given})', found.path) from None
    return _index(found.path, [found.path])


def plan_to(found: Examined, out: StrPath, overwrite: bool = False) -> Target:
    """Check, before any work, where ``repair_to`` writes; return the log's Target."""
    target = plan_output(out, [found.path], ROBY_LOG, overwrite)
    plan_index_output(index_path_for(target.path), [found.path])
    return target


def repair_to(found: Examined, target: Target) -> tuple[str, int]:
    """Write the kept header and chunks to ``target``; return (index path, indexed cycles)."""
    with target.stage() as staged, open(found.path, 'rb') as src, open(staged, 'wb') as dst:
        for span in [range(0, found.header_end), *found.kept]:
            src.seek(span.start)
            dst.write(src.read(len(span)))
    return _index(target.path, [found.path])
