# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Every frame of both recorded sessions, decoded by us, is what Ruby decoded (decoded_ruby_*.txt).

decode_transcript.rb (in /work/shared/roby-interface/capture) printed each
frame as ``Marshal.load`` gave it, with Roby loaded, in its own "wire" form;
``wire`` below prints our decoded values in that form, so each block is
compared whole. Our calls are checked too: what ``RobyInterface`` would send
is the recorded call's bytes.
"""

import re

import pytest

from interface_replay import records
from roby_log_bridge.interface.framing import ClientFramer
from roby_log_bridge.interface.protocol import PROTOCOL, REGISTRY, VOID
from roby_log_bridge.ruby_marshal import dumps, IMPLEMENTATIONS, make_loads
from roby_log_bridge.ruby_marshal.types import (
    RubyObject, RubyRegexp, RubySet, RubyStruct, RubyTime, Symbol,
)

from conftest import DATA

WIDTH = 100
_SIMPLE_SYMBOL = re.compile(r'[A-Za-z_][A-Za-z0-9_]*[?!=]?')
_ESCAPES = {'"': '\\"', '\\': '\\\\', '\n': '\\n', '\t': '\\t', '\r': '\\r', '\x1b': '\\e',
            '\f': '\\f', '\v': '\\v', '\b': '\\b', '\a': '\\a'}


def ruby_str(text):
    """Return Ruby's String#inspect of a UTF-8 String."""
    out = []
    for i, c in enumerate(text):
        if c in _ESCAPES:
            out.append(_ESCAPES[c])
        elif c == '#' and text[i + 1:i + 2] in ('{', '$', '@'):
            out.append('\\#')
        elif not c.isprintable():
            out.append(f'\\u{ord(c):04X}')
        else:
            out.append(c)
    return '"' + ''.join(out) + '"'


def ruby_float(value):
    text = repr(value)
    if 'e' in text:
        mantissa, exp = text.split('e')
        mantissa = mantissa if '.' in mantissa else mantissa + '.0'
        text = f'{mantissa}e{int(exp):+03d}'
    return text


def ruby_time(t):
    assert isinstance(t, RubyTime)
    import datetime
    moment = datetime.datetime.fromtimestamp(t.sec, datetime.timezone.utc) + \
        datetime.timedelta(seconds=t.utc_offset)
    sign = '+' if t.utc_offset >= 0 else '-'
    off = abs(t.utc_offset)
    return (f'Time({moment:%Y-%m-%d %H:%M:%S}.{t.nsec:09d} '
            f'{sign}{off // 3600:02d}{off % 3600 // 60:02d})')


def typed(obj):
    """Return whether obj is one of our Protocol dataclasses."""
    return type(obj).__module__.endswith('interface.protocol') and obj is not VOID


def pairs(obj):
    """Return (opening, [(key text, value)]) as decode_transcript.rb's wire_pairs."""
    if isinstance(obj, RubySet):
        return 'Set{', [('', v) for v in obj]
    if isinstance(obj, dict):
        return '{', [(f'{line(k)} => ', v) for k, v in obj.items()]
    if isinstance(obj, RubyStruct):
        return f'Struct {obj.class_name}{{', [(f'{k}: ', v) for k, v in obj.members.items()]
    if obj is VOID:
        return f'Object {PROTOCOL}VoidClass{{', []
    if isinstance(obj, RubyObject):
        return f'Object {obj.class_name}{{', [(f'{k}: ', v) for k, v in obj.ivars.items()]
    assert typed(obj), obj
    return (f'Struct {PROTOCOL}{type(obj).__name__}{{',
            [(f'{f}: ', getattr(obj, f)) for f in obj.__dataclass_fields__])


def line(obj):
    """Return decode_transcript.rb's wire_line of a value."""
    if obj is None:
        return 'nil'
    if obj is True or obj is False:
        return str(obj).lower()
    if isinstance(obj, Symbol):
        name = str(obj)
        return f':{name}' if _SIMPLE_SYMBOL.fullmatch(name) else f':{ruby_str(name)}'
    if isinstance(obj, str):
        return ruby_str(obj)
    if isinstance(obj, bytes):   # a binary String (ASCII-8BIT): ASCII only in the sessions
        return ruby_str(obj.decode('ascii'))
    if isinstance(obj, int):
        return str(obj)
    if isinstance(obj, float):
        return ruby_float(obj)
    if isinstance(obj, RubyTime):
        return ruby_time(obj)
    if isinstance(obj, RubyRegexp):
        return f'/{obj.source}/'
    if isinstance(obj, list) and not isinstance(obj, RubySet):
        return '[' + ', '.join(line(v) for v in obj) + ']'
    opening, items = pairs(obj)
    return opening + ', '.join(k + line(v) for k, v in items) + '}'


