# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The habits of ``ros2 bag play``: services, topics, keys, window and topic selection."""

import json
import fcntl
import os
import pty
import subprocess
import sys
import termios
import threading
import time

import pytest
from builtin_interfaces.msg import Time
from std_msgs.msg import Float64

from roby_log_bridge.mapping import Contract
from roby_log_bridge.playback.player import LogClock, Player, SPACING_SLACK, Window
from roby_log_bridge.testing import RigSink

from conftest import DATA
from mapped import echo, per_topic
from rostools import Collector
from test_replay import call, replay

pytestmark = pytest.mark.ros
SCHEDULER = DATA / 'scheduler' / 'scheduler.log'


@pytest.fixture
def collector(ros):
    c = Collector(f'controls_{os.getpid()}')
    yield c
    c.close()


def _publish(node, cls, topic, msg, until, timeout=10.0):
    """Publish msg on topic (again every 0.2 s) until ``until()`` is true; return it."""
    pub = node.create_publisher(cls, topic, 10)
    try:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pub.get_subscription_count():
                pub.publish(msg)
                time.sleep(0.2)
                if until():
                    return True
            else:
                time.sleep(0.05)
        return False
    finally:
        node.destroy_publisher(pub)


def _rate(node):
    return call(node, '/roby_replay/get_rate').message


def test_is_paused_get_rate_and_set_rate(collector):
    proc = replay(SCHEDULER, '--start-paused', '--wait-for-subscribers', 1)
    try:
        node = collector.node
        paused = call(node, '/roby_replay/is_paused')
        assert (paused.success, paused.message) == (True, 'paused')
        assert _rate(node) == '1.0'
        assert _publish(node, Float64, '/roby_replay/set_rate', Float64(data=2.5),
                        lambda: _rate(node) == '2.5')
        # a rate the parameter refuses changes nothing (and says so in the node's log)
        assert not _publish(node, Float64, '/roby_replay/set_rate', Float64(data=-3.0),
                            lambda: _rate(node) != '2.5', timeout=1.5)
        assert call(node, '/roby_replay/resume').success
        playing = call(node, '/roby_replay/is_paused')
        assert (playing.success, playing.message) == (False, 'playing')
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 0
        assert "rate -3.0 refused" in err
    finally:
        proc.kill()


def test_seek_while_playing_rebuilds_the_plan(collector):
    """Seek back to a log time: the plan view as it was there, then the log from there."""
    expected = echo(SCHEDULER)
    origin = expected[0]['stamp_ns']
    target = origin + 600_000_000
    plan = [m for m in expected if m['stamp_ns'] < target and m['topic'] == '/roby/plan'][-1]
    after = [m for m in expected if m['stamp_ns'] >= target]
    proc = replay(SCHEDULER, '--rate', 0.5, '--wait-for-subscribers', 1)
    try:
        assert collector.wait_for(1, timeout=20, topic='/roby/cycle')
        node = collector.node
        assert call(node, '/roby_replay/pause').success
        time.sleep(0.3)
        before = len(collector.received)
        seek = Time(sec=target // 10**9, nanosec=target % 10**9)
        # paused: seeking publishes nothing (the plan view comes with the next message)
        assert not _publish(node, Time, '/roby_replay/seek', seek,
                            lambda: len(collector.received) > before, timeout=1.0)
        assert _publish(node, Float64, '/roby_replay/set_rate', Float64(data=0.0),
                        lambda: _rate(node) == '0.0')
        assert call(node, '/roby_replay/resume').success
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, err
        assert collector.wait_for(before + 1 + len(after), timeout=10)
        time.sleep(0.2)
    finally:
        proc.kill()
    got = collector.received[before:]
    assert len(got) == 1 + len(after)
    assert per_topic((t, m) for t, m, _ in got) == \
        per_topic((m['topic'], m['msg']) for m in [plan, *after])


def _played(log, *options):
    proc = replay(log, '--rate', 0, '--wait-for-subscribers', 1, *options)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    return proc


def _window(expected, start, end):
    """Return what playing [start, end] gives: the plan view before start, the messages."""
    plan = [m for m in expected if m['stamp_ns'] < start and m['topic'] == '/roby/plan'][-1:]
    return plan + [m for m in expected if start <= m['stamp_ns'] <= end]


@pytest.mark.parametrize('option', ['duration', 'until'])
def test_playback_duration_and_until(collector, option):
    expected = echo(SCHEDULER)
    origin = expected[0]['stamp_ns']
    start, end = origin + 300_000_000, origin + 800_000_000
    window = ['--playback-duration', 0.5] if option == 'duration' else \
        ['--playback-until', f'{end / 1e9:.9f}']
    want = _window(expected, start, end)
    assert 0 < len(want) < len(expected) - 100
    _played(SCHEDULER, '--start-offset', 0.3, *window)
    assert collector.wait_for(len(want), timeout=10)
    time.sleep(0.3)
    assert per_topic((t, m) for t, m, _ in collector.received) == \
        per_topic((m['topic'], m['msg']) for m in want)


def test_delay_waits_before_playing(collector):
    start = time.monotonic()
    _played(DATA / 'basic' / 'basic.log', '--delay', 2.0)
    took = time.monotonic() - start
    first = min(collector.times())
    assert first - start >= 2.0, (first - start, took)


@pytest.mark.parametrize('options, topics', [
    (['--exclude-topics', '/roby/log', 'plan'],
     {'/roby/events', '/roby/tasks', '/roby/exceptions', '/roby/cycle'}),
    (['--regex', 'ev|cyc'], {'/roby/events', '/roby/cycle'}),
])
def test_exclude_topics_and_regex(collector, options, topics):
    expected = [m for m in echo(SCHEDULER) if m['topic'] in topics]
    _played(SCHEDULER, *options)
    assert collector.wait_for(len(expected), timeout=10)
    time.sleep(0.3)
    assert per_topic((t, m) for t, m, _ in collector.received) == \
        per_topic((m['topic'], m['msg']) for m in expected)


@pytest.mark.parametrize('options, error', [
    (['--regex', 'nothing'], "topics_regex 'nothing' matches no topic"),
    (['--regex', '('], "topics_regex '('"),
    (['--exclude-topics', '/roby/nope'], 'unknown topics'),
])
def test_bad_topic_selection_is_a_usage_error(options, error):
    proc = replay(SCHEDULER, *options)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert len(err.splitlines()) == 1 and error in err, err


def _keyboard_replay(*options):
    """
    Run the replay CLI on a pseudo-terminal; return (process, pty master).

    As from a shell: the terminal is the process' controlling terminal (its
    stdin) and the process is in its foreground group.
    """
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, '-m', 'roby_log_bridge', 'replay', str(SCHEDULER), *map(str, options)],
        stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True, preexec_fn=lambda: fcntl.ioctl(0, termios.TIOCSCTTY, 0))
    os.close(slave)
    return proc, master


