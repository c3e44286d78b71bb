# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Live bridging: tail a log being written, Roby's log server, and rig helpers."""

import gc
import json
import os
import pathlib
import struct
import subprocess
import sys
import threading
import time

import pytest

from conftest import DATA
from content import mutate
from mapped import echo, per_topic
from nodetools import node_main
from logtools import write_live
from roby_log_bridge.gc_pacing import STREAMING_THRESHOLD
from roby_log_bridge.live import LogFollower, NewLog, Status
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import Cycle
from roby_log_bridge.testing import RobyRig
from rostools import Collector
from servertools import RobyLogServer

pytestmark = pytest.mark.ros


def expected_of(*logs):
    return per_topic((m['topic'], m['msg']) for log in logs for m in echo(log))


def tail(*args):
    """Start a tail bridge that reads only once our subscriptions are matched."""
    return subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'tail', *map(str, args),
                             '--wait-for-subscribers', '1'],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop(proc, status=130):
    """SIGINT: 130 from the command line, 0 from the node executable (``status``)."""
    proc.send_signal(2)
    _, err = proc.communicate(timeout=20)
    assert proc.returncode == status, err
    return err


@pytest.fixture
def collector(ros):
    c = Collector(f'live_{os.getpid()}')
    yield c
    c.close()


def received(collector):
    return per_topic((t, m) for t, m, _ in collector.received)


def total(expected):
    return sum(len(v) for v in expected.values())


def test_follower_never_yields_a_partial_cycle(tmp_path):
    """The follower alone: cycles as written, split chunks waited for."""
    src = DATA / 'events' / 'events.log'
    dst = tmp_path / 'run.log'
    writer = threading.Thread(target=write_live, args=(src, dst, 0.01, 2))
    writer.start()
    got = []
    follower = LogFollower(dst, poll=0.01)
    done = lambda: not writer.is_alive() and len(got) >= 10  # noqa: E731
    for item in follower.items(done):
        if isinstance(item, Cycle):
            got.append((item.index, item.pos, len(item.messages)))
    writer.join()
    assert got == [(c.index, c.pos, len(c.messages)) for c in LogReader(src).cycles()]


def test_tail_publishes_a_growing_log_once(collector, scenario, tmp_path):
    dst = tmp_path / 'run.log'
    expected = expected_of(scenario['log'])
    proc = tail(dst)
    try:
        write_live(scenario['log'], dst, pace=0.01)
        assert collector.wait_for(total(expected), timeout=30)
        time.sleep(0.3)   # nothing more may come: none twice
    finally:
        stop(proc)
    assert received(collector) == expected


def test_truncation_and_a_new_log_in_the_directory(collector, tmp_path):
    first, second, third = (DATA / n / f'{n}.log' for n in ('basic', 'events', 'failure'))
    log = tmp_path / 'roby-events.log'
    proc = tail(tmp_path)
    try:
        write_live(first, log, pace=0.005)
        assert collector.wait_for(total(expected_of(first)), timeout=30)
        log.write_bytes(b'')   # truncated: then a new log in the same file
        write_live(second, log, pace=0.005)
        assert collector.wait_for(total(expected_of(first, second)), timeout=30)
        time.sleep(0.05)
        newer = tmp_path / 'roby2-events.log'   # Roby restarted: a newer log
        write_live(third, newer, pace=0.005)
        want = expected_of(first, second, third)
        assert collector.wait_for(total(want), timeout=30)
        time.sleep(0.3)
    finally:
        err = stop(proc)
    assert received(collector) == want
    assert 'file truncated' in err and 'switched to a newer log' in err


