# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Python values for Ruby objects that have no exact Python counterpart.

Mapping: nil/true/false/Integer/Float/Array map to None/bool/int/float/list;
a Hash is a dict (``HashWithDefault`` when it has a default value); a UTF-8
String is ``str``, an ASCII-8BIT (binary) String is ``bytes``, a String in
another encoding is ``EncodedStr`` (or ``EncodedBytes`` when its bytes are not
valid in that encoding). Everything else has a class here.
"""

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Union

# A decoded value: one of the above, or an object of a type a ClassRegistry
# gives, which may be any; what reads one checks it (shapes.py)
Value = Any


class Symbol(str):
    """A Ruby Symbol: a str, so it compares and hashes like its name."""

    __slots__ = ()

    def __repr__(self) -> str:
        return f':{str.__str__(self)}'


class EncodedStr(str):
    """A Ruby String in a text encoding other than UTF-8 (e.g. US-ASCII)."""

    __slots__ = ('encoding',)
    encoding: str

    def __new__(cls, text: str, encoding: str) -> 'EncodedStr':
        obj = super().__new__(cls, text)
        obj.encoding = encoding
        return obj

    def __reduce__(self) -> tuple[type['EncodedStr'], tuple[str, str]]:
        return (EncodedStr, (str(self), self.encoding))


class EncodedBytes(bytes):
    """A Ruby String whose bytes are not valid in its declared encoding."""

    encoding: str

    def __new__(cls, data: bytes, encoding: str) -> 'EncodedBytes':
        obj = super().__new__(cls, data)
        obj.encoding = encoding
        return obj

    def __reduce__(self) -> tuple[type['EncodedBytes'], tuple[bytes, str]]:
        return (EncodedBytes, (bytes(self), self.encoding))


class HashWithDefault(dict[Value, Value]):
    """A Ruby Hash dumped with a default value (Marshal type ``}``)."""

    __slots__ = ('default',)

    def __init__(self, *args: Any, default: Value = None) -> None:
        super().__init__(*args)
        self.default = default


class RubySet(list[Value]):
    """The elements of a Ruby Set, in insertion order."""

    __slots__ = ()


@dataclass(eq=False, slots=True)
class DistinctKey:
    """
    A Hash key that Python cannot use as is, compared by identity.

    Either unhashable (an Array or a Hash), or equal in Python to another key
    that Ruby keeps apart (``false`` and ``0``, ``1`` and ``1.0``, ``:a`` and
    ``"a"``).
    """

    value: Value


@dataclass(eq=False, slots=True)
class RubyObject:
    """An object of a class the decoder has no Python type for."""

    class_name: str
    ivars: dict[str, Value] = field(default_factory=dict)


@dataclass(eq=False, slots=True)
class RubyStruct:
    """A Ruby Struct instance of a class without a Python type."""

    class_name: str
    members: dict[str, Value] = field(default_factory=dict)


@dataclass(eq=False, slots=True)
class RubyUserDefined:
    """An object dumped with ``_dump`` (type ``u``) of an unknown class."""

    class_name: str
    payload: bytes
    ivars: dict[str, Value] = field(default_factory=dict)


@dataclass(eq=False, slots=True)
class RubyUserMarshal:
    """An object dumped with ``marshal_dump`` (type ``U``) of an unknown class."""

    class_name: str
    data: Value = None


@dataclass(eq=False, slots=True)
class RubyData:
    """A T_DATA object dumped with ``_dump_data`` (type ``d``)."""

    class_name: str
    data: Value = None


@dataclass(frozen=True, slots=True)
class RubyModule:
    """A reference to a Ruby Class (``c``) or Module (``m``, old ``M``)."""

    name: str
    kind: str = 'class'


@dataclass(frozen=True, slots=True)
class RubyRegexp:
    """A Regexp, kept as its source and option flags (never compiled)."""

    source: Union[str, bytes]
    options: int


@dataclass(frozen=True, slots=True)
class RubyRange:
    """A Ruby Range."""

    begin: Value
    end: Value
    exclude_end: bool


@dataclass(eq=False, slots=True)
class Extended:
    """An object extended with modules (Marshal type ``e``)."""

    modules: list[str]
    value: Value


@dataclass(eq=False, slots=True)
class UserClass:
    """An instance of a user subclass of String, Array, Hash or Regexp (``C``)."""

    class_name: str
    value: Value


@dataclass(eq=False, slots=True)
class WithIvars:
    """A value carrying instance variables other than its encoding."""

    value: Value
    ivars: dict[str, Value]


@dataclass(frozen=True, slots=True)
class RubyTime:
    """
    A Ruby Time, exact to the nanosecond fraction Marshal stores.

    ``sec`` is the Unix time, ``usec`` the microseconds and ``nano`` the
    nanoseconds below the microsecond (a Fraction when Ruby had one).
    """

    sec: int
    usec: int
    nano: Union[int, Fraction] = 0
    utc: bool = False
    utc_offset: Value = 0
    zone: Value = None

    @property
    def subsec(self) -> Fraction:
        """Return the fractional second, exact."""
        return Fraction(self.usec, 1_000_000) + Fraction(self.nano) / 1_000_000_000

    @property
    def nsec(self) -> int:
        """Whole nanoseconds within the second, as Ruby's Time#nsec."""
        return self.usec * 1000 + int(self.nano)

    def to_float(self) -> float:
        """Seconds since the epoch as a float."""
        return self.sec + self.usec / 1e6 + float(self.nano) / 1e9
