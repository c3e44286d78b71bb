# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Every message of every corpus resolved as Roby's PlanRebuilder does.

The per-message summaries of expected.json (edges, unreachable generators,
propagation, merged plans, garbage and finalization, status changes,
scheduler reports, argument updates, exceptions) against what the topics
carry: references, model names and typed values, message for message.
"""

import collections
import json
import subprocess

import pytest

from conftest import ORACLE
from mapped import mapped, ON_TOPICS, payloads
from resolved import same
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.plan.text import ruby_text
from roby_log_bridge.ruby_marshal import IMPLEMENTATIONS, make_loads


def _relation(ref):
    return ref['_model']


def summary(name, args):
    """Return a /roby/log payload's arguments in expected.json's per-message form."""
    if name == 'added_edge':
        return {'parent': args[0], 'child': args[1], 'relation': _relation(args[2][0]),
                'relations': [_relation(r) for r in args[2]], 'info': args[3]}
    if name == 'removed_edge':
        return {'parent': args[0], 'child': args[1], 'relation': _relation(args[2][0]),
                'relations': [_relation(r) for r in args[2]]}
    if name == 'updated_edge_info':
        return {'parent': args[0], 'child': args[1], 'relation': _relation(args[2]),
                'info': args[3]}
    if name == 'generator_unreachable':
        return {'generator': args[0], 'reason': args[1]}
    if name == 'generator_propagate_events':
        return {'forwarding': args[0], 'sources': args[1]['_set'], 'target': args[2]}
    if name == 'garbage_task':
        return {'object': args[1], 'can_finalize': args[2]}
    if name in ('garbage_event', 'finalized_task', 'finalized_event'):
        return {'object': args[1]}
    if name == 'event_status_change':
        return {'event': args[0], 'status': args[1]['_sym']}
    if name == 'merged_plan':
        plan = args[1]
        return {'tasks': [{'_task': t['_task'], 'model': t['model']} for t in plan['tasks']],
                'free_events': plan['free_events'],
                'task_event_count': plan['task_event_count']}
    if name == 'scheduler_report_trigger':
        return {'generator': args[0]}
    if name.startswith('scheduler_report_'):
        return {'message': args[0], 'objects': args[1:]}
    return {}


def without_inspect(value):
    """Return an expected.json value without its Ruby inspect strings (``*_inspect``)."""
    if isinstance(value, dict):
        return {k: without_inspect(v) for k, v in value.items() if not k.endswith('_inspect')}
    if isinstance(value, list):
        return [without_inspect(v) for v in value]
    return value


def expected_summary(message):
    """Return an expected.json message without its place, time and Ruby inspect strings."""
    return without_inspect({k: v for k, v in message.items()
                            if k not in ('cycle', 'msg', 'name', 'time')})


@pytest.fixture
def out(any_scenario):
    return mapped(any_scenario['log'])


def test_every_logged_message_resolves_as_robys(any_scenario, out):
    exp = [m for cycle in any_scenario['expected']['messages'] for m in cycle
           if m['name'] not in ON_TOPICS]
    got = payloads(out, '/roby/log')
    assert [(g['name'], g['cycle']) for g in got] == [(e['name'], e['cycle']) for e in exp]
    for g, e in zip(got, exp):
        sec, usec = e['time']
        assert g['time'] == sec + usec / 1e6
        diff = same(summary(g['name'], g['args']), expected_summary(e))
        assert diff is None, (e['cycle'], e['msg'], e['name'], diff)


def test_event_contexts_are_robys(any_scenario, out):
    got = payloads(out, '/roby/events')
    exp = any_scenario['expected']['generator_fired']
    assert len(got) == len(exp)
    for g, e in zip(got, exp):
        diff = same(g['context'], e['context'])
        assert diff is None, (e['cycle'], e['msg'], diff)


def tasks_per_cycle(out, expected):
    """Return {(cycle, task id): status values} of /roby/tasks, cycles told by their stamp."""
    cycle_of = {}
    for cycle, messages in enumerate(expected['messages']):
        sec, usec = messages[-1]['time']
        cycle_of[sec * 10**9 + usec * 1000] = cycle
    got = {}
    for m in out:
        if m.topic == '/roby/tasks':
            cycle = cycle_of[m.stamp_ns]
            for s in m.msg['status']:
                values = {v['key']: v['value'] for v in s['values']}
                got[cycle, int(values['id'])] = values
    return got


def test_status_changes_on_tasks(any_scenario, out):
    """After each cycle with task_status_change, the task shows its last status."""
    expected = any_scenario['expected']
    got = tasks_per_cycle(out, expected)
    last = {}
    for cycle in expected['messages']:
        for m in cycle:
            if m['name'] == 'task_status_change':
                last[m['cycle'], m['task']] = m
    for (cycle, task), m in last.items():
        values = got[cycle, task]
        assert values['model'] == m['model']
        assert (values['mission'], values['permanent']) == (
            json.dumps(m['status'] == 'mission'), json.dumps(m['status'] == 'permanent'))
    counts = collections.Counter(
        (s['task'], s['status']) if 'task' in s else (s['event']['_free_event'], s['status'])
        for s in expected['status_changes'])
    assert sum(counts.values()) == expected['message_counts'].get('task_status_change', 0) \
        + expected['message_counts'].get('event_status_change', 0)


def test_arguments_updates_on_tasks(any_scenario, out):
    """After each cycle with task_arguments_updated, the task shows the value Roby read."""
    expected = any_scenario['expected']
    got = tasks_per_cycle(out, expected)
    last = {}
    for m in expected['task_arguments_updated']:
        last[m['cycle'], m['task'], m['key']] = m
    for (cycle, task, key), m in last.items():
        values = got[cycle, task]
        assert values['model'] == m['model']
        diff = same(json.loads(values[f'argument.{key}']), m['value'])
        assert diff is None, (cycle, task, key, diff)


def test_one_text_rule_for_strings_of_every_encoding(ruby):
    """Names and messages: the text Ruby itself gives each String (test/oracle/text.rb)."""
    out = subprocess.run([ruby, str(ORACLE / 'text.rb')], capture_output=True, text=True,
                         check=True)
    cases = [line.split(' ', 1) for line in out.stdout.splitlines()]
    assert len(cases) > 15
    for implementation in IMPLEMENTATIONS:
        loads = make_loads(REGISTRY, implementation=implementation)
        for dump, text in cases:
            assert ruby_text(loads(bytes.fromhex(dump))) == json.loads(text), (dump, text)
    assert ruby_text(None) is None and ruby_text(12) is None
