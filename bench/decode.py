# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: our Marshal decoder against Ruby's, on the same chunks of long.log.

Prints both times and the ratio (target for the pure-Python decoder: 2.5x).
Usage: python bench/decode.py [LOG or LOG.xz]
"""

import sys
import time

from common import long_log, ruby_decode_seconds
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal import loads


def main():
    log = long_log(sys.argv[1] if len(sys.argv) > 1 else None)
    reader = LogReader(log)
    chunks = [payload for _, _, payload in reader.chunks()]
    ruby = ruby_decode_seconds(log)
    start = time.perf_counter()
    messages = sum(len(loads(c, REGISTRY)) // 4 for c in chunks)
    ours = time.perf_counter() - start
    assert messages == ruby['messages'], (messages, ruby['messages'])
    print(f'log: {log} ({len(chunks)} cycles, {messages} messages)')
    print(f'ruby Marshal.load: {ruby["seconds"]:.2f} s')
    print(f'roby_log_bridge (pure Python): {ours:.2f} s')
    print(f'ratio: {ours / ruby["seconds"]:.2f}x Ruby')


if __name__ == '__main__':
    main()
