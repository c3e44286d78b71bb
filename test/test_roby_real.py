# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Against a real Roby: the shared RiDemo app under ``roby run --interface-versions=2``.

Roby from sources (bench/README.md, "Roby from sources"); skipped, saying
why, where there is none (CI). One ``roby run`` on a free 127.0.0.1 port
serves the module: the client, then the interface node commanded by a real
rclpy client; the job states each sees are the ones Roby's own client saw
in the recordings, and the events log of the run holds the jobs' tasks.
"""

import json
import subprocess
import sys
import time

from mapped import echo
import pytest
from robytools import listening_addresses, roby_missing, RobyApp
from test_interface_node import (
    EXCEPTIONS, job_call, jobs, recorded_states, start_node, statuses, stop, subscriber,
)

from roby_log_bridge.errors import JobFailed
from roby_log_bridge.interface import RobyInterface
from roby_log_bridge.testing import RobyRig

NORMAL, INVALID = recorded_states('normal'), recorded_states('invalid')
# one Roby run for the module, and the last test reads what the node test saw: the whole
# module on one xdist worker, in order (--dist loadgroup)
pytestmark = pytest.mark.xdist_group('roby_real')
# what Roby's own client saw of each action's job in the recordings
EXPECTED = {'succeeds': NORMAL[1], 'say': NORMAL[2], 'fails': NORMAL[3],
            'runs_forever': NORMAL[4], 'say without message': INVALID[6]}


@pytest.fixture(scope='module')
def roby(tmp_path_factory):
    reason = roby_missing()
    if reason:
        pytest.skip(reason)
    app = RobyApp(tmp_path_factory.mktemp('roby'))
    yield app
    app.stop()


@pytest.fixture(scope='module')
def tasks_seen():
    """Give the task id of each job the node ran (and its action): the events log holds them."""
    return {}


def settled(states, expected, timeout=15.0):
    """Wait until ``states()`` is as long as ``expected`` (Roby's last cycles); return it."""
    end = time.monotonic() + timeout
    while len(states()) < len(expected) and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(0.3)   # nothing more comes after it
    return states()


def test_roby_listens_on_loopback_only(roby):
    found = listening_addresses(roby.proc.pid)
    assert ('127.0.0.1', roby.port) in found
    assert {address for address, _ in found} == {'127.0.0.1'}, found


def test_the_client_runs_every_action_as_roby_s_own_client_did(roby, tasks_seen):
    with RobyInterface(roby.host, roby.port, timeout=10) as client:
        actions = {a.name: a for a in client.actions()}
        assert set(actions) == {'succeeds', 'fails', 'runs_forever', 'say'}
        assert [(a.name, a.required) for a in actions['say'].arguments] == \
            [('message', True), ('repeat', False)]

        job = client.start_job('succeeds', duration=0.3)
        assert client.wait_for_job(job, 'success', timeout=20) == 'success'
        assert settled(lambda: client.job_states(job), EXPECTED['succeeds']) == \
            EXPECTED['succeeds']

        job = client.start_job('fails')
        with pytest.raises(JobFailed, match='MissionFailedError') as failed:
            client.wait_for_job(job, timeout=20)
        assert failed.value.state == 'failed'
        assert settled(lambda: client.job_states(job), EXPECTED['fails']) == EXPECTED['fails']

        job = client.start_job('runs_forever')
        assert client.wait_for_job(job, 'started', timeout=20) == 'started'
        assert job in client.jobs()
        assert client.kill_job(job) is True
        assert settled(lambda: client.job_states(job), EXPECTED['runs_forever']) == \
            EXPECTED['runs_forever']
        assert client.kill_job(job) is False   # gone

        job = client.start_job('say')   # Roby takes it, and fails it at planning
        with pytest.raises(JobFailed, match=r'ended planning_failed: Roby::(CodeError|'
                                            r'PlanningFailedError)') as failed:
            client.wait_for_job(job, timeout=20)
        assert failed.value.state == 'planning_failed'
        assert settled(lambda: client.job_states(job), EXPECTED['say without message']) == \
            EXPECTED['say without message']
        assert client.jobs() == {}   # every job finalized


def cli(roby, *args, timeout=60):
    """Run ``roby-log-bridge interface --host HOST:PORT ARGS``; return the finished process."""
    return subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'interface', '--host',
                           f'{roby.host}:{roby.port}', *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def up_to(states, last):
    """Return the states up to the first ``last``."""
    return states[:states.index(last) + 1]


def test_the_cli_runs_every_action_as_roby_s_own_client_did(roby):
    out = cli(roby, 'actions', '--json')
    assert out.returncode == 0, out.stderr
    assert [a['name'] for a in json.loads(out.stdout)] == \
        ['succeeds', 'fails', 'runs_forever', 'say']
    # every job progress, as `watch` prints it, while the other commands run
    watch = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'interface', '--host',
                              f'{roby.host}:{roby.port}', 'watch', '--json'],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             stdin=subprocess.DEVNULL)
    try:
        time.sleep(1.0)   # connected and handshaken
        out = cli(roby, 'start', 'succeeds', 'duration=0.3', '--wait', '--json')
        assert out.returncode == 0, out.stderr
        done = json.loads(out.stdout)
        assert (done['state'], done['states']) == \
            ('success', up_to(EXPECTED['succeeds'], 'success'))

        out = cli(roby, 'start', 'fails', '--wait')
        assert out.returncode == 1
        assert out.stdout.split() == [out.stdout.split()[0], 'failed']
        assert 'MissionFailedError' in out.stderr and len(out.stderr.splitlines()) == 1
        failed = int(out.stdout.split()[0])

        out = cli(roby, 'start', 'runs_forever')
        assert out.returncode == 0, out.stderr
        forever = int(out.stdout)
        end = time.monotonic() + 20
        while time.monotonic() < end:
            jobs = cli(roby, 'jobs', '--json')
            assert jobs.returncode == 0, jobs.stderr
            rows = {r['job_id']: r for r in json.loads(jobs.stdout)}
            if rows.get(forever, {}).get('state') == 'started':
                break
            time.sleep(0.2)
        assert rows[forever]['action'] == 'runs_forever'
        out = cli(roby, 'kill', str(forever))
        assert out.returncode == 0, out.stderr
        time.sleep(1.0)
        out = cli(roby, 'kill', str(forever))
        assert out.returncode == 1 and f'Roby has no job {forever}' in out.stderr

        out = cli(roby, 'start', 'say', '--wait', '--json')
        assert out.returncode == 1
        planning = json.loads(out.stdout)
        assert (planning['state'], planning['states']) == \
            ('planning_failed', up_to(EXPECTED['say without message'], 'planning_failed'))
        assert 'required argument message not given' in out.stderr
        time.sleep(1.0)   # the last cycles' progress
    finally:
        watch.send_signal(2)
        printed, err = watch.communicate(timeout=30)
    seen = {}
    for line in printed.splitlines():
        row = json.loads(line)
        if row['type'] == 'job_progress':
            seen.setdefault(row['job_id'], []).append(row['kind'])
    assert seen[done['job_id']] == EXPECTED['succeeds']
    assert seen[failed] == EXPECTED['fails']
    assert seen[forever] == EXPECTED['runs_forever']
    assert seen[planning['job_id']] == EXPECTED['say without message']
    out = cli(roby, 'jobs', '--json')
    assert (out.returncode, json.loads(out.stdout)) == (0, [])


