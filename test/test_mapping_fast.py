# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The mapping's fast paths give what its general path gives, on every corpus message."""

import pytest

from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import encoding, Mapper, mapper as mapper_module
from test_mapping_compiled_refs import mapped


class _General(dict):
    """A route table that sends every message through the plan model's apply."""

    def get(self, key, default=None):
        return None


def test_messages_logged_as_is_are_what_the_general_path_gives(any_scenario, monkeypatch):
    fast, fast_unknown = mapped(any_scenario['log'])
    monkeypatch.setattr(mapper_module, 'routes', lambda plan: _General())
    general, general_unknown = mapped(any_scenario['log'])
    assert len(fast) == len(general)
    for a, b in zip(fast, general):
        assert a == b
    assert fast_unknown == general_unknown


def test_the_as_is_path_is_taken(scenario):
    """Most messages of an application log take it: a Mapper that never does is caught."""
    mapper = Mapper()
    calls = 0

    def counted(msg):
        nonlocal calls
        calls += 1
        return apply(msg)
    apply = mapper.plan.apply
    mapper.plan.apply = counted
    total = 0
    for cycle in LogReader(scenario['log']).cycles():
        mapper.map_cycle(cycle)
        total += len(cycle.messages)
    assert calls < total


@pytest.mark.skipif(not encoding.AVAILABLE, reason='the compiled encoder is not built')
def test_the_compiled_encoder_is_the_python_one(any_scenario, monkeypatch):
    """Every payload written by _cjson (encode_log, encode_with, ...) is the Python walk's."""
    compiled, compiled_unknown = mapped(any_scenario['log'])
    monkeypatch.setattr(encoding, '_CEncoder', None)
    python, python_unknown = mapped(any_scenario['log'])
    assert len(compiled) == len(python)
    for a, b in zip(compiled, python):
        assert a == b
    assert compiled_unknown == python_unknown
