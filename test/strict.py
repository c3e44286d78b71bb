# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Type-strict equality of JSON-like values: 1, 1.0 and True all differ."""


def first_difference(a, b, path='$'):
    """Return the path of the first difference between a and b, or None."""
    if type(a) is not type(b):
        return f'{path}: {type(a).__name__} {a!r:.80} != {type(b).__name__} {b!r:.80}'
    if isinstance(a, dict):
        if list(a) != list(b) and set(a) != set(b):
            return f'{path}: keys {sorted(a)} != {sorted(b)}'
        for k in a:
            d = first_difference(a[k], b[k], f'{path}.{k}')
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f'{path}: length {len(a)} != {len(b)}'
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f'{path}[{i}]')
            if d:
                return d
        return None
    return None if a == b else f'{path}: {a!r:.80} != {b!r:.80}'
