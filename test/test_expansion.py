# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The expansion bound (ruby_marshal/expansion.py) in both decoders.

The compiled decoder keeps the bound while decoding, the pure one walks the
value after it: both must count alike (the compiled count is the walk's, to
the value) and refuse alike, on every chunk of the corpora and on link bombs
that Ruby dumps (test/oracle/bombs.rb).
"""

import subprocess

import pytest

from conftest import corpus_log, ORACLE, OTHER_SCENARIOS, SCENARIOS
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.errors import DecodeError
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal import DEFAULT_MAX_DEPTH, make_loads
from roby_log_bridge.ruby_marshal.expansion import EXPANSION, walk

EXPANDS = 'the chunk expands to more than'
DEEP = 'the chunk nests deeper than 200 levels once its links are expanded'
# name in bombs.rb: what both decoders say (None: decoded)
BOMBS = {
    'wide_5': None, 'wide_6': EXPANDS, 'wide_10': EXPANDS,
    'wide_hash_5': None, 'wide_hash_6': EXPANDS,
    'chain_150': None, 'chain_250': DEEP,
    'state_wide_5': None, 'state_wide_6': EXPANDS, 'state_chain_250': DEEP,
    'self_array': DEEP, 'self_hash': DEEP, 'self_key': DEEP, 'self_object': DEEP,
    'self_deep': DEEP,
}


@pytest.fixture(scope='module')
def bombs(ruby):
    """Name -> Marshal dump, as Ruby writes it."""
    out = subprocess.run([ruby, str(ORACLE / 'bombs.rb')], capture_output=True, text=True,
                         check=True).stdout
    return {name: bytes.fromhex(dump) for name, dump in map(str.split, out.splitlines())}


def outcome(data, implementation, max_depth=DEFAULT_MAX_DEPTH, expansion=EXPANSION):
    """Return 'decoded' or the DecodeError's message."""
    loads = make_loads(REGISTRY, max_depth, implementation, expansion)
    try:
        loads(data)
    except DecodeError as exc:
        return exc.message
    return 'decoded'


def assert_counted_as_the_walk(data):
    """Check that the compiled decoder takes a value of the walk's size and refuses one less."""
    count, depth = walk(make_loads(REGISTRY, implementation='python')(data), 10**12,
                        DEFAULT_MAX_DEPTH)
    for limit in count, count - 1:
        bound = (limit - EXPANSION[1] * len(data), EXPANSION[1])
        assert outcome(data, 'c', expansion=bound) == (
            'decoded' if limit == count
            else f'{EXPANDS} {limit} values (shared links): refused'), (count, limit)
    assert outcome(data, 'c') == outcome(data, 'python')
    for max_depth in depth, depth - 1:   # a lower bound may also change what nested loads give
        assert outcome(data, 'c', max_depth) == outcome(data, 'python', max_depth), max_depth
    return count, depth


@pytest.mark.parametrize('name', sorted(BOMBS))
def test_both_decoders_refuse_the_same_bombs(bombs, name):
    said = {impl: outcome(bombs[name], impl) for impl in ('c', 'python')}
    assert said['c'] == said['python']
    if BOMBS[name] is None:
        assert said['c'] == 'decoded'
        assert_counted_as_the_walk(bombs[name])
    else:
        assert said['c'].startswith(BOMBS[name])
        # without the bound the compiled decoder takes it: the bound refuses it
        assert outcome(bombs[name], 'c', expansion=None) == 'decoded'


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_the_compiled_count_of_every_real_chunk_is_the_walks(name):
    reader = LogReader(corpus_log(name))
    sizes = [assert_counted_as_the_walk(payload)[0] for _, _, payload in reader.chunks()]
    assert sizes and min(sizes) > 1


def test_a_bomb_inside_a_nested_load_is_counted_with_its_holder(bombs):
    # a StateSpace's fields are nested dumps: their links expand in the chunk's count
    small, large = bombs['state_wide_5'], bombs['state_wide_6']
    count = assert_counted_as_the_walk(small)[0]
    assert count > 10**5 > len(small) * EXPANSION[1]
    assert outcome(large, 'c').startswith(EXPANDS)
