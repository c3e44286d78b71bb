# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled decoder against the pure-Python one: same objects, same refusals."""

import dataclasses
import gc
import json
import os
import pathlib
import random
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from types import SimpleNamespace

import pytest

from conftest import corpus_log, DATA, ORACLE, OTHER_SCENARIOS, SCENARIOS
from memtools import growth_over_rounds
from roby_log_bridge.droby import REGISTRY, v5
from roby_log_bridge.errors import DecodeError
from roby_log_bridge.ruby_marshal import (
    ClassRegistry, compiled, decoder, default_implementation, IMPLEMENTATIONS, make_loads)
from roby_log_bridge.ruby_marshal.types import RubyUserDefined
from test_marshal_oracle import (
    assert_all_equal, chunks, generic_of_typed, ruby_canonical, variant_corpus, variant_spec,
    with_absent_fields)

ROOT = pathlib.Path(__file__).resolve().parent.parent


def structure(value, seen=None):
    """Everything about a decoded value: types, fields, and which objects are shared."""
    seen = {} if seen is None else seen
    if value is None or type(value) in (bool, int, float):
        return (type(value).__name__, repr(value))
    if isinstance(value, (str, bytes)):
        return (type(value).__name__, bytes(value) if isinstance(value, bytes) else str(value),
                getattr(value, 'encoding', None))
    if id(value) in seen:
        return ('shared', seen[id(value)])
    seen[id(value)] = len(seen)
    name = type(value).__name__
    if isinstance(value, list):
        return (name, [structure(v, seen) for v in value])
    if isinstance(value, dict):
        items = [(structure(k, seen), structure(v, seen)) for k, v in value.items()]
        return (name, items, structure(getattr(value, 'default', None), seen))
    if dataclasses.is_dataclass(value):
        return (name, [(f.name, structure(getattr(value, f.name), seen))
                       for f in dataclasses.fields(value)])
    return (name, repr(value))


@pytest.fixture(scope='module')
def both():
    return (make_loads(REGISTRY, implementation='c'),
            make_loads(REGISTRY, implementation='python'))


def outcome(loads, data):
    try:
        return structure(loads(data))
    except DecodeError:
        return 'DecodeError'


def test_the_compiled_decoder_is_built_and_the_default():
    assert compiled.AVAILABLE, 'the C extension was not built (pip install needs a compiler)'
    assert default_implementation() == 'c'


@pytest.mark.parametrize('name', SCENARIOS)
def test_same_objects_on_every_corpus_chunk(both, name):
    c, py = both
    for chunk in chunks(DATA / name / f'{name}.log', 11):
        assert structure(c(chunk)) == structure(py(chunk))


@pytest.mark.parametrize('name', OTHER_SCENARIOS)
def test_other_roby_runs_decode_to_typed_objects_the_same(both, name):
    """An older Roby release, Roby's own tests: no dump of a typed class left generic."""
    c, py = both
    for chunk in chunks(corpus_log(name), 11):
        value = py(chunk)
        assert structure(c(chunk)) == structure(value)
        assert generic_of_typed(value) == []


# as a newer Roby or a plugin (an ivar more), an older Roby (one less) would write them
REDUMP = {'add': {v5.TaskDump.RUBY_CLASS: '@plugin_data',
                  v5.TaskEventGeneratorDump.RUBY_CLASS: '@plugin_data'},
          'drop': {v5.EventDump.RUBY_CLASS: '@context',
                   v5.DRobyConstant.RUBY_CLASS: '@constant_renaming',
                   v5.LocalizedErrorDump.RUBY_CLASS: '@formatted_message'}}


