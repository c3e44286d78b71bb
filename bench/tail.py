# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: tail latency, from a chunk being written to its messages received.

A writer (this process) appends real cycles of long.log at Roby's pace to a
new file; the tail node follows it in another process; a subscriber here
records when each cycle's /roby/cycle message (the last of its cycle)
arrives. Prints p50 / p99 / max of receive time minus write time (target:
p99 at most 20 ms; Roby's own log server samples the file every 50 ms).
Usage: python bench/tail.py [LOG or LOG.xz] [--cycles N] [--pace S]
"""

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(81 + os.getpid() % 20))   # see test/conftest.py

from common import BENCH, long_log  # noqa: E402

sys.path.insert(0, str(BENCH.parent / 'test'))
from logtools import write_live  # noqa: E402


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--cycles', type=int, default=300)
    parser.add_argument('--pace', type=float, default=0.06,
                        help='seconds between cycles (long.log: about 0.06)')
    args = parser.parse_args()
    from replay import head_of
    from roby_log_bridge.testing import Subscriptions
    source = head_of(long_log(args.log), args.cycles)
    written = {}
    with tempfile.TemporaryDirectory() as tmp:
        dst = os.path.join(tmp, 'live-events.log')
        # --wait-for-subscribers counts subscribers of /roby/events
        subs = Subscriptions('bench_tail', topics=['/roby/cycle', '/roby/events'])
        proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'tail', dst,
                                 '--wait-for-subscribers', '1'],
                                stderr=subprocess.DEVNULL)
        try:
            assert subs.wait_for_publishers()
            write_live(source, dst, pace=args.pace, split_every=0,
                       on_cycle=lambda i: written.__setitem__(i, time.monotonic()))
            subs.wait_for(len(written), timeout=30, topic='/roby/cycle')
        finally:
            proc.send_signal(2)
            proc.wait(timeout=20)
        arrivals = subs.times('/roby/cycle')
        subs.close()
    count = min(len(arrivals), len(written))
    lat = sorted((arrivals[i] - written[i]) * 1e3 for i in range(count))
    p99 = lat[max(0, int(len(lat) * 0.99) - 1)]
    print(f'{len(lat)} cycles of {source} written every {args.pace * 1e3:.0f} ms')
    print(f'latency write -> received: p50 {statistics.median(lat):.2f} ms, '
          f'p99 {p99:.2f} ms, max {lat[-1]:.2f} ms (target p99 <= 20 ms)')


if __name__ == '__main__':
    sys.path.insert(0, str(BENCH))
    main()
