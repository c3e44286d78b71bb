# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: our Marshal decoders against Ruby's, on the same chunks of long.log.

Prints each time and its ratio to Ruby's (targets: pure Python at most 2.5x,
compiled at most 0.33x). This machine's speed drifts by up to a third from
minute to minute, so each round times Ruby and every decoder back to back,
and the ratios are of the best time of each over the rounds (as ``timeit``
does); the spread of each is printed too.
Usage: python bench/decode.py [LOG or LOG.xz] [--rounds N]
"""

import argparse
import time

from common import long_log, ruby_decode_seconds
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal import compiled, IMPLEMENTATIONS, make_loads

TARGETS = {'c': 0.33, 'python': 2.5}
NAMES = {'ruby': 'ruby Marshal.load', 'c': 'compiled (C)', 'python': 'pure Python'}


def time_decoder(implementation, chunks, messages):
    """Return the seconds one decoder takes over all chunks (checked against Ruby)."""
    loads = make_loads(REGISTRY, implementation=implementation)
    start = time.perf_counter()
    decoded = sum(len(loads(c)) // 4 for c in chunks)
    seconds = time.perf_counter() - start
    assert decoded == messages, (decoded, messages)
    return seconds


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--rounds', type=int, default=3)
    args = parser.parse_args()
    log = long_log(args.log)
    chunks = [payload for _, _, payload in LogReader(log).chunks()]
    implementations = [i for i in IMPLEMENTATIONS if i != 'c' or compiled.AVAILABLE]
    times = {name: [] for name in ['ruby', *implementations]}
    messages = None
    for _ in range(args.rounds):
        ruby = ruby_decode_seconds(log)
        messages = ruby['messages']
        times['ruby'].append(ruby['seconds'])
        for implementation in implementations:
            times[implementation].append(time_decoder(implementation, chunks, messages))
    print(f'log: {log} ({len(chunks)} cycles, {messages} messages), '
          f'best of {args.rounds} interleaved rounds')
    if not compiled.AVAILABLE:
        print('compiled (C): not built')
    ruby = min(times['ruby'])
    for name, seconds in times.items():
        best = min(seconds)
        spread = ', '.join(f'{s:.2f}' for s in seconds)
        line = f'{NAMES[name]}: {best:.2f} s (rounds: {spread})'
        if name != 'ruby':
            ratio = best / ruby
            target = TARGETS[name]
            line += (f' = {ratio:.2f}x Ruby (target {target}x: '
                     f'{"met" if ratio <= target else "NOT met"})')
        print(line)


if __name__ == '__main__':
    main()