def test_the_node_commands_and_publishes_every_action(roby, ros, tasks_seen):
    collector = subscriber('real_roby')
    node = start_node(roby.port, 'commands:=true')
    try:
        assert collector.wait_for(1, topic='/roby/jobs', timeout=30)

        def run(expected, action, **arguments):
            (r,) = job_call(collector.node, '/roby_interface/start_job', action=action,
                            **arguments)
            assert r.successful, r.reason
            job = int(r.reason)

            def states():
                status = jobs(collector).get(job)
                return json.loads(status['values']['states']) if status else []
            if action == 'runs_forever':
                assert collector.wait_until(lambda: 'started' in states(), 20), states()
                (k,) = job_call(collector.node, '/roby_interface/kill_job', job_id=job)
                assert k.successful, k.reason
            assert settled(states, expected, timeout=20) == expected
            status = jobs(collector)[job]
            tasks_seen[status['values']['task_id']] = action
            return status

        done = run(EXPECTED['succeeds'], 'succeeds', duration=0.3)
        assert (done['level'], done['values']['result']) == (0, 'success')
        assert json.loads(done['values']['arguments']) == {'duration': 0.3}
        failed = run(EXPECTED['fails'], 'fails')
        assert (failed['level'], failed['values']['result']) == (2, 'failed')
        killed = run(EXPECTED['runs_forever'], 'runs_forever')
        assert killed['values']['result'] == 'failed'
        said = run(EXPECTED['say'], 'say', message='hello from ROS', repeat=2)
        assert said['values']['result'] == 'success'
        planning = run(EXPECTED['say without message'], 'say')
        assert (planning['level'], planning['values']['result']) == (2, 'planning_failed')
        notes = collector.wait_until(
            lambda: [s for m in collector.messages('/roby/notifications')
                     for s in statuses(m)] or None, 10)
        assert [n['message'] for n in notes] == ['say: hello from ROS'] * 2
        classes = [statuses(m)[0]['values']['exception_class']
                   for m in collector.messages(EXCEPTIONS)]
        assert 'Roby::MissionFailedError' in classes and 'Roby::PlanningFailedError' in classes
    finally:
        code, err = stop(node)
        collector.close()
    assert code == 0 and 'Traceback' not in err, err
    assert 'lacks its required argument(s) message' in err


