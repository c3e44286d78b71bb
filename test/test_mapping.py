# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The plan model and topic contract against Roby's own plan rebuilder (expected.json)."""

import collections
import json
import struct

import pytest

from conftest import corpus_log
from mapped import mapped, ON_TOPICS, payloads, statuses
from resolved import readers_own_default, same
from roby_log_bridge.droby.v5 import DRobyID
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import Message
from roby_log_bridge.mapping import Contract, Mapper
from roby_log_bridge.plan import PlanModel, Unknown


@pytest.fixture
def out(any_scenario):
    return mapped(any_scenario['log'])


def test_events_equal_generator_fired(any_scenario, out):
    got = payloads(out, '/roby/events')
    exp = any_scenario['expected']['generator_fired']
    assert len(got) == len(exp)
    for g, e in zip(got, exp):
        if '_task_event' in e:
            assert (g['task_id'], g['task'], g['event']) == (e['task'], e['model'], e['symbol'])
            assert g['generator'] is None
        else:
            assert (g['task_id'], g['task'], g['generator']) == (None, None, e['model'])
        assert g['generator_id'] == e['generator_id']
        assert g['propagation_id'] == e['propagation_id']
        sec, usec = e['emitted_time']
        assert abs(g['emitted'] - (sec + usec / 1e6)) < 1e-6
        sec, usec = e['time']
        assert g['time'] == sec + usec / 1e6
        assert g['cycle'] == e['cycle']


def test_event_stamps_are_log_times(any_scenario, out):
    exp = [m['time'] for cycle in any_scenario['expected']['messages'] for m in cycle
           if m['name'] == 'generator_fired']
    stamps = [m.stamp_ns for m in out if m.topic == '/roby/events']
    assert stamps == [sec * 10**9 + usec * 1000 for sec, usec in exp]


def test_final_task_states(any_scenario, out):
    last = {}
    for s in statuses(out, '/roby/tasks'):
        last[int(s['values']['id'])] = s
        assert s['name'] == f"roby: {s['values']['model']} {s['values']['id']}"
        assert '/' not in s['name']
        assert s['level'] == (2 if s['message'] in ('failed', 'failed_to_start') else 0)
    exp = any_scenario['expected']['final_tasks']
    assert sorted(last) == sorted(t['id'] for t in exp)
    for t in exp:
        s = last[t['id']]['values']
        assert (s['model'], s['state']) == (t['model'], t['state']), t['id']
        assert (s['mission'], s['permanent']) == (
            json.dumps(t['mission']), json.dumps(t['permanent'])), t['id']


def test_state_transitions(any_scenario, out):
    """Each task's transitions, in order (tasks are grouped per cycle on /roby/tasks)."""
    got = collections.defaultdict(list)
    for s in statuses(out, '/roby/tasks'):
        for frm, to, event in json.loads(s['values']['transitions']):
            if to != 'failed_to_start':
                got[int(s['values']['id'])].append((frm, to, event))
    exp = collections.defaultdict(list)
    for t in any_scenario['expected']['task_state_changes']:
        exp[t['task']].append((t['from'], t['to'], t['event']))
    assert got == exp
    failed_to_start = [int(s['values']['id']) for s in statuses(out, '/roby/tasks')
                       if s['message'] == 'failed_to_start']
    assert set(failed_to_start) == {e['task'] for e in any_scenario['expected']['failed_to_start']}


def test_garbage_on_tasks(any_scenario):
    """A task's garbage value: true from the cycle of Roby's garbage_task on (the GC took it)."""
    expected = {}
    for g in any_scenario['expected']['garbage_and_finalization']:
        if g['name'] == 'garbage_task':
            expected.setdefault(g['object']['_task'], g['cycle'])
    got, last = {}, {}
    mapper = Mapper()
    for cycle in LogReader(any_scenario['log']).cycles():
        for s in statuses(mapper.map_cycle(cycle), '/roby/tasks'):
            ident = int(s['values']['id'])
            garbage = json.loads(s['values']['garbage'])
            assert garbage or not last.get(ident), ident   # once garbage, garbage
            if garbage:
                got.setdefault(ident, cycle.index)
            last[ident] = garbage
    assert got == expected
    assert sorted(last) == sorted(t['id'] for t in any_scenario['expected']['final_tasks'])


