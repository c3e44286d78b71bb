# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: our Marshal decoders against Ruby's, on the same chunks of long.log.

Prints each time and its ratio to Ruby's (targets: pure Python at most 2.2x,
compiled at most 0.33x). This machine's speed drifts by up to a third from
minute to minute, and not by the same amount for Ruby and for Python: timing
each over the whole log, even back to back, compared different moments. So
the log is cut into segments of consecutive chunks, and each segment is
decoded by Ruby (one process that waits for the ranges to time,
``bench/ruby_decode.rb --serve``) and by each of our decoders moments apart,
the order alternating from segment to segment. A round is one pass over all
segments; its ratio is a decoder's total over Ruby's. The ratio given is the
median of the rounds' ratios; every round is printed. Our decoders run as
the streaming entry points (convert, replay, tail) run them: under
``gc_pacing.streaming_gc``, the decoders themselves leave the collector alone.

``--tricks`` adds the pure decoder with each of its speed tricks off in turn
(``decoder.Tricks``), and both decoders with the collector paused around
each dump (what they did until #19 §5) and at CPython's default thresholds;
each such row also gives its time against its decoder's usual one.
Usage: python bench/decode.py [LOG or LOG.xz] [--rounds N] [--segments N] [--tricks]
"""

import argparse
import contextlib
import dataclasses
import gc
import json
import statistics
import subprocess
import time

from common import BENCH, long_log
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.gc_pacing import streaming_gc
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal import compiled, decoder, DEFAULT_MAX_DEPTH, make_loads

TARGETS = {'c': 0.33, 'python': 2.2}


@dataclasses.dataclass(frozen=True)
class Variant:
    """One decoder as timed: its implementation, pure tricks, collector policy."""

    label: str
    implementation: str
    tricks: decoder.Tricks = decoder.TRICKS
    collector: str = 'streaming'   # streaming_gc, 'paused' around each dump, or 'default'

    def loads(self):
        """Return a fresh decoding function (a new Symbol cache, as make_loads gives)."""
        if self.implementation == 'c':
            loads = make_loads(REGISTRY, implementation='c')
        else:
            cache = {}
            tricks = self.tricks
            loads = lambda data: decoder.loads(  # noqa: E731
                data, REGISTRY, DEFAULT_MAX_DEPTH, cache, tricks)
        return paused(loads) if self.collector == 'paused' else loads

    def context(self):
        """Return the collector policy the decoder runs under."""
        return contextlib.nullcontext() if self.collector == 'default' else streaming_gc()


def paused(loads):
    """Return loads with the collector paused around each dump, as the decoders did."""
    def run(data):
        enabled = gc.isenabled()
        gc.disable()
        try:
            return loads(data)
        finally:
            if enabled:
                gc.enable()
    return run


def variants(with_tricks):
    """Return the decoders to time: both as used, and with --tricks each trick off."""
    usual = [Variant('compiled (C)', 'c')] if compiled.AVAILABLE else []
    usual.append(Variant('pure Python', 'python'))
    if not with_tricks:
        return usual
    more = [Variant(f'pure Python without {f.name}', 'python',
                    decoder.Tricks(**{f.name: False}))
            for f in dataclasses.fields(decoder.Tricks)]
    for v in usual:
        more.append(Variant(f'{v.label}, collector paused per dump', v.implementation,
                            collector='paused'))
        more.append(Variant(f"{v.label}, CPython's default collector", v.implementation,
                            collector='default'))
    return usual + more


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


def time_decoder(loads, chunks, context):
    """Return (seconds, messages) of decoding chunks with one decoder."""
    with context:
        start = time.perf_counter()
        messages = sum(len(loads(c)) // 4 for c in chunks)
        return time.perf_counter() - start, messages


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--segments', type=int, default=10)
    parser.add_argument('--tricks', action='store_true',
                        help='also time each speed trick off, and other collector policies')
    args = parser.parse_args()
    log = long_log(args.log)
    chunks = [payload for _, _, payload in LogReader(log).chunks()]
    timed = variants(args.tricks)
    bounds = [len(chunks) * k // args.segments for k in range(args.segments + 1)]
    times = {name: [] for name in ['ruby', *timed]}
    ruby = RubyDecoder(log)
    assert ruby.chunks == len(chunks), (ruby.chunks, len(chunks))
    try:
        for round_ in range(args.rounds):
            loads = {v: v.loads() for v in timed}
            total = dict.fromkeys(times, 0.0)
            for k, (first, end) in enumerate(zip(bounds, bounds[1:])):
                order = ['ruby', *timed]
                if (k + round_) % 2:
                    order.reverse()
                counts = set()
                for v in order:
                    seconds, messages = (
                        ruby.time(first, end) if v == 'ruby' else
                        time_decoder(loads[v], chunks[first:end], v.context()))
                    total[v] += seconds
                    counts.add(messages)
                assert len(counts) == 1, counts
            for v, seconds in total.items():
                times[v].append(seconds)
    finally:
        ruby.close()
    print(f'log: {log} ({len(chunks)} cycles), {args.rounds} rounds of {args.segments} '
          f'segments, each decoded by Ruby and by each decoder in turn')
    if not compiled.AVAILABLE:
        print('compiled (C): not built')
    print('ruby Marshal.load: ' + ', '.join(f'{s:.2f}' for s in times['ruby']) + ' s')
    usual = {v.implementation: v for v in timed[:2 if compiled.AVAILABLE else 1]}
    for v in timed:
        seconds = times[v]
        ratios = [s / r for s, r in zip(seconds, times['ruby'])]
        ratio = statistics.median(ratios)
        line = (f'{v.label}: ' + ', '.join(f'{s:.2f}' for s in seconds) + ' s = '
                + ', '.join(f'{r:.2f}x' for r in ratios) + f' Ruby, median {ratio:.2f}x')
        if v is usual[v.implementation]:
            target = TARGETS[v.implementation]
            line += f' (target {target}x: {"met" if ratio <= target else "NOT met"})'
        else:
            base = times[usual[v.implementation]]
            change = statistics.median(s / b for s, b in zip(seconds, base)) - 1
            line += f'; {change:+.1%} against {usual[v.implementation].label}'
        print(line)


if __name__ == '__main__':
    main()
