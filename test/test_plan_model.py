# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The plan model itself against Roby's PlanRebuilder (expected.json), every corpus log."""

from roby_log_bridge.logfile import LogReader
from roby_log_bridge.plan import PlanModel, Task


def rebuilt(log):
    """Return the plan model after the whole log, and every Task it ever held (by id)."""
    plan = PlanModel()
    seen = {}
    for cycle in LogReader(log).cycles():
        plan.begin_cycle(cycle.index, cycle.models)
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
