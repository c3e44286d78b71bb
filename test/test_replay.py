# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The replay node, with real rclpy and DDS on loopback: a subscriber in this process."""

import contextlib
import gc
import json
import os
import shutil
import subprocess
import sys
import threading
import time

import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from conftest import DATA
from mapped import echo, per_topic
from nodetools import node_main
from rostools import Collector, counting_subscriber, final_count

pytestmark = pytest.mark.ros


def replay(log, *options):
    cmd = [sys.executable, '-m', 'roby_log_bridge', 'replay', str(log), *map(str, options)]
    return subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.fixture
def collector(ros):
    c = Collector(f'test_collector_{os.getpid()}')
    yield c
    c.close()


def test_rate0_delivers_exactly_what_echo_prints(collector, scenario):
    expected = echo(scenario['log'])
    proc = replay(scenario['log'], '--rate', 0, '--wait-for-subscribers', 1)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert collector.wait_for(len(expected), timeout=30)
    time.sleep(0.2)
    got = per_topic((t, m) for t, m, _ in collector.received)
    assert got == per_topic((m['topic'], m['msg']) for m in expected)


@contextlib.contextmanager
def no_gc_pauses():
    """
    Keep this (observing) process's garbage collector out of a timed window.

    By the replay tests, pytest holds a large heap; a full collection in the
    subscriber's process would delay reception and be blamed on the bridge.
    """
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


def duration_at(collector, log, rate):
    expected = echo(log)
    with no_gc_pauses():
        proc = replay(log, '--rate', rate, '--wait-for-subscribers', 1)
        proc.communicate(timeout=120)
        assert proc.returncode == 0
        assert collector.wait_for(len(expected), timeout=30)
    times = collector.times()
    log_span = (expected[-1]['stamp_ns'] - expected[0]['stamp_ns']) / 1e9
    return max(times) - min(times), log_span


@pytest.mark.quiet
def test_rate_1_takes_the_log_duration(collector):
    took, span = duration_at(collector, DATA / 'basic' / 'basic.log', 1.0)
    assert abs(took - span) <= 0.05 * span, (took, span)


@pytest.mark.quiet
def test_rate_2_halves_it(collector):
    took, span = duration_at(collector, DATA / 'basic' / 'basic.log', 2.0)
    assert abs(took - span / 2) <= 0.05 * span / 2, (took, span)


def call(node, name, srv=Trigger, request=None, timeout=10.0):
    import rclpy
    client = node.create_client(srv, name)
    assert client.wait_for_service(timeout_sec=timeout), name
    future = client.call_async(request or srv.Request())
    end = time.monotonic() + timeout
    while not future.done() and time.monotonic() < end:
        time.sleep(0.01)
    node.destroy_client(client)
    assert future.done(), name
    del rclpy
    return future.result()


def test_pause_resume_play_next(collector):
    log = DATA / 'basic' / 'basic.log'
    total = len(echo(log))
    proc = replay(log, '--rate', 1, '--start-paused', '--wait-for-subscribers', 1)
    try:
        assert collector.wait_for_publishers(timeout=30)   # the node is up, paused
        time.sleep(0.5)
        assert collector.messages() == []
        assert call(collector.node, '/roby_replay/play_next').success
        assert collector.wait_for(1, timeout=5)
        time.sleep(0.5)
        assert len(collector.messages()) == 1
        assert call(collector.node, '/roby_replay/toggle_paused').message == 'playing'
        assert collector.wait_for(5, timeout=5)
        assert call(collector.node, '/roby_replay/pause').success
        time.sleep(0.3)
        frozen = len(collector.messages())
        time.sleep(0.8)
        assert len(collector.messages()) == frozen < total
        assert call(collector.node, '/roby_replay/resume').message == 'playing'
        assert not call(collector.node, '/roby_replay/play_next').success  # not paused
        proc.communicate(timeout=30)
        assert proc.returncode == 0
        assert collector.wait_for(total, timeout=10)
    finally:
        proc.kill()


def set_rate(node, value, kind=ParameterType.PARAMETER_DOUBLE):
    req = SetParameters.Request()
    pv = ParameterValue(type=kind)
    if kind == ParameterType.PARAMETER_DOUBLE:
        pv.double_value = value
    elif kind == ParameterType.PARAMETER_INTEGER:
        pv.integer_value = value
    else:
        pv.string_value = value
    req.parameters = [Parameter(name='rate', value=pv)]
    return call(node, '/roby_replay/set_parameters', SetParameters, req).results[0]


