# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The compiled decoder (the ``_cdecoder`` C extension), when it was built.

It decodes the hot types itself and calls the pure decoder's helpers for the
rare ones, so both produce the same objects. ``pip install`` and colcon build
it when a C compiler is there; without one, ``AVAILABLE`` is False and the
pure-Python decoder is used.
"""

import dataclasses
from types import SimpleNamespace
from typing import Any, Callable, Optional

from ..errors import DecodeError
from . import decoder, types
from .decoder import ClassRegistry
from .types import Value

_CDecoder: Optional[type['_cdecoder.Decoder']]
_CMessageBuilder: Optional[type['_cdecoder.MessageBuilder']]
try:
    from . import _cdecoder
    _CDecoder, _CMessageBuilder = _cdecoder.Decoder, _cdecoder.MessageBuilder
except ImportError:  # not built: no compiler when the package was installed
    _CDecoder = _CMessageBuilder = None

AVAILABLE = _CDecoder is not None


def _nested_loader(compiled: '_cdecoder.Decoder', depth: int) -> Callable[[bytes], Value]:
    return lambda payload: compiled.loads_nested(payload, depth)


_HELPERS = SimpleNamespace(
    Symbol=types.Symbol, PENDING=decoder.PENDING, DecodeError=DecodeError,
    make_string=decoder.make_string, make_time=decoder.make_time,
    ruby_key=decoder.ruby_key, DistinctKey=types.DistinctKey,
    HashWithDefault=types.HashWithDefault, RubyObject=types.RubyObject,
    core_object=decoder.core_object, RubyUserDefined=types.RubyUserDefined,
    user_marshal_value=decoder.user_marshal_value, RubyModule=types.RubyModule,
    RubyStruct=types.RubyStruct, string_value=decoder.string_value,
    symbol_value=decoder.symbol_value, binary_symbol=decoder.binary_symbol,
    regexp_value=decoder.regexp_value,
    wrap_ivars=decoder.wrap_ivars, extend=decoder.extend, UserClass=types.UserClass,
    RubyData=types.RubyData, parse_float=decoder.parse_float,
    nested_loader=_nested_loader, RubySet=types.RubySet, RubyTime=types.RubyTime,
    SYMBOL_CACHE_MAX=decoder.SYMBOL_CACHE_MAX, positional_object=decoder.positional_object,
)


def _init_fields(make: type) -> list[dataclasses.Field[Any]]:
    """Return the fields of a dataclass in the order of its ``__init__``: keyword-only last."""
    fields = dataclasses.fields(make)
    return [f for f in fields if not f.kw_only] + [f for f in fields if f.kw_only]


def slot_fields(make: object) -> Optional[tuple[str, ...]]:
    """
    Field names of a class whose ``__init__`` only stores its arguments in slots.

    Such objects are built by filling the slots directly: the same object,
    without running the generated ``__init__``. In ``__init__`` order; the
    keyword-only fields, never given by the decoder, must have a plain
    default (see ``slot_defaults``). None for any other factory.
    """
    if not (isinstance(make, type) and dataclasses.is_dataclass(make)) \
            or hasattr(make, '__post_init__') or '__slots__' not in make.__dict__:
        return None
    fields = _init_fields(make)
    if not all(f.init for f in fields) or any(
            f.kw_only and f.default is dataclasses.MISSING for f in fields):
        return None
    return tuple(f.name for f in fields)


def slot_defaults(make: type) -> tuple[Any, ...]:
    """Return the defaults of a slot class's keyword-only fields, the slots after its ivars'."""
    return tuple(f.default for f in _init_fields(make) if f.kw_only)


def make_loads(registry: ClassRegistry, max_depth: int,
               expansion: Optional[tuple[int, int]] = None) -> Callable[[bytes], Value]:
    """
    Return ``loads(data)`` of one compiled decoder (it caches Symbols across calls).

    ``expansion``: ``(base, per_byte)``, the bound kept while decoding (expansion.py).
    """
    if _CDecoder is None:
        raise RuntimeError('the compiled Marshal decoder was not built')
    makes = [make for _, make in registry.positional.values()]
    makes += [*registry.user_marshal.values(), types.RubyTime]
    slots: dict[type, tuple[str, ...]] = {}
    for make in makes:
        fields = slot_fields(make)
        if fields is not None and isinstance(make, type):   # fields: a type's, or None
            slots[make] = fields
    slots[types.HashWithDefault] = ('default',)
    defaults = {make: slot_defaults(make) for make in slots if make is not types.HashWithDefault}
    return _CDecoder(registry, _HELPERS, max_depth, slots, defaults, expansion).loads


def message_builder(message_type: type, max_sec: int) -> Callable[[object, list[int]], list[Any]]:
    """
    Return ``build(value, last)``: logfile.reader.messages_of, compiled.

    ``message_type``: its Message class (a slots dataclass of name, sec,
    usec, args, raw_time), built by filling its slots.
    """
    if _CMessageBuilder is None:
        raise RuntimeError('the compiled Marshal decoder was not built')
    return _CMessageBuilder(message_type, DecodeError, max_sec)
