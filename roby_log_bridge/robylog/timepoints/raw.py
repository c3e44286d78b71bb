# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log timepoints --raw``: every timepoint as it comes, with its group path."""

import time
from typing import Hashable, Iterable, Iterator

from .source import ruby_to_s_bytes, Timepoint


def format_time(usec_since_epoch: int) -> str:
    """``Roby.format_time``: local ``HH:MM:SS`` and the milliseconds, cut."""
    sec, usec = divmod(usec_since_epoch, 1_000_000)
    return time.strftime('%H:%M:%S', time.localtime(sec)) + f'.{usec // 1000:03d}'


def raw_lines(timepoints: Iterable[Timepoint]) -> Iterator[bytes]:
    """
    Yield one line per timepoint (bytes, without its newline), as Roby prints them.

    Roby keeps a path per thread that starts as ``[thread name]``; a group
    start pushes its name, an end pops one (even the thread name, when the
    end closes a group opened before logging began). Faithful to that.
    """
    paths: dict[Hashable, list[object]] = {}
    for tp in timepoints:
        path = paths.setdefault(tp.thread_id, [tp.thread_name])
        if tp.kind == 'end' and path:
            path.pop()
        prefix = b'/'.join(ruby_to_s_bytes(p) for p in path)
        suffix = {'point': b'', 'start': b' {', 'end': b' }'}[tp.kind]
        yield b'%s %s/%s%s' % (format_time(tp.time).encode(), prefix, ruby_to_s_bytes(tp.name),
                               suffix)
        if tp.kind == 'start':
            path.append(tp.name)
