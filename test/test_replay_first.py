# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Subscribers that run before the bridge get every message, with no flag (issue #24).

Each subscriber here exists before the replay (or tail) starts, which then
runs as a user runs it: no ``--wait-for-subscribers``. The subscribers that
bound what they cost run in a process of their own, with Fast DDS's defaults
(a user's ``ros2 topic echo``; not this process' faster announcements,
conftest.py). A busy loop takes one core meanwhile, as a loaded machine would.
"""

import os
import re
import signal
import subprocess
import sys
import time

import pytest
from roby_log_bridge.ros.discovery import DISCOVERY_WAIT, QUIET

from conftest import DATA
from mapped import echo, per_topic
from rostools import Collector, SubscriberProcess

pytestmark = pytest.mark.ros
# a test that bounds a subscriber's cost or the wall time from above is marked
# quiet: it runs with no other test beside it (conftest.py)

LOG = DATA / 'failure' / 'failure.log'   # 285 messages over 1.0 s of log
RUNS = 3
# what a subscriber may add to a replay's wall time: the discovery wait (at most
# one Fast DDS announcement period and the quiet time after the match) and the
# acknowledgement of the last messages
SUBSCRIBER_COST = DISCOVERY_WAIT + QUIET + 0.5


def bridge(command, *options):
    cmd = [sys.executable, '-m', 'roby_log_bridge', command, *map(str, options)]
    return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture
def user_subscriber():
    """Run a subscriber to every contract topic in a process of its own (rostools.py)."""
    sub = SubscriberProcess(f'user_subscriber_{os.getpid()}')
    yield sub
    sub.close()


@pytest.fixture
def busy_core():
    """Keep one core busy for the test (only while it runs: it waits its turn to run alone)."""
    proc = subprocess.Popen([sys.executable, '-c', 'while True: pass'])
    yield
    proc.kill()
    proc.wait()


@pytest.fixture(scope='module')
def expected():
    """Return the messages of LOG by topic, its log duration and its count."""
    messages = echo(LOG)
    span = (messages[-1]['stamp_ns'] - messages[0]['stamp_ns']) / 1e9
    return per_topic((m['topic'], m['msg']) for m in messages), span, len(messages)


def summary(err):
    """Return the end summary's totals line and its per-topic counts."""
    lines = err.splitlines()
    at = next(i for i, line in enumerate(lines) if ': played ' in line)
    counts = {}
    for line in lines[at + 1:]:
        m = re.fullmatch(r'  (/\S+) +(\d+)', line)
        if m is None:
            break
        counts[m[1]] = int(m[2])
    return lines[at], counts


def time_to(log_line):
    """Return the ROS log time of a ``[INFO] [SECONDS] [node]: ...`` line."""
    return float(re.match(r'\[\w+\] \[([\d.]+)\]', log_line)[1])


@pytest.mark.quiet
@pytest.mark.parametrize('rate', [10, 1, 0])
def test_a_subscriber_started_first_gets_every_message_with_no_flag(
        user_subscriber, busy_core, expected, rate):
    want, _, total = expected
    for run in range(RUNS):
        proc = bridge('replay', LOG, '--rate', rate)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        got = user_subscriber.received(total, 10, 0.1)
        assert len(got) == total, (run, len(got), err)
        assert per_topic(got) == want, (run, err)
        # what the subscriber costs: the discovery wait, from the node's start, and
        # the acknowledgement of the last messages (the summary is logged after it)
        lines = err.splitlines()
        discovery = next(line for line in lines if 'discovery: ' in line)
        assert '1 subscriber(s) matched on 6 topic(s)' in discovery, err
        waited = float(re.search(r'after ([\d.]+) s', discovery)[1])
        played = next(line for line in lines if ': played ' in line)
        acked = float(re.search(r'then ([\d.]+) s until', played)[1])
        assert waited + acked <= SUBSCRIBER_COST, f'run {run}: {discovery} / {played}'
        assert acked < 0.75, played   # not Fast DDS's 3 s heartbeat period
        totals, counts = summary(err)
        assert counts == {topic: len(msgs) for topic, msgs in want.items()}, err
        assert ('lateness none (as fast as possible)' in totals) == (rate == 0), totals


