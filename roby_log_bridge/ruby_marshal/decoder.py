# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A pure-Python decoder for Ruby Marshal format 4.8, shaped as Ruby's marshal.c.

A reader per type (``_Decoder.run``), the fast paths listed in ``Tricks``.
Object links and symbol links are numbered exactly as marshal.c does
(notably, a ``_dump`` object is registered *after* the instance variables of
its payload). Nothing in the data is executed: unknown classes decode to
generic objects. Hostile input is bounded: every length is checked against
what remains of the data before anything is allocated, and nesting deeper
than ``max_depth`` is refused.
"""

# the readers are defined anew for each dump: their annotations stay strings,
# one constant each, never evaluated
from __future__ import annotations

import codecs
from dataclasses import dataclass, field
from fractions import Fraction
from itertools import repeat
import struct
from typing import Callable, Iterable, NoReturn, Optional, TypeVar, Union

from ..errors import DecodeError
from .text import text_of
from .types import (
    EncodedBytes, EncodedStr, Extended, HashWithDefault, RubyData,
    RubyModule, RubyObject, RubyRange, RubyRegexp, RubySet, RubyStruct,
    RubyTime, RubyUserDefined, RubyUserMarshal, Symbol, DistinctKey,
    UserClass, Value, WithIvars,
)

DEFAULT_MAX_DEPTH = 200
SYMBOL_CACHE_MAX = 8192
UINT64 = struct.Struct('<Q')
TIME_PAYLOAD = struct.Struct('<II')
# the largest dump read through a list of its byte values (8 bytes a byte);
# larger ones, far larger than any chunk of a real log, index their bytes
LIST_INDEXED_MAX = 1 << 22

Ivars = dict[str, Value]
# a class's ivar names in the order its dumps write them, and its constructor
# called with their values in that order
Positional = tuple[tuple[str, ...], Callable[..., Value]]
# loads of nested Marshal data, within the bounds of the dump that holds it
NestedLoad = Callable[[bytes], Value]
# a positional class found by its name's link byte (class_links): its name,
# ivar names and constructor, the link bytes of its ivar names, its count byte
KnownClass = tuple[Symbol, tuple[str, ...], Callable[..., Value], tuple[int, ...], int]
H = TypeVar('H', bound=dict[Value, Value])


@dataclass
class ClassRegistry:
    """
    Python types for Ruby classes, by Ruby class name.

    ``objects``: ``o`` objects, factory(ivars dict); ``positional``: ``o``
    objects whose ivars come in a fixed order, ``(ivar names, constructor)``
    called with the values in that order (the fast path). A dump of a
    positional class with other ivars is built by its ``objects`` factory,
    if it has one, else is a generic RubyObject. ``user_defined``: ``u``
    objects, factory(payload, ivars, load) where load decodes nested Marshal
    data within the same bounds; ``user_marshal``: ``U`` objects,
    factory(data); ``structs``: ``S`` objects, factory(members dict).
    """

    objects: dict[str, Callable[[Ivars], Value]] = field(default_factory=dict)
    positional: dict[str, Positional] = field(default_factory=dict)
    user_defined: dict[str, Callable[[bytes, Ivars, NestedLoad], Value]] = field(
        default_factory=dict)
    user_marshal: dict[str, Callable[[Value], Value]] = field(default_factory=dict)
    structs: dict[str, Callable[[Ivars], Value]] = field(default_factory=dict)


class _Pending:
    """Marks an object-table slot whose object is still being decoded."""

    __slots__ = ()


PENDING = _Pending()
EMPTY_REGISTRY = ClassRegistry()


def _days_from_civil(y: int, m: int, d: int) -> int:
    """Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant)."""
    y -= m <= 2
    era = (y if y >= 0 else y - 399) // 400
    yoe = y - era * 400
    doy = (153 * (m + (-3 if m > 2 else 9)) + 2) // 5 + d - 1
    doe = yoe * 365 + yoe // 4 - yoe // 100 + doy
    return era * 146097 + doe - 719468


def _text(value: Value) -> Value:
    if isinstance(value, bytes):
        return value.decode('latin-1')
    return value


def make_string(raw: bytes, encoding: Optional[str]) -> Union[str, bytes]:
    """Turn String bytes and their Ruby encoding name into a Python value."""
    if encoding is None or encoding == 'ASCII-8BIT':
        return raw
    if encoding == 'UTF-8':
        try:
            return raw.decode('utf-8')
        except UnicodeDecodeError:
            return EncodedBytes(raw, encoding)
    try:
        return EncodedStr(raw.decode(codecs.lookup(encoding).name), encoding)
    except (LookupError, UnicodeDecodeError):
        return EncodedBytes(raw, encoding)


def ruby_key(h: dict[Value, Value], key: Value) -> Value:
    """
    Key under which to store ``key``, already equal to a key of ``h``.

    Ruby merges keys only when they are of one class and equal (``eql?``);
    Python also merges ``0``, ``0.0``, ``False`` or a Symbol and a String.
    """
    stored = next(k for k in h if k == key)
    return key if type(stored) is type(key) else DistinctKey(key)


def _encode_wrapped(value: Value, encoding: Optional[str]) -> Value:
    """Apply a String encoding through C/e wrappers; None if no String inside."""
    if isinstance(value, UserClass):
        inner = _encode_wrapped(value.value, encoding)
        return None if inner is None else UserClass(value.class_name, inner)
    if isinstance(value, Extended):
        inner = _encode_wrapped(value.value, encoding)
        return None if inner is None else Extended(value.modules, inner)
    if type(value) is bytes:
        return make_string(value, encoding)
    return None


def split_encoding(ivars: Ivars) -> tuple[Optional[str], Ivars]:
    """Pop a String's encoding ivars (``E``, ``encoding``): (encoding name, rest)."""
    encoding: Optional[str] = None
    if 'E' in ivars:
        flag = ivars.pop('E')
        encoding = 'UTF-8' if flag is True else 'US-ASCII'
    if 'encoding' in ivars:
        encoding = _text(ivars.pop('encoding'))
    return encoding, ivars