def test_arguments_on_tasks(any_scenario, out):
    """Each task's last arguments, names and values, as Roby's rebuilt task has them."""
    last = {int(s['values']['id']): s['values'] for s in statuses(out, '/roby/tasks')}
    log = any_scenario['log'].read_bytes()
    for t in any_scenario['expected']['final_tasks']:
        args = {k[len('argument.'):]: json.loads(v) for k, v in last[t['id']].items()
                if k.startswith('argument.')}
        expected = {k['_sym']: v for k, v in t['arguments']['_hash']
                    if not readers_own_default(k['_sym'], v, log)}
        assert sorted(args) == sorted(expected), t['id']
        for name, value in expected.items():
            assert same(args[name], value) is None, (t['id'], name)


def error_class(error):
    """Return the class an exception status shows for an expected.json error ('' for none)."""
    return (error.get('_exception') if isinstance(error, dict) else None) or ''


def error_message(error):
    """Return the message an exception status shows for an expected.json error or reason."""
    if isinstance(error, dict) and '_exception' in error:
        return error['message']
    return '' if error is None else error


def test_exceptions(any_scenario, out):
    """Each exception status, in log order, against its message in expected.json."""
    exp = [m for cycle in any_scenario['expected']['messages'] for m in cycle
           if m['name'] in ('exception_notification', 'generator_emit_failed',
                            'task_failed_to_start')]
    got = statuses(out, '/roby/exceptions')
    assert [s['values']['kind'] for s in got] == [e['name'] for e in exp]
    level = {'fatal': 2, 'nonfatal': 1, 'free_event': 1, 'handled': 0}
    for s, e in zip(got, exp):
        g, where = s['values'], (e['cycle'], e['msg'])
        error = e.get('exception', e.get('error', e.get('reason')))
        assert g['exception_class'] == error_class(error), where
        assert s['name'] == f"roby: {error_class(error) or e['name']}", where
        assert g['message'] == s['message'] == error_message(error), where
        error = error if isinstance(error, dict) else {}
        assert same(json.loads(g['failure_point']), error.get('failure_point')) is None, where
        assert same(json.loads(g['original_exceptions']),
                    error.get('original_exceptions', [])) is None, where
        if e['name'] == 'exception_notification':
            assert (g['mode'], s['level']) == (e['mode'], level[e['mode']]), where
            assert json.loads(g['handled'] or 'null') == e['handled'], where
            assert same(json.loads(g['trace']), e['trace']) is None, where
            assert same(json.loads(g['involved']), e['involved']) is None, where
            tasks = [r for r in e['involved'] if '_task' in r]
            assert json.loads(g['involved_task_ids']) == [r['_task'] for r in tasks], where
            assert json.loads(g['involved_models']) == [r['model'] for r in tasks], where
            continue
        assert s['level'] == 2, where
        if e['name'] == 'task_failed_to_start':
            assert (int(g['task_id']), g['task_model']) == (e['task'], e['model']), where
        else:
            generator = e['generator']
            assert g['task_id'] == str(generator.get('task', '')), where
            assert g['task_model'] == (generator['model'] if 'task' in generator else ''), \
                where


def test_log_carries_every_other_message(any_scenario, out):
    got = collections.Counter(p['name'] for p in payloads(out, '/roby/log'))
    exp = {k: v for k, v in any_scenario['expected']['message_counts'].items()
           if k not in ON_TOPICS}
    assert got == exp


