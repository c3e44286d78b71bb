# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: convert long.log to MCAP, against Ruby's decode-only time of the same file.

Prints the conversion time divided by Ruby's decode-only time (measured in
the same run), and the peak memory of converting long.log and a synthetic log
three times longer made from its real cycles: the peak must not grow.
Usage: python bench/convert.py [LOG or LOG.xz] [--times N]
"""

import argparse
import json
import pathlib
import resource
import shutil
import subprocess
import sys
import tempfile
import threading
import time

from common import BENCH, long_log, ruby_decode_seconds

sys.path.insert(0, str(BENCH.parent / 'test'))
from logtools import repeat_log  # noqa: E402


def rss_mb():
    """Return this process's current resident set size in MB."""
    with open('/proc/self/statm') as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def child(log, out):
    """
    Convert in this process; print seconds and peak RSS as JSON.

    The peak is sampled from /proc (every 50 ms) rather than taken from
    ru_maxrss, which Linux carries over from the parent across exec.
    """
    from roby_log_bridge.convert import convert
    peak = [rss_mb()]
    done = threading.Event()

    def sample():
        while not done.wait(0.05):
            peak[0] = max(peak[0], rss_mb())
    threading.Thread(target=sample, daemon=True).start()
    start = time.perf_counter()
    summary = convert([log], out)
    seconds = time.perf_counter() - start
    done.set()
    peak[0] = max(peak[0], rss_mb())
    print(json.dumps({'seconds': seconds, 'messages': summary.messages,
                      'peak_rss_mb': peak[0]}))


def measure(log, workdir):
    out = pathlib.Path(workdir) / f'{log.stem}.bag'
    shutil.rmtree(out, ignore_errors=True)
    result = subprocess.run([sys.executable, __file__, '--child', str(log), str(out)],
                            capture_output=True, text=True, check=True)
    shutil.rmtree(out, ignore_errors=True)
    return json.loads(result.stdout)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--times', type=int, default=3)
    parser.add_argument('--child', nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(*args.child)
    log = long_log(args.log)
    ruby = ruby_decode_seconds(log)
    with tempfile.TemporaryDirectory(dir=log.parent) as workdir:
        one = measure(log, workdir)
        longer = repeat_log(log, pathlib.Path(workdir) / f'long-x{args.times}.log', args.times)
        many = measure(longer, workdir)
    print(f'log: {log}: {one["messages"]} ROS messages')
    print(f'ruby decode only: {ruby["seconds"]:.2f} s')
    print(f'convert to MCAP: {one["seconds"]:.2f} s = {one["seconds"] / ruby["seconds"]:.2f}x '
          'Ruby decode-only')
    print(f'peak RSS: {one["peak_rss_mb"]:.0f} MB for long.log, {many["peak_rss_mb"]:.0f} MB '
          f'for a log {args.times}x longer ({many["seconds"]:.1f} s)')


if __name__ == '__main__':
    main()