def string_value(raw: bytes, ivars: Ivars) -> Union[str, bytes, WithIvars]:
    """Return a String from its bytes and ivars (encoding, maybe others)."""
    encoding, extra = split_encoding(ivars)
    value = make_string(raw, encoding)
    return WithIvars(value, extra) if extra else value


def symbol_value(raw: bytes, ivars: Ivars) -> Symbol:
    r"""
    Return a Symbol from its bytes and ivars (its encoding; others dropped, as Ruby).

    A Symbol is a name: bytes that are no text in its encoding (binary ones
    read as UTF-8) are written ``\xNN``, the one rule of names (``text.py``).
    """
    encoding = split_encoding(ivars)[0]
    text = None if encoding is None else make_string(raw, encoding)
    return Symbol(text if isinstance(text, str) else text_of(raw, encoding))


def binary_symbol(raw: bytes) -> Symbol:
    """Return a Symbol without ivars (ASCII-8BIT): its ASCII text, or the rule of names."""
    return Symbol(raw.decode('ascii') if raw.isascii() else text_of(raw))


def regexp_value(raw: bytes, options: int, ivars: Ivars) -> Union[RubyRegexp, WithIvars]:
    """Return a Regexp from its source bytes, option flags and ivars."""
    encoding, extra = split_encoding(ivars)
    obj = RubyRegexp(make_string(raw, encoding), options)
    return WithIvars(obj, extra) if extra else obj


def wrap_ivars(inner: Value, ivars: Ivars) -> Value:
    """Return a value read under ``I`` other than a String, Symbol or Regexp."""
    encoding, extra = split_encoding(ivars)
    outer = _encode_wrapped(inner, encoding)
    if outer is not None:
        return WithIvars(outer, extra) if extra else outer
    if encoding is not None:
        if encoding in ('UTF-8', 'US-ASCII'):
            extra['E'] = encoding == 'UTF-8'
        else:
            extra['encoding'] = encoding
    return WithIvars(inner, extra)


def extend(module: str, value: Value) -> Extended:
    """Return ``value`` extended with ``module`` (type ``e``, possibly repeated)."""
    if isinstance(value, Extended):
        return Extended([module] + value.modules, value.value)
    return Extended([module], value)


def user_marshal_value(name: str, value: Value,
                       factories: dict[str, Callable[[Value], Value]]) -> Value:
    """Return a ``U`` object: a Rational, a registered class, or a generic one."""
    if name == 'Rational' and isinstance(value, list) and len(value) == 2 \
            and all(type(x) is int for x in value) and value[1] != 0:
        return Fraction(value[0], value[1])
    make = factories.get(name)
    return make(value) if make else RubyUserMarshal(name, value)


def set_value(h: Value) -> Union[RubySet, RubyObject]:
    """Return a Set from its ``@hash`` (its elements, as keys), else a generic object."""
    if not isinstance(h, dict):
        return RubyObject('Set', {'@hash': h})
    if DistinctKey in map(type, h):
        return RubySet(k.value if type(k) is DistinctKey else k for k in h)
    return RubySet(h)


def range_value(excl: Value, begin: Value, end: Value) -> RubyRange:
    """Return a Range from its ivars, in the order Ruby writes them."""
    return RubyRange(begin, end, bool(excl))


# Ruby's core classes dumped as ``o`` objects: their ivars in the order Ruby
# writes them and a constructor, as positional classes of a registry are
CORE_CLASSES: dict[str, Positional] = {
    'Set': (('@hash',), set_value), 'Range': (('excl', 'begin', 'end'), range_value)}
# the kinds of RubyModule, by type byte
MODULE_KINDS: dict[int, str] = {0x63: 'class', 0x6D: 'module', 0x4D: 'old_module'}


