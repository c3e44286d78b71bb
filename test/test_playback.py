# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""LogClock, Window and the collector's pacing, without ROS."""

import gc
import threading
import time

import pytest

from conftest import DATA
from roby_log_bridge.gc_pacing import STREAMING_THRESHOLD, streaming_gc
from roby_log_bridge.mapping import Contract
from roby_log_bridge.playback.player import LogClock, Player, Window
from roby_log_bridge.testing import RigSink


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


@pytest.mark.parametrize('rate', [1e-300, 5e-324])
def test_a_tiny_rate_waits_instead_of_overflowing(rate):
    """A wait at rate 5e-324 would last past what a timeout holds: it is taken in steps."""
    clock = LogClock(rate=rate)
    clock.start(0)
    got = []
    worker = threading.Thread(target=lambda: got.append(clock.wait_until(10**9)), daemon=True)
    worker.start()
    time.sleep(0.3)
    assert worker.is_alive()   # still waiting (before: OverflowError in the thread)
    clock.set_rate(0.0)
    worker.join(5)
    assert got == [True]


@pytest.mark.parametrize('window, note', [
    (Window(start_offset=1e8), 'nothing to play: no message in the window (start offset '
                               '1e+08 s)'),
    (Window(until_ns=10**12), 'nothing to play: no message in the window (until '
                              '1000.000000)'),
    (Window(duration=0.0), 'not looped: the window (duration 0 s) holds one instant of log '
                           'time (1797214254.626661)'),
])
def test_a_loop_over_an_empty_window_ends_at_once(window, note):
    """A pass that plays nothing, or one instant, would restart at once forever."""
    sink = RigSink()
    player = Player(DATA / 'basic' / 'basic.log', Contract(), LogClock(rate=1.0), sink,
                    loop=True, window=window)
    worker = threading.Thread(target=player.run, daemon=True)
    worker.start()
    worker.join(10)
    spinning = worker.is_alive()
    player.stop()
    assert not spinning
    assert player.state.error is None and player.state.loops == 0
    assert player.state.note == note
    assert len(sink.messages()) == (0 if note.startswith('nothing') else
                                    player.state.published) and player.state.published < 5
