# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Our Marshal decoder against Ruby's own Marshal.load (the oracle)."""

import json
import struct
import subprocess

import pytest

from conftest import DATA, ORACLE, SCENARIOS
from roby_log_bridge.canonical import to_canonical
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.ruby_marshal import decoder, IMPLEMENTATIONS, make_loads
from strict import first_difference


def chunks(path, offset):
    """Every size-prefixed chunk of a file from offset on."""
    data = path.read_bytes()
    pos = offset
    out = []
    while pos < len(data):
        (size,) = struct.unpack_from('<I', data, pos)
        out.append(data[pos + 4:pos + 4 + size])
        pos += 4 + size
    return out


def ruby_canonical(ruby, path, offset, classes=None):
    cmd = [ruby, str(ORACLE / 'canonical.rb'), str(path), str(offset)]
    if classes:
        cmd.append(str(classes))
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return [json.loads(line) for line in out.stdout.splitlines()]


def ours(chunk, loads):
    return json.loads(json.dumps(to_canonical(loads(chunk))))


def assert_all_equal(expected, chunk_list):
    """Both decoders, the compiled one and the pure-Python one, must give Ruby's values."""
    assert len(expected) == len(chunk_list)
    for implementation in IMPLEMENTATIONS:
        loads = make_loads(REGISTRY, implementation=implementation)
        diffs = [(i, first_difference(e, ours(c, loads)))
                 for i, (e, c) in enumerate(zip(expected, chunk_list))]
        diffs = [d for d in diffs if d[1]]
        assert not diffs, f'{implementation}: {len(diffs)} chunks differ, first: {diffs[0]}'


@pytest.mark.parametrize('name', SCENARIOS)
def test_every_corpus_chunk_equals_ruby(ruby, name):
    log = DATA / name / f'{name}.log'
    # offset 11: the options header chunk is compared too
    assert_all_equal(ruby_canonical(ruby, log, 11), chunks(log, 11))


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_generated_stress_corpus_equals_ruby(ruby, tmp_path, seed):
    corpus = tmp_path / f'stress-{seed}.bin'
    subprocess.run([ruby, str(ORACLE / 'stress.rb'), str(corpus), '1500', str(seed)],
                   check=True)
    expected = ruby_canonical(ruby, corpus, 0, ORACLE / 'stress_classes.rb')
    assert_all_equal(expected, chunks(corpus, 0))


def test_dumps_past_the_list_limit_decode_the_same(ruby, tmp_path, monkeypatch):
    """The pure decoder reads large dumps from their bytes, not a list of them: same values."""
    monkeypatch.setattr(decoder, 'LIST_INDEXED_MAX', 0)
    corpus = tmp_path / 'stress.bin'
    subprocess.run([ruby, str(ORACLE / 'stress.rb'), str(corpus), '500', '4'], check=True)
    log = DATA / 'failure' / 'failure.log'
    loads = make_loads(REGISTRY, implementation='python')
    for path, offset, classes in ((corpus, 0, ORACLE / 'stress_classes.rb'), (log, 11, None)):
        expected = ruby_canonical(ruby, path, offset, classes)
        assert [ours(c, loads) for c in chunks(path, offset)] == expected


def test_stress_corpus_covers_every_type(ruby, tmp_path):
    """The generated corpus must really contain each Marshal type it claims to."""
    corpus = tmp_path / 'stress.bin'
    subprocess.run([ruby, str(ORACLE / 'stress.rb'), str(corpus), '1500', '1'], check=True)
    loads = make_loads(REGISTRY, implementation='python')
    text = json.dumps([ours(c, loads) for c in chunks(corpus, 0)])
    for tag in ('"_sym"', '"_str"', '"_bytes_hex"', '"_hash"', '"default"', '"_set"',
                '"_time"', '"subsec"', '"_range"', '"_rational"', '"_regexp"',
                '"_module"', '"_object"', '"_struct"', '"_usermarshal"', '"_extended"',
                '"_user_class"', '"_float": "nan"', '"_float": "-0.0"'):
        assert tag in text, tag
