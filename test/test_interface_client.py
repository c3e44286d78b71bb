# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
RobyInterface on Roby's real bytes: the recorded sessions replayed (interface_replay.Replay).

Each test makes the calls Roby's own client made, in its order, and gets
what the real ``roby run`` answered, byte for byte; the replay checks that
each call we send is the recorded one.
"""

import time

import pytest

from interface_replay import Replay
from roby_log_bridge.errors import BadCall, InterfaceClosed, JobFailed
from roby_log_bridge.interface import (
    ExceptionReport, JobProgress, Notification, RobyInterface, Task,
)
from roby_log_bridge.ruby_marshal.types import RubyRegexp

# the job states of the recorded session (README of /work/shared/roby-interface)
RECORDED = {
    1: 'monitored planning_ready planning replaced planning ready started success dropped '
       'finalized finalized',
    3: 'monitored planning_ready planning replaced planning ready started failed dropped '
       'finalized finalized',
    4: 'monitored planning_ready planning replaced planning ready started dropped failed '
       'finalized finalized',
}


def normal_session(roby, seen):
    """Make the calls of session_normal (client_session.rb), checking each answer."""
    assert roby.jobs() == {}
    assert roby.call([], 'log_dir') == '/opt/ri/run2/ri_demo/logs/20261224-1045'
    assert roby.call([], 'log_server_port') == 37441
    assert roby.call([], 'log_event_subscribe', 'generator_fired') == 3180
    assert roby.call([], 'log_event_subscribe', RubyRegexp('^scheduler_report_', 0)) == 3200
    job = roby.start_job('succeeds', duration=0.5)
    assert job == 1
    assert roby.wait_for_job(job, 'started') == 'started'
    jobs = roby.jobs()
    assert list(jobs) == [1] and jobs[1].state == 'started'
    assert jobs[1].action == 'succeeds' and jobs[1].arguments == {'duration': 0.5}
    assert isinstance(jobs[1].placeholder, Task)
    assert jobs[1].placeholder.model == 'RiDemo::Tasks::TimedSuccess'
    assert roby.wait_for_job(job) == 'success'
    roby.call([], 'log_event_unsubscribe', 3180)
    assert roby.call([], 'log_event_unsubscribe', 3200) == {}
    job = roby.start_job('say', message='hello from the V2 client', repeat=2)
    assert job == 2
    assert roby.wait_for_job(job, 'finalized') == 'finalized'
    job = roby.start_job('fails')
    with pytest.raises(JobFailed) as failed:
        roby.wait_for_job(job)
    job = roby.start_job('runs_forever')
    assert roby.wait_for_job(job, 'started') == 'started'
    assert roby.jobs()[4].action == 'runs_forever'
    assert roby.kill_job(job) is True
    killed = roby.wait_for_job(job, 'finalized')
    assert roby.jobs() == {}
    return failed.value, killed


def test_the_normal_session():
    seen = []
    with Replay('normal') as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            roby.on_message(seen.append, [JobProgress, Notification, ExceptionReport])
            assert [a.name for a in roby.actions()] == ['succeeds', 'fails', 'runs_forever',
                                                        'say']
            say = roby.action('say')
            assert [(a.name, a.required, a.default) for a in say.arguments] == \
                [('message', True, None), ('repeat', False, 1)]
            assert say.doc == 'sends a notification with the given message, then succeeds'
            failed, killed = normal_session(roby, seen)
            for job_id, states in RECORDED.items():
                assert ' '.join(roby.job_states(job_id)) == states
        assert server.errors == [] and len(server.received) == len(server.sections)
    # the job's failure carries Roby's exception
    assert failed.job_id == 3 and failed.state == 'failed'
    assert failed.exception.error.class_name == 'Roby::MissionFailedError'
    assert failed.exception.failed_task.model == 'RiDemo::Tasks::FailsImmediately'
    assert failed.exception.kind == 'fatal' and failed.exception.job_ids == [3]
    assert str(failed).startswith(f'127.0.0.1:{server.port}: job 3 (RiDemo::Actions::Demo.'
                                  'fails()) ended failed: Roby::MissionFailedError: mission '
                                  'failed: RiDemo::Tasks::FailsImmediately<id:110> finished')
    assert '\n' not in str(failed)
    assert killed == 'finalized'
    # pushed messages came to the callback in order, as Roby named them
    notes = [m for m in seen if isinstance(m, Notification)]
    assert [(n.source, n.level, n.message) for n in notes] == \
        [('RiDemo', 'INFO', 'say: hello from the V2 client')] * 2
    progress = [(m.kind, m.job_id) for m in seen if isinstance(m, JobProgress)]
    assert progress[0] == ('monitored', 1) and progress[-1] == ('finalized', 4)
    monitored = next(m for m in seen if isinstance(m, JobProgress) and m.kind == 'monitored')
    assert monitored.job_name == 'RiDemo::Actions::Demo.succeeds(duration => 0.5)'
    assert [t.model for t in monitored.extra] == ['RiDemo::Tasks::TimedSuccess',
                                                  'Roby::Actions::Task']


def test_the_invalid_session():
    with Replay('invalid') as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            with pytest.raises(BadCall) as nomethod:
                roby.call([], 'no_such_command', 42)
            with pytest.raises(BadCall) as noaction:
                roby.start_job('no_such_action', duration=1.0)
            job = roby.start_job('say')        # Roby accepts it, and fails it at planning
            assert job == 6
            assert roby.kill_job(12345) is False
            with pytest.raises(JobFailed) as failed:
                roby.wait_for_job(job)
            assert roby.jobs() == {}
            handled = roby.job_exceptions(job)
        assert server.errors == []
    assert nomethod.value.class_name == 'NoMethodError'
    assert str(nomethod.value) == (f'127.0.0.1:{server.port}: no_such_command: Roby raised '
                                   "NoMethodError: undefined method `no_such_command' for "
                                   '#<Roby::Interface::Interface:0x00007f27aa300100>')
    assert noaction.value.class_name == 'Roby::Application::ActionResolutionError'
    assert 'cannot find an action named no_such_action' in str(noaction.value)
    assert failed.value.state == 'planning_failed'
    assert failed.value.exception.error.class_name == 'Roby::PlanningFailedError'
    assert [(e.kind, e.error.class_name) for e in handled] == \
        [('handled', 'Roby::CodeError'), ('fatal', 'Roby::PlanningFailedError')]
    assert 'user code raised an exception Roby::Actions::Task<id:162>' in handled[0].error.message
    assert str(failed.value).count('\n') == 0


def test_messages_iterates_over_what_is_pushed():
    with Replay('normal', calls=[0, 6]) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            progress = roby.messages([JobProgress], timeout=10)
            job = roby.start_job('succeeds', duration=0.5)
            kinds = []
            for message in progress:
                if message.job_id == job:
                    kinds.append(message.kind)
                if kinds[-1:] == ['success']:
                    break
        assert server.errors == []
    assert ' '.join(kinds) == RECORDED[1].split(' success')[0] + ' success'


def test_a_call_with_keywords_is_sent_as_roby_does():
    """``start_job('say', message=..., repeat=2)``: a Symbol-keyed Hash of keywords."""
    with Replay('normal', calls=[0, 10]) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            assert roby.start_job('say', message='hello from the V2 client', repeat=2) == 2
            assert roby.wait_for_job(2) == 'success'
        assert server.errors == []
        assert server.received[1].endswith(
            b'{\x07:\x0cmessageI"\x1dhello from the V2 client\x06;\x06T:\x0brepeati\x07')


def test_roby_quitting_ends_every_wait_in_one_line():
    with Replay('normal', calls=[0, 12], at_end='quit') as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            job = roby.start_job('runs_forever')
            assert roby.wait_for_job(job, 'started') == 'started'
            start = time.monotonic()
            with pytest.raises(InterfaceClosed) as closed:
                roby.wait_for_job(job, 'success', timeout=10)
            assert time.monotonic() - start < 5
            with pytest.raises(InterfaceClosed):
                roby.jobs()
    assert str(closed.value).startswith(f'127.0.0.1:{server.port}')
    assert 'Roby closed the connection (did it quit?)' in str(closed.value)


@pytest.mark.quiet
def test_the_stream_cut_anywhere_reassembles():
    """Roby's bytes one at a time: every frame split at every byte still decodes."""
    with Replay('normal', calls=[0, 6], piece=1) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=20) as roby:
            assert len(roby.actions()) == 4
            job = roby.start_job('succeeds', duration=0.5)
            assert roby.wait_for_job(job, 'finalized', timeout=20) == 'finalized'
            end = time.monotonic() + 10
            while len(roby.job_states(job)) < 11 and time.monotonic() < end:
                time.sleep(0.01)   # the second finalized (the planning task's) comes after
            assert ' '.join(roby.job_states(job)) == RECORDED[1]
        assert server.errors == []


