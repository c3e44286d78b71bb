# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Compact JSON text of canonical values, the payloads of the String topics.

``JsonEncoder().encode(value, hook)`` is equal to
``dumps(to_canonical(value, hook))``: the compiled ``_cjson`` extension when
it was built (one pass, no intermediate dicts), else that Python expression.
"""

import json
from typing import Any, Callable, Optional

from ..droby.canonical import Hook, to_canonical
from ..droby.v5 import OBJECT_CLASSES
from ..ruby_marshal.types import DistinctKey, HashWithDefault, RubySet, Symbol

_CEncoder: Optional[type['_cjson.Encoder']]
try:
    from . import _cjson
    _CEncoder = _cjson.Encoder
except ImportError:  # not built: no compiler when the package was installed
    _CEncoder = None

AVAILABLE = _CEncoder is not None
# _cjson.Encoder.log_run: (messages, start, routes, cycle, cycle_index, log_name,
# log_type, out) -> (index where it stopped, content error or None)
LogRun = Callable[[list[Any], int, dict[str, Any], int, Optional[int], str, str, list[Any]],
                  tuple[int, Optional[Exception]]]

# Payloads are compact JSON (NaN-free: canonical JSON has no NaN); one encoder serves all.
dumps = json.JSONEncoder(ensure_ascii=False, separators=(',', ':')).encode


def python_json(value: object, hook: Optional[Hook] = None) -> str:
    """Return ``dumps(to_canonical(value, hook))``: the canonical form as compact JSON."""
    return dumps(to_canonical(value, hook))


def python_json_in(head: dict[str, Any], key: str, value: object,
                   hook: Optional[Hook] = None) -> str:
    """Return the JSON of ``head`` (plain data) with ``key``: the canonical form of value."""
    if key in head:
        raise ValueError('key already in head')
    return dumps(dict(head, **{key: to_canonical(value, hook)}))


def python_json_with(head: dict[str, Any], key: str, value: object,
                     hook: Optional[Hook] = None) -> str:
    """Return the JSON of ``head`` with its ``key`` (a placeholder) the canonical form of value."""
    if key not in head:
        raise ValueError('key not in head')
    return dumps(dict(head, **{key: to_canonical(value, hook)}))


def python_log_json(name: str, sec: int, usec: int, cycle: Any, cycle_index: Any,
                    args: object, hook: Optional[Hook] = None) -> str:
    """Return the log topic's JSON of a message: its name, log time, cycle, then its args."""
    return python_json_in({'name': name, 'time': sec + usec / 1e6, 'cycle': cycle,
                           'cycle_index': cycle_index}, 'args', args, hook)


class JsonEncoder:
    """
    The compiled encoder, with the Python walk for what it refuses.

    ``encode``, ``encode_in``, ``encode_with`` and ``encode_log`` equal
    ``python_json``, ``python_json_in``, ``python_json_with`` and
    ``python_log_json``. They are compiled when built. A value the compiled encoder refuses (a
    string with a lone surrogate, say) is left to the Python walk, whose
    result or error is then the answer; ``fallbacks`` counts those values,
    so a test can tell that real data never takes the slow path. ``refs``:
    ``(DRobyID, RemoteDRobyID, objects, models, kinds, EventDump, RubyTime)``,
    so that the compiled encoder writes the references to the objects of a
    plan itself, and the events they emitted, as the hook would (see
    ``values.REF_KINDS``).
    """

    def __init__(self, refs: Optional[tuple[Any, ...]] = None) -> None:
        self.fallbacks = 0
        self._compiled = None if _CEncoder is None else _CEncoder(
            Symbol, DistinctKey, HashWithDefault, RubySet, frozenset(OBJECT_CLASSES),
            to_canonical)
        if self._compiled is not None and refs is not None:
            self._compiled.set_refs(*refs)

    def encode(self, value: object, hook: Optional[Hook] = None) -> str:
        """Return ``python_json(value, hook)``."""
        if self._compiled is not None:
            try:
                return self._compiled.encode(value, hook)
            except (TypeError, ValueError, RecursionError):
                self.fallbacks += 1
        return python_json(value, hook)

    def encode_in(self, head: dict[str, Any], key: str, value: object,
                  hook: Optional[Hook] = None) -> str:
        """Return ``python_json_in(head, key, value, hook)``."""
        if self._compiled is not None:
            try:
                return self._compiled.encode_in(head, key, value, hook)
            except (TypeError, ValueError, RecursionError):
                self.fallbacks += 1
        return python_json_in(head, key, value, hook)

    def encode_with(self, head: dict[str, Any], key: str, value: object,
                    hook: Optional[Hook] = None) -> str:
        """Return ``python_json_with(head, key, value, hook)``."""
        if self._compiled is not None:
            try:
                return self._compiled.encode_with(head, key, value, hook)
            except (TypeError, ValueError, RecursionError):
                self.fallbacks += 1
        return python_json_with(head, key, value, hook)

    def encode_log(self, name: str, sec: int, usec: int, cycle: Any, cycle_index: Any,
                   args: object, hook: Optional[Hook] = None) -> str:
        """Return ``python_log_json(name, sec, usec, cycle, cycle_index, args, hook)``."""
        if self._compiled is not None:
            try:
                return self._compiled.encode_log(name, sec, usec, cycle, cycle_index, args,
                                                 hook)
            except (TypeError, ValueError, RecursionError):
                return self._refused_log(name, sec, usec, cycle, cycle_index, args, hook)
        return python_log_json(name, sec, usec, cycle, cycle_index, args, hook)

    def _refused_log(self, name: str, sec: int, usec: int, cycle: Any, cycle_index: Any,
                     args: object, hook: Optional[Hook] = None) -> str:
        """Return what encode_log gives for args the compiled encoder refused."""
        self.fallbacks += 1
        return python_log_json(name, sec, usec, cycle, cycle_index, args, hook)

    def log_run(self, message_type: type, out_type: type, as_is: object,
                errors: tuple[type[Exception], ...], hook: Hook) -> Optional[LogRun]:
        """
        Return the compiled loop of ``Mapper.map_cycle`` over messages logged as is.

        None when the encoder is not built (the mapping's Python loop then
        does it all). Their texts are ``encode_log``'s with this hook.
        """
        if self._compiled is None:
            return None
        self._compiled.set_log_run(message_type, out_type, as_is, errors, self._refused_log,
                                   hook)
        return self._compiled.log_run