@pytest.mark.parametrize('kind', [ParameterType.PARAMETER_DOUBLE,
                                  ParameterType.PARAMETER_INTEGER])
def test_rate_changes_while_playing(collector, kind):
    """``ros2 param set /roby_replay rate 2`` sends an INTEGER: accepted as a double is."""
    number = float if kind == ParameterType.PARAMETER_DOUBLE else int
    log = DATA / 'scheduler' / 'scheduler.log'
    total = len(echo(log))
    proc = replay(log, '--rate', 0.05, '--wait-for-subscribers', 1)
    try:
        assert collector.wait_for(3, timeout=20)
        bad = set_rate(collector.node, number(-1), kind)
        assert not bad.successful and bad.reason
        assert not set_rate(collector.node, 'fast', ParameterType.PARAMETER_STRING).successful
        assert set_rate(collector.node, number(2), kind).successful
        start = time.monotonic()
        assert set_rate(collector.node, number(0), kind).successful
        proc.communicate(timeout=30)
        assert proc.returncode == 0
        assert collector.wait_for(total, timeout=10)
        assert time.monotonic() - start < 5  # at rate 0.05 it would take ~30 s
    finally:
        proc.kill()


def test_clock_follows_log_time(ros):
    log = DATA / 'basic' / 'basic.log'
    expected = echo(log)
    c = Collector(f'clock_{os.getpid()}', topics=['/roby/events'], extra=[
        (Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))])
    try:
        proc = replay(log, '--rate', 1, '--clock', 50, '--wait-for-subscribers', 1)
        proc.communicate(timeout=60)
        assert proc.returncode == 0
        clock = [m['clock']['sec'] * 10**9 + m['clock']['nanosec']
                 for m in c.messages('/clock')]
        assert len(clock) > 20
        assert clock == sorted(clock)
        assert expected[0]['stamp_ns'] <= clock[0]
        assert clock[-1] - expected[-1]['stamp_ns'] < 0.05e9   # held at the end
        received = c.received
        for topic, msg, at in received:
            if topic == '/roby/events':   # /clock near each event's log time
                event_ns = round(json.loads(msg['data'])['time'] * 1e9)
                near = [m['clock']['sec'] * 10**9 + m['clock']['nanosec']
                        for t, m, r in received if t == '/clock' and abs(r - at) < 0.05]
                assert near and min(abs(n - event_ns) for n in near) < 0.1e9
    finally:
        c.close()


def test_truncated_log_publishes_complete_cycles_then_fails(collector, tmp_path):
    data = (DATA / 'basic' / 'basic.log').read_bytes()
    exp = json.loads((DATA / 'basic' / 'expected.json').read_text())['per_cycle']
    log = tmp_path / 'cut.log'
    log.write_bytes(data[:exp[5]['file_pos'] + 7])
    whole = tmp_path / 'whole.log'
    whole.write_bytes(data[:exp[5]['file_pos']])
    expected = echo(whole)
    proc = replay(log, '--rate', 0, '--wait-for-subscribers', 1)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert f"at byte {exp[5]['file_pos']}" in err
    assert collector.wait_for(len(expected), timeout=10)
    assert len(collector.messages()) == len(expected)


def test_sigint_shuts_down_cleanly(collector):
    proc = replay(DATA / 'scheduler' / 'scheduler.log', '--rate', 0.1,
                  '--wait-for-subscribers', 1)
    assert collector.wait_for(2, timeout=20)
    proc.send_signal(2)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == 130, err   # the command line's status for a signal
    assert 'Traceback' not in err


def test_loop_restarts_and_is_announced(ros):
    from diagnostic_msgs.msg import DiagnosticArray
    log = DATA / 'basic' / 'basic.log'
    total = len(echo(log))
    c = Collector(f'loop_{os.getpid()}', extra=[
        (DiagnosticArray, '/diagnostics', QoSProfile(depth=100))])
    proc = replay(log, '--rate', 0, '--loop', '--wait-for-subscribers', 1)
    try:
        assert c.wait_for(2 * total + 1, timeout=60, topic=None)
        end = time.monotonic() + 10
        loops = 0
        while time.monotonic() < end and loops < 1:
            for d in c.messages('/diagnostics'):
                values = {v['key']: v['value'] for v in d['status'][0]['values']}
                loops = max(loops, int(values['loops']))
            time.sleep(0.1)
        assert loops >= 1
        assert proc.poll() is None   # looping until stopped
    finally:
        proc.send_signal(2)
        proc.communicate(timeout=20)
        c.close()
    assert proc.returncode == 130   # stopped by the signal
    events = [json.loads(m['data']) for m in c.messages('/roby/events')]
    first = [e['generator_id'] for e in events[:12]]
    assert [e['generator_id'] for e in events[12:24]] == first   # the same log again