def positional_object(name: str, order: tuple[str, ...], make: Callable[..., Value],
                      ivars: Ivars, by_name: Optional[Callable[[Ivars], Value]] = None) -> Value:
    """
    Return an object of a positional class whose ivars were not in its order.

    The same ivars in another order: its constructor, by name. Other ivars:
    ``by_name(ivars)`` (the registry's ``objects`` factory of the class), or
    a generic RubyObject without one. Both decoders call this.
    """
    if ivars.keys() == set(order):
        return make(*map(ivars.__getitem__, order))
    if by_name is not None:
        return by_name(ivars)
    return RubyObject(name, ivars)


def core_object(name: str, ivars: Ivars) -> Value:
    """Return an ``o`` object of a core class from its ivars (for the compiled decoder)."""
    return positional_object(name, *CORE_CLASSES[name], ivars)


def parse_float(raw: bytes) -> float:
    """Return the Float of a ``f`` payload; ValueError if it is not one."""
    text = raw.split(b'\0', 1)[0]
    if text == b'nan':
        return float('nan')
    if text == b'inf':
        return float('inf')
    if text == b'-inf':
        return float('-inf')
    if b'_' not in text:
        try:
            return float(text)
        except ValueError:
            pass
    raise ValueError(f'invalid float {text!r}')


def make_time(payload: bytes, ivars: Ivars) -> RubyTime:
    """Decode the 8-byte payload of Time#_dump plus its ivars."""
    if len(payload) != 8:
        raise ValueError(f'Time payload of {len(payload)} bytes, expected 8')
    p, s = TIME_PAYLOAD.unpack(payload)
    if not p & 0x80000000:
        sec, usec, utc = p, s, False
    else:
        utc = bool(p & 0x40000000)
        year = ivars.get('year', ((p >> 14) & 0xFFFF) + 1900)
        days = _days_from_civil(year, ((p >> 10) & 0xF) + 1, (p >> 5) & 0x1F)
        sec = (days * 86400 + (p & 0x1F) * 3600 + ((s >> 26) & 0x3F) * 60
               + ((s >> 20) & 0x3F))
        usec = s & 0xFFFFF
    nano: Union[int, Fraction] = 0
    num = ivars.get('nano_num')
    if num is not None:
        den = ivars.get('nano_den', 1)
        if type(num) is int and type(den) is int and den > 0 and num % den == 0:
            nano = num // den   # the usual case: whole nanoseconds, no Fraction
        else:
            nano = Fraction(num, den)
            if nano.denominator == 1:
                nano = nano.numerator
    offset = 0 if utc else ivars.get('offset', 0)
    zone = ivars.get('zone')
    zone = 'UTC' if utc and zone is None else _text(zone)
    return RubyTime(sec, usec, nano, utc, offset, zone)


@dataclass(frozen=True)
class Tricks:
    """
    The speed tricks of the pure decoder, each a fast path it may take.

    All are on by default. One turned off (``loads(..., tricks=Tricks(x=False))``)
    leaves the same code and the same results; it only never takes that path.
    They are read once per dump. ``python bench/decode.py --tricks`` times the
    decoder with each off in turn: bench/README.md has the figures.
    """

    # Each with the time the decoder takes without it, all others on, on
    # long.log (bench/decode.py --tricks; bench/README.md has the history).
    # A list of the dump's byte values indexed rather than the bytes: a list
    # index is a specialised instruction, a bytes index a generic call (dumps
    # up to LIST_INDEXED_MAX: the list costs 8 bytes a byte). +7.8%.
    byte_list: bool = True
    # A length, count or link of one byte read where it is needed, not by
    # r_long. +10.2%.
    short_lengths: bool = True
    # The leaf values of arrays and objects (bignums, nil, links, fixnums,
    # symbol links) read by the value loop itself, not by a reader each. +21.2%.
    inline_leaves: bool = True
    # A positional class whose name and ivar names are one-byte links in a
    # dump: its later objects found by the link byte of their class name,
    # with the class's slots and count byte. +34.4%.
    class_links: bool = True
    # The ivar names of a positional object checked by their link bytes (two
    # byte comparisons), not read and compared as Symbols. +42.7%.
    ivar_links: bool = True
    # An object's ivar count checked as one byte against its class's. +5.8%.
    count_byte: bool = True
    # A bignum of 4 shorts (Ruby's object hashes: a third of the values of
    # long.log's objects) unpacked by struct, not sliced and converted. +4.6%.
    hash_unpack: bool = True
    # The Symbols of one decoder shared across its dumps, not built per dump.
    # +6.2%.
    symbol_cache: bool = True


TRICKS = Tricks()


def loads(data: bytes, registry: Optional[ClassRegistry] = None,
          max_depth: int = DEFAULT_MAX_DEPTH,
          symbol_cache: Optional[dict[bytes, Symbol]] = None, tricks: Tricks = TRICKS) -> Value:
    """
    Decode one Marshal dump (bytes) and return its value.

    ``symbol_cache``: a dict kept by the caller across dumps, to share the
    Symbols (immutable) of their names instead of building them again.
    ``tricks``: the fast paths to take (all of them by default). The
    collector is left alone: a decode leaves no garbage cycles, and the
    streaming entry points set their own collection policy (gc_pacing.py).
    """
    if not tricks.symbol_cache:
        symbol_cache = None
    return _load(bytes(data), registry or EMPTY_REGISTRY, max_depth, 0, symbol_cache, tricks)


