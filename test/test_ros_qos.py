# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What subscribers with the QoS of everyday tools get; QoS overrides; late joiners."""

import json
import os
import subprocess
import sys
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
)
from std_msgs.msg import String

from conftest import DATA
from mapped import echo
from rostools import Collector, subscriber_env
from test_replay import call, replay

pytestmark = pytest.mark.ros
FAILURE = DATA / 'failure' / 'failure.log'

# Subscribes to every contract topic with a QoS of argv[1] (events last),
# prints the count per topic as JSON once its stdin is closed (the replay has
# ended) and then nothing came for 0.5 s.
QOS_SUBSCRIBER = r'''
import json, sys, threading, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from roby_log_bridge.mapping import Contract
from roby_log_bridge.mapping.messages import RclpyBuilder
rclpy.init()
node = rclpy.create_node('qos_subscriber')
qos = {'default': QoSProfile(depth=10),
       'best_effort': QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)}[sys.argv[1]]
count = {}
b = RclpyBuilder()
for t in sorted(Contract(), key=lambda t: t.key == 'events'):
    node.create_subscription(b.message_class(t.type), t.name,
                             lambda m, n=t.name: count.__setitem__(n, count.get(n, 0) + 1), qos)
print('ready', flush=True)
over = []   # when stdin was closed
threading.Thread(target=lambda: (sys.stdin.read(), over.append(time.monotonic())),
                 daemon=True).start()
last = time.monotonic()
while not over or time.monotonic() - max(last, over[0]) < 0.5:
    n = sum(count.values())
    rclpy.spin_once(node, timeout_sec=0.1)
    if sum(count.values()) != n:
        last = time.monotonic()
print(json.dumps(count), flush=True)
'''


@pytest.mark.quiet
@pytest.mark.parametrize('qos', ['default', 'best_effort'])
def test_a_depth_10_subscriber_gets_every_message_at_rate_1(ros, qos):
    """failure.log: 227 /roby/log messages, many 10 us apart in the log (before: 140 / 101)."""
    counts = {}
    for m in echo(FAILURE):
        counts[m['topic']] = counts.get(m['topic'], 0) + 1
    assert counts['/roby/log'] == 227
    sub = subprocess.Popen([sys.executable, '-c', QOS_SUBSCRIBER, qos], stdin=subprocess.PIPE,
                           stdout=subprocess.PIPE, text=True, env=subscriber_env())
    try:
        assert sub.stdout.readline() == 'ready\n'
        proc = replay(FAILURE, '--rate', 1, '--wait-for-subscribers', 1)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        got = json.loads(sub.communicate(input='', timeout=60)[0])   # the replay is over
    finally:
        sub.kill()
    assert got == counts


OVERRIDES = '''
/roby/events:
  durability: transient_local
  history: keep_last
  depth: 100
/roby/cycle:
  reliability: best_effort
'''


def _durable_collector(name):
    """Keep-all subscribers, and one on /roby/events that matches only a transient-local offer."""
    durable = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return Collector(name, topics=['/roby/tasks'],
                     extra=[(String, '/roby/events', durable)])


def _offered(node, topic):
    infos = node.get_publishers_info_by_topic(topic)
    assert len(infos) == 1, infos
    return infos[0].qos_profile