def test_start_offset(collector):
    log = DATA / 'basic' / 'basic.log'
    expected = echo(log)
    origin = expected[0]['stamp_ns']
    # the plan is rebuilt from the start, but only what is after the offset is sent,
    # and first the plan view as it was at the offset
    start = origin + 0.7e9
    plan = [m for m in expected if m['stamp_ns'] < start and m['topic'] == '/roby/plan'][-1:]
    assert plan
    want = plan + [m for m in expected if m['stamp_ns'] >= start]
    proc = replay(log, '--rate', 0, '--start-offset', 0.7, '--wait-for-subscribers', 1)
    proc.communicate(timeout=60)
    assert proc.returncode == 0
    assert collector.wait_for(len(want), timeout=10)
    time.sleep(0.3)
    got = per_topic((t, m) for t, m, _ in collector.received)
    assert got == per_topic((m['topic'], m['msg']) for m in want)


def test_diagnostics_report_the_node_health(ros):
    from diagnostic_msgs.msg import DiagnosticArray
    c = Collector(f'diag_{os.getpid()}', topics=['/roby/events'], extra=[
        (DiagnosticArray, '/diagnostics', QoSProfile(depth=100))])
    proc = replay(DATA / 'scheduler' / 'scheduler.log', '--rate', 0.5,
                  '--wait-for-subscribers', 1)
    try:
        assert c.wait_for(3, timeout=20, topic='/diagnostics')
    finally:
        proc.send_signal(2)
        proc.communicate(timeout=20)
        c.close()
    status = c.messages('/diagnostics')[-1]['status'][0]
    assert status['name'] == 'roby_log_bridge: replay' and status['level'] == 0
    values = {v['key']: v['value'] for v in status['values']}
    assert {'position', 'cycles_per_s', 'lag', 'errors', 'messages_published', 'rate',
            'paused', 'loops', 'log_file'} <= set(values)
    assert float(values['position']) > 0 and values['errors'] == '0'
    assert values['rate'] == '0.5'


def test_a_stalled_reliable_subscriber_still_gets_everything(ros, tmp_path):
    """It stops reading for 7 s in the middle of a rate-0 replay: the node waits for its acks."""
    import signal
    from logtools import repeat_log
    log = repeat_log(DATA / 'actions' / 'actions.log', tmp_path / 'many.log', 20)
    expected = len(echo(log))
    sub = counting_subscriber(expected)
    try:
        proc = replay(log, '--rate', 0, '--wait-for-subscribers', 1)
        assert sub.stdout.readline() == 'first\n'
        sub.send_signal(signal.SIGSTOP)
        time.sleep(7)
        sub.send_signal(signal.SIGCONT)
        _, err = proc.communicate(timeout=120)
        assert proc.returncode == 0, err
        assert final_count(sub) == expected
    finally:
        sub.kill()


def test_the_player_leaves_the_collector_of_a_library_user_alone():
    # the Player run from a thread of an application, as the replay node runs it
    from roby_log_bridge.mapping import Contract
    from roby_log_bridge.playback.player import LogClock, Player

    class Thresholds:   # a Sink that notes the collector's thresholds at each message
        def __init__(self):
            self.seen = []

        def write(self, messages):
            self.seen += [(m, gc.get_threshold()) for m in messages]

        def close(self):
            pass
    before = gc.get_threshold()
    sink = Thresholds()
    player = Player(DATA / 'basic' / 'basic.log', Contract(), LogClock(rate=0.0), sink)
    worker = threading.Thread(target=player.run)
    worker.start()
    worker.join(60)
    assert player.state.error is None and player.state.finished
    assert [json.loads(json.dumps(m.to_json())) for m, _ in sink.seen] == \
        echo(DATA / 'basic' / 'basic.log')
    assert {t for _, t in sink.seen} == {before} and gc.get_threshold() == before