def test_cycle_topic(any_scenario, out):
    got = statuses(out, '/roby/cycle')
    per_cycle = any_scenario['expected']['per_cycle']
    assert len(got) == len(per_cycle)
    for s, p in zip(got, per_cycle):
        v = s['values']
        info = p['info']
        assert int(v['cycle_index']) == info['cycle_index']
        assert float(v['end']) == info['end']
        assert float(v['start']) == info['start'][0] + info['start'][1] / 1e6
        assert int(v['gc.count']) == info['gc']['count']
        assert {k for k in v if not k.startswith(('gc.', 'state.'))} == {
            k for k in info if k not in ('gc', 'state')}


def test_every_message_lands_on_one_topic(any_scenario, out):
    per_topic = collections.Counter(m.topic for m in out)
    exp = any_scenario['expected']['message_counts']
    assert per_topic['/roby/events'] == exp.get('generator_fired', 0)
    assert per_topic['/roby/cycle'] == exp['cycle_end']
    assert per_topic['/roby/exceptions'] == sum(
        exp.get(k, 0) for k in ('exception_notification', 'generator_emit_failed',
                                'task_failed_to_start'))


OLD = {b'task_status_change': b'notify_plan_status_change',
       b'garbage_task': b'garbage', b'garbage_event': b'garbage',
       b'generator_propagate_events': b'generator_propagate_event'}


def old_vocabulary_copy(src, dst):
    """Rewrite the message-name Symbols of every chunk into the 2016 names."""
    data = src.read_bytes()
    reader = LogReader(src)
    out = bytearray(data[:reader.data_pos])
    for _, _, payload in reader.chunks():
        for new, old in OLD.items():
            payload = payload.replace(b':' + bytes([len(new) + 5]) + new,
                                      b':' + bytes([len(old) + 5]) + old)
        out += struct.pack('<I', len(payload)) + payload
    dst.write_bytes(bytes(out))


def test_old_vocabulary_gives_the_same_topics(any_scenario, tmp_path, out):
    old = tmp_path / 'old.log'
    old_vocabulary_copy(any_scenario['log'], old)
    names = {str(m.name) for c in LogReader(old).cycles() for m in c.messages}
    assert not names & {'task_status_change', 'garbage_task', 'garbage_event',
                        'generator_propagate_events'}
    assert [m.to_json() for m in mapped(old)] == [m.to_json() for m in out]


def test_every_reference_of_the_corpus_resolves(any_scenario):
    from roby_log_bridge.mapping import Mapper
    mapper = Mapper()
    for cycle in LogReader(any_scenario['log']).cycles():
        mapper.map_cycle(cycle)
    assert mapper.plan.unknown_refs == 0


def test_unknown_reference_is_a_counted_placeholder():
    plan = PlanModel()
    rec = plan.apply(Message('task_status_change', 1, 0, [DRobyID(999, 0), 'mission']))
    assert plan.unknown_refs == 1
    placeholder = plan.resolve(DRobyID(999, 0))
    assert isinstance(placeholder, Unknown) and placeholder.id == 999
    assert rec.name == 'task_status_change'


def test_prefix_and_topic_selection():
    contract = Contract('/robot1/roby', ['/robot1/roby/events'])
    assert [t.name for t in contract] == ['/robot1/roby/events']
    with pytest.raises(ValueError, match='unknown topics'):
        Contract(None, ['/nope'])


def test_a_cycle_without_cycle_end_still_shows_its_task_changes(ruby, tmp_path):
    """The tasks message of a cycle whose cycle_end is missing: at its last message."""
    from content import mutate
    original = corpus_log('basic')
    first = next(LogReader(original).cycles())
    assert first.messages[-1].name == 'cycle_end'
    log = mutate(ruby, 'basic', tmp_path / 'noend.log', 'rename', len(first.messages) - 1,
                 'no_such_message')
    tasks = [(m.stamp_ns, m.msg) for m in mapped(original) if m.topic == '/roby/tasks']
    got = [(m.stamp_ns, m.msg) for m in mapped(log) if m.topic == '/roby/tasks']
    assert len(tasks) > 1 and got == tasks