@pytest.mark.parametrize('name', SCENARIOS)
def test_real_chunks_with_an_ivar_more_or_less_are_typed_the_same(ruby, tmp_path, both, name):
    """Every chunk of a log, re-dumped by Ruby with such ivars: Ruby's values, typed, in both."""
    spec = tmp_path / 'spec.json'
    spec.write_text(json.dumps(REDUMP))
    log = tmp_path / f'{name}.log'
    subprocess.run([ruby, str(ORACLE / 'redump.rb'), str(corpus_log(name)), str(log), str(spec)],
                   check=True)
    expected = [with_absent_fields(e) for e in ruby_canonical(ruby, log, 11)]
    assert '"@plugin_data"' in json.dumps(expected)
    dumps = chunks(log, 11)
    assert_all_equal(expected, dumps)
    c, py = both
    for chunk in dumps:
        value = py(chunk)
        assert structure(c(chunk)) == structure(value)
        assert generic_of_typed(value) == []


def test_dumps_with_other_ivars_than_todays_are_typed_the_same(ruby, tmp_path, both):
    """A lacking ivar takes Roby's default, others are kept in dump order: in both decoders."""
    c, py = both
    dumps = chunks(variant_corpus(ruby, tmp_path), 0)
    objects = variant_spec()['objects']
    for chunk in dumps:
        assert structure(c(chunk)) == structure(py(chunk))
    for loads in both:
        decoded = [loads(chunk) for chunk in dumps]
        for (name, ivars), obj in zip(objects, decoded):
            cls = type(obj)
            assert cls.RUBY_CLASS == name
            present = [iv for iv in ivars if iv in cls.IVARS]
            assert [iv for iv, _ in obj.extra_ivars] == [iv for iv in ivars if iv not in present]
            assert all(getattr(obj, f) is None for f, iv in zip(cls.FIELDS, cls.IVARS)
                       if iv.startswith('@') and iv not in ivars
                       and iv != '@constant_renaming')
        everything = decoded[len(objects)]   # all of them in one dump, linking names
        assert structure(everything) == structure(decoded[:len(objects)])
        lacking = [k for k, (name, ivars) in enumerate(objects)
                   if name == v5.DRobyConstant.RUBY_CLASS and '@constant_renaming' not in ivars]
        assert [decoded[k].constant_renaming for k in lacking] == [[]]
        # a list of its own: Roby's reader would append to it
        again = loads(dumps[lacking[0]])
        assert again.constant_renaming is not decoded[lacking[0]].constant_renaming
        assert all(o.extra_ivars == () for o in decoded[:len(objects):5])
        arguments = decoded[len(objects) + 1:]
        assert [type(a) for a in arguments] == [v5.ActionArgument] * 5
        assert [a.example for a in arguments] == ['value 4', None, 'value 4', 0, None]
        assert [a.extra_members for a in arguments] == [(), (), (('unit', [5, 'sym']),), (), ()]


def test_the_compiled_decoder_fills_the_slots_of_todays_dumps(monkeypatch):
    """The fast path: a dump with today's ivars is built without running ``__init__``."""
    loads = make_loads(REGISTRY, implementation='c')

    def refuse(self, *args, **kwargs):
        raise AssertionError(f'{type(self).__name__}.__init__ called')
    for cls in v5.OBJECT_CLASSES:
        assert compiled.slot_fields(cls) == cls.FIELDS + ('extra_ivars',)
        monkeypatch.setattr(cls, '__init__', refuse)
    found = []

    def collect(value):
        if type(value) in v5.OBJECT_CLASSES:
            found.append(value)
            for name in value.FIELDS:
                collect(getattr(value, name))
        elif type(value) in (list, dict):
            for item in (value.values() if type(value) is dict else value):
                collect(item)
    for chunk in chunks(corpus_log('actions'), 11):
        collect(loads(chunk))
    assert len({type(o) for o in found}) > 10
    assert all(o.extra_ivars == () for o in found)


