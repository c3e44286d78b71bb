# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled messages_of (compiled.message_builder) against the Python one."""

import pytest

from conftest import corpus_log, OTHER_SCENARIOS, SCENARIOS
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.errors import DecodeError
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import MAX_SEC, Message, messages_of
from roby_log_bridge.ruby_marshal import compiled, make_loads
from roby_log_bridge.ruby_marshal.types import EncodedStr, RubySet, Symbol

BUILD = compiled.message_builder(Message, MAX_SEC)


def built(build, value, last):
    """Return (the Messages or the DecodeError's message, last after it)."""
    try:
        return build(value, last), last
    except DecodeError as exc:
        return exc.message, last


def assert_same(value, last=(0, 0)):
    """Both build the same Messages, or refuse with the same message, and leave last alike."""
    got = built(BUILD, value, list(last))
    assert got == built(messages_of, value, list(last))
    return got


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_every_real_chunk_gives_the_same_messages(name):
    loads = make_loads(REGISTRY)
    last_c, last_py = [0, 0], [0, 0]
    for _, _, payload in LogReader(corpus_log(name)).chunks():
        value = loads(payload)
        messages = BUILD(value, last_c)
        assert messages == messages_of(value, last_py) and last_c == last_py
        assert all(type(m) is Message for m in messages)


@pytest.mark.parametrize('value', [
    {}, (Symbol('a'), 0, 0, []), None, [Symbol('a'), 0, 0], [Symbol('a'), 0, 0, [], 1],
    [1, 0, 0, []], [Symbol('a'), True, 0, []], [Symbol('a'), 0, 1.0, []],
    [Symbol('a'), 0, 0, ()], [Symbol('a'), 5, 6, [], b'b', 0, 0, []],
])
def test_a_chunk_that_is_not_quadruples_is_refused_alike(value):
    said, last = assert_same(value, (5, 6))
    assert isinstance(said, str) and 'not' in said and last == [5, 6]


@pytest.mark.parametrize('sec, usec', [
    (-1, 0), (MAX_SEC + 1, 0), (2**64, 0), (10**400, 0), (-10**400, 5), (0, 10**6), (0, -1),
    (0, 2**63), (5, 10**6 + 1)])
def test_a_time_out_of_range_is_stamped_with_the_one_before_alike(sec, usec):
    value = [Symbol('a'), 7, 8, [1], EncodedStr('b', 'ISO-8859-1'), sec, usec, RubySet([2]),
             'c', sec, usec, []]
    messages, last = assert_same(value, (1, 2))
    assert [(m.sec, m.usec, m.raw_time) for m in messages] == \
        [(7, 8, None), (7, 8, (sec, usec)), (7, 8, (sec, usec))]
    assert last == [7, 8]
    first_out, _ = assert_same(value[4:], (1, 2))
    assert [(m.sec, m.usec) for m in first_out] == [(1, 2), (1, 2)]


def test_the_bounds_of_a_log_time_are_in_range_alike():
    value = [Symbol('a'), MAX_SEC, 999_999, [], Symbol('b'), 0, 0, []]
    messages, last = assert_same(value)
    assert [m.raw_time for m in messages] == [None, None] and last == [0, 0]
    assert messages[0].stamp_ns == MAX_SEC * 10**9 + 999_999_000


def test_a_bad_message_after_good_ones_names_its_index_alike():
    value = [Symbol('a'), 3, 4, [], Symbol('b'), 5, 6, [], Symbol('c'), 7, 8, None]
    said, last = assert_same(value)
    assert said == 'message 2 is not name, sec, usec, args' and last == [5, 6]
