# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A bound on the work a decoded dump can ask for.

Marshal links let a few hundred bytes denote a value of 10^10 nodes (arrays
sharing arrays) or one that contains itself. Everything after the decoder
(canonical JSON, the mapping, the plan model) walks values as trees, so a
dump is refused when its value, links expanded, has more nodes than
``EXPANSION_BASE + EXPANSION_PER_BYTE`` x its size, or is deeper than the
decoder's own nesting bound.

The compiled decoder keeps this bound while decoding (each container knows its
size and height once built, _cdecoder.c); the pure decoder walks the value
after decoding (``walk``), as counting in its hot loop would cost it more than
the walk (its every value, against the walk's every container). Both count the
same: a value and its referents as ``gc.get_referents`` gives them, a
container among them (tracked by the collector, not a class) with its own
(test_expansion.py checks it on every corpus chunk); only a top value the
collector does not track (a Hash of leaves) is one value to the compiled
decoder, at most one per byte to the walk: never near the bound.
"""

import gc
from itertools import filterfalse
from typing import Any, Callable

from ..errors import DecodeError

# Real chunks expand to at most 0.44 values per byte (every corpus, counted
# as here): a margin of 9x, as much as a chunk without links may hold (1
# value per byte), and room for small chunks.
EXPANSION_PER_BYTE = 4
EXPANSION_BASE = 1_000_000
EXPANSION = (EXPANSION_BASE, EXPANSION_PER_BYTE)

_referents = gc.get_referents
_is_container = gc.is_tracked   # str, bytes, int, float, None: untracked leaves
# an object's class is among what it holds: classes are callable, decoded values not
_is_class = callable


def containers(values: list[Any]) -> list[Any]:
    """Return the containers among values (what a walk goes into): tracked, and no class."""
    return list(filterfalse(_is_class, filter(_is_container, values)))


def walk(value: object, limit: int, max_depth: int) -> tuple[int, int]:
    """
    Return the size and depth of value, links expanded; DecodeError past a bound.

    Breadth first, one level at a time through ``gc.get_referents`` (what each
    container holds, in C); it stops as soon as a bound is passed: its cost is
    bounded too.
    """
    level = [value]
    count = 1
    depth = 0
    while level:
        depth += 1
        if depth > max_depth:
            raise DecodeError(f'the chunk nests deeper than {max_depth} levels once '
                              'its links are expanded (a value that contains itself?)', offset=0)
        held = _referents(*level)
        count += len(held)
        if count > limit:
            raise DecodeError(f'the chunk expands to more than {limit} values (shared '
                              'links): refused', offset=0)
        level = containers(held)
    return count, depth


def bounded(loads: Callable[[bytes], Any], expansion: tuple[int, int],
            max_depth: int) -> Callable[[bytes], Any]:
    """Return ``loads`` checked by ``walk``: the bound of a decoder that does not keep it."""
    base, per_byte = expansion

    def checked(data: bytes) -> Any:
        value = loads(data)
        walk(value, base + per_byte * len(data), max_depth)
        return value
    return checked
