# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Our Marshal decoder against Ruby's own Marshal.load (the oracle)."""

import dataclasses
import json
import struct
import subprocess

import pytest

from conftest import corpus_log, DATA, ORACLE, OTHER_SCENARIOS, SCENARIOS
from roby_log_bridge.droby.canonical import to_canonical
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.droby.v5 import ActionArgument, OBJECT_CLASSES
from roby_log_bridge.ruby_marshal import decoder, IMPLEMENTATIONS, make_loads
from roby_log_bridge.ruby_marshal.types import RubyObject, RubyStruct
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


TYPED = set(REGISTRY.positional) | set(REGISTRY.structs)


def generic_of_typed(value, seen=None):
    """Return the class names of the generic objects (RubyObject, RubyStruct) of typed classes."""
    seen = set() if seen is None else seen
    if id(value) in seen or isinstance(value, (str, bytes, int, float)) or value is None:
        return []
    seen.add(id(value))
    if isinstance(value, dict):
        items = [*value.keys(), *value.values(), getattr(value, 'default', None)]
    elif isinstance(value, list):
        items = value
    elif dataclasses.is_dataclass(value):
        items = [getattr(value, f.name) for f in dataclasses.fields(value)]
    elif isinstance(value, tuple):
        items = value
    else:
        items = []
    found = [str(value.class_name)] if isinstance(value, (RubyObject, RubyStruct)) \
        and value.class_name in TYPED else []
    return found + [name for item in items for name in generic_of_typed(item, seen)]


def assert_all_equal(expected, chunk_list):
    """Both decoders, the compiled one and the pure-Python one, must give Ruby's values."""
    assert len(expected) == len(chunk_list)
    for implementation in IMPLEMENTATIONS:
        loads = make_loads(REGISTRY, implementation=implementation)
        diffs = [(i, first_difference(e, ours(c, loads)))
                 for i, (e, c) in enumerate(zip(expected, chunk_list))]
        diffs = [d for d in diffs if d[1]]
        assert not diffs, f'{implementation}: {len(diffs)} chunks differ, first: {diffs[0]}'


# the value Roby's reader takes for an ivar a dump lacks, when not nil
ROBY_DEFAULTS = {('Roby::DRoby::V5::DRobyConstant', '@constant_renaming'): []}


def with_absent_fields(value):
    """
    Ruby's canonical form with the fields a dump of a typed class lacks.

    Our typed objects have every field of today's Roby: one whose ivar (or
    Struct member) the dump lacks holds the value Roby's reader takes for it.
    """
    if isinstance(value, list):
        return [with_absent_fields(v) for v in value]
    if not isinstance(value, dict):
        return value
    out = {k: with_absent_fields(v) for k, v in value.items()}
    name = value.get('_object')
    if name in REGISTRY.positional:
        for ivar in REGISTRY.positional[name][0]:
            out['ivars'].setdefault(ivar, json.loads(json.dumps(
                ROBY_DEFAULTS.get((name, ivar)))))
    if value.get('_struct') == ActionArgument.RUBY_CLASS:
        for member in ActionArgument.MEMBERS:
            out['members'].setdefault(member, None)
    return out


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_every_corpus_chunk_equals_ruby(ruby, name):
    """Every log, of today's Roby, an older release and Roby's test suite."""
    log = corpus_log(name)
    # offset 11: the options header chunk is compared too
    expected = [with_absent_fields(e) for e in ruby_canonical(ruby, log, 11)]
    assert_all_equal(expected, chunks(log, 11))


def variant_spec():
    """Today's classes with an ivar less, one more, in another order; Structs of 4 and 6."""
    objects = []
    for cls in OBJECT_CLASSES:
        ivars = [iv for iv in cls.IVARS if iv.startswith('@')]   # not an Exception's own
        variants = [ivars, ivars + ['@plugin_data'], ivars[::-1], ivars[:-1] + ['@renamed']]
        if ivars:
            variants.append(ivars[:len(ivars) // 2] + ivars[len(ivars) // 2 + 1:])
        objects += [(cls.RUBY_CLASS, v) for v in variants]
    members = list(ActionArgument.MEMBERS)
    structs = [(ActionArgument.RUBY_CLASS, m) for m in (
        members, members[:4], members + ['unit'], members[::-1], ['name', 'doc'])]
    return {'objects': objects, 'structs': structs}


def variant_corpus(ruby, tmp_path):
    """Ruby-made dumps of Roby's classes with other ivars than today's (oracle/variants.rb)."""
    spec = tmp_path / 'variants.json'
    spec.write_text(json.dumps(variant_spec()))
    corpus = tmp_path / 'variants.bin'
    subprocess.run([ruby, str(ORACLE / 'variants.rb'), str(spec), str(corpus)], check=True)
    return corpus


def test_dumps_with_other_ivars_than_todays_equal_ruby(ruby, tmp_path):
    """Each shows all the ivars Ruby reads, a lacking field as Roby's reader takes it."""
    corpus = variant_corpus(ruby, tmp_path)
    expected = ruby_canonical(ruby, corpus, 0)
    assert len(expected) == len(variant_spec()['objects']) + 1 + 5
    plugin = [e for e in expected if isinstance(e, dict) and '@plugin_data' in e.get('ivars', {})]
    assert len(plugin) == len(OBJECT_CLASSES)
    assert_all_equal([with_absent_fields(e) for e in expected], chunks(corpus, 0))
    for implementation in IMPLEMENTATIONS:
        loads = make_loads(REGISTRY, implementation=implementation)
        assert [generic_of_typed(loads(c)) for c in chunks(corpus, 0)] == [[]] * len(expected)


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
