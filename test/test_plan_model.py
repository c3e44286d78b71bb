# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The plan model itself against Roby's PlanRebuilder (expected.json), every corpus log."""

import dataclasses

import pytest

from conftest import corpus_log, DATA, load_scenario
from content import mutate
from roby_log_bridge.droby import v5
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.plan import PlanModel, Task, TaskEvent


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


def _tasks_of(log):
    """Return every Task the plan model ever held, by id (after the whole log)."""
    return rebuilt(log)[1]


@pytest.mark.parametrize('fired, added', [('failed', 'success'), ('success', 'failed')])
def test_a_task_that_emitted_success_and_failed_ends_in_success(ruby, tmp_path, fired, added):
    """
    Roby's Task#current_roby_task_state asks success? before failed?: success wins.

    Each terminal event sets its own flag (Task#update_task_status), so a
    task that emitted both, in either order, before it stopped is a success.
    The log: a real one where the first task to emit ``fired`` emits ``added``
    just before it.
    """
    scenario = 'failure' if fired == 'failed' else 'basic'
    log = mutate(ruby, scenario, tmp_path / 'both.log', 'also_fire', fired, added)
    seen = _tasks_of(log)
    [both] = [t for t in seen.values() if {'success', 'failed', 'stop'} <= t.emitted]
    assert both.state == 'success'
    # every other task ends as in Roby's reading of the original log
    exp = {t['id']: t['state'] for t in load_scenario(scenario)['expected']['final_tasks']}
    assert {i: t.state for i, t in seen.items() if t is not both} == \
        {i: s for i, s in exp.items() if i != both.id}
    assert exp[both.id] == fired


def _mission_of(log, ident):
    """Return (mission in the first cycle that has the task, mission_ever at the end)."""
    plan = PlanModel()
    task = None
    for cycle in LogReader(log).cycles():
        plan.begin_cycle(cycle.index)
        for msg in cycle.messages:
            plan.apply(msg)
        if task is None and isinstance(plan.objects.get(ident), Task):
            task = plan.objects[ident]
            first = task.mission
        plan.end_cycle()
    return first, task.mission_ever


def test_a_merged_plans_mission_tasks_make_a_mission_without_the_tasks_flag(ruby, tmp_path):
    """actions.log's task 64 is a mission by its merged plan only (no task_status_change)."""
    log = mutate(ruby, 'actions', tmp_path / 'list.log', 'mission_by', 'list')
    expected = {t['id']: t for t in load_scenario('actions')['expected']['final_tasks']}
    assert expected[64]['mission_ever'] and not expected[64]['mission']
    assert _mission_of(corpus_log('actions'), 64) == (True, True)
    assert _mission_of(log, 64) == (True, True)


def test_a_tasks_mission_flag_without_the_merged_plans_mission_tasks_is_no_mission(
        ruby, tmp_path):
    """
    Roby's PlanRebuilder: a merged plan's mission_tasks decide, not its tasks' flags.

    PlanDumper::DRoby#proxy loads the tasks (TaskDumper::DRoby#update adds a
    task whose ``flags[:mission]`` is set to the plan's missions), then
    replaces ``plan.mission_tasks`` by the dumped ``@mission_tasks``.
    """
    log = mutate(ruby, 'actions', tmp_path / 'flags.log', 'mission_by', 'flags')
    assert _mission_of(log, 64) == (False, False)


def _first_start(log):
    """Return (index among the log's messages, task id) of the first task's start emission."""
    plan = PlanModel()
    index = 0
    for cycle in LogReader(log).cycles():
        plan.begin_cycle(cycle.index)
        for msg in cycle.messages:
            plan.apply(msg)
            if msg.name == 'generator_fired':
                generator = plan.resolve(msg.args[0].generator)
                if isinstance(generator, TaskEvent) and generator.symbol == 'start':
                    return index, generator.task.id
            index += 1
        plan.end_cycle()
    raise AssertionError('no task started')


def test_a_task_that_stops_without_a_logged_start_ends_as_its_terminal_event(ruby, tmp_path):
    """Roby's Task#update_task_status finishes a task on stop whatever came before."""
    index, ident = _first_start(corpus_log('basic'))
    log = mutate(ruby, 'basic', tmp_path / 'nostart.log', 'rename', index, 'no_such_message')
    expected = {t['id']: t['state'] for t in load_scenario('basic')['expected']['final_tasks']}
    assert expected[ident] in ('success', 'failed')
    seen = _tasks_of(log)
    assert 'start' not in seen[ident].emitted
    assert {i: t.state for i, t in seen.items()} == expected


def test_a_task_dumped_again_is_seen_once(ruby, tmp_path):
    """basic.log with its first cycle (its merged plans) twice: the same tasks, not new ones."""
    log = mutate(ruby, 'basic', tmp_path / 'twice.log', 'duplicate_cycle', 0)
    plan, seen = rebuilt(log)
    assert plan.tasks_seen == len(seen) == len(load_scenario('basic')['expected']['final_tasks'])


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


def test_a_model_that_is_its_own_supermodel_takes_its_own_arguments(ruby, tmp_path):
    """A hostile log's model whose @supermodel is its own id: the walk up the models ends."""
    log = mutate(ruby, 'arguments', tmp_path / 'loop.log', 'self_supermodel')
    _, seen = rebuilt(log)
    looped = [t.model for t in seen.values() if t.model.supermodel is t.model]
    assert looped and any(m.arguments for m in looped)
    assert all(m.all_arguments() == m.arguments for m in looped)
