# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The mapper held to its contract, msg_defs/topics.json, on every log of every corpus.

Each String payload validates against its JSON schema; the KeyValue keys of
the DiagnosticArray topics are those the contract declares; each message goes
to the topic whose ``sources`` name it (the log topic takes the rest, and
what could not be applied); the contract's version is the one implemented.
"""

import json
import pathlib

import jsonschema
import pytest

from conftest import corpus_log, OTHER_SCENARIOS, SCENARIOS
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Contract, Mapper
from roby_log_bridge.mapping.contract import check_version, CONTRACT_VERSION
from roby_log_bridge.plan.model import OLD_NAMES

MSG_DEFS = pathlib.Path(__file__).resolve().parents[1] / 'msg_defs'
SPEC = Contract.spec()
TOPICS = {t['name']: t for t in SPEC['topics']}
SCHEMAS = {name: jsonschema.Draft202012Validator(
    json.loads((MSG_DEFS / t['payload_schema']).read_text()))
    for name, t in TOPICS.items() if 'payload_schema' in t}


def declared_keys(topic):
    """Return (keys, key prefixes) of a topic's declared values: the word before any note."""
    words = [v.split(' ', 1)[0] for v in TOPICS[topic]['status']['values']]
    return ({w for w in words if not w.endswith('<name>')},
            {w[:-len('<name>')] for w in words if w.endswith('<name>')})


def sources(topic):
    return set(TOPICS[topic]['sources'])


def mapped_cycles(name):
    """Yield (cycle, its OutMessages as echo prints them) for every cycle of a log."""
    mapper = Mapper()
    for cycle in LogReader(corpus_log(name)).cycles():
        yield cycle, [json.loads(json.dumps(m.to_json())) for m in mapper.map_cycle(cycle)]


def _empty(value):
    """Whether an info value has nothing to flatten: an empty Hash, or a state without fields."""
    return value == {} or getattr(value, 'fields', None) == {}


def test_the_schemas_are_valid_schemas():
    assert set(SCHEMAS) == {'events', 'log'}
    for validator in SCHEMAS.values():
        jsonschema.Draft202012Validator.check_schema(validator.schema)


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_the_corpus_maps_as_the_contract_says(name):
    task_keys, task_prefixes = declared_keys('tasks')
    exception_keys, _ = declared_keys('exceptions')
    # the topics with one message per source message (tasks and plan are per cycle)
    per_message = ('events', 'exceptions', 'cycle')
    dedicated = {s for t in per_message for s in sources(t)}
    seen = set()
    for cycle, outs in mapped_cycles(name):
        by_topic = {}
        for out in outs:
            topic = out['topic'].removeprefix('/roby/')
            seen.add(topic)
            assert out['type'] == TOPICS[topic]['type']
            by_topic.setdefault(topic, []).append(out['msg'])
            if topic in SCHEMAS:
                payload = json.loads(out['msg']['data'])
                errors = [e.message for e in SCHEMAS[topic].iter_errors(payload)]
                assert not errors, f'{name} cycle {cycle.index}: {topic} payload: {errors}'
        names = [OLD_NAMES.get(m.name, str(m.name)) for m in cycle.messages]
        logged = [json.loads(m['data']) for m in by_topic.get('log', [])]
        unresolved = [p['name'] for p in logged if 'warning' in p]
        # the log topic takes what no per-message topic names, and what could not be applied
        assert not {p['name'] for p in logged if 'warning' not in p} & dedicated
        # one message per source message on the per-message topics
        for topic in per_message:
            expected = sum(n in sources(topic) for n in names) \
                - sum(n in sources(topic) for n in unresolved)
            assert len(by_topic.get(topic, [])) == expected, (name, cycle.index, topic)
        # tasks (and the plan view after it) only in a cycle with one of its sources
        if 'tasks' in by_topic:
            assert sources('tasks') & set(names), (name, cycle.index)
        assert ('plan' in by_topic) == ('tasks' in by_topic)
        for msg in by_topic.get('tasks', []) + by_topic.get('plan', []):
            for status in msg['status']:
                keys = [v['key'] for v in status['values']]
                assert task_keys <= set(keys), (name, cycle.index, keys)
                assert all(k in task_keys or k.startswith(tuple(task_prefixes))
                           for k in keys), (name, cycle.index, keys)
        for msg in by_topic.get('exceptions', []):
            for status in msg['status']:
                assert [v['key'] for v in status['values']] == \
                    [v.split(' ', 1)[0] for v in TOPICS['exceptions']['status']['values']]
                assert {v['key'] for v in status['values']} == exception_keys
        for msg in by_topic.get('cycle', []):
            info = cycle.messages[-1].args[0]
            # every info key, flattened with '.' (an empty Hash or state has no leaf)
            keys = {v['key'] for v in msg['status'][0]['values']}
            assert {k.split('.', 1)[0] for k in keys} == \
                {str(k) for k, v in info.items() if not _empty(v)}
    assert seen, f'{name} maps to nothing'


def test_the_contract_version_is_the_one_implemented():
    assert SPEC['version'] == CONTRACT_VERSION
    check_version(SPEC)
    with pytest.raises(ValueError, match='version 2; this mapping implements version 1'):
        check_version(dict(SPEC, version=2))