def test_the_replay_node_paces_the_collector_while_playing_and_restores_it(ros):
    from rclpy.parameter import Parameter as Param
    from roby_log_bridge.gc_pacing import STREAMING_THRESHOLD
    from roby_log_bridge.ros.replay import ReplayNode
    before = gc.get_threshold()
    node = ReplayNode(parameter_overrides=[   # no subscriber comes: no discovery wait
        Param('log_file', value=str(DATA / 'basic' / 'basic.log')), Param('rate', value=1.0),
        Param('discovery_wait', value=0.0)])
    try:
        deadline = time.monotonic() + 20
        while node.player.state.published == 0 and time.monotonic() < deadline:
            ros.spin_once(node, timeout_sec=0.05)
        assert node.player.state.published > 0 and not node.finished
        assert gc.get_threshold() == (max(STREAMING_THRESHOLD, before[0]), *before[1:])
        ros.spin_until_future_complete(node, node.finished.future, timeout_sec=60)
        assert node.finished and node.exit_code == 0
    finally:
        node.stop()
        node.destroy_node()
    assert gc.get_threshold() == before


def test_an_integer_rate_is_accepted_on_the_command_line():
    """``ros2 run roby_log_bridge replay --ros-args -p rate:=0``: YAML makes it an integer."""
    proc = node_main('replay', '-p', f"log_file:={DATA / 'basic' / 'basic.log'}",
                     '-p', 'rate:=0', '-p', 'discovery_wait:=0.0')   # no subscriber comes
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err


@pytest.mark.parametrize('rate', ['-1', 'nan', '1e9'])
def test_a_bad_rate_is_a_one_line_usage_error(rate):
    proc = replay(DATA / 'basic' / 'basic.log', '--rate', rate)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert out == '' and len(err.splitlines()) == 1 and 'rate' in err, err


def test_replay_runs_under_use_sim_time(ros):
    """use_sim_time:=true, as launch files set it: the node is its own /clock source."""
    log = DATA / 'basic' / 'basic.log'
    expected = echo(log)
    c = Collector(f'sim_{os.getpid()}', extra=[
        (Clock, '/clock', QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))])
    proc = node_main('replay', '-p', f'log_file:={log}', '-p', 'use_sim_time:=true',
                     '-p', 'rate:=2.0', '-p', 'publish_clock:=true',
                     '-p', 'wait_for_subscribers:=1')
    try:
        _, err = proc.communicate(timeout=30)   # about a second without sim time
        assert proc.returncode == 0, err
        assert c.wait_for(len(expected), timeout=10, topic=None)
    finally:
        proc.kill()
        c.close()
    got = per_topic((t, m) for t, m, _ in c.received if t != '/clock')
    assert got == per_topic((m['topic'], m['msg']) for m in expected)
    assert c.messages('/clock')
    assert err.count('use_sim_time is true') == 1 and 'steady clock' in err


def test_a_log_whose_name_yaml_reads_specially_is_replayed(collector, tmp_path):
    """The CLI hands the path to the node as a ROS parameter: rcl reads it as YAML."""
    folder = tmp_path / "-[x] a: b #c 'q' \"d\" {e}\nz"
    folder.mkdir()
    log = folder / '- [\'"\n#: x.log'
    shutil.copyfile(DATA / 'basic' / 'basic.log', log)
    expected = echo(log)
    proc = replay(log, '--rate', 0, '--wait-for-subscribers', 1)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0, err
    assert collector.wait_for(len(expected), timeout=10)
    assert len(collector.messages()) == len(expected)
    # the start line and the summary name it on one line each (its newline escaped)
    assert all(line.startswith(('[INFO] ', '  /roby/')) for line in err.splitlines()), err
    assert err.count('''#c 'q' "d" {e}\\nz/- ['"\\n#: x.log''') == 2, err


def test_a_log_whose_name_is_not_utf8_is_a_usage_error(tmp_path):
    log = tmp_path / os.fsdecode(b'x\xff.log')
    shutil.copyfile(DATA / 'basic' / 'basic.log', log)
    proc = replay(log, '--rate', 0)
    out, err = proc.communicate(timeout=60)
    lines = err.strip().splitlines()
    assert proc.returncode == 2 and out == '' and len(lines) == 1, err
    assert "is not valid UTF-8: a ROS string parameter cannot hold it" in lines[0]
