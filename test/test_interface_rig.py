# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The rig API of the interface (roby_log_bridge.testing): jobs started, waited for, with the bridge.

Roby's side is the recorded session replayed (Roby's real bytes); the
bridge replays the events log that the same ``roby run`` wrote, so the
tasks the interface names are the tasks the bridge publishes.
"""

import pytest

from conftest import DATA
from interface_replay import Replay
from roby_log_bridge.errors import JobFailed
from roby_log_bridge.testing import Job, RobyInterface, RobyRig

LOG = DATA / 'roby-interface' / 'default-events.log'


def test_the_rig_api_on_the_recorded_session(roby_interface):
    with Replay('normal', calls=[0, 6, 11, 12, 14]) as server:
        roby = roby_interface(f'127.0.0.1:{server.port}')
        assert [a.name for a in roby.actions()] == ['succeeds', 'fails', 'runs_forever', 'say']
        job = roby.start_job('succeeds', duration=0.5)
        assert isinstance(job, Job) and job.job_id == 1
        assert job.wait() == 'success'
        failing = roby.start_job('fails')
        with pytest.raises(JobFailed) as failed:
            failing.wait(timeout=10)
        forever = roby.start_job('runs_forever')
        assert forever.wait('started') == 'started'
        assert roby.kill_job(forever) is True
        assert forever.wait('finalized') == 'finalized'
        assert 'dropped' in forever.states()
    assert server.errors == []
    assert failed.value.exception.error.class_name == 'Roby::MissionFailedError'
    assert failed.value.exception.failed_task.model == 'RiDemo::Tasks::FailsImmediately'
    assert [e.error.class_name for e in failing.exceptions()] == ['Roby::MissionFailedError']
    assert [e.kind for e in roby.interface_exceptions()] == ['fatal']
    assert [n.message for n in roby.notifications()] == ['say: hello from the V2 client'] * 2


def test_a_planning_failure_raises_with_roby_s_exception():
    with Replay('invalid', calls=[0, 3, 4]) as server:
        with RobyInterface(f'127.0.0.1:{server.port}') as roby:
            job = roby.start_job('say')
            assert roby.kill_job(12345) is False
            with pytest.raises(JobFailed) as failed:
                job.wait()
    assert failed.value.state == 'planning_failed'
    assert failed.value.exception.error.class_name == 'Roby::PlanningFailedError'


@pytest.mark.ros
def test_one_rig_starts_jobs_and_waits_for_the_bridged_events():
    """A rig with an interface: the job through Roby's interface, its events through ROS."""
    with Replay('normal', calls=[0, 7]) as server:
        with RobyRig(LOG, mode='replay', interface=f'127.0.0.1:{server.port}') as rig:
            jobs = rig.jobs()
            placeholder = jobs[1].placeholder
            assert (jobs[1].action, placeholder.model) == ('succeeds',
                                                           'RiDemo::Tasks::TimedSuccess')
            event = rig.wait_for_event(task='RiDemo::Tasks::TimedSuccess', event='success',
                                       timeout=30)
            status = rig.wait_for_task_state(model='RiDemo::Tasks::TimedSuccess',
                                             state='success', timeout=30)
            # the interface's task is the bridged one: the same droby id
            assert status['id'] == str(placeholder.id)
            assert event['task_id'] == placeholder.id
        assert server.errors == []


def test_a_rig_without_an_interface_says_so():
    rig = RobyRig(LOG, mode='replay')
    with pytest.raises(RuntimeError, match="interface='HOST"):
        rig.start_job('succeeds')
