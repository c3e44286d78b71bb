# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The interface node's job view (core, no rclpy) on Roby's recorded messages."""

import dataclasses
import json

from interface_replay import frame_payload, Replay, sections

from roby_log_bridge.interface import (
    ExceptionReport, JobProgress, Notification, RobyInterface,
)
from roby_log_bridge.interface.protocol import pushed, REGISTRY
from roby_log_bridge.interface.job_view import (
    ERROR, exception_status, JobView, KEPT_FINALIZED, notification_status, OK, WARN,
)
from roby_log_bridge.mapping import Contract
from roby_log_bridge.mapping.contract import interface_topics
from roby_log_bridge.ruby_marshal import make_loads

LOADS = make_loads(REGISTRY)


def recorded_progress(session):
    """Return the JobProgress messages of a recorded session, typed as the client has them."""
    out = []
    for section in sections(session):
        for frame in section.frames:
            tag, payload = LOADS(frame_payload(frame))
            if str(tag) == 'job_progress':
                out.append(pushed('job_progress', payload))
    return out


def test_jobs_running_before_the_node_came_are_seeded_from_roby_s_jobs():
    # the recorded jobs call made while `succeeds` ran (call 7): its reply, as Roby sent it
    with Replay('normal', calls=[0, 7]) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as client:
            running = client.jobs()
    view = JobView()
    view.seed(running)
    (status,) = view.statuses()
    assert (status.name, status.level, status.message) == ('roby: job 1', OK, 'started')
    assert status.values == {
        'job_id': '1', 'action': 'succeeds', 'state': 'started', 'result': '',
        'arguments': '{"duration": 0.5}', 'task_id': '44', 'job_name': '',
        'states': '["started"]'}


def test_levels_follow_the_states_roby_named():
    view = JobView()
    for progress in recorded_progress('normal') + recorded_progress('invalid'):
        view.update(progress)
    levels = {s.values['action']: (s.level, s.values['result']) for s in view.statuses()}
    assert levels == {'succeeds': (OK, 'success'), 'say': (ERROR, 'planning_failed'),
                      'fails': (ERROR, 'failed'), 'runs_forever': (ERROR, 'failed')}
    # dropped before any result (a kill's first word) warns, until Roby names the failure
    killed = [p for p in recorded_progress('normal') if p.job_id == 4]
    upto = [p.kind for p in killed].index('dropped') + 1
    view = JobView()
    for progress in killed[:upto]:
        view.update(progress)
    (status,) = view.statuses()
    assert (status.message, status.level) == ('dropped', WARN)


def test_finalized_jobs_are_kept_up_to_the_bound():
    job1 = [p for p in recorded_progress('normal') if p.job_id == 1]
    view = JobView()
    count = KEPT_FINALIZED + 5
    for job_id in range(1, count + 1):   # the recorded job again and again, renumbered
        for progress in job1:
            view.update(dataclasses.replace(progress, job_id=job_id))
    kept = [int(s.values['job_id']) for s in view.statuses()]
    assert kept == list(range(6, count + 1))
    assert all(json.loads(s.values['states']) == [p.kind for p in job1]
               for s in view.statuses())


def declared(key):
    """Return the value keys topics.json declares for an interface topic (first words)."""
    topic = next(t for t in Contract.spec()['interface_topics'] if t['name'] == key)
    return [v.split(' ', 1)[0] for v in topic['status']['values']]


def test_the_statuses_have_the_values_the_contract_declares():
    view = JobView()
    reports, notes = [], []
    for session in ('normal', 'invalid'):
        for section in sections(session):
            for frame in section.frames:
                tag, payload = LOADS(frame_payload(frame))
                message = pushed(str(tag), payload) if str(tag) != 'reply' else None
                if isinstance(message, JobProgress):
                    view.update(message)
                elif isinstance(message, ExceptionReport):
                    reports.append(exception_status(message))
                elif isinstance(message, Notification):
                    notes.append(notification_status(message))
    assert len(reports) == 3 and len(notes) == 2
    for key, statuses in (('jobs', view.statuses()), ('job_exceptions', reports),
                          ('notifications', notes)):
        assert all(list(s.values) == declared(key) for s in statuses), key
    assert set(interface_topics()) == {'jobs', 'job_exceptions', 'notifications'}
    assert interface_topics('/robot')['jobs'].name == '/robot/jobs'
    assert not set(interface_topics()) & set(Contract().topics)   # log nodes never have them
