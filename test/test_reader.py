# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The log reader against the corpus' expected.json, truncation and corruption."""

import collections
import hashlib
import json
import random

import pytest

from roby_log_bridge.droby.v5 import StateSpace
from roby_log_bridge.errors import (
    CorruptChunk, NotARobyLog, RobyLogError, TruncatedLog, UnsupportedVersion,
)
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal.types import (
    RubyObject, RubyStruct, RubyUserDefined, Symbol,
)


def test_cycles_match_expected(scenario):
    exp = scenario['expected']
    reader = LogReader(scenario['log'])
    assert reader.version == exp['format_version']
    assert {str(k): v for k, v in reader.options.items()} == exp['header']
    cycles = list(reader.cycles())
    assert len(cycles) == exp['cycle_count']
    assert [(c.index, c.pos, c.size, len(c.messages)) for c in cycles] == [
        (p['cycle'], p['file_pos'], p['chunk_size'], p['message_count'])
        for p in exp['per_cycle']]
    counts = collections.Counter(str(m.name) for c in cycles for m in c.messages)
    assert counts == exp['message_counts']
    times = [[m.sec, m.usec] for c in cycles for m in c.messages]
    assert times == [m['time'] for cycle in exp['messages'] for m in cycle]


def test_chunks_are_byte_exact(scenario):
    reader = LogReader(scenario['log'])
    digest = hashlib.sha256()
    for _, _, payload in reader.chunks():
        digest.update(payload)
    assert digest.hexdigest() == scenario['expected']['chunks_sha256']


def generic_objects(value, seen=None):
    """Every generic (unknown-class) object reachable from value."""
    seen = set() if seen is None else seen
    if id(value) in seen:
        return []
    seen.add(id(value))
    found = []
    if isinstance(value, (RubyObject, RubyStruct, RubyUserDefined)):
        found.append(value.class_name)
    children = []
    if isinstance(value, dict):
        children = [*value.keys(), *value.values()]
    elif isinstance(value, list):
        children = value
    elif hasattr(type(value), '__slots__') and not isinstance(value, (str, bytes)):
        children = [getattr(value, s, None) for s in type(value).__slots__]
    for child in children:
        found += generic_objects(child, seen)
    return found


def test_every_class_in_the_corpus_is_typed(scenario):
    reader = LogReader(scenario['log'])
    for cycle in reader.cycles():
        assert generic_objects([m.args for m in cycle.messages]) == []


def test_state_space_fields_match_roby(scenario):
    """The nested Marshal of Roby::StateSpace, against Roby's own reading."""
    exp = scenario['expected']['per_cycle']
    for cycle, p in zip(LogReader(scenario['log']).cycles(), exp):
        state = cycle.messages[-1].args[0]['state']
        assert isinstance(state, StateSpace)
        assert p['info']['state']['_class'] == 'Roby::StateSpace'
        assert plain(state) == p['info']['state']


def plain(value):
    """Return the plain JSON form of expected.json's cycle info."""
    if isinstance(value, StateSpace):
        return {'_class': value.ruby_class,
                'members': {str(k): plain(v) for k, v in value.fields.items()}}
    if isinstance(value, Symbol):
        return {'_sym': str(value)}
    if isinstance(value, str):
        return str(value)
    if isinstance(value, list):
        return [plain(v) for v in value]
    return value


