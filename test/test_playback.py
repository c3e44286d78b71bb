# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""LogClock, Window and the collector's pacing, without ROS."""

import gc
import threading

from roby_log_bridge.gc_pacing import STREAMING_THRESHOLD, streaming_gc
from roby_log_bridge.playback import LogClock, Window


class Monotonic:
    """A monotonic clock the test advances by hand."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_log_time_is_continuous_across_rate_changes_and_pauses():
    wall = Monotonic()
    clock = LogClock(rate=1.0, monotonic=wall)
    assert clock.now() is None
    clock.start(5 * 10**9)
    wall.now += 1.0
    assert clock.now() == 6 * 10**9
    clock.set_rate(2.0)          # from here, two log seconds per wall second
    assert clock.now() == 6 * 10**9
    wall.now += 1.0
    assert clock.now() == 8 * 10**9
    clock.pause()
    wall.now += 5.0
    assert clock.now() == 8 * 10**9 and clock.lateness(7 * 10**9) == 0.0
    clock.resume()
    wall.now += 0.5
    assert clock.now() == 9 * 10**9
    assert clock.lateness(8 * 10**9) == 0.5   # one log second late at rate 2


def test_a_window_ends_at_the_first_of_its_duration_and_until():
    start = 7 * 10**9
    assert Window().end_ns(start) is None
    assert Window(duration=2.0).end_ns(start) == start + 2 * 10**9
    assert Window(until_ns=start + 10**9).end_ns(start) == start + 10**9
    assert Window(duration=2.0, until_ns=start + 10**9).end_ns(start) == start + 10**9
    assert Window(duration=1.0, until_ns=start + 3 * 10**9).end_ns(start) == start + 10**9


def test_overlapping_paced_blocks_restore_the_collector_whatever_order_they_end_in():
    # two nodes of one process, each pacing in its own thread, the first one stops first
    before = gc.get_threshold()
    paced = (max(STREAMING_THRESHOLD, before[0]), *before[1:])
    inside, leave = threading.Event(), threading.Event()

    def second():
        with streaming_gc():
            inside.set()
            leave.wait(10)
    with streaming_gc():
        worker = threading.Thread(target=second)
        worker.start()
        assert inside.wait(10)
    assert gc.get_threshold() == paced   # the second block still runs
    leave.set()
    worker.join(10)
    assert gc.get_threshold() == before
