# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: the cost of the plan model + mapping per message, and memory along the file.

Times, in one run on long.log, decoding alone and decoding + plan model +
mapping, and prints the difference per message, and how much of it the
compiled loop for the messages logged as is (``_cjson``'s ``log_run``) took:
what compiling the rest (the plan model's general path) could at most take
off. Samples the RSS after each tenth of the file to show it stays flat.
Usage: python bench/mapping.py [LOG or LOG.xz]
"""

import resource
import sys
import time

from common import long_log
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper


def rss_mb():
    """Return the current resident set size of this process, in MB."""
    with open('/proc/self/statm') as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def main():
    log = long_log(sys.argv[1] if len(sys.argv) > 1 else None)
    start = time.perf_counter()
    messages = sum(len(c.messages) for c in LogReader(log).cycles())
    decode = time.perf_counter() - start

    reader = LogReader(log)
    size = reader.file_size()
    mapper = Mapper()
    compiled = [0.0, 0]   # seconds in the compiled loop, its calls
    log_run = mapper._log_run

    def timed_log_run(*args):
        start = time.perf_counter()
        try:
            return log_run(*args)
        finally:
            compiled[0] += time.perf_counter() - start
            compiled[1] += 1
    mapper._log_run = timed_log_run
    published = 0
    samples = []
    start = time.perf_counter()
    for cycle in reader.cycles():
        published += len(mapper.map_cycle(cycle))
        if cycle.pos * 10 // size > len(samples):
            samples.append(rss_mb())
    total = time.perf_counter() - start
    samples.append(rss_mb())
    mapping = total - decode
    print(f'log: {log} ({messages} messages -> {published} ROS messages)')
    print(f'decode only: {decode:.2f} s; decode + plan model + mapping: {total:.2f} s')
    print(f'plan model + mapping: {mapping:.2f} s = {mapping / messages * 1e6:.1f} us/message')
    print(f'of which the compiled loop for the messages logged as is: {compiled[0]:.2f} s '
          f'({compiled[1]} calls); the rest (the plan model\'s general path, the mapping '
          f'around it): {mapping - compiled[0]:.2f} s')
    print('RSS (MB) after each tenth of the file: '
          + ' '.join(f'{s:.0f}' for s in samples))
    print(f'live plan at the end: {len(mapper.plan.objects)} objects, '
          f'{len(mapper.plan.models)} models')


if __name__ == '__main__':
    main()
