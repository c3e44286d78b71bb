# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Ruby Marshal 4.8: decoding (``loads``, ``make_loads``) and encoding (``dumps``).

Two decoders give the same objects: the compiled one (``compiled.py``), used
when it was built, and the pure-Python one (``decoder.py``), the fallback.
``ROBY_LOG_BRIDGE_DECODER=python`` (or ``c``) forces one of them.
"""

import os
from typing import Any, Callable, Optional

from . import compiled, decoder
from .decoder import ClassRegistry, DEFAULT_MAX_DEPTH, EMPTY_REGISTRY
from .encoder import dumps
from .expansion import bounded
from .types import Symbol

IMPLEMENTATIONS = ('c', 'python')


def default_implementation() -> str:
    """Return the decoder to use: the environment's choice, else the fastest built."""
    chosen = os.environ.get('ROBY_LOG_BRIDGE_DECODER')
    if chosen:
        if chosen not in IMPLEMENTATIONS:
            raise ValueError(f'ROBY_LOG_BRIDGE_DECODER={chosen!r}: expected c or python')
        return chosen
    return 'c' if compiled.AVAILABLE else 'python'


def make_loads(registry: Optional[ClassRegistry] = None, max_depth: int = DEFAULT_MAX_DEPTH,
               implementation: Optional[str] = None,
               expansion: Optional[tuple[int, int]] = None) -> Callable[[bytes], Any]:
    """
    Return ``loads(data)`` for many dumps decoded with one registry.

    ``expansion``: ``(base, per_byte)``: a dump whose value, links expanded, is
    larger than base + per_byte x its size, or deeper than max_depth, raises
    DecodeError (expansion.py; both decoders count alike).
    """
    registry = registry or EMPTY_REGISTRY
    if (implementation or default_implementation()) == 'c':
        return compiled.make_loads(registry, max_depth, expansion)
    symbol_cache: dict[bytes, Symbol] = {}

    def loads(data: bytes) -> Any:
        return decoder.loads(data, registry, max_depth, symbol_cache)
    return loads if expansion is None else bounded(loads, expansion, max_depth)


def loads(data: bytes, registry: Optional[ClassRegistry] = None,
          max_depth: int = DEFAULT_MAX_DEPTH,
          expansion: Optional[tuple[int, int]] = None) -> Any:
    """Decode one Marshal dump (bytes) and return its value."""
    return make_loads(registry, max_depth, expansion=expansion)(data)


__all__ = ['ClassRegistry', 'DEFAULT_MAX_DEPTH', 'IMPLEMENTATIONS', 'default_implementation',
           'dumps', 'loads', 'make_loads']
