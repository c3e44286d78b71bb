# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: our Marshal decoders against Ruby's, on the same chunks of long.log.

Prints each time and its ratio to Ruby's (targets: pure Python at most 2.5x,
compiled at most 0.33x). Usage: python bench/decode.py [LOG or LOG.xz]
"""

import sys
import time

from common import long_log, ruby_decode_seconds
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.ruby_marshal import compiled, IMPLEMENTATIONS, make_loads

TARGETS = {'c': 0.33, 'python': 2.5}
NAMES = {'c': 'compiled (C)', 'python': 'pure Python'}


def main():
    log = long_log(sys.argv[1] if len(sys.argv) > 1 else None)
    chunks = [payload for _, _, payload in LogReader(log).chunks()]
    ruby = ruby_decode_seconds(log)
    print(f'log: {log} ({len(chunks)} cycles, {ruby["messages"]} messages)')
    print(f'ruby Marshal.load: {ruby["seconds"]:.2f} s')
    for implementation in IMPLEMENTATIONS:
        if implementation == 'c' and not compiled.AVAILABLE:
            print('compiled (C): not built')
            continue
        loads = make_loads(REGISTRY, implementation=implementation)
        start = time.perf_counter()
        messages = sum(len(loads(c)) // 4 for c in chunks)
        ours = time.perf_counter() - start
        assert messages == ruby['messages'], (messages, ruby['messages'])
        ratio = ours / ruby['seconds']
        target = TARGETS[implementation]
        print(f'{NAMES[implementation]}: {ours:.2f} s = {ratio:.2f}x Ruby '
              f'(target {target}x: {"met" if ratio <= target else "NOT met"})')


if __name__ == '__main__':
    main()
