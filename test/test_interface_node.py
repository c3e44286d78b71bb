# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The interface node (``ros2 run roby_log_bridge interface``) on Roby's recorded bytes.

test/interface_replay.py plays the sessions that Roby's own client recorded
against a real ``roby run``; the node, a process of its own as ``ros2 run``
starts it, publishes what they hold, and a real rclpy client commands it.
"""

import json
import os

from diagnostic_msgs.msg import DiagnosticArray
from interface_replay import frame_payload, Replay, sections
from nodetools import node_main
import pytest
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rostools import Collector

from roby_log_bridge.mapping.contract import interface_topics
from roby_log_bridge.ros.qos import qos_profile
from roby_log_bridge.ruby_marshal import loads

pytestmark = pytest.mark.ros
TOPICS = interface_topics()
JOBS, EXCEPTIONS, NOTIFICATIONS = (TOPICS[k].name for k in
                                   ('jobs', 'job_exceptions', 'notifications'))
OK, WARN, ERROR = 0, 1, 2


def recorded_states(session):
    """Return {job id: [job_progress kinds]} as Roby's own client received them."""
    states = {}
    for section in sections(session):
        for frame in section.frames:
            tag, payload = loads(frame_payload(frame))
            if str(tag) == 'job_progress':
                states.setdefault(payload[1], []).append(str(payload[0]))
    return states


def subscriber(name):
    """Return a Collector of the interface topics (/roby/jobs with its latched QoS)."""
    extra = [(DiagnosticArray, t.name, qos_profile(t.qos)) for t in TOPICS.values()] + \
        [(DiagnosticArray, '/diagnostics', 10)]
    return Collector(f'{name}_{os.getpid()}', topics=['/roby/events'], extra=extra)


def start_node(port, *params):
    """Start the node on 127.0.0.1:port (``-p NAME:=VALUE`` for each param)."""
    args = ['-p', 'host:=127.0.0.1', '-p', f'port:={port}', '-p', 'reconnect_period:=0.2',
            '-p', 'wait_for_subscribers:=1']
    for p in params:
        args += ['-p', p]
    return node_main('interface', *args)


def stop(proc):
    """Stop the node as Ctrl-C does; return (exit code, stderr)."""
    if proc.poll() is None:
        proc.send_signal(2)
    _, err = proc.communicate(timeout=30)
    return proc.returncode, err


def jobs(collector):
    """Return the jobs of the last /roby/jobs array: {job id: status with values as a dict}."""
    msgs = collector.messages(JOBS)
    if not msgs:
        return {}
    return {int(s['values']['job_id']): s for s in statuses(msgs[-1])}


def statuses(msg):
    """Return the statuses of a plain DiagnosticArray, each with its values as a dict."""
    return [dict(s, values={v['key']: v['value'] for v in s['values']}) for s in msg['status']]


def node_state(collector, state, port, timeout=15):
    """
    Wait until the node of the server on ``port`` says on /diagnostics it is in ``state``.

    Return that status. Its first /roby/jobs array is no sign of being
    connected: a subscriber made here may also get, at once, the latched
    last array of the node of an earlier test.
    """
    said = collector.wait_until(lambda: [s for m in collector.messages('/diagnostics')
                                         for s in statuses(m)
                                         if s['values'].get('server') == f'127.0.0.1:{port}'
                                         and s['values'].get('state') == state],
                                timeout)
    assert said, collector.messages('/diagnostics')
    return said[-1]


def finalized(collector, job_ids, timeout=30, states=None):
    """Wait until every job is finalized on /roby/jobs (with these states); return the jobs."""
    def done():
        found = jobs(collector)
        if not all(found.get(j, {}).get('message') == 'finalized' for j in job_ids):
            return None
        if states is not None and {j: json.loads(found[j]['values']['states'])
                                   for j in job_ids} != states:
            return None   # a job is finalized twice (its placeholder, its planning task)
        return found
    found = collector.wait_until(done, timeout)
    assert found, jobs(collector)
    return found


def job_call(node, service, timeout=15, **params):
    """Call the node's SetParameters command service with typed parameters; return results."""
    from test_replay import call
    request = SetParameters.Request()
    request.parameters = [Parameter(name=k, value=value(v)) for k, v in params.items()]
    return call(node, service, SetParameters, request, timeout=timeout).results


def value(v):
    """Return the ParameterValue of a Python bool, int, float or str."""
    if isinstance(v, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v)
    if isinstance(v, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v)
    if isinstance(v, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)


@pytest.fixture
def collector(ros):
    c = subscriber('interface_test')
    yield c
    c.close()


