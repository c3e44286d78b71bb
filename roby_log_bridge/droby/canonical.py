# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The canonical JSON form of decoded Ruby values.

It keeps every Ruby type apart (Symbol vs String, Integer vs Float, string
encodings, Hash defaults) with the conventions of the corpus' expected.json:
plain JSON for nil, booleans, Integers, finite Floats and UTF-8 Strings, and
one-key-tagged objects (``{"_sym": ...}``, ``{"_hash": [[k, v], ...]}``, ...)
for the rest. ``decode`` prints it, and the Ruby oracle
(test/oracle/canonical.rb) produces the same form from Ruby's own Marshal.load.
"""

import math
from fractions import Fraction
from itertools import chain
from typing import Any, Callable, Iterable, Optional

from .v5 import ActionArgument, CompiledPredicate, StateSpace
from ..ruby_marshal.types import (
    EncodedBytes, EncodedStr, Extended, HashWithDefault, RubyData, RubyModule,
    RubyObject, RubyRange, RubyRegexp, RubySet, RubyStruct, RubyTime,
    RubyUserDefined, RubyUserMarshal, Symbol, DistinctKey, UserClass,
    Value, WithIvars,
)


# Python writes Integers of at most 4300 digits as text (the default of
# sys.set_int_max_str_digits); a larger one is written in hex.
_HUGE = 10 ** 4300
# the canonical form: plain JSON data (None, bool, int, float, str, list, dict)
Canonical = Any
# called with a value of no known type: its canonical form, or NotImplemented
Hook = Callable[[Any], Any]


def _int(value: int) -> Canonical:
    return value if -_HUGE < value < _HUGE else {'_int_hex': hex(value)}


def _float(value: float) -> Canonical:
    if math.isnan(value):
        return {'_float': 'nan'}
    if math.isinf(value):
        return {'_float': 'inf' if value > 0 else '-inf'}
    if value == 0 and math.copysign(1, value) < 0:
        return {'_float': '-0.0'}
    return value


def _time(t: RubyTime) -> dict[str, Canonical]:
    offset, zone = to_canonical(t.utc_offset), t.zone   # valid Marshal may hold anything
    if zone is not None and not isinstance(zone, str):   # a String of any encoding: as is
        zone = to_canonical(zone)
    out = {'_time': [_int(t.sec), t.usec], 'nsec': t.nsec, 'utc_offset': offset,
           'utc': t.utc, 'zone': zone}
    sub = t.subsec
    if (sub * 1_000_000_000).denominator != 1:
        out['subsec'] = [sub.numerator, sub.denominator]
    return out


def _ivars(pairs: Iterable[tuple[object, Value]], hook: Optional[Hook]) -> dict[str, Canonical]:
    return {str(k): to_canonical(v, hook) for k, v in pairs}


# one branch per Ruby type, by type(value) read once (t): value is a Value
# (Any), as mypy does not narrow it through t
def to_canonical(value: Value, hook: Optional[Hook] = None) -> Canonical:  # noqa: C901
    """
    Return the canonical JSON-ready form of a decoded value.

    ``hook``, if given, is called first for every typed Roby object (classes
    with ``IVARS``); what it returns other than None replaces the default form.
    That form lists a typed object's fields, then the ivars it has no field
    for (``extra_ivars``, the members of a Struct likewise): so a dump of
    another Roby release shows all it holds, and a field its dump lacked
    shows the default it was given.
    """
    if value is None or value is True or value is False:
        return value
    t = type(value)
    if t is int:
        return value if -_HUGE < value < _HUGE else {'_int_hex': hex(value)}
    if t is str:
        return value
    if t is float:
        return _float(value)
    if t is list:
        return [to_canonical(v, hook) for v in value]
    if t is Symbol:
        return {'_sym': str(value)}
    if t is EncodedStr:
        return {'_str': str(value), 'encoding': value.encoding}
    if t is bytes:
        return {'_bytes_hex': value.hex(), 'encoding': 'ASCII-8BIT'}
    if t is EncodedBytes:
        return {'_bytes_hex': bytes(value).hex(), 'encoding': value.encoding}
    if t is dict or t is HashWithDefault:
        out = {'_hash': [[to_canonical(k.value if type(k) is DistinctKey else k, hook),
                          to_canonical(v, hook)] for k, v in value.items()]}
        if t is HashWithDefault:
            out['default'] = to_canonical(value.default, hook)
        return out
    if t is RubySet:
        return {'_set': [to_canonical(v, hook) for v in value]}
    if t is RubyTime:
        return _time(value)
    if t is Fraction:
        return {'_rational': [_int(value.numerator), _int(value.denominator)]}
    if t is RubyRange:
        return {'_range': [to_canonical(value.begin, hook), to_canonical(value.end, hook),
                           value.exclude_end]}
    if t is RubyRegexp:
        return {'_regexp': to_canonical(value.source, hook), 'options': value.options}
    if t is RubyModule:
        return {'_module': value.name, 'kind': value.kind}
    if t is RubyObject:
        return {'_object': str(value.class_name), 'ivars': _ivars(value.ivars.items(), hook)}
    if t is RubyStruct:
        return {'_struct': str(value.class_name),
                'members': _ivars(value.members.items(), hook)}
    if t is ActionArgument:
        members = ((name, getattr(value, name)) for name in ActionArgument.MEMBERS)
        return {'_struct': value.RUBY_CLASS,
                'members': _ivars(chain(members, value.extra_members), hook)}
    if t is RubyUserDefined:
        return {'_userdef': str(value.class_name), 'payload_hex': value.payload.hex(),
                'ivars': _ivars(value.ivars.items(), hook)}
    if t is StateSpace:
        return {'_userdef': value.ruby_class, 'payload_hex': value.payload.hex(),
                'ivars': {}, 'fields': _ivars(value.fields.items(), hook)}
    if t is RubyUserMarshal or t is CompiledPredicate:
        name = value.class_name if t is RubyUserMarshal else value.RUBY_CLASS
        return {'_usermarshal': str(name), 'data': to_canonical(value.data, hook)}
    if t is RubyData:
        return {'_data': str(value.class_name), 'data': to_canonical(value.data, hook)}
    if t is Extended:
        return {'_extended': [str(m) for m in value.modules],
                'value': to_canonical(value.value, hook)}
    if t is UserClass:
        return {'_user_class': str(value.class_name), 'value': to_canonical(value.value, hook)}
    if t is WithIvars:
        return {'_ivars': _ivars(value.ivars.items(), hook),
                'value': to_canonical(value.value, hook)}
    ivars = getattr(t, 'IVARS', None)
    if ivars is not None:
        if hook is not None:
            out = hook(value)
            if out is not None:
                return out
        return {'_object': t.RUBY_CLASS, 'ivars': _ivars(chain(
            zip(ivars, (getattr(value, name) for name in t.FIELDS)), value.extra_ivars), hook)}
    raise TypeError(f'no canonical form for {t.__name__}')
