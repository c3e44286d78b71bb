# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: our Marshal decoders against Ruby's, on the same chunks of long.log.

Prints each time and its ratio to Ruby's (targets: pure Python at most 2.5x,
compiled at most 0.33x). This machine's speed drifts by up to a third from
minute to minute, and not by the same amount for Ruby and for Python: timing
each over the whole log, even back to back, compared different moments. So
the log is cut into segments of consecutive chunks, and each segment is
decoded by Ruby (one process that waits for the ranges to time,
``bench/ruby_decode.rb --serve``) and by each of our decoders moments apart,
the order alternating from segment to segment. A round is one pass over all
segments; its ratio is a decoder's total over Ruby's. The ratio given is the
median of the rounds' ratios; every round is printed.
Usage: python bench/decode.py [LOG or LOG.xz] [--rounds N] [--segments N]
"""

import argparse
import json
import statistics
import subprocess
import time

from common import BENCH, long_log
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal import compiled, IMPLEMENTATIONS, make_loads

TARGETS = {'c': 0.33, 'python': 2.5}
NAMES = {'ruby': 'ruby Marshal.load', 'c': 'compiled (C)', 'python': 'pure Python'}


class RubyDecoder:
    """Ruby's decode of the log's chunks, timed by range in a waiting process."""

    def __init__(self, log):
        self.process = subprocess.Popen(
            ['ruby', str(BENCH / 'ruby_decode.rb'), str(log), '--serve'],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.chunks = json.loads(self.process.stdout.readline())['chunks']

    def time(self, first, end):
        """Return (seconds, messages) of decoding chunks first to end (excluded)."""
        self.process.stdin.write(f'{first} {end}\n')
        self.process.stdin.flush()
        answer = json.loads(self.process.stdout.readline())
        return answer['seconds'], answer['messages']

    def close(self):
        """End the Ruby process."""
        self.process.stdin.close()
        self.process.wait()


def time_decoder(loads, chunks):
    """Return (seconds, messages) of decoding chunks with one decoder."""
    start = time.perf_counter()
    messages = sum(len(loads(c)) // 4 for c in chunks)
    return time.perf_counter() - start, messages


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--segments', type=int, default=10)
    args = parser.parse_args()
    log = long_log(args.log)
    chunks = [payload for _, _, payload in LogReader(log).chunks()]
    implementations = [i for i in IMPLEMENTATIONS if i != 'c' or compiled.AVAILABLE]
    bounds = [len(chunks) * k // args.segments for k in range(args.segments + 1)]
    times = {name: [] for name in ['ruby', *implementations]}
    ruby = RubyDecoder(log)
    assert ruby.chunks == len(chunks), (ruby.chunks, len(chunks))
    try:
        for round_ in range(args.rounds):
            loads = {i: make_loads(REGISTRY, implementation=i) for i in implementations}
            total = dict.fromkeys(times, 0.0)
            for k, (first, end) in enumerate(zip(bounds, bounds[1:])):
                order = ['ruby', *implementations]
                if (k + round_) % 2:
                    order.reverse()
                counts = set()
                for name in order:
                    seconds, messages = (ruby.time(first, end) if name == 'ruby' else
                                         time_decoder(loads[name], chunks[first:end]))
                    total[name] += seconds
                    counts.add(messages)
                assert len(counts) == 1, counts
            for name, seconds in total.items():
                times[name].append(seconds)
    finally:
        ruby.close()
    print(f'log: {log} ({len(chunks)} cycles), {args.rounds} rounds of {args.segments} '
          f'segments, each decoded by Ruby and by each decoder in turn')
    if not compiled.AVAILABLE:
        print('compiled (C): not built')
    for name, seconds in times.items():
        line = f'{NAMES[name]}: ' + ', '.join(f'{s:.2f}' for s in seconds) + ' s'
        if name != 'ruby':
            ratios = [s / r for s, r in zip(seconds, times['ruby'])]
            ratio = statistics.median(ratios)
            target = TARGETS[name]
            line += (f' = {", ".join(f"{r:.2f}x" for r in ratios)} Ruby, median '
                     f'{ratio:.2f}x (target {target}x: {"met" if ratio <= target else "NOT met"})')
        print(line)


if __name__ == '__main__':
    main()
