# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Ruby's ``format('%.Nf')``, checked against Ruby itself (the oracle)."""

import random
import struct
import subprocess

from conftest import corpus_log, SCENARIOS
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.index import index_entry
from roby_log_bridge.robylog.rubyfmt import format_fixed, format_int

DIGITS = (0, 1, 2, 3, 5)


def _corpus_floats():
    """Every Float of the corpus' cycle_end timings: what stats prints."""
    values = []
    for name in SCENARIOS:
        for cycle in LogReader(corpus_log(name)).cycles():
            entry = index_entry(cycle)
            values += [v for v in entry.values() if isinstance(v, float)]
    return values


def _values():
    rng = random.Random(17)
    values = [k / 2000 for k in range(4000)] + [k / 20000 for k in range(4000)]
    values += [rng.randint(0, 10 ** 6) / 10 ** rng.randint(0, 7)
               + rng.choice((0, 5e-4, 5e-5, 5e-3)) for _ in range(4000)]
    values += [struct.unpack('<d', struct.pack('<Q', rng.getrandbits(62)))[0]
               for _ in range(1000)]
    values += [rng.uniform(0, 3) for _ in range(2000)] + _corpus_floats()
    values += [-v for v in values[:500]] + [0.0, -0.0, 5e-324, 1e15 + 0.5, 2.0 ** 60]
    return values


def test_format_fixed_is_rubys(ruby):
    values = _values()
    script = ('STDIN.each_line { |l| f = Float(l); '
              'puts [0, 1, 2, 3, 5].map { |n| format("%.#{n}f", f) }.join(" ") }')
    out = subprocess.run([ruby, '-e', script], input='\n'.join(map(repr, values)),
                         capture_output=True, text=True, check=True).stdout.splitlines()
    assert len(out) == len(values)
    ours = [' '.join(format_fixed(v, n) for n in DIGITS) for v in values]
    mismatches = [(v, r, o) for v, r, o in zip(values, out, ours) if r != o]
    assert not mismatches[:10]
    # Ruby's rounding is not C's: the plain Python formatting would differ
    plain = [' '.join('%.*f' % (n, v) for n in DIGITS) for v in values]
    assert sum(r != p for r, p in zip(out, plain)) > 100


def test_format_int_truncates_like_ruby(ruby):
    values = [5.99, -5.99, 0.5, 7, 123456.7]
    out = subprocess.run([ruby, '-e', 'puts [5.99, -5.99, 0.5, 7, 123456.7].map { |v| '
                          'format("%i", v) }'], capture_output=True, text=True,
                         check=True).stdout.split()
    assert [format_int(v) for v in values] == out
