# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""References written by the compiled encoder itself are the hook's, on every corpus message."""

import pytest

from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import encoding, Mapper, values


def mapped(log):
    mapper = Mapper()
    out = []
    for cycle in LogReader(log).cycles():
        out += mapper.map_cycle(cycle)
        out += mapper.take_warnings()
    return out, mapper.plan.unknown_refs


@pytest.mark.skipif(not encoding.AVAILABLE, reason='the compiled encoder is not built')
def test_compiled_references_are_the_hooks(any_scenario, monkeypatch):
    fast, fast_unknown = mapped(any_scenario['log'])
    # the same mapping with every reference left to the Python hook
    monkeypatch.setattr(values, 'JsonEncoder', lambda refs=None: encoding.JsonEncoder())
    slow, slow_unknown = mapped(any_scenario['log'])
    assert len(fast) == len(slow)
    for a, b in zip(fast, slow):
        assert a == b
    assert fast_unknown == slow_unknown   # unknown ids still counted (by the hook)
