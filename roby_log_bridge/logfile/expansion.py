# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A bound on the work a decoded chunk can ask for.

Marshal links let a few hundred bytes denote a value of 10^10 nodes (arrays
sharing arrays) or one that contains itself. Everything after the decoder
(canonical JSON, the mapping, the plan model) walks values as trees, so a
chunk is refused when its value, links expanded, has more nodes than
``EXPANSION_BASE + EXPANSION_PER_BYTE`` x its size, or is deeper than the
decoder's own nesting bound. The walk is breadth first, one level at a time
through ``gc.get_referents`` (what each container holds, in C), and stops as
soon as the bound is passed: its cost is bounded too.
"""

import gc
from itertools import filterfalse

from ..errors import DecodeError
from ..ruby_marshal import DEFAULT_MAX_DEPTH

# Real chunks expand to at most 0.44 values per byte (every corpus, counted
# as here): a margin of 9x, as much as a chunk without links may hold (1
# value per byte), and room for small chunks.
EXPANSION_PER_BYTE = 4
EXPANSION_BASE = 1_000_000

_referents = gc.get_referents
_is_container = gc.is_tracked   # str, bytes, int, float, None: untracked leaves
# an object's class is among what it holds: classes are callable, decoded values not
_is_class = callable


def check_expansion(value, size, max_depth=DEFAULT_MAX_DEPTH):
    """Raise DecodeError when value, links expanded, is too large for a chunk of size bytes."""
    limit = EXPANSION_BASE + EXPANSION_PER_BYTE * size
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
        level = list(filterfalse(_is_class, filter(_is_container, held)))