@pytest.mark.slow
def test_truncation_at_every_offset(tmp_path):
    """Cut the basic log at every byte: complete cycles, then TruncatedLog."""
    from conftest import DATA
    log = DATA / 'basic' / 'basic.log'
    data = log.read_bytes()
    per_cycle = json.loads((DATA / 'basic' / 'expected.json').read_text())['per_cycle']
    ends = [p['file_pos'] + 4 + p['chunk_size'] for p in per_cycle]
    path = tmp_path / 'cut.log'
    data_pos = per_cycle[0]['file_pos']
    for cut in range(data_pos, len(data)):
        path.write_bytes(data[:cut])
        reader = LogReader(path)
        complete = sum(1 for e in ends if e <= cut)
        got = []
        if cut in ends or cut == data_pos:
            got = [c[0] for c in reader.chunks()]
        else:
            with pytest.raises(TruncatedLog) as info:
                for chunk in reader.chunks():
                    got.append(chunk[0])
            start = data_pos if complete == 0 else ends[complete - 1]
            assert info.value.offset == start
            assert f'at byte {start}' in str(info.value)
        assert got == list(range(complete))
        if cut % 251 == 0:  # full decoding of a sample of the cuts
            decoded = []
            try:
                for c in reader.cycles():
                    decoded.append(c.index)
            except TruncatedLog:
                pass
            assert len(decoded) == complete


def test_truncated_header(tmp_path):
    for data in (b'ROBY', b'ROBYLOG\x05\x00\x00\x00', b'ROBYLOG\x05\x00\x00\x00\x0f\x00'):
        path = tmp_path / 'h.log'
        path.write_bytes(data)
        with pytest.raises(TruncatedLog):
            LogReader(path)


def test_not_a_log_and_versions(tmp_path):
    path = tmp_path / 'x.log'
    path.write_bytes(b'hello world, not a log')
    with pytest.raises(NotARobyLog, match='at byte 0'):
        LogReader(path)
    path.write_bytes(b'ROBYLOG\x04\x00\x00\x00')
    with pytest.raises(UnsupportedVersion, match='upgrade-format'):
        LogReader(path)
    path.write_bytes(b'ROBYLOG\x06\x00\x00\x00')
    with pytest.raises(UnsupportedVersion, match='newer'):
        LogReader(path)


def corrupt_copy(src, dst, offset, byte):
    data = bytearray(src.read_bytes())
    data[offset] = byte
    dst.write_bytes(bytes(data))


def test_corrupt_chunk_names_cycle_and_can_be_skipped(scenario, tmp_path):
    exp = scenario['expected']['per_cycle']
    victim = exp[len(exp) // 2]
    path = tmp_path / 'bad.log'
    # type byte 0xff right after the Marshal header of the victim cycle
    corrupt_copy(scenario['log'], path, victim['file_pos'] + 6, 0xFF)
    reader = LogReader(path)
    got = []
    with pytest.raises(CorruptChunk) as info:
        for c in reader.cycles():
            got.append(c.index)
    assert got == list(range(victim['cycle']))
    assert info.value.cycle == victim['cycle']
    assert f"cycle {victim['cycle']}" in str(info.value)
    skipping = LogReader(path, skip_corrupt=True)
    rest = [c.index for c in skipping.cycles()]
    assert rest == [c for c in range(len(exp)) if c != victim['cycle']]
    assert [e.cycle for e in skipping.errors] == [victim['cycle']]


def test_random_corruption_raises_only_our_errors(tmp_path):
    from conftest import DATA
    src = DATA / 'failure' / 'failure.log'
    data = src.read_bytes()
    rng = random.Random(20261214)
    path = tmp_path / 'fuzz.log'
    outcomes = collections.Counter()
    for _ in range(1000):
        buf = bytearray(data)
        for _ in range(rng.randint(1, 4)):
            buf[rng.randrange(len(buf))] = rng.randrange(256)
        path.write_bytes(bytes(buf))
        try:
            for _ in LogReader(path, skip_corrupt=rng.random() < 0.5).cycles():
                pass
            outcomes['ok'] += 1
        except RobyLogError as exc:
            outcomes[type(exc).__name__] += 1
    # some mutations decode, the others end in one of our errors (any other
    # exception fails the test); each kind is reached
    assert outcomes['ok'] > 0
    assert outcomes['CorruptChunk'] > 0
    assert set(outcomes) - {'ok'} <= {'CorruptChunk', 'TruncatedLog', 'NotARobyLog',
                                      'UnsupportedVersion', 'DecodeError'}