def test_state_payloads_of_any_shape_decode_the_same(ruby, tmp_path, both):
    """Roby's StateSpace payload gives its fields; any other shape the raw payload: no error."""
    corpus = tmp_path / 'states.bin'
    subprocess.run([ruby, str(ORACLE / 'state_payloads.rb'), str(corpus)], check=True)
    dumps = chunks(corpus, 0)
    assert len(dumps) == 12
    c, py = both
    for chunk in dumps:
        assert structure(c(chunk)) == structure(py(chunk))
    for loads in both:
        good, *bad, nested = [loads(chunk) for chunk in dumps]
        assert type(good) is v5.StateSpace and list(good.fields) == ['pose', 'count']
        assert good.fields['pose'].fields == {'x': 1.5, 'y': 'two'}
        assert good.aliases == {'a': 'pose'}
        assert [type(b) for b in bad] == [RubyUserDefined] * 10
        assert all(b.class_name == 'Roby::StateSpace' and b.payload in d
                   for b, d in zip(bad, dumps[1:]))
        assert type(nested) is v5.StateSpace and nested.fields['count'] == 3
        assert type(nested.fields['pose']) is RubyUserDefined
        assert nested.fields['pose'].class_name == 'Roby::StateField'
    first = tmp_path / 'good.bin'
    first.write_bytes(len(dumps[0]).to_bytes(4, 'little') + dumps[0])
    assert_all_equal(ruby_canonical(ruby, first, 0), dumps[:1])


def test_same_objects_on_the_stress_corpus(ruby, tmp_path, both):
    c, py = both
    corpus = tmp_path / 'stress.bin'
    subprocess.run([ruby, str(ORACLE / 'stress.rb'), str(corpus), '1500', '7'], check=True)
    for chunk in chunks(corpus, 0):
        assert structure(c(chunk)) == structure(py(chunk))


def test_corrupted_chunks_give_the_same_outcome(both):
    """Random byte damage: both decode the same objects, or both refuse with DecodeError."""
    c, py = both
    sources = [ch for name in SCENARIOS for ch in chunks(DATA / name / f'{name}.log', 11)]
    rng = random.Random(14122026)
    refused = 0
    for _ in range(3000):
        data = bytearray(rng.choice(sources))
        for _ in range(rng.randint(1, 3)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        got = outcome(c, bytes(data))
        assert got == outcome(py, bytes(data))
        refused += got == 'DecodeError'
    assert refused > 300


@pytest.mark.slow
def test_every_truncation_is_a_decode_error(both):
    """Each names a byte of what it was given, past the header: where the value cut began."""
    c, py = both
    chunk = chunks(DATA / 'failure' / 'failure.log', 11)[1]
    for end in range(len(chunk)):
        for loads in (c, py):
            with pytest.raises(DecodeError) as refused:
                loads(chunk[:end])
            assert (2 if end >= 2 else 0) <= refused.value.offset <= end


def test_nesting_without_depth_is_bounded(both):
    """Ivars of Symbols in key position do not count as depth: the C stack is still capped."""
    nested = b'\x04\x08o' + b'I:\x06a\x06' * 100_000 + b'0'
    for loads in both:
        with pytest.raises(DecodeError):
            loads(nested)
    with pytest.raises(DecodeError, match='nesting'):
        both[0](b'\x04\x08' + b'[\x06' * 1_000_000 + b'0')


def test_the_environment_can_force_the_pure_decoder(monkeypatch):
    monkeypatch.setenv('ROBY_LOG_BRIDGE_DECODER', 'python')
    assert default_implementation() == 'python'
    monkeypatch.setenv('ROBY_LOG_BRIDGE_DECODER', 'fortran')
    with pytest.raises(ValueError, match='ROBY_LOG_BRIDGE_DECODER'):
        default_implementation()


def test_without_a_compiler_the_package_installs_and_decodes(tmp_path):
    """CC=false: the extension is skipped, and the pure-Python decoder does the work."""
    env = dict(os.environ, CC='false', LDSHARED='false')
    built = subprocess.run([sys.executable, 'setup.py', 'build', '--build-base',
                            str(tmp_path / 'build'), '--build-lib', str(tmp_path / 'lib')],
                           env=env, check=True, capture_output=True, text=True, cwd=ROOT)
    assert 'building extension "roby_log_bridge.ruby_marshal._cdecoder" failed' in built.stderr
    assert (tmp_path / 'lib' / 'roby_log_bridge' / 'ruby_marshal' / 'decoder.py').exists()
    assert not list((tmp_path / 'lib').rglob('_cdecoder*.so'))
    env = dict(os.environ, PYTHONPATH=str(tmp_path / 'lib'))
    env.pop('ROBY_LOG_BRIDGE_DECODER', None)
    script = ('import roby_log_bridge.ruby_marshal as m, roby_log_bridge.cli as cli;'
              'print(m.default_implementation()); cli.main(["info", "--json", %r])'
              % str(DATA / 'basic' / 'basic.log'))
    out = subprocess.run([sys.executable, '-c', script], env=env, cwd=tmp_path,
                         capture_output=True, text=True, check=True).stdout
    assert out.startswith('python\n')
    assert '"cycles"' in out
    # the whole mapping without any compiled part prints what the compiled build prints
    log = str(DATA / 'failure' / 'failure.log')
    script = ('import roby_log_bridge.mapping.encoding as e, roby_log_bridge.cli as cli;'
              'assert not e.AVAILABLE; cli.main(["echo", %r])' % log)
    pure = subprocess.run([sys.executable, '-c', script], env=env, cwd=tmp_path,
                          capture_output=True, text=True, check=True).stdout
    built = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'echo', log],
                           capture_output=True, text=True, check=True).stdout
    assert pure == built and len(pure.splitlines()) > 50