@pytest.mark.quiet
def test_tail_from_the_start_of_a_log_gives_a_subscriber_started_first_everything(
        user_subscriber, busy_core, expected):
    want, _, total = expected
    proc = bridge('tail', LOG)
    try:
        got = user_subscriber.received(total, 30, 0.3)
        assert len(got) == total and per_topic(got) == want, len(got)
    finally:
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    assert 'discovery: 1 subscriber(s) matched on 6 topic(s)' in err, err
    assert f'reading path {LOG}, on 6 topic(s): /roby/events, ' in err, err
    totals = next(line for line in err.splitlines() if ': stopped reading ' in line)
    assert f'stopped reading {LOG}: {total} message(s), ' in totals, err


@pytest.mark.quiet
def test_the_start_line_the_discovery_bound_and_the_end_summary(ros, expected):
    """With no subscriber, not on a terminal: the bound is waited, and everything is said."""
    want, span, total = expected
    start = time.monotonic()
    proc = bridge('replay', LOG, '--rate', 4, '--discovery-wait', 0.5)
    _, err = proc.communicate(timeout=60)
    took = time.monotonic() - start
    assert proc.returncode == 0, err
    assert took >= 0.5 + span / 4
    lines = [line for line in err.splitlines() if 'discovery: ' in line]
    assert len(lines) == 1 and 'no subscriber matched within 0.5' in lines[0], err
    topics = '/roby/events, /roby/tasks, /roby/plan, /roby/exceptions, /roby/cycle, /roby/log'
    assert f'playing {LOG} at rate 4, on 6 topic(s): {topics}' in err
    totals, counts = summary(err)
    assert counts == {topic: len(msgs) for topic, msgs in want.items()}
    assert f'played {LOG}: {total} message(s), {span:.3f} s of log time in ' in totals
    wall = float(re.search(r'in ([\d.]+) s of wall time', totals)[1])
    assert span / 4 - 0.05 <= wall <= span / 4 + 1.0, totals
    late = re.search(r'lateness max ([\d.]+) ms, mean ([\d.]+) ms', totals)
    assert late and float(late[2]) <= float(late[1]), totals


def test_quiet_silences_the_start_line_the_discovery_and_the_summary(ros):
    proc = bridge('replay', LOG, '--rate', 0, '--discovery-wait', 0.2, '--quiet')
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and out == '' and err == '', err


def test_wait_for_subscribers_replaces_the_discovery_wait(ros):
    c = Collector(f'first_count_{os.getpid()}')
    try:
        proc = bridge('replay', DATA / 'basic' / 'basic.log', '--rate', 0,
                      '--wait-for-subscribers', 1, '--discovery-wait', 30)
        _, err = proc.communicate(timeout=25)   # the 30 s bound is not waited for
        assert proc.returncode == 0 and 'discovery: ' not in err, err
    finally:
        c.close()


def test_the_nodes_point_fast_dds_at_the_bridges_writer_profile_unless_told_otherwise():
    from roby_log_bridge.ros.fastdds import PROFILE, prompt_acknowledgements
    assert PROFILE.is_file() and '<heartbeatPeriod>' in PROFILE.read_text()
    env = {}
    assert prompt_acknowledgements(env) and env == {'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE)}
    env = {'RMW_IMPLEMENTATION': 'rmw_fastrtps_cpp'}
    assert prompt_acknowledgements(env) and env['FASTRTPS_DEFAULT_PROFILES_FILE'] == str(PROFILE)
    for theirs in ({'FASTRTPS_DEFAULT_PROFILES_FILE': 'mine.xml'},
                   {'FASTDDS_DEFAULT_PROFILES_FILE': 'mine.xml'},
                   {'RMW_IMPLEMENTATION': 'rmw_cyclonedds_cpp'}):
        env = dict(theirs)
        assert not prompt_acknowledgements(env) and env == theirs
