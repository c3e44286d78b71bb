# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The mapping's fast paths give what its general path gives, on every corpus message."""

import pytest

from conftest import corpus_log
from content import mutate
from roby_log_bridge.errors import MessageWarning
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import encoding, Mapper, mapper as mapper_module, values
from test_mapping_compiled_refs import mapped


class _General(dict):
    """A route table that sends every message through the plan model's apply."""

    def get(self, key, default=None):
        return None


def test_messages_logged_as_is_are_what_the_general_path_gives(any_scenario, monkeypatch):
    fast, fast_unknown = mapped(any_scenario['log'])
    monkeypatch.setattr(mapper_module, 'routes', lambda plan: _General())
    monkeypatch.setattr(values.Resolver, 'log_run', lambda self, *args: None)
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


def mapped_loops(log, monkeypatch, compiled_loop):
    """Map a log with the compiled encoder, through the compiled loop or the Python one."""
    with monkeypatch.context() as patch:
        if not compiled_loop:
            patch.setattr(values.Resolver, 'log_run', lambda self, *args: None)
        mapper = Mapper()
        out = []
        for cycle in LogReader(log).cycles():
            out += mapper.map_cycle(cycle)
            out += mapper.take_warnings()
    return out, mapper.plan.unknown_refs, mapper.resolver.encoder.fallbacks


def assert_same_loops(log, monkeypatch):
    """Return the compiled loop's mapping, checked equal to the Python loop's."""
    compiled = mapped_loops(log, monkeypatch, True)
    python = mapped_loops(log, monkeypatch, False)
    assert len(compiled[0]) == len(python[0])
    for a, b in zip(compiled[0], python[0]):
        assert type(a) is type(b)
        if isinstance(a, MessageWarning):   # exceptions: equal by identity only
            assert (str(a), a.cycle, a.index, a.name) == (str(b), b.cycle, b.index, b.name)
        else:
            assert a == b
    assert compiled[1:] == python[1:]
    return compiled


@pytest.mark.skipif(not encoding.AVAILABLE, reason='the compiled encoder is not built')
def test_the_compiled_loop_is_the_python_loop(any_scenario, monkeypatch):
    assert_same_loops(any_scenario['log'], monkeypatch)


def _as_is_indexes(log):
    """
    Return the log-wide index of a message logged as is amid others, and of one with a handler.

    Both have messages logged as is before and after them in their cycle.
    """
    mapper = Mapper()
    kinds = []   # per message: None (general path), False (as is), True (with a handler)
    for cycle in LogReader(log).cycles():
        for msg in cycle.messages:
            route = mapper._routes.get(msg.name, mapper_module._AS_IS)
            kinds.append(None if cycle.models or route is None else route[0] is not None)
    amid = [i for i in range(1, len(kinds) - 1)
            if kinds[i - 1] is not None and kinds[i + 1] is not None]
    return (next(i for i in amid if kinds[i] is False),
            next(i for i in amid if kinds[i] is True))


@pytest.mark.skipif(not encoding.AVAILABLE, reason='the compiled encoder is not built')
def test_the_compiled_loop_on_hostile_messages_logged_as_is(ruby, tmp_path, monkeypatch):
    """Refused values, failing handlers, times out of range amid a run: as the Python loop."""
    plain, quiet = _as_is_indexes(corpus_log('basic'))
    mutations = {
        'huge': ('set_arg', plain, 0, 'huge'),   # refused by _cjson: the Python walk
        'huge_quiet': ('set_arg', quiet, 0, 'huge'),
        'id_array': ('arg_id', plain, 0, 'array'),   # refused, then the walk fails: warned
        'quiet_id_array': ('arg_id', quiet, 1, 'array'),   # the handler fails: warned
        'quiet_hash': ('set_arg', quiet, 1, 'hash'),
        'time': ('time', plain, 2**31, 0),   # raw_time: the general path amid a run
        'timepoint': ('rename', plain, 'timepoint_unknown'),
    }
    fallbacks = warnings = 0
    for name, mutation in mutations.items():
        out, _, fell = assert_same_loops(
            mutate(ruby, 'basic', tmp_path / f'{name}.log', *mutation), monkeypatch)
        fallbacks += fell
        warnings += sum(isinstance(o, MessageWarning) for o in out)
    assert fallbacks >= 3 and warnings >= 3   # every way out of the loop was taken