def _wait(predicate, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.1)
    return False


def test_keyboard_controls_on_a_terminal(collector):
    proc, master = _keyboard_replay('--start-paused', '--wait-for-subscribers', 1)
    node = collector.node
    try:
        assert call(node, '/roby_replay/is_paused').success
        saved = termios.tcgetattr(master)
        assert not saved[3] & termios.ICANON   # the node put its terminal in cbreak mode
        os.write(master, b'\x1b[C')             # right arrow: one message
        assert collector.wait_for(1, timeout=10)
        time.sleep(0.5)
        assert len(collector.received) == 1
        os.write(master, b'\x1b[A')             # up: x1.1
        assert _wait(lambda: _rate(node) == repr(1.0 * 1.1))
        os.write(master, b'\x1b[B\x1b[B')       # down twice: /1.1 twice
        assert _wait(lambda: _rate(node) == repr(1.0 * 1.1 / 1.1 / 1.1))
        os.write(master, b' ')                  # space: resume
        assert _wait(lambda: not call(node, '/roby_replay/is_paused').success)
        os.write(master, b' ')                  # space: pause again
        assert _wait(lambda: call(node, '/roby_replay/is_paused').success)
        os.write(master, b' ')
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, err
        assert 'keyboard controls: SPACE pause/resume' in err
        assert termios.tcgetattr(master)[3] & termios.ICANON   # given back
    finally:
        proc.kill()
        os.close(master)


def test_no_keyboard_controls_on_a_terminal_not_in_our_foreground(collector):
    """A terminal that is not the process' own foreground one: the node leaves it alone."""
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, '-m', 'roby_log_bridge', 'replay', str(SCHEDULER), '--start-paused',
         '--wait-for-subscribers', '1'],
        stdin=slave, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    os.close(slave)
    try:
        assert call(collector.node, '/roby_replay/is_paused').success
        assert termios.tcgetattr(master)[3] & termios.ICANON
        os.write(master, b' ')
        time.sleep(1.0)
        assert call(collector.node, '/roby_replay/is_paused').success
    finally:
        proc.kill()
        proc.communicate(timeout=30)
        os.close(master)


def test_keyboard_controls_can_be_disabled(collector):
    proc, master = _keyboard_replay('--start-paused', '--disable-keyboard-controls',
                                    '--wait-for-subscribers', 1)
    node = collector.node
    try:
        assert call(node, '/roby_replay/is_paused').success
        assert termios.tcgetattr(master)[3] & termios.ICANON
        os.write(master, b' \x1b[A')
        time.sleep(1.0)
        assert call(node, '/roby_replay/is_paused').success and _rate(node) == '1.0'
    finally:
        proc.kill()
        proc.communicate(timeout=30)
        os.close(master)


