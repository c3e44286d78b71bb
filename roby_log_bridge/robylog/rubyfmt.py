# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Ruby's ``format('%.Nf', float)``, digit for digit.

Ruby rounds with its own dtoa (David Gay's, as patched by Ruby): a first
try in double arithmetic that, when the digit after the last one is within
its error bound of a half, rounds that "half" to even instead of looking at
the exact value. So Ruby prints ``'%.3f' % 2.0005`` as ``2.000`` where C
and Python print ``2.001``. Roby's reports (``roby-log stats``, the
timepoint analysis) are printed that way; byte-for-byte parity needs the
same rounding. This follows the steps of David Gay's dtoa in mode 3
(ndigits past the decimal point) as Ruby builds it (missing/dtoa.c, with
Ruby's ``half`` patch), in Python floats and exact Fractions; the tests
check it against ruby itself.
"""

import math
from fractions import Fraction
from typing import Optional, Union

_TENS = [10.0 ** i for i in range(23)]
_BIG_TENS = (1e16, 1e32, 1e64, 1e128, 1e256)
_QUICK_MAX = 14


def _decimal_exponent(d: float) -> tuple[int, bool]:
    """Dtoa's estimate of floor(log10(d)) and whether it still needs checking."""
    mantissa, exp = math.frexp(d)   # d = mantissa * 2**exp, mantissa in [0.5, 1)
    d2, i = mantissa * 2.0, exp - 1
    ds = (d2 - 1.5) * 0.289529654602168 + 0.1760912590558 + i * 0.301029995663981
    k = math.floor(ds)
    if 0 <= k <= 22:
        if d < _TENS[k]:
            k -= 1
        return k, False
    return k, True


def _quick(d: float, ndigits: int, k: int, k_check: bool) -> tuple[Optional[int], bool]:
    """
    Dtoa's double-arithmetic try: ``(q, half)``, q in units of 10**-ndigits.

    ``q`` is None when the exact computation must decide; ``half`` then
    says the try saw a tie on an even digit.
    """
    ilim = ndigits + k + 1
    if not 0 <= ilim <= _QUICK_MAX:
        return None, False
    factors = [_BIG_TENS[i] for i in range(len(_BIG_TENS)) if abs(k) >> 4 >> i & 1]
    ieps = 2 + len(factors)
    if k > 0:
        ds = _TENS[k & 0xf]
        for factor in factors:
            ds *= factor
        d /= ds
    elif k < 0:
        d *= _TENS[-k & 0xf]
        for factor in factors:
            d *= factor
    if k_check and d < 1.0 and ilim > 0:
        if ilim - 1 <= 0:
            return None, False
        ilim -= 1
        d *= 10.0
        ieps += 1
    eps = math.ldexp(ieps * d + 7.0, -52)
    if ilim == 0:
        d -= 5.0
        if d > eps:
            return 1, False
        if d < -eps:
            return 0, False
        return None, False
    eps *= _TENS[ilim - 1]
    q = 0
    for i in range(1, ilim + 1):
        digit = int(d)
        d -= digit
        q = q * 10 + digit
        if not d:   # exact: the remaining digits are zeros
            return q * 10 ** (ilim - i), False
        if i < ilim:
            d *= 10.0
    if d > 0.5 + eps:
        return q + 1, False
    if d < 0.5 - eps:
        return q, False
    if q & 1:
        return q + 1, False
    return None, True


def _exact(x: float, ndigits: int, half: bool) -> int:
    """Compute Q = x * 10**ndigits exactly, rounded as dtoa does."""
    scaled: Fraction = Fraction(x) * 10 ** ndigits
    q = math.floor(scaled)
    rem = scaled - q
    if q == 0:
        # fcvt style: one digit or none; an exact half gives none
        return 1 if rem > Fraction(1, 2) else 0
    twice = 2 * rem
    if twice > 1 or (twice == 1 and q & 1):
        if not half:
            return q + 1
        digits = str(q)
        stripped = digits.rstrip('9')
        if not stripped:
            return q + 1
        last = int(stripped[-1])
        if last & 1:
            return q + 1
        zeros: int = 10 ** (len(digits) - len(stripped))
        return int(stripped) * zeros
    return q


def format_fixed(value: Union[float, Fraction], ndigits: int) -> str:
    """Return ``format('%.<ndigits>f', value)`` as Ruby prints it."""
    value = float(value)
    if math.isnan(value):
        return 'NaN'
    if math.isinf(value):
        return '-Inf' if value < 0 else 'Inf'
    sign = '-' if math.copysign(1.0, value) < 0 else ''
    d = abs(value)
    q: Optional[int]
    if d == 0.0:
        q = 0
    else:
        k, k_check = _decimal_exponent(d)
        q, half = _quick(d, ndigits, k, k_check)
        if q is None:
            q = _exact(d, ndigits, half)
    text = str(q).rjust(ndigits + 1, '0')
    if ndigits:
        text = text[:-ndigits] + '.' + text[-ndigits:]
    return sign + text


def format_int(value: Union[float, Fraction]) -> str:
    """Return ``format('%i', value)``: Integers as they are, Floats truncated."""
    return str(int(value))
