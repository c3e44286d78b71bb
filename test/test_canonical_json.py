# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled canonical JSON encoder against the Python walk + json.dumps."""

import math
import subprocess

import pytest

from conftest import corpus_log, DATA, ORACLE, OTHER_SCENARIOS, SCENARIOS
from memtools import growth_over_rounds
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import encoding, Mapper
from roby_log_bridge.mapping.encoding import (
    JsonEncoder, python_json, python_json_in, python_json_with, python_log_json,
)
from roby_log_bridge.ruby_marshal import make_loads
from roby_log_bridge.ruby_marshal.types import DistinctKey, HashWithDefault, RubySet, Symbol
from test_marshal_oracle import chunks


@pytest.fixture(scope='module')
def encoders():
    assert encoding.AVAILABLE, 'the _cjson extension was not built'
    return JsonEncoder()


@pytest.fixture(scope='module')
def encode(encoders):
    return encoders.encode


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_every_message_of_the_corpus(name):
    """
    Arguments of every message, raw and with references resolved through the plan.

    The compiled encoder gives them all: not one goes to the Python walk.
    """
    encoders = JsonEncoder()
    encode, encode_in = encoders.encode, encoders.encode_in
    mapper = Mapper()
    count = 0
    for cycle in LogReader(corpus_log(name)).cycles():
        for msg in cycle.messages:
            for hook in (None, mapper.resolver._hook):
                assert encode(msg.args, hook) == python_json(msg.args, hook)
                count += 1
            head = {'name': msg.name, 'time': msg.time, 'cycle': cycle.index}
            hook = mapper.resolver._hook
            assert encode_in(head, 'args', msg.args, hook) \
                == python_json_in(head, 'args', msg.args, hook)
            assert encoders.encode_with(dict(head, args=None, after=1), 'args', msg.args, hook) \
                == python_json_with(dict(head, args=None, after=1), 'args', msg.args, hook)
            log_head = (msg.name, msg.sec, msg.usec, cycle.index, 3)
            assert encoders.encode_log(*log_head, msg.args, hook) \
                == python_log_json(*log_head, msg.args, hook)
        mapper.map_cycle(cycle)
    assert count > 20
    assert encoders.fallbacks == 0, f'{encoders.fallbacks} values refused by _cjson'
    assert mapper.resolver.encoder.fallbacks == 0


def test_every_type_of_the_stress_corpus(encode, ruby, tmp_path):
    corpus = tmp_path / 'stress.bin'
    subprocess.run([ruby, str(ORACLE / 'stress.rb'), str(corpus), '1500', '3'], check=True)
    loads = make_loads(REGISTRY)
    for chunk in chunks(corpus, 0):
        value = loads(chunk)
        assert encode(value) == python_json(value)


@pytest.mark.parametrize('value', [
    None, True, False, 0, -1, 2**70, -(2**64), 0.1, 1e300, -2.5e-300, 1.0, float('nan'),
    float('inf'), float('-inf'), -0.0, '', 'plain', 'quote " and \\ backslash',
    'controls \b\f\n\r\t \x00 \x01 \x1f \x7f', 'é€𝄞 \u2028', Symbol('sym'), Symbol('é"'),
    [[], [[]], {}], {Symbol('a'): [1, 2.5], 'b': None, 3: {}},
    {DistinctKey(0): 'zero', DistinctKey(False): 'false', DistinctKey([1]): 'list'},
    HashWithDefault({'k': 1}, default=Symbol('d')), [True, 1, 1.0, Symbol('1'), '1'],
    RubySet(), RubySet([1, Symbol('s'), RubySet([{}]), float('nan')]),
])
def test_edge_values(encode, value):
    assert encode(value) == python_json(value)


def test_what_the_compiled_encoder_refuses_goes_to_python():
    encoders = JsonEncoder()
    encode = encoders.encode
    lone = '\ud800 lone surrogate'
    assert encode([lone]) == python_json([lone])
    assert encoders.fallbacks == 1
    assert encoders.encode_in({'a': 1}, 'b', [lone]) == python_json_in({'a': 1}, 'b', [lone])
    assert encoders.fallbacks == 2
    deep = []
    for _ in range(5000):
        deep = [deep]
    for walk in (encode, python_json):   # too deep for both: the same error, no crash
        with pytest.raises(RecursionError):
            walk(deep)
    with pytest.raises(TypeError, match='no canonical form'):
        encode(object())


def test_hook_results_are_plain_json(encode):
    """What the hook returns is already canonical: Symbols in it are plain strings."""
    def hook(value):
        return {'ref': Symbol('x'), 'n': [math.pi, True, None]}
    dump = REGISTRY.positional['Roby::DRoby::V5::DRobyID'][1](7, 1234)
    assert encode([dump], hook) == python_json([dump], hook)
    assert encode([dump], hook) == '[{"ref":"x","n":[3.141592653589793,true,null]}]'


def test_no_memory_is_leaked(encode):
    """Reference leaks in C show as memory that grows with each round of the same work."""
    mapper = Mapper()
    cycles = list(LogReader(DATA / 'failure' / 'failure.log').cycles())
    values = [m.args for c in cycles for m in c.messages]

    def work():
        for value in values:
            encode(value, mapper.resolver._hook)
            encode(value)
        encode(['\ud800'])   # refused by C, done by Python
    growth = growth_over_rounds(work)
    assert growth < 32 * 1024, f'{growth} bytes more after 8 rounds'


@pytest.mark.parametrize('sec, usec', [
    (0, 0), (0, 50), (1, 0), (1, 999999), (9, 100000), (1797214311, 572356), (2**31, 10),
    (2**32 - 1, 999999), (2**32, 1), (2**40, 123456), (10**10, 5), (10**16, 7), (10**17, 0),
])
def test_log_times_are_written_as_repr_writes_them(sec, usec):
    """Where "sec.usec" is that float's repr, and where it is not (another double, exponent)."""
    encoders = JsonEncoder()
    for u in (usec, *range(max(usec - 500, 0), min(usec + 500, 10**6))):
        assert encoders.encode_log('n', sec, u, 1, None, [], None) \
            == python_log_json('n', sec, u, 1, None, [], None)
    assert encoders.fallbacks == 0


@pytest.mark.parametrize('value', [0, 1, -1, 9, 10, -10, 2**63 - 1, -2**63, 2**63, -2**63 - 1,
                                   10**30, -(10**30)])
def test_integers_at_the_limits_of_the_compiled_path(encode, value):
    assert encode([value, {value: value}]) == python_json([value, {value: value}])


def test_encode_with_writes_the_value_in_its_place(encoders):
    head = {'a': 1, 'context': 'placeholder', 'z': [2.5]}
    value = [Symbol('s'), {1: 2}]
    assert encoders.encode_with(head, 'context', value) \
        == python_json_with(head, 'context', value) \
        == '{"a":1,"context":[{"_sym":"s"},{"_hash":[[1,2]]}],"z":[2.5]}'
    with pytest.raises(ValueError):
        encoders.encode_with({'a': 1}, 'context', value)


@pytest.mark.parametrize('head', [{}, {'a': 1}, {'name': Symbol('n'), 'x': [1.5, None]}])
def test_encode_in_adds_the_key_last(encoders, head):
    encode_in = encoders.encode_in
    value = [Symbol('s'), {1: 2}]
    assert encode_in(head, 'args', value) == python_json_in(head, 'args', value)
    with pytest.raises(ValueError):
        encode_in({'args': 1}, 'args', value)