def test_server_mode_reassembles_and_reconnects(collector):
    log = DATA / 'scheduler' / 'scheduler.log'
    ends = [c.pos + 4 + c.size for c in LogReader(log).cycles()]
    data = log.read_bytes()
    server = RobyLogServer(log)
    proc = tail('--server', f'127.0.0.1:{server.port}')
    try:
        client = server.accept_and_send_initial(ends[5])
        for a, b in zip(ends[5:10], ends[6:11]):   # live appends, in pieces too
            time.sleep(0.02)
            client.sendall(data[a:a + 3])
            time.sleep(0.01)
            client.sendall(data[a + 3:b])
        time.sleep(0.3)
        client.close()   # the server goes away ...
        server.clients.clear()
        client = server.accept_and_send_initial(len(data))   # ... and comes back
        want = expected_of(log)
        assert collector.wait_for(total(want), timeout=30)
        time.sleep(0.3)
    finally:
        stop(proc)
        server.close()
    assert received(collector) == want


def test_rig_waits_for_success_on_a_live_log(ros, tmp_path):
    """An example rig: Roby writes a log while the test waits on its events."""
    log = tmp_path / 'basic-events.log'
    with RobyRig(log) as rig:
        writer = threading.Thread(target=write_live,
                                  args=(DATA / 'basic' / 'basic.log', log, 0.05))
        writer.start()
        event = rig.wait_for_event(task='Demo::Worker', event='success', timeout=20)
        assert event['task_id'] in (29, 40)
        mission = rig.wait_for_task_state(model='Demo::Mission', state='success', timeout=20)
        # the status at the end of the cycle in which it succeeded, as Roby had it
        exp = json.loads((DATA / 'basic' / 'expected.json').read_text())
        done = next(t['cycle'] for t in exp['task_state_changes']
                    if t['task'] == int(mission['id']) and t['to'] == 'success')
        status = [s['status'] for s in exp['status_changes']
                  if s.get('task') == int(mission['id']) and s['cycle'] <= done][-1]
        assert mission['mission'] == json.dumps(status == 'mission')
        writer.join()
        rig.expect_no_exception(within=0.2)
        with pytest.raises(AssertionError, match='timed out'):
            rig.wait_for_event(task='Demo::Worker', event='failed', timeout=0.5)


def test_a_chatty_bridge_does_not_block_its_rig(ros, ruby, tmp_path):
    """A bridge that prints far more than a pipe holds (64 KiB) still delivers everything."""
    # the first cycle of a real log with one message at a time out of range (a
    # warning line each time it is read), 300 times over
    one = mutate(ruby, 'basic', tmp_path / 'one.log', 'time', 5, 2**31, 0)
    reader = LogReader(one)
    with open(one, 'rb') as f:
        head = f.read(reader.data_pos)
    _, _, first = next(reader.chunks())
    log = tmp_path / 'chatty.log'
    log.write_bytes(head + (struct.pack('<I', len(first)) + first) * 300)
    events = sum(1 for m in echo(log) if m['topic'] == '/roby/events')
    with RobyRig(log, options=['--ros-args', '--log-level', 'debug']) as rig:
        rig.subs.wait_until(lambda: len(rig.events()) >= events, 60)
        assert len(rig.events()) == events
        printed = rig.output()
    assert printed.count('is out of range') >= 300 and len(printed) > 64 << 10


def test_rig_asserts_on_an_exception(roby_rig, tmp_path):
    log = tmp_path / 'failure-events.log'
    rig = roby_rig(log)
    writer = threading.Thread(target=write_live,
                              args=(DATA / 'failure' / 'failure.log', log, 0.02))
    writer.start()
    error = rig.wait_for_exception('Roby::ChildFailedError', mode='fatal', timeout=20)
    assert error['task_model'] in ('Demo::Motor', 'Demo::Supervisor')
    writer.join()
    with pytest.raises(AssertionError, match='Roby exception'):
        rig.expect_no_exception(mode='fatal', within=0.5)
    rig.expect_no_exception(exception_class='Roby::NoSuchError')