@pytest.mark.parametrize('mode', ['replay', 'tail'])
def test_qos_overrides_file(ros, tmp_path, mode):
    overrides = tmp_path / 'overrides.yaml'
    overrides.write_text(OVERRIDES)
    events = [m['msg'] for m in echo(FAILURE) if m['topic'] == '/roby/events']
    c = _durable_collector(f'overrides_{mode}_{os.getpid()}')
    cmd = [sys.executable, '-m', 'roby_log_bridge', mode, str(FAILURE),
           '--qos-profile-overrides-path', str(overrides), '--wait-for-subscribers', '1']
    proc = subprocess.Popen(cmd + (['--rate', '0'] if mode == 'replay' else []),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert c.wait_for(len(events), timeout=30, topic='/roby/events')
        offered = _offered(c.node, '/roby/events')
        assert offered.durability == DurabilityPolicy.TRANSIENT_LOCAL
        # (history and depth are local: discovery does not tell them)
        assert _offered(c.node, '/roby/cycle').reliability == ReliabilityPolicy.BEST_EFFORT
        # not overridden: the contract's
        assert _offered(c.node, '/roby/log').durability == DurabilityPolicy.VOLATILE
    finally:
        # replay ends at the end of the log (a SIGINT could come in its shutdown)
        if proc.poll() is None and (mode == 'tail' or sys.exc_info()[0] is not None):
            proc.send_signal(2)
        _, err = proc.communicate(timeout=30)
        c.close()
    # a replay at rate 0 may have ended before the signal; tail runs until it
    assert proc.returncode in ((0, 130) if mode == 'replay' else (130,)), err
    assert c.messages('/roby/events') == events


@pytest.mark.parametrize('text, error', [
    ('/roby/event:\n  depth: 3\n', 'no such topic /roby/event'),
    ('/roby/events:\n  reliability: sometimes\n', "/roby/events: reliability: unknown value"),
    ('/roby/events:\n  depth: -1\n',
     '/roby/events: depth: must be an integer from 0 to 2147483647, got -1'),
    # past what rclpy hands to rcl (a C int; int64 ns): tracebacks before
    ('/roby/events:\n  depth: 4294967296\n',
     '/roby/events: depth: must be an integer from 0 to 2147483647, got 4294967296'),
    ('/roby/cycle:\n  depth: 2147483648\n', '/roby/cycle: depth: must be an integer'),
    ('/roby/events:\n  deadline: {sec: 99999999999999999999, nsec: 0}\n',
     '/roby/events: deadline: must be {sec: int, nsec: int}, at most 9223372036854775807 ns '
     "in all, got {'sec': 99999999999999999999, 'nsec': 0}"),
    ('/roby/log:\n  lifespan: {sec: 9223372036, nsec: 854775808}\n',
     '/roby/log: lifespan: must be {sec: int, nsec: int}, at most'),
    ('/roby/plan:\n  liveliness_lease_duration: {sec: true, nsec: 0}\n',
     '/roby/plan: liveliness_lease_duration: must be {sec: int, nsec: int}'),
    ('/roby/events:\n  deadline: 5\n', 'deadline: must be {sec: int, nsec: int}'),
    # (rclpy warned on two lines and took the middleware's default depth)
    ('/roby/plan:\n  depth: 0\n', '/roby/plan: depth: 0 with history keep_last keeps no sample'),
    ('/roby/events:\n  history: keep_last\n  depth: 0\n',
     '/roby/events: depth: 0 with history keep_last keeps no sample'),
    ('/roby/events: [1\n', 'not YAML'),
    ('- 1\n', 'must map topic names to policies'),
])
@pytest.mark.parametrize('mode', ['replay', 'tail'])
def test_a_bad_overrides_file_is_a_one_line_usage_error(tmp_path, mode, text, error):
    overrides = tmp_path / 'bad.yaml'
    overrides.write_text(text)
    proc = subprocess.run([sys.executable, '-m', 'roby_log_bridge', mode, str(FAILURE),
                           '--qos-profile-overrides-path', str(overrides)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert len(proc.stderr.splitlines()) == 1, proc.stderr
    assert f'{overrides}: ' in proc.stderr and error in proc.stderr, proc.stderr


def _late_plan(name):
    """Join late: a transient-local keep-last-1 subscriber of /roby/plan; return its messages."""
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    late = Collector(name, topics=['/roby/events'],
                     extra=[(DiagnosticArray, '/roby/plan', latched)])
    try:
        assert late.wait_for(1, timeout=10, topic='/roby/plan')
        time.sleep(0.5)
        return late.messages('/roby/plan')
    finally:
        late.close()


def test_a_late_subscriber_gets_the_current_plan_from_tail(ros):
    """The tail node read the whole log long ago: a new subscriber still gets the plan."""
    messages = echo(FAILURE)
    plans = [m['msg'] for m in messages if m['topic'] == '/roby/plan']
    c = Collector(f'early_{os.getpid()}')
    proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'tail', str(FAILURE),
                             '--wait-for-subscribers', '1'], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        # the whole log read and published (not a fixed sleep after its plans)
        assert c.wait_for(len(messages), timeout=30)
        assert c.messages('/roby/plan') == plans
        c.close()
        assert _late_plan(f'late_{os.getpid()}') == [plans[-1]]
    finally:
        proc.send_signal(2)
        proc.communicate(timeout=30)
    assert proc.returncode == 130


def test_a_late_subscriber_gets_the_current_plan_from_a_paused_replay(ros):
    log = DATA / 'scheduler' / 'scheduler.log'
    c = Collector(f'early_replay_{os.getpid()}')
    proc = replay(log, '--rate', 0.3, '--wait-for-subscribers', 1)
    try:
        assert c.wait_for(3, timeout=30, topic='/roby/plan')
        assert call(c.node, '/roby_replay/pause').success
        time.sleep(0.5)
        current = c.messages('/roby/plan')[-1]
        assert _late_plan(f'late_replay_{os.getpid()}') == [current]
        statuses = {s['name']: s['message'] for s in current['status']}
        assert statuses and all(state in ('pending', 'running', 'success', 'finished',
                                          'failed', 'failed_to_start')
                                for state in statuses.values())
    finally:
        proc.kill()
        proc.communicate(timeout=30)
        c.close()
