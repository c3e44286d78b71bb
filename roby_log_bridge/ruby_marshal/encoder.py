# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A Ruby Marshal 4.8 writer for the values this package writes back.

Used for index files, whose entries are Hashes of cycle information, and for
the calls of Roby's remote interface (``interface``). Symbols
are linked as Ruby does; other repeated objects are written again (Ruby
loads that the same, only shared identity is lost).
"""

import math
from typing import Optional

from .types import EncodedBytes, EncodedStr, HashWithDefault, RubyRegexp, RubyUserDefined, Symbol

_FIXNUM_MAX = (1 << 30) - 1
_FIXNUM_MIN = -(1 << 30)


def dumps(value: object) -> bytes:
    """Return the Marshal dump (bytes) of value."""
    out = bytearray(b'\x04\x08')
    _Encoder(out).write(value)
    return bytes(out)


class _Encoder:
    def __init__(self, out: bytearray) -> None:
        self.out = out
        self.symbols: dict[str, int] = {}

    def long(self, n: int) -> None:
        out = self.out
        if n == 0:
            out.append(0)
        elif 0 < n < 123:
            out.append(n + 5)
        elif -124 < n < 0:
            out.append((n - 5) & 0xFF)
        else:
            raw = n.to_bytes(8, 'little', signed=True)
            size = 8
            fill = 0 if n >= 0 else 0xFF
            while size > 1 and raw[size - 1] == fill:
                size -= 1
            out.append(size if n >= 0 else 256 - size)
            out += raw[:size]

    def raw(self, data: bytes) -> None:
        self.long(len(data))
        self.out += data

    def symbol(self, name: str) -> None:
        index = self.symbols.get(name)
        if index is not None:
            self.out.append(0x3B)
            self.long(index)
            return
        self.symbols[name] = len(self.symbols)
        data = name.encode('utf-8')
        if data.isascii():
            self.out.append(0x3A)
            self.raw(data)
        else:
            self.out += b'I:'
            self.raw(data)
            self.long(1)
            self.symbol('E')
            self.out.append(0x54)

    def string(self, data: bytes, encoding: Optional[str]) -> None:
        if encoding is None:
            self.out.append(0x22)
            self.raw(data)
            return
        self.out += b'I"'
        self.raw(data)
        self.long(1)
        if encoding in ('UTF-8', 'US-ASCII'):
            self.symbol('E')
            self.out.append(0x54 if encoding == 'UTF-8' else 0x46)
        else:
            self.symbol('encoding')
            self.string(encoding.encode('ascii'), None)

    def regexp(self, value: RubyRegexp) -> None:
        """Write a Regexp: US-ASCII when its source is ASCII-only, as Ruby makes literals."""
        source = value.source
        data = source.encode('utf-8') if isinstance(source, str) else bytes(source)
        self.out += b'I/'
        self.raw(data)
        self.out.append(value.options & 0xFF)
        self.long(1)
        self.symbol('E')
        self.out.append(0x46 if data.isascii() else 0x54)

    def write(self, value: object) -> None:  # noqa: C901 - one branch per Ruby type
        out = self.out
        if value is None:
            out.append(0x30)
        elif value is True:
            out.append(0x54)
        elif value is False:
            out.append(0x46)
        elif isinstance(value, int):
            if _FIXNUM_MIN <= value <= _FIXNUM_MAX:
                out.append(0x69)
                self.long(value)
            else:
                out.append(0x6C)
                out.append(0x2B if value >= 0 else 0x2D)
                mag = abs(value)
                data = mag.to_bytes((mag.bit_length() + 15) // 16 * 2, 'little')
                self.long(len(data) // 2)
                out += data
        elif isinstance(value, float):
            out.append(0x66)
            if math.isnan(value):
                text = 'nan'
            elif math.isinf(value):
                text = 'inf' if value > 0 else '-inf'
            elif value == 0:
                text = '-0' if math.copysign(1, value) < 0 else '0'
            else:
                text = repr(value)
                if text.endswith('.0'):
                    text = text[:-2]
            self.raw(text.encode('ascii'))
        elif isinstance(value, Symbol):
            self.symbol(str(value))
        elif isinstance(value, EncodedStr):
            self.string(str(value).encode(_codec(value.encoding)), value.encoding)
        elif isinstance(value, str):
            self.string(value.encode('utf-8'), 'UTF-8')
        elif isinstance(value, EncodedBytes):
            self.string(bytes(value), value.encoding)
        elif isinstance(value, (bytes, bytearray)):
            self.string(bytes(value), None)
        elif isinstance(value, (list, tuple)):
            out.append(0x5B)
            self.long(len(value))
            for item in value:
                self.write(item)
        elif isinstance(value, dict):
            has_default = isinstance(value, HashWithDefault)
            out.append(0x7D if has_default else 0x7B)
            self.long(len(value))
            for key, item in value.items():
                self.write(key)
                self.write(item)
            if isinstance(value, HashWithDefault):
                self.write(value.default)
        elif isinstance(value, RubyRegexp):
            self.regexp(value)
        elif isinstance(value, RubyUserDefined) or hasattr(value, 'ruby_class'):
            # a _dump payload: a RubyUserDefined's, or a typed one's (droby.v5.StateSpace)
            name = getattr(value, 'class_name', None) or value.ruby_class
            out.append(0x75)
            self.symbol(name)
            self.raw(getattr(value, 'payload'))
        else:
            raise TypeError(f'cannot write {type(value).__name__} as Ruby Marshal')


def _codec(encoding: str) -> str:
    return 'ascii' if encoding == 'US-ASCII' else encoding


__all__ = ['dumps']