def nested_loader(registry: ClassRegistry, max_depth: int, depth: int,
                  tricks: Tricks = TRICKS) -> NestedLoad:
    """Return a loader of nested Marshal data (a ``_dump`` payload) at ``depth``."""
    return lambda payload: _load(bytes(payload), registry, max_depth, depth, None, tricks)


def _load(data: bytes, registry: ClassRegistry, max_depth: int, base_depth: int,
          symbol_cache: Optional[dict[bytes, Symbol]], tricks: Tricks) -> Value:
    decoder = _Decoder(data, registry, max_depth, base_depth, symbol_cache, tricks)
    try:
        return decoder.run()
    except DecodeError:
        raise
    except IndexError:
        raise DecodeError('unexpected end of Marshal data',
                          offset=min(decoder.pos, len(data))) from None
    except RecursionError:
        raise DecodeError('nesting exceeds the recursion limit',
                          offset=decoder.pos) from None
    except (ValueError, TypeError, OverflowError, ZeroDivisionError) as exc:
        raise DecodeError(f'invalid Marshal data: {exc}',
                          offset=decoder.pos) from None


class _Decoder:
    """
    State of one decoding run; ``run`` defines the readers and reads the dump.

    The readers are shaped as marshal.c's: ``r_long``, ``r_bytes``,
    ``r_symbol``, ``r_symreal``, ``r_ivar`` and ``r_object``, which calls the
    reader of the value's type byte (``r_array``, ``r_typed_object``, ...),
    each taking the depth of the value that holds it. They are closures over
    one set of cells (the position, the data, the tables of objects and
    symbols) rather than methods: a cell is read by one instruction, an
    attribute of self by a lookup.
    """

    def __init__(self, data: bytes, registry: ClassRegistry, max_depth: int, base_depth: int,
                 symbol_cache: Optional[dict[bytes, Symbol]], tricks: Tricks) -> None:
        self.data = data
        self.registry = registry
        self.max_depth = max_depth
        self.base_depth = base_depth
        self.symbol_cache: dict[bytes, Symbol] = {} if symbol_cache is None else symbol_cache
        self.tricks = tricks
        self.pos = 0

    def run(self) -> Value:  # noqa: C901 - the readers, one per Marshal type, share its cells
        raw_data = self.data
        n = len(raw_data)
        tricks = self.tricks
        data: Union[list[int], bytes] = \
            list(raw_data) if tricks.byte_list and n <= LIST_INDEXED_MAX else raw_data
        registry = self.registry
        obj_factories = registry.objects
        positional = registry.positional
        max_depth = self.max_depth
        symbols: list[Symbol] = []
        symbol_cache = self.symbol_cache
        objs: list[Value] = []
        append_obj = objs.append
        # the byte after ';' that links to a plain Symbol (one-byte links only);
        # by that byte of its name, a positional class whose ivar names are all
        # linked so: (name, ivar names, constructor, their link bytes, the byte
        # of their count)
        link_bytes: dict[str, int] = {}
        classes: list[Optional[KnownClass]] = [None] * 256
        from_bytes = int.from_bytes
        unpack_u64 = UINT64.unpack_from
        # the fast paths, as a disabled trick leaves them: a bound no byte
        # meets, a type byte no value has
        short_max = 128 if tricks.short_lengths else 5
        leaf_bignum, leaf_nil, leaf_link, leaf_fixnum, leaf_symlink = (
            (0x6C, 0x30, 0x40, 0x69, 0x3B) if tricks.inline_leaves else (-1,) * 5)
        hash_span = 11 if tricks.hash_unpack else -1   # type, sign, length, 4 shorts
        class_links, ivar_links, count_bytes = (
            tricks.class_links, tricks.ivar_links, tricks.count_byte)
        pos = 0

        def fail(message: str) -> NoReturn:
            self.pos = pos
            raise DecodeError(message, offset=pos)

        def check_depth(depth: int) -> None:
            if depth > max_depth:
                fail(f'nesting deeper than {max_depth} levels')

        # ----------------------------------------------- lengths and names

        def r_long() -> int:
            """Read a Marshal long: one byte, or a length byte and up to 4 bytes."""
            nonlocal pos
            c = data[pos]
            pos += 1
            if c == 0:
                return 0
            if c < 128:
                if c > 4:
                    return c - 5
                end = pos + c
                if end > n:
                    fail('integer runs past the end of the data')
                v = from_bytes(raw_data[pos:end], 'little')
                pos = end
                return v
            if c <= 251:
                return c - 251
            c = 256 - c
            end = pos + c
            if end > n:
                fail('integer runs past the end of the data')
            v = from_bytes(raw_data[pos:end], 'little') - (1 << (8 * c))
            pos = end
            return v

        def r_bytes() -> bytes:
            """Read a length and that many bytes, checked against what is left."""
            nonlocal pos
            size = data[pos]
            if 4 < size < short_max:  # the length of most Symbols and Strings
                pos += 1
                size -= 5
            else:
                size = r_long()
            end = pos + size
            if size < 0 or end > n:
                fail(f'length {size} exceeds the {n - pos} bytes left')
            raw = raw_data[pos:end]
            pos = end
            return raw

        def r_count(per_item: int) -> int:
            """Read a count of items of ``per_item`` bytes or more; checked past one byte."""
            nonlocal pos
            size = data[pos]
            if 4 < size < short_max:  # so few items need no check: each is read checked
                pos += 1
                return size - 5
            size = r_long()
            if size < 0 or size * per_item > n - pos:
                fail(f'element count {size} exceeds the {n - pos} bytes left')
            return size

        def r_symbol() -> Symbol:
            """Read a Symbol where one must be: a link, a definition, one with ivars."""
            nonlocal pos
            c = data[pos]
            pos += 1
            if c == 0x3B:
                return r_symlink(0)
            if c == 0x3A:
                return r_symreal()
            if c == 0x49 and data[pos] == 0x3A:
                pos += 1
                return r_symreal_ivars(0)
            fail(f'expected a Symbol, got type byte 0x{c:02x}')

        def r_symlink(depth: int) -> Symbol:
            """TYPE_SYMLINK ';': a Symbol defined earlier in the dump."""
            i = r_long()
            if not 0 <= i < len(symbols):
                fail(f'symbol link {i} to an undefined symbol')
            return symbols[i]

        def r_symreal(depth: int = 0) -> Symbol:
            """TYPE_SYMBOL ':': a Symbol without ivars (binary), shared through the cache."""
            raw = r_bytes()
            sym = symbol_cache.get(raw)
            if sym is None:
                sym = binary_symbol(raw)
                if len(symbol_cache) < SYMBOL_CACHE_MAX:
                    symbol_cache[raw] = sym
            index = len(symbols)
            if index < 123:
                link_bytes[sym] = index + 5 if index else 0   # as Ruby writes the link
            symbols.append(sym)
            return sym

        def r_symreal_ivars(depth: int) -> Symbol:
            """Read a Symbol with ivars (its encoding), registered before them."""
            raw = r_bytes()
            idx = len(symbols)
            # nil until its ivars are read (as in _cdecoder.c): a link to it from
            # them (hostile) reads nil where a name goes
            symbols.append(None)  # type: ignore[arg-type]  # - a Symbol once its ivars are read
            sym = symbol_value(raw, r_ivars(depth))
            symbols[idx] = sym
            return sym

        def r_ivars(depth: int) -> Ivars:
            """Read a count of ivars and the ivars: a dict by name."""
            return r_ivars_counted(r_long(), depth, {})

        def r_ivars_counted(count: int, depth: int, ivars: Ivars) -> Ivars:
            """Read ``count`` ivar pairs into ``ivars`` (each value as r_object would)."""
            nonlocal pos
            if count < 0 or 2 * count > n - pos:
                fail(f'element count {count} exceeds the {n - pos} bytes left')
            for _ in range(count):
                key = r_symbol()
                pos += 1
                ivars[key] = readers[data[pos - 1]](depth)
            return ivars

        # ------------------------------------------------ values, by type

        def r_object(depth: int) -> Value:
            """Read any value: the reader of its type byte (marshal.c's r_object0 switch)."""
            nonlocal pos
            c = data[pos]
            pos += 1
            return readers[c](depth)

        def r_values(values: list[Value], slots: Iterable[Optional[int]],
                     order: tuple[str, ...], depth: int) -> Optional[Symbol]:
            """
            Append the values of an array or a positional object to ``values``.

            ``slots``: per value, None (an array element) or the link byte of
            the ivar name before it (-1 if it has none). Return None, or the
            ivar name read where ``order`` expected another (the caller reads
            the rest by name). The hot loop of the decoder (inline_leaves):
            most values are leaves inside arrays and objects, read here in the
            order long.log has them, the others by their reader. ``values``
            grows by ``values.append(v)``, which CPython calls without making
            a bound method per container (4%, 159aa6a).
            """
            nonlocal pos
            for link in slots:
                if link is None:
                    pass
                elif data[pos + 1] == link and data[pos] == 0x3B:
                    pos += 2
                elif (key := r_symbol()) != order[len(values)]:
                    return key
                t = data[pos]
                if t == leaf_bignum and 4 < data[pos + 2] < 128:  # up to 122 shorts
                    end = pos + 3 + (data[pos + 2] - 5) * 2
                    if end > n:
                        fail('bignum runs past the end of the data')
                    v = unpack_u64(raw_data, pos + 3)[0] if end - pos == hash_span \
                        else from_bytes(raw_data[pos + 3:end], 'little')
                    if data[pos + 1] == 0x2D:
                        v = -v
                    append_obj(v)
                    values.append(v)
                    pos = end
                elif t == leaf_nil:
                    values.append(None)
                    pos += 1
                elif t == leaf_link:  # an object link of up to 2 bytes
                    b = data[pos + 1]
                    if b == 2:  # the most common in a chunk of thousands of objects
                        x = data[pos + 2] | data[pos + 3] << 8
                        end = pos + 4
                    elif 4 < b < 128:
                        x = b - 5
                        end = pos + 2
                    elif b == 1:
                        x = data[pos + 2]
                        end = pos + 3
                    else:
                        x = len(objs)
                    if x < len(objs) and objs[x] is not PENDING:
                        values.append(objs[x])
                        pos = end
                    else:
                        values.append(r_object(depth))
                elif t == leaf_fixnum:  # a fixnum of up to 3 bytes
                    b = data[pos + 1]
                    if 4 < b < 128:
                        values.append(b - 5)
                        pos += 2
                    elif b == 3:
                        values.append(data[pos + 2] | data[pos + 3] << 8 | data[pos + 4] << 16)
                        pos += 5
                    elif b == 2:
                        values.append(data[pos + 2] | data[pos + 3] << 8)
                        pos += 4
                    elif b == 1:
                        values.append(data[pos + 2])
                        pos += 3
                    elif b == 0:
                        values.append(0)
                        pos += 2
                    else:
                        values.append(r_object(depth))
                elif t == leaf_symlink and 4 < data[pos + 1] < 128:  # a one-byte symbol link
                    x = data[pos + 1] - 5
                    if x < len(symbols):
                        values.append(symbols[x])
                        pos += 2
                    else:
                        values.append(r_object(depth))
                else:
                    pos += 1
                    values.append(readers[t](depth))
            return None

        def r_array(depth: int) -> list[Value]:
            """TYPE_ARRAY '[': registered before its elements."""
            nonlocal pos
            size = data[pos]
            if 4 < size < short_max:  # as r_count reads it, without a call
                pos += 1
                size -= 5
            else:
                size = r_count(1)
            depth += 1
            if depth > max_depth:
                fail(f'nesting deeper than {max_depth} levels')
            values: list[Value] = []
            append_obj(values)
            r_values(values, repeat(None, size), (), depth)
            return values

        def r_typed_object(depth: int) -> Value:
            """
            TYPE_OBJECT 'o': a positional class by its constructor, others by ivars.

            A positional class (registry.positional, CORE_CLASSES) is found by
            its name's link byte once known (class_links), its ivar count
            checked as one byte (count_byte) and its ivar names by their link
            bytes (ivar_links); a dump that departs from the class's ivars is
            built by name (positional_object).
            """
            nonlocal pos
            depth += 1
            if depth > max_depth:
                fail(f'nesting deeper than {max_depth} levels')
            known = classes[data[pos + 1]] if data[pos] == 0x3B else None
            if known is not None:
                pos += 2
                name, order, make, slots, count_byte = known
            else:
                name = r_symbol()
                spec = positional.get(name)
                if spec is None and name not in obj_factories:
                    spec = CORE_CLASSES.get(name)
                if spec is None:
                    return r_plain_object(name, depth)
                order, make = spec
                slots = tuple(map(link_bytes.get, order, repeat(-1))) if ivar_links \
                    else (-1,) * len(order)
                count_byte = len(order) + 5 if len(order) < 123 and count_bytes else -1
                if class_links and -1 not in slots and name in link_bytes:
                    classes[link_bytes[name]] = name, order, make, slots, count_byte
            idx = len(objs)
            append_obj(PENDING)
            if data[pos] == count_byte:  # as many ivars as its class has
                pos += 1
            elif (count := r_long()) != len(order):
                obj = positional_object(name, order, make, r_ivars_counted(count, depth, {}),
                                        obj_factories.get(name))
                objs[idx] = obj
                return obj
            values: list[Value] = []
            key = r_values(values, slots, order, depth)
            if key is None:
                obj = make(*values)
            else:  # another order or other ivars: by name
                ivars = dict(zip(order, values))
                ivars[key] = r_object(depth)
                r_ivars_counted(len(order) - len(values) - 1, depth, ivars)
                obj = positional_object(name, order, make, ivars, obj_factories.get(name))
            objs[idx] = obj
            return obj

        def r_plain_object(name: Symbol, depth: int) -> Value:
            """Read an ``o`` object that has no positional Python type."""
            make = obj_factories.get(name)
            if make is None:
                obj = RubyObject(name)
                append_obj(obj)
                r_ivars_counted(r_long(), depth, obj.ivars)
                return obj
            idx = len(objs)
            append_obj(PENDING)
            ivars = r_ivars(depth)
            obj = make(ivars)
            objs[idx] = obj
            return obj

        def r_link(depth: int) -> Value:
            """TYPE_LINK '@': an object read earlier in the dump."""
            i = r_long()
            if not 0 <= i < len(objs):
                fail(f'object link {i} to an undefined object')
            obj = objs[i]
            if obj is PENDING:
                fail(f'object link {i} into an object still being decoded')
            return obj

        def r_nil(depth: int) -> None:
            """TYPE_NIL '0'."""
            return None

        def r_true(depth: int) -> bool:
            """TYPE_TRUE 'T'."""
            return True

        def r_false(depth: int) -> bool:
            """TYPE_FALSE 'F'."""
            return False

        def r_fixnum(depth: int) -> int:
            """TYPE_FIXNUM 'i'."""
            return r_long()

        def r_bignum(depth: int) -> int:
            """TYPE_BIGNUM 'l': a sign byte, a count of shorts, the magnitude."""
            nonlocal pos
            sign = data[pos]
            pos += 1
            size = r_long() * 2
            end = pos + size
            if size < 0 or end > n:
                fail(f'bignum length {size} exceeds the {n - pos} bytes left')
            v = from_bytes(raw_data[pos:end], 'little')
            pos = end
            if sign == 0x2D:
                v = -v
            append_obj(v)
            return v

        def r_float(depth: int) -> float:
            """TYPE_FLOAT 'f': its text."""
            raw = r_bytes()
            try:
                v = parse_float(raw)
            except ValueError as exc:
                fail(str(exc))
            append_obj(v)
            return v

        def r_string(depth: int) -> bytes:
            """TYPE_STRING '"': bytes (an encoding comes as ivars, under 'I')."""
            raw = r_bytes()
            append_obj(raw)
            return raw

        def r_ivar(depth: int) -> Value:
            """TYPE_IVAR 'I': a value and its ivars, as marshal.c's r_ivar reads them."""
            nonlocal pos
            depth += 1
            check_depth(depth)
            t = data[pos]
            if t == 0x22:  # the common case: a String and its encoding
                pos += 1
                raw = r_bytes()
                idx = len(objs)
                append_obj(raw)
                value = string_value(raw, r_ivars(depth))
                objs[idx] = value
                return value
            if t == 0x75:
                pos += 1
                return r_userdef(depth - 1, True)
            if t == 0x3A:
                pos += 1
                return r_symreal_ivars(depth)
            if t == 0x2F:
                pos += 1
                return r_regexp(depth - 1, True)
            idx = len(objs)
            inner = r_object(depth)
            outer = wrap_ivars(inner, r_ivars(depth))
            if idx < len(objs) and objs[idx] is inner:
                objs[idx] = outer
            return outer

        def r_regexp(depth: int, has_ivars: bool = False) -> Union[RubyRegexp, WithIvars]:
            """TYPE_REGEXP '/': its source, its option flags, then its ivars if under 'I'."""
            nonlocal pos
            raw = r_bytes()
            options = data[pos]
            pos += 1
            idx = len(objs)
            append_obj(PENDING)
            obj = regexp_value(raw, options, r_ivars(depth + 1) if has_ivars else {})
            objs[idx] = obj
            return obj

        def r_hash(depth: int) -> dict[Value, Value]:
            """TYPE_HASH '{'."""
            return r_entries({}, depth + 1)

        def r_hash_def(depth: int) -> HashWithDefault:
            """TYPE_HASH_DEF '}': a Hash, then its default."""
            h = r_entries(dict.__new__(HashWithDefault), depth + 1)
            h.default = r_object(depth + 1)
            return h

        def r_entries(h: H, depth: int) -> H:
            """Read the pairs of a Hash into ``h``, registered before them (as r_object would)."""
            nonlocal pos
            size = r_count(2)
            check_depth(depth)
            append_obj(h)
            for _ in range(size):
                pos += 1
                key = readers[data[pos - 1]](depth)
                pos += 1
                value = readers[data[pos - 1]](depth)
                try:
                    if key in h:
                        key = ruby_key(h, key)
                except TypeError:
                    key = DistinctKey(key)
                h[key] = value
            return h

        def r_struct(depth: int) -> Value:
            """TYPE_STRUCT 'S': a class name and its members by name."""
            name = r_symbol()
            size = r_count(2)
            depth += 1
            check_depth(depth)
            make = registry.structs.get(name)
            idx = len(objs)
            if make is None:
                obj = RubyStruct(name)
                append_obj(obj)
                for _ in range(size):
                    key = r_symbol()
                    obj.members[key] = r_object(depth)
                return obj
            append_obj(PENDING)
            members: Ivars = {}
            for _ in range(size):
                key = r_symbol()
                members[key] = r_object(depth)
            objs[idx] = obj = make(members)
            return obj

        def r_userdef(depth: int, has_ivars: bool = False) -> Value:
            """TYPE_USERDEF 'u': a ``_dump`` payload, registered after its ivars."""
            depth += 1
            check_depth(depth)
            name = r_symbol()
            payload = r_bytes()
            ivars = r_ivars(depth) if has_ivars else {}
            obj: Value
            if name == 'Time':
                obj = make_time(payload, ivars)
            else:
                make = registry.user_defined.get(name)
                if make is None:
                    obj = RubyUserDefined(name, payload, ivars)
                else:
                    obj = make(payload, ivars,
                               nested_loader(registry, max_depth, depth + 1, tricks))
            append_obj(obj)
            return obj

        def r_usrmarshal(depth: int) -> Value:
            """TYPE_USRMARSHAL 'U': a class name and the value of its ``marshal_dump``."""
            name = r_symbol()
            depth += 1
            check_depth(depth)
            idx = len(objs)
            append_obj(PENDING)
            value = r_object(depth)
            obj = user_marshal_value(name, value, registry.user_marshal)
            objs[idx] = obj
            return obj

        def r_module(depth: int) -> RubyModule:
            """TYPE_CLASS 'c', TYPE_MODULE 'm', TYPE_MODULE_OLD 'M': a name."""
            kind = MODULE_KINDS[data[pos - 1]]
            obj = RubyModule(r_bytes().decode('latin-1'), kind)
            append_obj(obj)
            return obj

        def r_extended(depth: int) -> Value:
            """TYPE_EXTENDED 'e': a module name, then the value it extends."""
            return r_wrapped(depth, extend, r_symbol())

        def r_uclass(depth: int) -> Value:
            """TYPE_UCLASS 'C': a subclass of String, Array, Hash or Regexp, then the value."""
            return r_wrapped(depth, UserClass, r_symbol())

        def r_wrapped(depth: int, wrap: Callable[[Symbol, Value], Value],
                      name: Symbol) -> Value:
            """Read the next value and register ``wrap(name, it)`` in its place."""
            check_depth(depth + 1)
            idx = len(objs)
            inner = r_object(depth + 1)
            outer = wrap(name, inner)
            if idx < len(objs) and objs[idx] is inner:
                objs[idx] = outer
            return outer

        def r_data(depth: int) -> RubyData:
            """TYPE_DATA 'd': a class name and the value of its ``_dump_data``."""
            obj = RubyData(r_symbol())
            check_depth(depth + 1)
            append_obj(obj)
            obj.data = r_object(depth + 1)
            return obj

        def r_unknown(depth: int) -> NoReturn:
            nonlocal pos
            pos -= 1
            fail(f'unknown Marshal type byte 0x{data[pos]:02x}')

        readers: list[Callable[[int], Value]] = [r_unknown] * 256
        for type_byte, reader in (
                (0x6F, r_typed_object), (0x5B, r_array), (0x40, r_link), (0x3B, r_symlink),
                (0x3A, r_symreal), (0x30, r_nil), (0x54, r_true), (0x46, r_false),
                (0x69, r_fixnum), (0x6C, r_bignum), (0x66, r_float), (0x22, r_string),
                (0x49, r_ivar), (0x2F, r_regexp), (0x7B, r_hash), (0x7D, r_hash_def),
                (0x53, r_struct), (0x75, r_userdef), (0x55, r_usrmarshal),
                (0x63, r_module), (0x6D, r_module), (0x4D, r_module),
                (0x65, r_extended), (0x43, r_uclass), (0x64, r_data)):
            readers[type_byte] = reader

        def cut() -> None:
            """
            Empty the cells the readers reach each other through.

            Else they would make a reference cycle per decode (nested ones
            too), left to the collector.
            """
            nonlocal readers, fail, check_depth, r_long, r_bytes, r_count, r_symbol, r_symlink
            nonlocal r_symreal, r_symreal_ivars, r_ivars, r_ivars_counted, r_object, r_values
            nonlocal r_array, r_typed_object, r_plain_object, r_link, r_bignum, r_float, r_ivar
            nonlocal r_regexp, r_hash, r_hash_def, r_entries, r_struct, r_userdef, r_usrmarshal
            nonlocal r_module, r_extended, r_uclass, r_wrapped, r_data, r_unknown
            del readers, fail, check_depth, r_long, r_bytes, r_count, r_symbol, r_symlink
            del r_symreal, r_symreal_ivars, r_ivars, r_ivars_counted, r_object, r_values
            del r_array, r_typed_object, r_plain_object, r_link, r_bignum, r_float, r_ivar
            del r_regexp, r_hash, r_hash_def, r_entries, r_struct, r_userdef, r_usrmarshal
            del r_module, r_extended, r_uclass, r_wrapped, r_data, r_unknown

        try:
            if n < 2:
                fail('data too short for a Marshal header')
            if data[0] != 4 or data[1] > 8:
                fail(f'unsupported Marshal version {data[0]}.{data[1]}')
            pos = 2
            value = r_object(self.base_depth)
            if pos != n:
                fail(f'{n - pos} bytes left after the Marshal data')
            return value
        finally:
            self.pos = pos  # where the data ran out, for the error
            cut()