def test_jobs_exceptions_and_notifications_of_the_normal_session(collector):
    expected = recorded_states('normal')
    assert sorted(expected) == [1, 2, 3, 4]
    with Replay('normal', calls=[0, 1]) as server:   # handshake, jobs: the node's calls
        node = start_node(server.port)
        try:
            found = finalized(collector, expected, states=expected)
            assert collector.wait_for(2, topic=NOTIFICATIONS, timeout=10)
            assert collector.wait_for(1, topic=EXCEPTIONS, timeout=10)
        finally:
            code, err = stop(node)
        assert server.errors == []
    assert code == 0, err
    # every state Roby's own client saw, in order, for every job
    assert {j: json.loads(s['values']['states']) for j, s in found.items()} == expected
    by_action = {s['values']['action']: s for s in found.values()}
    assert set(by_action) == {'succeeds', 'say', 'fails', 'runs_forever'}
    succeeds = by_action['succeeds']
    assert succeeds['name'] == 'roby: job 1' and succeeds['level'] == OK
    assert succeeds['values']['result'] == 'success'
    assert json.loads(succeeds['values']['arguments']) == {'duration': 0.5}
    assert succeeds['values']['task_id'] == '44'   # the placeholder (6) got replaced
    assert succeeds['values']['job_name'] == 'RiDemo::Actions::Demo.succeeds(duration => 0.5)'
    assert succeeds['hardware_id'] == f'roby interface 127.0.0.1:{server.port}'
    assert json.loads(by_action['say']['values']['arguments']) == {
        'message': 'hello from the V2 client', 'repeat': 2}
    assert (by_action['fails']['level'], by_action['fails']['values']['result']) == \
        (ERROR, 'failed')
    # killed: Roby names it dropped, then failed
    assert (by_action['runs_forever']['level'], by_action['runs_forever']['values']['result']) \
        == (ERROR, 'failed')
    # each array is the view at one moment (keep last 1: a subscriber may miss some): every
    # job's states in each are the start of its final ones
    for msg in collector.messages(JOBS):
        for s in statuses(msg):
            seen = json.loads(s['values']['states'])
            assert seen == expected[int(s['values']['job_id'])][:len(seen)]
            assert s['message'] == [k for k in seen if k != 'replaced'][-1]
    notes = [statuses(m)[0] for m in collector.messages(NOTIFICATIONS)]
    assert [(n['name'], n['level'], n['message']) for n in notes] == [
        ('roby: notification RiDemo', OK, 'say: hello from the V2 client')] * 2
    assert notes[0]['values'] == {'source': 'RiDemo', 'level': 'INFO',
                                  'message': 'say: hello from the V2 client'}
    (exc,) = [statuses(m)[0] for m in collector.messages(EXCEPTIONS)]
    assert exc['name'] == 'roby: Roby::MissionFailedError' and exc['level'] == ERROR
    assert exc['values']['kind'] == 'fatal'
    assert json.loads(exc['values']['job_ids']) == [3]
    assert exc['values']['failed_task_model'] == 'RiDemo::Tasks::FailsImmediately'
    assert set(exc['values']) == {'kind', 'exception_class', 'message', 'failed_task_id',
                                  'failed_task_model', 'involved_task_ids', 'job_ids'}


def test_planning_failed_and_its_exceptions_in_the_invalid_session(collector):
    expected = recorded_states('invalid')
    assert list(expected) == [6]
    with Replay('invalid', calls=[0, 5]) as server:
        node = start_node(server.port)
        try:
            found = finalized(collector, [6], states=expected)
            assert collector.wait_for(2, topic=EXCEPTIONS, timeout=10)
        finally:
            stop(node)
    job = found[6]
    assert json.loads(job['values']['states']) == expected[6]
    assert (job['level'], job['values']['action'], job['values']['result']) == \
        (ERROR, 'say', 'planning_failed')
    assert json.loads(job['values']['arguments']) == {}
    excs = [statuses(m)[0] for m in collector.messages(EXCEPTIONS)]
    assert [(e['name'], e['level'], e['values']['kind']) for e in excs] == [
        ('roby: Roby::CodeError', OK, 'handled'),
        ('roby: Roby::PlanningFailedError', ERROR, 'fatal')]
    assert excs[0]['message'] == ('Roby::CodeError: user code raised an exception '
                                  'Roby::Actions::Task<id:162> finished')
    assert 'message: the text to send as notification (required)' in \
        excs[0]['values']['message']
    assert [json.loads(e['values']['job_ids']) for e in excs] == [[6], [6]]