def test_no_memory_is_leaked_by_decoding_or_refusing():
    """Reference leaks in C show as memory that grows with each round of the same work."""
    sources = [ch for name in SCENARIOS for ch in chunks(DATA / name / f'{name}.log', 11)]
    rng = random.Random(7)
    damaged = []
    for _ in range(400):
        data = bytearray(rng.choice(sources))
        data[rng.randrange(len(data))] = rng.randrange(256)
        damaged.append(bytes(data))

    def work():
        loads = make_loads(REGISTRY, implementation='c')
        for data in sources + damaged:
            try:
                loads(data)
            except DecodeError:
                pass
    growth = growth_over_rounds(work)
    assert growth < 64 * 1024, f'{growth} bytes more after 8 rounds'


@pytest.mark.parametrize('slots', [True, False])
def test_a_positional_class_of_many_ivars_is_typed_in_both(slots):
    """More ivars than the C decoder gathers on its stack: still the typed object."""
    names = [f'f{i}' for i in range(40)]
    cls = dataclasses.make_dataclass('Big', names, eq=False, slots=slots)
    ivars = tuple('@' + n for n in names)
    registry = ClassRegistry(positional={'Big': (ivars, cls)})
    data = b'\x04\x08o:\x08Big' + bytes([40 + 5]) + b''.join(
        b':' + bytes([len(iv) + 5]) + iv.encode() + b'i' + bytes([i + 5])
        for i, iv in enumerate(ivars))
    for implementation in ('c', 'python'):
        obj = make_loads(registry, implementation=implementation)(data)
        assert type(obj) is cls
        assert [getattr(obj, n) for n in names] == list(range(40))


