# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Hostile Marshal data: bounded, and only our own DecodeError."""

import tracemalloc

import pytest

from roby_log_bridge.errors import DecodeError
from roby_log_bridge.ruby_marshal import (
    decoder, DEFAULT_MAX_DEPTH, dumps, IMPLEMENTATIONS, make_loads)
from roby_log_bridge.ruby_marshal.types import Symbol


@pytest.fixture(params=IMPLEMENTATIONS)
def loads(request):
    """Each test runs with the compiled decoder and with the pure-Python one."""
    return make_loads(implementation=request.param)


def test_length_larger_than_data_is_refused_without_allocating(loads):
    # a String claiming 2**31 bytes, and an Array claiming 2**30 elements
    with pytest.raises(DecodeError, match='exceeds'):
        loads(b'\x04\x08"\x04\x00\x00\x00\x80abc')
    with pytest.raises(DecodeError, match='exceeds'):
        loads(b'\x04\x08[\x04\x00\x00\x00\x40i\x06')


def test_deep_nesting_is_refused(loads):
    deep = b'\x04\x08' + b'[\x06' * (DEFAULT_MAX_DEPTH + 5) + b'0'
    with pytest.raises(DecodeError, match='nesting deeper'):
        loads(deep)
    ok = b'\x04\x08' + b'[\x06' * (DEFAULT_MAX_DEPTH - 1) + b'0'
    assert loads(ok) is not None


@pytest.mark.parametrize('data, message', [
    (b'', 'too short'),
    (b'\x05\x080', 'unsupported Marshal version'),
    (b'\x04\x08@\x06', 'undefined object'),
    (b'\x04\x08;\x00', 'undefined symbol'),
    (b'\x04\x08[\x07i\x06', 'unexpected end'),
    (b'\x04\x08X', 'unknown Marshal type'),
    (b'\x04\x08i\x06i\x06', 'bytes left after'),
    (b'\x04\x08f\x081_0', 'invalid float'),
])
def test_malformed_data_raises_decode_error(loads, data, message):
    with pytest.raises(DecodeError, match=message):
        loads(data)


def test_unknown_class_is_generic_and_nothing_runs(loads):
    # an object of a class we do not know: decoded as data, never instantiated
    data = b'\x04\x08o:\x11Kernel::Evil\x06:\x09@cmdI"\x0brm -rf\x06:\x06ET'
    obj = loads(data)
    assert obj.class_name == 'Kernel::Evil'
    assert obj.ivars == {'@cmd': 'rm -rf'}


def test_encoder_round_trip(loads):
    value = {Symbol('a'): [1, -1, 122, 123, -124, 2**40, -(2**70), 1.5, -0.0, None,
                           True, 'é', b'\x00\xff', Symbol('a')], 'k': {Symbol('b'): 0}}
    assert loads(dumps(value)) == value


def test_a_dump_past_the_list_limit_is_not_copied_into_a_list(monkeypatch):
    """Only small dumps are read through a list of their byte values (8 bytes a byte)."""
    size = 1 << 20
    data = b'\x04\x08"' + bytes([3]) + size.to_bytes(3, 'little') + b'x' * size
    loads = make_loads(implementation='python')
    peaks = []
    for limit in (size + 16, size - 1):
        monkeypatch.setattr(decoder, 'LIST_INDEXED_MAX', limit)
        tracemalloc.start()
        assert len(loads(data)) == size
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[0] > 8 * size > 2 * size > peaks[1]