def test_a_start_offset_plays_everything_after_it_even_when_the_clock_went_back():
    """A log of Roby's own test suite whose clock is set back: nothing after the start is lost."""
    from conftest import corpus_log, OTHER_SCENARIOS
    [name] = [n for n in OTHER_SCENARIOS if 'test_deadline_updates_on_emission' in n]
    log = corpus_log(name)
    every = echo(log)
    stamps = [m['stamp_ns'] for m in every]
    # the message after the step back, and a start between its time and the one before
    back = next(i for i in range(1, len(stamps)) if stamps[i] < stamps[i - 1])
    start_ns = (stamps[back] + stamps[back - 1]) // 2 + 1
    first = next(i for i, s in enumerate(stamps) if s >= start_ns)
    assert first < back   # the step back comes after the start: it must be played
    seen = RigSink()
    player = Player(log, Contract(), LogClock(rate=0.0), seen,
                    window=Window(start_offset=(start_ns - stamps[0]) / 1e9))
    player.run()
    assert player.state.error is None
    got = [{'topic': t, 'msg': json.loads(json.dumps(m))} for t, m, _ in seen.received]
    plan = [m for m in every[:first] if m['topic'] == '/roby/plan'][-1:]
    assert got == [{'topic': m['topic'], 'msg': m['msg']} for m in plan + every[first:]]


class TimedSink(RigSink):
    """A rig sink that notes when each write began; ``before(n)`` runs before the n-th."""

    def __init__(self, before):
        super().__init__()
        self.times = []
        self.before = before

    def write(self, messages):
        self.times.append(time.monotonic())
        self.before(len(self.times))
        super().write(messages)


def smallest_gap(times):
    """Return the least time between two consecutive writes."""
    return min(b - a for a, b in zip(times, times[1:]))


@pytest.mark.quiet
def test_min_spacing_never_makes_a_dense_log_fall_behind():
    """At rate 100, actions.log is far denser than one message per 0.5 ms: no drift."""
    log = DATA / 'actions' / 'actions.log'
    every = echo(log)
    duration = (every[-1]['stamp_ns'] - every[0]['stamp_ns']) / 1e9 / 100
    spacing = 0.0005
    # spaced without a bound, the last message would be this late
    assert len(every) * spacing - duration > 2 * SPACING_SLACK
    lags = []
    player = Player(log, Contract(), LogClock(rate=100.0), RigSink(),
                    window=Window(min_spacing=spacing), lag_samples=lags)
    player.run()
    assert player.state.error is None and len(lags) == len(every)
    assert max(lags) < 2 * SPACING_SLACK


def test_min_spacing_spaces_out_the_backlog_after_a_slow_start():
    """The first publication stalls 0.3 s (a cold start): the backlog it leaves is still spaced."""
    log = DATA / 'failure' / 'failure.log'
    every = echo(log)
    spacing = 0.0005
    stamps = [m['stamp_ns'] for m in every]
    backlog = sum(s - stamps[0] < 0.3e9 for s in stamps)
    # the log has a burst in that time, and spacing the backlog fits in the slack
    assert 50 < backlog and backlog * spacing < SPACING_SLACK

    def stall_first(n):
        if n == 1:
            time.sleep(0.3)
    sink = TimedSink(stall_first)
    player = Player(log, Contract(), LogClock(rate=1.0), sink,
                    window=Window(min_spacing=spacing))
    player.run()
    assert player.state.error is None and len(sink.times) == len(every)
    assert smallest_gap(sink.times[:backlog]) > 0.8 * spacing


@pytest.mark.quiet
def test_each_pass_of_a_loop_spaces_out_its_first_burst():
    """actions.log at rate 100 ends a pass with the slack used up: the next one starts afresh."""
    log = DATA / 'actions' / 'actions.log'
    spacing = 0.0005
    passes = []   # the pass of each write

    def before(n):
        passes.append(player.state.loops)
        if passes[-1] == 1 and passes.count(1) == 50:
            player.stop()
    sink = TimedSink(before)
    player = Player(log, Contract(), LogClock(rate=100.0), sink, loop=True,
                    window=Window(min_spacing=spacing))
    thread = threading.Thread(target=player.run)
    thread.start()
    thread.join(timeout=60)
    assert not thread.is_alive() and player.state.error is None
    first, second = ([t for t, p in zip(sink.times, passes) if p == n] for n in (0, 1))
    for times in (first, second):
        assert smallest_gap(times[:50]) > 0.8 * spacing
    # the pass before ended with its bursts published as they came (the slack used up)
    assert smallest_gap(first[-50:]) < 0.5 * spacing