def test_one_rig_starts_jobs_and_waits_for_their_bridged_events(roby, ros, roby_interface):
    assert [a.name for a in roby_interface(f'{roby.host}:{roby.port}').actions()] == \
        ['succeeds', 'fails', 'runs_forever', 'say']
    # the rig tails the run's log directory and drives Roby through its interface
    with RobyRig(roby.dir / 'logs' / 'current', interface=f'{roby.host}:{roby.port}') as rig:
        job = rig.start_job('succeeds', duration=1.0)
        assert job.wait('started', timeout=20) == 'started'
        task_id = rig.jobs()[job.job_id].placeholder.id
        assert job.wait(timeout=20) == 'success'
        # the job's task, by the id the interface gave, succeeded in the bridged log
        event = rig.wait_for_event(event='success', timeout=20,
                                   where=lambda e: e['task_id'] == task_id)
        assert event['task'] == 'RiDemo::Tasks::TimedSuccess'
        assert rig.wait_for_task_state(task_id=task_id, state='success', timeout=20)

        job = rig.start_job('fails')
        with pytest.raises(JobFailed, match='MissionFailedError'):
            job.wait(timeout=20)
        assert rig.wait_for_exception(exception_class='Roby::MissionFailedError',
                                      mode='fatal', timeout=20)

        job = rig.start_job('runs_forever')
        assert job.wait('started', timeout=20) == 'started'
        assert rig.kill_job(job) is True
        assert settled(job.states, EXPECTED['runs_forever']) == EXPECTED['runs_forever']

        job = rig.start_job('say')
        with pytest.raises(JobFailed) as failed:
            job.wait(timeout=20)
        assert failed.value.state == 'planning_failed'
        assert settled(job.states, EXPECTED['say without message']) == \
            EXPECTED['say without message']
        assert rig.jobs() == {}


def test_the_events_log_of_the_run_holds_the_jobs_tasks(roby, tasks_seen):
    if not tasks_seen:
        pytest.skip('the node test did not run')
    assert roby.stop() is not None
    statuses_seen = {}
    for out in echo(roby.events_log()):
        if out['topic'] == '/roby/tasks':
            for s in out['msg']['status']:
                values = {v['key']: v['value'] for v in s['values']}
                statuses_seen.setdefault(values['id'], set()).add(values['model'])
    assert len(tasks_seen) == 5
    models = {'succeeds': 'TimedSuccess', 'fails': 'FailsImmediately',
              'runs_forever': 'RunsForever', 'say': 'Say'}
    for task_id, action in tasks_seen.items():
        # the job's task (its placeholder when planning failed), by the same id
        assert statuses_seen.get(task_id) == {f'RiDemo::Tasks::{models[action]}'}, \
            (task_id, action, statuses_seen.get(task_id))
