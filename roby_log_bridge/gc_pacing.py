# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Fewer young-generation collections while a log streams through.

A cycle holds thousands of containers at once (its decoded messages and what
is mapped from them) and frees them all when the next one starts. With
CPython's default threshold (a collection every 700 net new containers) the
collector runs several times per cycle over objects about to be freed by
reference counting anyway: about 8% of a conversion; in the replay and tail
nodes it also made most of the lateness above 1 ms (replay at rate 1) and
the worst tail latencies. A higher threshold keeps it for what it is for,
garbage cycles, which are still collected.

The threshold is the process's: only entry points (the CLI's ``main``, the
nodes) enter ``streaming_gc``, never library code a user may call from a thread.
"""

import contextlib
import gc
import threading
from typing import Iterator

STREAMING_THRESHOLD = 50_000

# Blocks may overlap (two nodes of one process, each in its thread, end in any
# order): the first to enter saves the thresholds, the last to leave restores them.
_lock = threading.Lock()
_saved: list[tuple[int, int, int]] = []
_depth = 0


@contextlib.contextmanager
def streaming_gc(threshold: int = STREAMING_THRESHOLD) -> Iterator[None]:
    """Raise the young-generation threshold within the block, then restore it."""
    global _depth
    with _lock:
        if _depth == 0:
            old = gc.get_threshold()
            _saved[:] = [old]
            gc.set_threshold(max(threshold, old[0]), *old[1:])
        _depth += 1
    try:
        yield
    finally:
        with _lock:
            _depth -= 1
            if _depth == 0:
                gc.set_threshold(*_saved.pop())
