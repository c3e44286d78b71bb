# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The plan model itself against Roby's PlanRebuilder (expected.json), every corpus log."""

import dataclasses

import pytest

from conftest import DATA
from roby_log_bridge.droby import v5
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.plan import PlanModel, Task


def rebuilt(log):
    """Return the plan model after the whole log, and every Task it ever held (by id)."""
    plan = PlanModel()
    seen = {}
    for cycle in LogReader(log).cycles():
        plan.begin_cycle(cycle.index)
        for msg in cycle.messages:
            plan.apply(msg)
            seen.update((i, o) for i, o in plan.objects.items() if type(o) is Task)
        plan.end_cycle()
    return plan, seen


def test_every_task_ends_as_robys(any_scenario):
    plan, seen = rebuilt(any_scenario['log'])
    exp = {t['id']: t for t in any_scenario['expected']['final_tasks']}
    assert sorted(seen) == sorted(exp)
    for ident, t in exp.items():
        task = seen[ident]
        assert (task.model_name, task.state, task.first_cycle) == \
            (t['model'], t['state'], t['first_cycle']), ident
        assert (task.mission, task.permanent, task.mission_ever, task.permanent_ever) == \
            (t['mission'], t['permanent'], t['mission_ever'], t['permanent_ever']), ident


def test_finalized_tasks_leave_the_plan(any_scenario):
    plan, seen = rebuilt(any_scenario['log'])
    finalized = {e['object']['_task'] for e in any_scenario['expected']['garbage_and_finalization']
                 if e['name'] == 'finalized_task' and '_task' in e['object']}
    live = {i for i, o in plan.objects.items() if type(o) is Task}
    assert live == set(seen) - finalized
    assert all(seen[i].finalized for i in finalized)


@pytest.mark.parametrize('pair, problem', [
    (0, '@tasks[0] is a 70-bit Integer, not a 64-bit one while serving merged_plan('),
    (1, '@tasks[1] (a task) is an Integer, not a TaskDumper::DRoby while serving merged_plan('),
], ids=['id', 'dump'])
def test_a_bad_pair_of_a_plan_dump_is_named(pair, problem):
    """A merged plan's @tasks checked pair by pair: the bad one named, its dump not merged."""
    plan = PlanModel()
    for cycle in LogReader(DATA / 'basic' / 'basic.log').cycles():
        for msg in cycle.messages:
            if msg.name == 'merged_plan' and isinstance(msg.args[1], v5.PlanDump) \
                    and msg.args[1].tasks:
                tasks = msg.args[1].tasks
                tasks[pair] = dataclasses.replace(tasks[0], id=2**69) if pair == 0 else 7
                rec = plan.apply(msg)
                assert rec.problem is not None and rec.problem.startswith(problem), rec
                return
            plan.apply(msg)
    pytest.fail('no merged_plan with tasks in the log')