def test_a_late_subscriber_gets_the_jobs_at_once(ros):
    with Replay('normal', calls=[0, 1]) as server:
        node = start_node(server.port)
        first = subscriber('interface_first')
        try:
            finalized(first, [1, 2, 3, 4], states=recorded_states('normal'))
            late = subscriber('interface_late')
            try:
                assert late.wait_for(1, topic=JOBS, timeout=15)
                assert jobs(late) == jobs(first)
            finally:
                late.close()
        finally:
            first.close()
            stop(node)


def test_commands_are_off_unless_turned_on(collector):
    with Replay('normal', calls=[0, 1]) as server:
        node = start_node(server.port)
        try:
            status = node_state(collector, 'connected', server.port)
            names = dict(collector.node.get_service_names_and_types())
            assert '/roby_interface/start_job' not in names
            assert '/roby_interface/kill_job' not in names
            assert status['values']['commands'] == 'off'
        finally:
            stop(node)


def test_start_and_kill_jobs_from_a_ros_client(collector):
    # the recorded start_job('succeeds', duration: 0.5) and kill_job(4), byte for byte
    with Replay('normal', calls=[0, 1, 6, 14]) as server:
        node = start_node(server.port, 'commands:=true')
        try:
            node_state(collector, 'connected', server.port)
            (started,) = job_call(collector.node, '/roby_interface/start_job',
                                  action='succeeds', duration=0.5)
            assert (started.successful, started.reason) == (True, '1')
            (killed,) = job_call(collector.node, '/roby_interface/kill_job', job_id=4)
            assert (killed.successful, killed.reason) == (True, '')
            found = finalized(collector, [1, 4])
        finally:
            code, err = stop(node)
        assert server.errors == []
    assert code == 0, err
    assert found[1]['values']['result'] == 'success'
    assert 'started job 1: succeeds' in err and 'killed job 4' in err


def test_bad_commands_are_one_line_answers(collector):
    with Replay('normal', calls=[0, 1]) as server:   # none of these reaches Roby
        node = start_node(server.port, 'commands:=true')
        try:
            node_state(collector, 'connected', server.port)
            start = '/roby_interface/start_job'
            (r,) = job_call(collector.node, start, action='no_such_action')
            assert not r.successful
            assert r.reason == ("Roby has no action 'no_such_action' (it has succeeds, "
                                'fails, runs_forever, say)')
            (r,) = job_call(collector.node, start, duration=0.5)
            assert (r.successful, r.reason) == (
                False, "give the action's name as the string parameter 'action'")
            (r,) = job_call(collector.node, '/roby_interface/kill_job', job_id='4')
            assert not r.successful and "integer parameter 'job_id'" in r.reason
        finally:
            code, err = stop(node)
        assert server.errors == []
    assert code == 0 and 'Traceback' not in err


def test_no_roby_is_a_warning_and_retries(collector):
    from robytools import free_port
    port = free_port()
    node = start_node(port)
    try:
        diag = node_state(collector, 'disconnected', port)
        assert diag['level'] == WARN
        assert 'is Roby running with its V2 interface' in diag['message']
        assert node.poll() is None   # still trying
    finally:
        code, err = stop(node)
    assert code == 0
    assert err.count('disconnected:') == 1, err   # said once, not at every retry


def test_roby_quitting_is_told_and_the_node_connects_again(collector):
    # Roby closes the connection once the session is sent (it quit), then comes back
    with Replay('normal', calls=[0, 1], at_end='close', connections=2) as server:
        node = start_node(server.port)
        try:
            def states():
                return [s['values'] for m in collector.messages('/diagnostics')
                        for s in statuses(m) if s['name'] == 'roby_log_bridge: interface']
            again = collector.wait_until(
                lambda: [v for v in states() if v['connections'] == '2'], 30)
            assert again, states()

            # the jobs of the Roby connected to: what the first connection saw is not kept
            # (the same job ids again would otherwise go through their states twice)
            def seen():
                return {j: json.loads(s['values']['states'])
                        for j, s in jobs(collector).items()}
            expected = recorded_states('normal')
            assert collector.wait_until(lambda: seen() == expected, 15), seen()
        finally:
            code, err = stop(node)
        assert server.errors == []
    assert code == 0
    assert 'disconnected: ' in err and 'Roby closed the connection' in err, err
    assert err.count('connected: 4 actions, 0 jobs running') == 2, err


def test_a_bad_topic_prefix_is_a_usage_error():
    node = node_main('interface', '-p', 'topic_prefix:=/no spaces')
    _, err = node.communicate(timeout=60)
    assert node.returncode == 2
    assert err.strip().splitlines() == [
        "InterfaceNode: error: topic prefix '/no spaces' gives the topic name "
        "'/no spaces/jobs', which " + err.split(', which ', 1)[1].strip()]