def test_a_failure_waits_for_roby_s_exception():
    """Roby pushes the exception after the job's failed progress: the wait gets it."""
    with Replay('normal', calls=[0, 11], pause=0.3) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            job = roby.start_job('fails')
            with pytest.raises(JobFailed) as failed:
                roby.wait_for_job(job)
    assert failed.value.exception.error.class_name == 'Roby::MissionFailedError'


def test_one_connection_per_object():
    with Replay('normal', calls=[0]) as server:
        roby = RobyInterface('127.0.0.1', server.port, timeout=10).connect()
        with pytest.raises(RuntimeError, match='was connected already'):
            roby.connect()
        roby.close()
        with pytest.raises(InterfaceClosed, match='closed by this client'):
            roby.jobs()


@pytest.mark.parametrize('timeout', [float('nan'), 0, -1, '10', True])
def test_a_timeout_that_is_not_a_positive_number_is_refused_in_one_sentence(timeout):
    with pytest.raises(ValueError, match=r'^127\.0\.0\.1:1: timeout must be a positive number '):
        RobyInterface('127.0.0.1', 1, timeout=timeout)


@pytest.mark.parametrize('timeout', [1e300, float('inf')])
def test_a_huge_or_infinite_timeout_waits_without_overflowing(timeout):
    # 1e300 was an OverflowError from the socket and from the lock's C timeout
    with Replay('normal', calls=[0, 6]) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=timeout) as roby:
            progress = roby.messages([JobProgress], timeout=timeout)
            job = roby.start_job('succeeds', duration=0.5)
            assert roby.wait_for_job(job, 'success', timeout=timeout) == 'success'
            assert any(m.job_id == job for m in progress)
            with pytest.raises(ValueError, match='timeout must be a positive number'):
                roby.wait_for_job(job, 'success', timeout=float('nan'))
        assert server.errors == []
