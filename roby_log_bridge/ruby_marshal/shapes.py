# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Shape checks of decoded values, for what reads them above the decoder.

Valid Marshal may hold anything where Roby writes an Array of ids: the plan
model and the mapping check what they read with ``expect`` and name what
they found with ``describe``, so a warning says what was wrong, in Ruby terms.
"""

from typing import TypeVar

T = TypeVar('T')

_NAMES = {int: 'an Integer', float: 'a Float', str: 'a String', bool: 'a boolean',
          list: 'an Array', dict: 'a Hash', type(None): 'nil'}


class UnexpectedShape(ValueError):
    """A decoded value is not of the type its place in a Roby dump requires."""


def describe(value: object) -> str:
    """Name the type of a decoded value as Ruby would (for warnings)."""
    t = type(value)
    name = getattr(t, 'RUBY_CLASS', None) or getattr(value, 'class_name', None)
    if name is not None:
        name = str(name).removeprefix('Roby::DRoby::V5::')
        ivars = getattr(value, 'ivars', None)
        if t.__name__ == 'RubyObject' and name.endswith('::DRoby') and ivars:
            # a dump of a newer Roby or of a plugin: its ivars are not the known ones
            return f"a {name} of other ivars ({', '.join(map(str, ivars))})"
        return f'a {name}'
    return _NAMES.get(t) or f'a {t.__name__.removeprefix("Ruby")}'


def expect(value: object, types: 'type[T] | tuple[type[T], ...]', what: str,
           optional: bool = True) -> 'T | None':
    """Return value if it is one of types (or nil when optional); else raise UnexpectedShape."""
    if isinstance(value, types) or (optional and value is None):
        return value
    names = types if isinstance(types, tuple) else (types,)
    wanted = ' or '.join(getattr(t, 'RUBY_CLASS', None) and
                         f'a {getattr(t, "RUBY_CLASS").removeprefix("Roby::DRoby::V5::")}'
                         or _NAMES.get(t, t.__name__) for t in names)
    raise UnexpectedShape(f'{what} is {describe(value)}, not {wanted}')
