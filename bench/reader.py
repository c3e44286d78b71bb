# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: the reader's own cost per Roby message (``LogReader.cycles()``).

Decodes the first CYCLES cycles of long.log into Messages ROUNDS times,
under the collector policy of the CLI (``streaming_gc``), and prints the
fastest and the median round per message. Compare two trees by running it
alternately with each on PYTHONPATH.
Usage: python bench/reader.py [CYCLES [ROUNDS [LOG or LOG.xz]]]
"""

import itertools
import sys
import time

from common import long_log
from roby_log_bridge.gc_pacing import streaming_gc
from roby_log_bridge.logfile import LogReader


def read(log, cycles):
    """Read the first cycles of log; return its number of messages."""
    return sum(len(c.messages) for c in itertools.islice(LogReader(log).cycles(), cycles))


def main():
    cycles = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 7
    log = long_log(sys.argv[3] if len(sys.argv) > 3 else None)
    with streaming_gc():
        messages = read(log, cycles)
        times = []
        for _ in range(rounds):
            start = time.perf_counter()
            read(log, cycles)
            times.append(time.perf_counter() - start)
    times.sort()
    print(f'{cycles} cycles, {messages} messages: {times[0] * 1e6 / messages:.2f} us/message '
          f'(fastest of {rounds} rounds), median {times[rounds // 2] * 1e6 / messages:.2f}')


if __name__ == '__main__':
    main()