@pytest.mark.parametrize('names_past_one_byte', [False, True])
def test_positional_objects_named_by_links_in_any_order(names_past_one_byte):
    """Later objects of a class link its name and ivar names: checked, whatever the order."""
    cls = dataclasses.make_dataclass('P', ['a', 'b'], eq=False, slots=True)
    registry = ClassRegistry(positional={'P': (('@a', '@b'), cls)})

    def long(i):   # a count or index, as Ruby writes it
        return b'\x00' if i == 0 else bytes([i + 5]) if i < 123 else b'\x01' + bytes([i])

    def obj(name, *keys):
        return b'o' + name + long(len(keys)) + b''.join(
            key + b'i' + long(i + 1) for i, key in enumerate(keys))

    filler = b'[' + long(130) + b''.join(b':' + long(4) + b's%03d' % i for i in range(130))
    first = obj(b':\x06P', b':\x07@a', b':\x07@b')
    p = 130 if names_past_one_byte else 0   # the index of :P, then :@a and :@b
    a, b = b';' + long(p + 1), b';' + long(p + 2)
    later = [(a, b), (b, a), (a, b), (a, a), (a,), (a, b)]
    data = b'\x04\x08[' + long(2 + len(later)) + (
        filler + first if names_past_one_byte else first + filler) + b''.join(
        obj(b';' + long(p), *keys) for keys in later)
    for implementation in ('c', 'python'):
        decoded = make_loads(registry, implementation=implementation)(data)
        objects = [v for v in decoded if type(v) is not list]
        assert [type(o).__name__ for o in objects] == ['P'] * 4 + ['RubyObject'] * 2 + ['P']
        typed = [(o.a, o.b) for o in objects if type(o) is cls]
        assert typed == [(1, 2), (1, 2), (2, 1), (1, 2), (1, 2)]
        assert [o.ivars for o in objects[4:6]] == [{'@a': 2}, {'@a': 1}]


def test_a_set_keeps_the_elements_python_would_merge(both):
    """Set[0, false, 1, 1.0]: four elements in Ruby, two keys of a Python dict."""
    data = b'\x04\x08o:\x08Set\x06:\x0a@hash}\x09i\x00TFTi\x06Tf\x061TF'
    for loads in both:
        elements = loads(data)
        assert type(elements).__name__ == 'RubySet'
        assert [(type(v), v) for v in elements] == [(int, 0), (bool, False), (int, 1),
                                                    (float, 1.0)]
        plain = loads(b'\x04\x08o:\x08Set\x06:\x0a@hash}\x07i\x07TFTF')
        assert [(type(v), v) for v in plain] == [(int, 2), (bool, False)]


def test_ranges_and_sets_are_typed_by_their_ivars_in_any_order(both):
    """Ruby's order, a later object linking its names, another order: typed; other ivars: not."""
    ranges = (b'\x04\x08[\x09o:\x0aRange\x08:\x09exclF:\x0abegini\x06:\x08endi\x07'
              b'o;\x00\x08;\x06T;\x07i\x08;\x08i\x09'   # the same class and ivars, linked
              b'o;\x00\x08;\x07i\x0a;\x08i\x0b;\x06T'   # begin, end, excl
              b'o;\x00\x09;\x06T;\x07i\x06;\x08i\x07:\x07@xi\x00')  # one ivar more
    sets = (b'\x04\x08[\x09o:\x08Set\x06:\x0a@hash}\x06i\x06TF'
            b'o;\x00\x06;\x06}\x06i\x07TF'             # linked names
            b'o;\x00\x06;\x06[\x06i\x06'                 # @hash not a Hash
            b'o;\x00\x07;\x06}\x00F:\x07@xT')             # one ivar more
    for loads in both:
        typed = [(r.begin, r.end, r.exclude_end) if type(r).__name__ == 'RubyRange' else r.ivars
                 for r in loads(ranges)]
        assert typed == [(1, 2, False), (3, 4, True), (5, 6, True),
                         {'excl': True, 'begin': 1, 'end': 2, '@x': 0}]
        decoded = loads(sets)
        assert [type(s).__name__ for s in decoded] == ['RubySet'] * 2 + ['RubyObject'] * 2
        assert decoded[:2] == [[1], [2]]
        assert decoded[2].ivars == {'@hash': [1]}
        assert list(decoded[3].ivars) == ['@hash', '@x']