def test_a_file_that_is_not_a_log_is_reported_and_waited_on(tmp_path):
    path = tmp_path / 'x-events.log'
    path.write_bytes(b'this is not a Roby log at all')
    follower = LogFollower(path, poll=0.01)
    items = []
    start = time.monotonic()
    for item in follower.items(lambda: time.monotonic() - start > 0.5):
        items.append(item)
        if len(items) == 2:
            write_live(DATA / 'basic' / 'basic.log', path, pace=0)   # replaced by a log
    errors = [i for i in items if isinstance(i, Status) and i.state == 'damaged']
    assert len(errors) == 1 and 'ROBYLOG' in errors[0].detail
    assert sum(isinstance(i, Cycle) for i in items) == 14


def test_follower_polls_without_inotify(tmp_path):
    src = DATA / 'basic' / 'basic.log'
    dst = tmp_path / 'p.log'
    writer = threading.Thread(target=write_live, args=(src, dst, 0.01))
    writer.start()
    follower = LogFollower(dst, poll=0.01, use_inotify=False)
    assert not follower.watch.uses_inotify
    items = []
    # until all 14 cycles came (a 'waiting' status comes first if the follower is first)
    for item in follower.items(lambda: not writer.is_alive()
                               and sum(isinstance(i, Cycle) for i in items) >= 14):
        items.append(item)
    writer.join()
    waiting = [i for i in items if isinstance(i, Status) and i.state == 'waiting']
    assert waiting in ([], [Status('waiting', f'{dst} does not exist yet: waiting for it to '
                                              'appear')])   # the writer may come second
    assert isinstance(items[len(waiting)], NewLog)
    assert [i.index for i in items if isinstance(i, Cycle)] == list(range(14))


def test_follower_says_once_that_it_waits_for_a_missing_file(tmp_path):
    log = tmp_path / 'later.log'
    follower = LogFollower(log, poll=0.01)
    items = []
    writer = threading.Timer(0.3, write_live, args=(DATA / 'basic' / 'basic.log', log, 0))
    writer.start()
    start = time.monotonic()
    for item in follower.items(lambda: len(items) > 15 or time.monotonic() - start > 20):
        items.append(item)
    writer.join()
    assert items[0] == Status('waiting', f'{log} does not exist yet: waiting for it to appear')
    assert sum(isinstance(i, Status) for i in items) == 1
    assert isinstance(items[1], NewLog)
    assert [i.index for i in items if isinstance(i, Cycle)] == list(range(14))


def test_inotify_is_used_on_linux(tmp_path):
    follower = LogFollower(tmp_path / 'x.log')
    assert follower.watch.uses_inotify == sys.platform.startswith('linux')
    follower.watch.close()


def test_pytest_plugin_is_registered():
    out = subprocess.run([sys.executable, '-m', 'pytest', '--fixtures', '-p', 'no:cacheprovider',
                          str(pathlib.Path(__file__))], capture_output=True, text=True)
    assert 'roby_rig' in out.stdout


def test_tail_node_paces_the_collector_while_following_and_restores_it(ros):
    from rclpy.parameter import Parameter
    from roby_log_bridge.ros.tail import TailNode
    before = gc.get_threshold()
    log = DATA / 'basic' / 'basic.log'
    cycles = len(list(LogReader(log).cycles()))
    node = TailNode(parameter_overrides=[   # no subscriber comes: no discovery wait
        Parameter('path', value=str(log)), Parameter('discovery_wait', value=0.0)])
    try:
        deadline = time.monotonic() + 20
        while node.cycles < cycles and time.monotonic() < deadline:
            ros.spin_once(node, timeout_sec=0.05)
        assert node.cycles == cycles and node.published > 0
        assert gc.get_threshold() == (max(STREAMING_THRESHOLD, before[0]), *before[1:])
    finally:
        node.stop()
        node.destroy_node()
    assert gc.get_threshold() == before


