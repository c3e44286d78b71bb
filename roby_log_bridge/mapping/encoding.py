# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Compact JSON text of canonical values, the payloads of the String topics.

``json_encoder()`` gives ``encode(value, hook)``, equal to
``dumps(to_canonical(value, hook))``: the compiled ``_cjson`` extension when
it was built (one pass, no intermediate dicts), else that Python expression.
"""

import json

from ..canonical import to_canonical
from ..droby.v5 import OBJECT_CLASSES
from ..ruby_marshal.types import DistinctKey, HashWithDefault, Symbol

try:
    from ._cjson import Encoder as _CEncoder
except ImportError:  # not built: no compiler when the package was installed
    _CEncoder = None

AVAILABLE = _CEncoder is not None

# Payloads are compact JSON (NaN-free: canonical JSON has no NaN); one encoder serves all.
dumps = json.JSONEncoder(ensure_ascii=False, separators=(',', ':')).encode


def python_json(value, hook=None):
    """Return ``dumps(to_canonical(value, hook))``: the canonical form as compact JSON."""
    return dumps(to_canonical(value, hook))


def python_json_in(head, key, value, hook=None):
    """Return the JSON of ``head`` (plain data) with ``key``: the canonical form of value."""
    if key in head:
        raise ValueError('key already in head')
    return dumps(dict(head, **{key: to_canonical(value, hook)}))


def json_encoder(refs=None):
    """
    Return ``(encode, encode_in)``, equal to ``python_json`` and ``python_json_in``.

    They are compiled when built. A value the compiled encoder refuses (a
    string with a lone surrogate, say) is left to the Python walk, whose
    result or error is then the answer. ``refs``: ``(DRobyID, RemoteDRobyID,
    objects, models, kinds)``, so that the compiled encoder writes the references to
    the objects of a plan itself, as the hook would (see ``values.REF_KINDS``).
    """
    if not AVAILABLE:
        return python_json, python_json_in
    encoder = _CEncoder(Symbol, DistinctKey, HashWithDefault, frozenset(OBJECT_CLASSES),
                        to_canonical)
    if refs is not None:
        encoder.set_refs(*refs)

    def encode(value, hook=None):
        try:
            return encoder.encode(value, hook)
        except (TypeError, ValueError, RecursionError):
            return python_json(value, hook)

    def encode_in(head, key, value, hook=None):
        try:
            return encoder.encode_in(head, key, value, hook)
        except (TypeError, ValueError, RecursionError):
            return python_json_in(head, key, value, hook)
    return encode, encode_in
