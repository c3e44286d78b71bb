# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Selecting topics selects messages, nothing else.

Each topic's messages must be the same whether it is mapped alone or with
every other topic: the plan model registers the models dumped in a
message's arguments as it applies the message, as Roby's rebuilder does
when it unmarshals it, not when some topic's mapping happens to encode
them (before, the log topic mapped alone named Roby::CommandFailed
'<unknown>' in the failure scenario, its class having been registered by
the exceptions topic).
"""

import gc

import pytest

from conftest import corpus_log, OTHER_SCENARIOS, SCENARIOS
from roby_log_bridge.mapping import select_topics
from roby_log_bridge.droby import v5
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import holds_models
from roby_log_bridge.mapping import Contract, Mapper
from roby_log_bridge.ruby_marshal.expansion import containers


def mapped(log, contract):
    mapper = Mapper(contract)
    return [m.to_json() for cycle in LogReader(log).cycles() for m in mapper.map_cycle(cycle)]


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_each_topic_alone_is_its_share_of_all(name):
    log = corpus_log(name)
    everything = mapped(log, Contract())
    for topic in Contract():
        alone = mapped(log, select_topics(topics=[topic.name]))
        assert alone == [m for m in everything if m['topic'] == topic.name], topic.name


def test_the_failure_log_names_its_exception_classes_on_the_log_topic_alone():
    alone = mapped(corpus_log('failure'), select_topics(topics=['log']))
    texts = [m['msg']['data'] for m in alone]
    assert any('"_exception":"Roby::CommandFailed"' in t for t in texts)
    assert not any('"_exception":"<unknown>"' in t for t in texts)


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_a_chunk_without_model_class_names_holds_no_model(name):
    """The byte test that spares most chunks the search is never wrong (real chunks)."""
    reader = LogReader(corpus_log(name))
    announced = (v5.DRobyModel, v5.DRobyClass, v5.TaskModelDump)
    for cycle, (_, _, payload) in zip(reader.cycles(), LogReader(corpus_log(name)).chunks()):
        if holds_models(payload):
            continue
        level, seen = [[m.args for m in cycle.messages]], set()
        while level:
            level = [v for v in containers(gc.get_referents(*level)) if id(v) not in seen]
            seen.update(map(id, level))
            assert not any(type(v) in announced for v in level)