@pytest.fixture
def watcher(ros):
    """Collect the contract topics and /diagnostics."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import QoSProfile
    c = Collector(f'watch_{os.getpid()}', extra=[
        (DiagnosticArray, '/diagnostics', QoSProfile(depth=1000))])
    yield c
    c.close()


def tail_statuses(collector):
    return [dict(s, values={v['key']: v['value'] for v in s['values']})
            for d in collector.messages('/diagnostics') for s in d['status']
            if s['name'] == 'roby_log_bridge: tail']


def contract_messages(collector):
    return per_topic((t, m) for t, m, _ in collector.received if t != '/diagnostics')


def test_tail_reports_a_damaged_log_and_follows_the_next_one(watcher, tmp_path):
    """0xFFFFFFFF after the last cycle: reported on /diagnostics, then Roby restarts."""
    first, second = DATA / 'basic' / 'basic.log', DATA / 'events' / 'events.log'
    log = tmp_path / 'run-events.log'
    log.write_bytes(first.read_bytes())
    damage = log.stat().st_size
    with open(log, 'ab') as out:
        out.write(b'\xff\xff\xff\xff' + second.read_bytes()[11:])
    line = f'{log} at byte {damage}: cycle 14: chunk size prefix 4294967295'
    proc = tail(log)
    try:
        found = watcher.wait_until(lambda: [s for s in tail_statuses(watcher)
                                            if s['values']['state'] == 'damaged'], 30)
        assert found and line in found[0]['message'] and found[0]['level'] == 2
        assert found[0]['values']['errors'] == '1'
        assert watcher.wait_for(total(expected_of(first)), timeout=30)
        log.write_bytes(b'')   # Roby starts again on the same file
        write_live(second, log, pace=0.005)
        want = expected_of(first, second)
        assert watcher.wait_until(lambda: contract_messages(watcher) == want, 30)
        assert proc.poll() is None
    finally:
        err = stop(proc)
    assert err.count(line) == 1 and 'Traceback' not in err


def test_tail_diagnostics_run_under_use_sim_time(watcher):
    """use_sim_time:=true and no /clock anywhere: /diagnostics still comes every second."""
    proc = node_main('tail', '-p', f"path:={DATA / 'basic' / 'basic.log'}",
                     '-p', 'use_sim_time:=true', '-p', 'wait_for_subscribers:=1')
    try:
        assert watcher.wait_until(lambda: len(tail_statuses(watcher)) >= 4, 15)
    finally:
        err = stop(proc, status=0)
    assert err.count('use_sim_time is true') == 1


@pytest.mark.parametrize('kind', ['FIFO', 'symbolic link loop'])
def test_a_path_that_cannot_be_a_log_file_is_reported_once(tmp_path, kind):
    """Never blocks in open() (a FIFO), never waits in silence; followed once it is a log."""
    path = tmp_path / 'x-events.log'
    if kind == 'FIFO':
        os.mkfifo(path)
    else:
        path.symlink_to(tmp_path / 'loop')
        (tmp_path / 'loop').symlink_to(path)
    follower = LogFollower(path, poll=0.01)
    items = []
    start = time.monotonic()

    def follow():
        for item in follower.items(lambda: time.monotonic() - start > 1.5):
            items.append(item)
            if len(items) == 1:   # reported: it becomes a log
                path.unlink()
                write_live(DATA / 'basic' / 'basic.log', path, pace=0)
    thread = threading.Thread(target=follow, daemon=True)
    thread.start()
    thread.join(timeout=30)
    assert not thread.is_alive(), 'the follower blocked'
    problems = [i for i in items if isinstance(i, Status) and i.state == 'damaged']
    what = 'not a regular file (a FIFO)' if kind == 'FIFO' else 'Too many levels'
    assert len(problems) == 1 and what in problems[0].detail, problems
    assert str(path) in problems[0].detail
    assert sum(isinstance(i, Cycle) for i in items) == 14


# every character that YAML reads specially, and a newline (rcl reads parameters as YAML)
YAML_SPECIAL = "-[x] a: b #c 'q' \"d\" {e}\nz"


@pytest.mark.parametrize('directory', [False, True])
def test_tail_says_once_that_it_waits_for_a_missing_log(collector, tmp_path, directory):
    """Started before Roby: one line naming what it waits for, then the log is followed."""
    from roby_log_bridge.errors import one_line
    folder = tmp_path / YAML_SPECIAL
    folder.mkdir()
    log = folder / (f'{YAML_SPECIAL}-events.log' if directory else YAML_SPECIAL)
    said = (f'{one_line(str(folder))} holds no *-events.log yet: waiting for one to appear'
            if directory else f'{one_line(str(log))} does not exist yet: waiting for it to appear')
    expected = expected_of(DATA / 'basic' / 'basic.log')
    proc = tail(folder if directory else log)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr), daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 30
        while not any(said in line for line in lines) and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.5)   # a while without the file
        write_live(DATA / 'basic' / 'basic.log', log, pace=0.005)
        assert collector.wait_for(total(expected), timeout=30)
    finally:
        proc.send_signal(2)
        assert proc.wait(timeout=20) == 130
        reader.join(timeout=5)
    err = ''.join(lines)
    assert received(collector) == expected
    assert err.count(said) == 1, err
    assert err.count('waiting for') == 1, err


def test_tail_on_an_ipv6_server(collector):
    log = DATA / 'basic' / 'basic.log'
    server = RobyLogServer(log, host='::1')
    server.sock.settimeout(30)   # a client that never connects fails the test, no hang
    proc = tail('--server', f'[::1]:{server.port}')
    try:
        server.accept_and_send_initial(None)
        want = expected_of(log)
        assert collector.wait_for(total(want), timeout=30)
    finally:
        err = stop(proc)
        server.close()
    assert received(collector) == want
    assert f'following [::1]:{server.port} (connected to a new log)' in err


@pytest.mark.parametrize('params, words', [
    (['-p', 'server:=h:99999'], ["parameter 'server'", "'h:99999'", '1..65535']),
    (['-p', "server:='[::1'"], ["parameter 'server'", "'[::1'"]),
    (['-p', 'path:=x.log', '-p', 'server:=::1'], ['not both', "'x.log'", "'::1'"])])
def test_the_tail_node_refuses_bad_source_parameters(params, words):
    proc = node_main('tail', *params)
    try:
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()   # an accepted source would follow forever
    lines = err.strip().splitlines()
    assert proc.returncode == 2 and out == '' and len(lines) == 1, err
    assert all(w in lines[0] for w in words), lines


def test_ros_arguments_that_rcl_cannot_parse_are_a_usage_error():
    """``-p server:=[::1`` is no YAML: rcl says so on a line of its own, then ours."""
    proc = node_main('tail', '-p', 'server:=[::1')
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and out == '' and 'Traceback' not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 2 and lines[1].startswith('TailNode: error: failed to initialize '
                                                   "rcl: Couldn't parse parameter override "
                                                   "rule: '-p server:=[::1'"), lines


@pytest.mark.quiet
def test_stopping_tail_on_a_server_logs_nothing_once_shut_down():
    """SIGINT shuts the context down first: a line logged then fails on /rosout."""
    log = DATA / 'basic' / 'basic.log'
    for _ in range(4):
        server = RobyLogServer(log)
        # no subscriber will come: connect at once, not after the discovery bound
        proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'tail', '--server',
                                 f'127.0.0.1:{server.port}', '--discovery-wait', '0'],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        server.accept_and_send_initial(None)
        time.sleep(0.5)
        proc.send_signal(2)
        time.sleep(0.01)
        server.close()
        _, err = proc.communicate(timeout=20)
        assert proc.returncode == 130, err
        assert 'rosout' not in err and 'closed the connection' not in err, err