def test_decoding_leaves_the_collector_alone_in_any_thread():
    """Embedding: a decode from a thread neither pauses the collector nor turns it back on."""
    chunk = max(chunks(DATA / 'actions' / 'actions.log', 11), key=len)
    seen = []

    def recording(make):
        return lambda *values: seen.append(gc.isenabled()) or make(*values)

    registry = dataclasses.replace(REGISTRY, positional={
        name: (order, recording(make)) for name, (order, make) in REGISTRY.positional.items()})
    runs = []
    callback = lambda phase, info: runs.append(phase)  # noqa: E731
    threshold = gc.get_threshold()
    for implementation in IMPLEMENTATIONS:
        loads = make_loads(registry, implementation=implementation)

        def decode():
            loads(chunk)
            with pytest.raises(DecodeError):
                loads(chunk[:-1])

        for enabled in (True, False):
            seen.clear()
            runs.clear()
            gc.collect()
            gc.callbacks.append(callback)
            (gc.enable if enabled else gc.disable)()
            try:
                with ThreadPoolExecutor(1) as pool:
                    pool.submit(decode).result()
                assert gc.isenabled() is enabled and gc.get_threshold() == threshold
            finally:
                gc.enable()
                gc.callbacks.remove(callback)
            assert len(seen) > 1000 and set(seen) == {enabled}, implementation
            assert (runs != []) is enabled, implementation   # it collected mid-chunk


def test_decoding_leaves_no_garbage_cycles(both):
    """Nothing for the collector to free after a decode, nested Marshal dumps included."""
    chunk = chunks(DATA / 'actions' / 'actions.log', 11)[3]
    assert b'Roby::StateSpace' in chunk
    for loads in both:
        gc.collect()
        gc.disable()
        try:
            for _ in range(3):
                loads(chunk)
            with pytest.raises(DecodeError):
                loads(chunk[:len(chunk) // 2])
            assert gc.collect() == 0
        finally:
            gc.enable()


def test_every_helper_of_the_compiled_decoder_is_given_and_fetched_at_init():
    """The C list of helper names is compiled.py's; one missing fails the init by its name."""
    source = (ROOT / 'roby_log_bridge' / 'ruby_marshal' / '_cdecoder.c').read_text()
    listed = re.findall(r'^    X\(H_\w+, "(\w+)"\)', source, re.MULTILINE)
    assert sorted(listed) == sorted(vars(compiled._HELPERS))
    for name in listed:
        helpers = SimpleNamespace(**{k: v for k, v in vars(compiled._HELPERS).items()
                                     if k != name})
        with pytest.raises(AttributeError, match=name):
            compiled._CDecoder(REGISTRY, helpers, 200, {}, {})


def test_bignums_of_every_length_equal_ruby(ruby, both):
    """Up to 8 bytes the compiled decoder builds them itself, longer ones through int."""
    script = ('STDOUT.write Marshal.dump('
              '(1..40).flat_map { |k| x = (1 << (8 * k - 1)) + k; [x, -x] })')
    data = subprocess.run([ruby, '-e', script], capture_output=True, check=True).stdout
    expected = [v for k in range(1, 41) for v in ((1 << (8 * k - 1)) + k, -(1 << (8 * k - 1)) - k)]
    for loads in both:
        assert loads(data) == expected


def test_a_helper_refusing_the_data_is_the_same_decode_error(both):
    """A Time payload of 7 bytes: make_time's ValueError, as a DecodeError at the same byte."""
    refusals = []
    for loads in both:
        with pytest.raises(DecodeError) as refused:
            loads(b'\x04\x08u:\tTime\x0c1234567')
        refusals.append((str(refused.value), refused.value.offset))
    assert refusals[0] == refusals[1]
    assert 'invalid Marshal data: Time payload of 7 bytes, expected 8' in refusals[0][0]


@pytest.mark.parametrize('trick', [f.name for f in dataclasses.fields(decoder.Tricks)])
def test_each_speed_trick_off_gives_the_same_objects(both, trick):
    """bench/decode.py --tricks times the pure decoder without each: only its speed may change."""
    tricks = decoder.Tricks(**{trick: False})
    cache = {}
    for name in ('actions', 'failure'):
        for chunk in chunks(DATA / name / f'{name}.log', 11):
            assert structure(decoder.loads(chunk, REGISTRY, symbol_cache=cache, tricks=tricks)) \
                == structure(both[1](chunk))
