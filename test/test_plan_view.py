# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The latched plan view and the numeric state codes, on every real log."""

import json

import pytest

from conftest import corpus_log, DATA, load_scenario, OTHER_SCENARIOS, SCENARIOS
from content import mutate
from mapped import mapped, statuses
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper
from roby_log_bridge.plan.model import droby_id

STATE_CODES = json.loads((DATA.parent.parent / 'msg_defs' / 'topics.json').read_text())[
    'state_codes']


def _plan_views(out):
    """Yield (the tasks messages so far, applied) and each plan message, in order."""
    alive = {}
    for m in out:
        if m.topic == '/roby/tasks':
            for s in m.msg['status']:
                values = {v['key']: v['value'] for v in s['values']}
                alive[values['id']] = (s['name'], values['state'])
                if values['finalized'] == 'true':
                    del alive[values['id']]
        elif m.topic == '/roby/plan':
            yield dict(alive), m


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS, ids=str)
def test_plan_view_is_every_task_alive_with_its_state(name):
    out = mapped(corpus_log(name))
    views = list(_plan_views(out))
    tasks = [m for m in out if m.topic == '/roby/tasks']
    assert len(views) == len(tasks)
    for alive, plan in views:
        got = {}
        for s in plan.msg['status']:
            values = {v['key']: v['value'] for v in s['values']}
            got[values['id']] = (s['name'], values['state'])
            assert s['message'] == values['state']
        assert got == alive
    # and after the last cycle: Roby's own final tasks, less the finalized ones
    exp = json.loads((corpus_log(name).parent / 'expected.json').read_text())
    finalized = {g['object']['_task'] for g in exp['garbage_and_finalization']
                 if g['name'] == 'finalized_task'}
    final = {str(t['id']): t['state'] for t in exp['final_tasks'] if t['id'] not in finalized}
    assert {i: state for i, (_, state) in (views[-1][0] if views else {}).items()} == final
    # each plan view is stamped as the tasks message it follows
    assert [m.stamp_ns for m in tasks] == [p.stamp_ns for _, p in views]


def test_state_code_is_the_documented_number_of_the_state(scenario):
    out = mapped(scenario['log'])
    seen = set()
    for topic in ('/roby/tasks', '/roby/plan'):
        for s in statuses(out, topic):
            keys = list(s['values'])
            # beside state, and the names of the other values unchanged
            assert keys[keys.index('state') + 1] == 'state_code'
            assert int(s['values']['state_code']) == STATE_CODES[s['values']['state']]
            seen.add(s['values']['state'])
    assert seen and seen <= set(STATE_CODES)
    assert sorted(STATE_CODES.values()) == list(range(len(STATE_CODES)))


def test_the_plan_view_is_latched_in_the_contract():
    from roby_log_bridge.mapping import Contract
    plan = Contract()['plan']
    assert plan.name == '/roby/plan' and plan.type == 'diagnostic_msgs/msg/DiagnosticArray'
    assert plan.qos == {'reliability': 'reliable', 'durability': 'transient_local',
                        'history': 'keep_last', 'depth': 1}


def test_a_garbage_task_not_finalized_stays_in_the_plan_as_garbage(ruby, tmp_path):
    """
    A task Roby's GC took but could not finalize yet stays in the plan, garbage.

    Roby's ExecutablePlan#garbage_task leaves a task that cannot be finalized
    in the plan, marked garbage, until it can be: made here by renaming every
    finalized_task of a real log. Each garbage task shows it in the cycle of
    its garbage_task, and in every plan view after it.
    """
    log = mutate(ruby, 'actions', tmp_path / 'kept.log', 'rename_all', 'finalized_task',
                 'no_such_message')
    mapper = Mapper()
    garbage = set()
    for cycle in LogReader(log).cycles():
        now = {str(droby_id(m.args[1])) for m in cycle.messages if m.name == 'garbage_task'}
        out = mapper.map_cycle(cycle)
        shown = {s['values']['id']: s['values'] for s in statuses(out, '/roby/tasks')}
        assert {(i, shown[i]['garbage'], shown[i]['finalized']) for i in now} == \
            {(i, 'true', 'false') for i in now}
        garbage |= now
        for s in statuses(out, '/roby/plan'):
            assert (s['values']['garbage'] == 'true') == (s['values']['id'] in garbage)
    assert len(garbage) == load_scenario('actions')['expected']['message_counts']['garbage_task']