def walk(obj):
    """Yield obj and every value inside it."""
    yield obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from walk(k)
            yield from walk(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from walk(v)
    elif isinstance(obj, (RubyStruct, RubyObject)) or typed(obj):
        for _, v in pairs(obj)[1]:
            yield from walk(v)


def wire(obj, indent=0):
    """Return decode_transcript.rb's wire form of a value (lines of at most WIDTH)."""
    one = line(obj)
    containers = (list, dict, RubyObject, RubyStruct)
    if len(one) + indent <= WIDTH or not (isinstance(obj, containers) or typed(obj)):
        return one
    pad = ' ' * (indent + 2)
    if isinstance(obj, list) and not isinstance(obj, RubySet):
        return '[\n' + ',\n'.join(pad + wire(v, indent + 2) for v in obj) + \
            '\n' + ' ' * indent + ']'
    opening, items = pairs(obj)
    if not items:
        return one
    return opening + '\n' + ',\n'.join(f'{pad}{k}{wire(v, indent + 2)}' for k, v in items) + \
        '\n' + ' ' * indent + '}'


def frames(session):
    """Return every frame as decode_transcript.rb numbers them: (direction, header, payload)."""
    buffers = {'c2s': b'', 's2c': b''}
    out = []
    for direction, data in records(session):
        buffers[direction] += data
        while True:
            frame = _parse(buffers[direction])
            if frame is None:
                break
            header, payload, used = frame
            buffers[direction] = buffers[direction][used:]
            out.append((direction, header, payload))
    assert buffers == {'c2s': b'', 's2c': b''}
    return out


def _parse(buf):
    """One frame at the start of buf, RFC 6455 by hand as the Ruby script does: the oracle side."""
    if len(buf) < 2:
        return None
    size, off = buf[1] & 0x7F, 2
    if size == 126:
        size, off = int.from_bytes(buf[2:4], 'big'), 4
    elif size == 127:
        size, off = int.from_bytes(buf[2:10], 'big'), 10
    key = None
    if buf[1] & 0x80:
        key, off = buf[off:off + 4], off + 4
    if len(buf) < off + size:
        return None
    payload = buf[off:off + size]
    if key:
        payload = bytes(b ^ key[i % 4] for i, b in enumerate(payload))
    return buf[:off], payload, off + size


def ruby_blocks(session):
    """Return {frame number: (header line, printed object)} of decoded_ruby_<session>.txt."""
    text = (DATA / 'roby-interface' / f'decoded_ruby_{session}.txt').read_text()
    blocks = {}
    for block in re.split(r'^=== frame (?=\d)', text, flags=re.M)[1:]:
        head, _, rest = block.partition('\n')
        _, _, rest = rest.partition('\n')   # the "marshal (first 64 bytes)" line
        obj = rest.split('\n=== ')[0].rstrip('\n')
        blocks[int(head.split()[0])] = (head, obj)
    return blocks


@pytest.mark.parametrize('implementation', IMPLEMENTATIONS)
@pytest.mark.parametrize('session', ['normal', 'invalid'])
def test_every_frame_decodes_as_ruby_decoded_it(session, implementation):
    loads = make_loads(REGISTRY, implementation=implementation)
    recorded = frames(session)
    blocks = ruby_blocks(session)
    assert len(blocks) > 10
    for number, (head, printed) in blocks.items():
        direction, header, payload = recorded[number]
        assert f' {direction} ' in head and f'payload={len(payload)} bytes' in head
        assert f'header={header[:len(header) - (4 if header[1] & 0x80 else 0)].hex()}' in head
        value = loads(payload)
        assert wire(value) == printed, f'frame {number}'
        assert not [v for v in walk(value) if isinstance(v, RubyStruct)
                    and str(v.class_name).startswith(PROTOCOL)], 'a Protocol struct left untyped'
    # the frames Ruby did not print are cycle ends (only the first one is printed)
    skipped = [loads(p) for i, (_, _, p) in enumerate(recorded) if i not in blocks]
    assert skipped and all(str(v[0]) == 'cycle_end' for v in skipped)


def test_the_typed_structs_are_the_protocol_classes():
    value = make_loads(REGISTRY)(frames('normal')[1][2])
    action = value[1][Symbol('actions')][0]
    assert type(action).__name__ == 'ActionModel' and action.name == 'succeeds'
    assert action.arguments[0].default == 0.2 and action.arguments[0].example is VOID


@pytest.mark.parametrize('session', ['normal', 'invalid'])
def test_our_calls_are_the_recorded_bytes(session):
    """The encoder writes each recorded call as Ruby's Marshal.dump did, byte for byte."""
    loads = make_loads(REGISTRY)
    calls = [p for d, _, p in frames(session) if d == 'c2s']
    assert len(calls) >= 6
    for payload in calls:
        value = loads(payload)
        assert dumps(value) == payload, value
    # and framed by the client: masked, in one binary frame holding that payload
    framed = ClientFramer('x').encode(calls[1])
    assert framed[0] == 0x82 and framed[1] == 0x80 | len(calls[1])
    assert _parse(framed)[1] == calls[1]
