# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: replay at rate 0 against a bare rclpy publishing loop; rate-1 jitter.

In one run: (1) the replay node at rate 0 on the log, (2) a bare rclpy loop
publishing the same messages, built beforehand, on the same topics and QoS;
both to one counting subscriber in another process, then both again without
subscribers. The ratio of their times is the bridge's overhead (target: at
most 1.3x). Each round runs (1) and (2) back to back; the overhead is the
median of the rounds' ratios, each printed too. With a subscriber, both
rates are set by the reliable QoS's acknowledgements (a full history makes
the publisher wait) and swing by 2x from round to round, so only ratios
taken side by side compare. (3) the replay node at rate 1 on the log's first
cycles: p50 / p99 of publish time minus due time, with min_spacing as
configured (a log denser than one message per spacing plays up to
playback.SPACING_SLACK late) and with min_spacing 0 (the player alone).
DDS stays on loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, own domain).
Usage: python bench/replay.py [LOG or LOG.xz] [--cycles N] [--rounds N]
       [--jitter-cycles N]
"""

import argparse
import os
import pathlib
import statistics
import struct
import sys
import threading
import time

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(61 + os.getpid() % 20))   # see test/conftest.py

from common import BENCH, long_log, OUT  # noqa: E402

sys.path.insert(0, str(BENCH.parent / 'test'))
from rostools import counting_subscriber, final_count  # noqa: E402


def head_of(log, cycles):
    """Return a log holding the first ``cycles`` cycles of log (real chunks)."""
    from roby_log_bridge.logfile import LogReader
    reader = LogReader(log)
    out = OUT / f'{log.stem}-first{cycles}.log'
    with open(out, 'wb') as f:
        f.write(log.read_bytes()[:reader.data_pos])
        for index, _, payload in reader.chunks():
            if index >= cycles:
                break
            f.write(struct.pack('<I', len(payload)) + payload)
    return out


def outs_of(log):
    from roby_log_bridge.logfile import LogReader
    from roby_log_bridge.mapping import Mapper
    mapper = Mapper()
    return [m for c in LogReader(log).cycles() for m in mapper.map_cycle(c)]


def wait_matched(pubs, timeout=20):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(p.get_subscription_count() for p in pubs):
            return
        time.sleep(0.05)
    raise RuntimeError('the counting subscriber was not matched')


def bare_loop(log, rclpy, subscriber=True):
    """Time publishing pre-built messages in a plain loop (the reference)."""
    from roby_log_bridge.mapping import Contract
    from roby_log_bridge.ros.publish import publish_reliably
    from roby_log_bridge.ros.qos import qos_profile
    from roby_log_bridge.mapping.messages import RclpyBuilder
    outs = outs_of(log)
    builder = RclpyBuilder()
    built = [(m.topic, builder.build(m.type, m.msg)) for m in outs]
    node = rclpy.create_node('bench_bare')
    pubs = {t.name: node.create_publisher(builder.message_class(t.type), t.name,
                                          qos_profile(t.qos)) for t in Contract()}
    sub = counting_subscriber(len(built)) if subscriber else None
    if sub:
        wait_matched(pubs.values())
    start = time.perf_counter()
    for topic, msg in built:
        publish_reliably(pubs[topic], msg)   # the same backpressure as the node
    elapsed = time.perf_counter() - start
    received = final_count(sub) if sub else None
    node.destroy_node()
    return elapsed, len(built), received


def bridge(log, rclpy, rate, lag_samples=None, subscriber=True, min_spacing=None):
    """Time the replay node (in this process, as `replay` runs it) on the log."""
    from rclpy.parameter import Parameter
    from roby_log_bridge.ros.replay import ReplayNode
    sub = counting_subscriber(len(outs_of(log))) if subscriber else None
    spacing = [] if min_spacing is None else [Parameter('min_spacing', value=min_spacing)]
    node = ReplayNode(parameter_overrides=[
        Parameter('log_file', value=str(log)), Parameter('rate', value=float(rate)),
        Parameter('wait_for_subscribers', value=1 if sub else 0),
        Parameter('discovery_wait', value=0.0), *spacing])   # (none without a subscriber)
    if lag_samples is not None:
        node.player.lag_samples = lag_samples
    started = threading.Event()
    original = node.player.run

    def timed_run():
        started.t0 = time.perf_counter()
        original()
        started.t1 = time.perf_counter()
    node.player.run = timed_run
    while not node.finished:
        rclpy.spin_once(node, timeout_sec=0.05)
    node.destroy_node()
    received = final_count(sub) if sub else None
    return started.t1 - started.t0, node.player.state.published, received


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--cycles', type=int, default=200,
                        help='the first N cycles of the log (default 200; 0: all)')
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--jitter-cycles', type=int, default=300)
    args = parser.parse_args()
    log = long_log(args.log)
    if args.cycles:
        log = head_of(log, args.cycles)
    import rclpy
    rclpy.init()
    results = {True: [], False: []}
    try:
        for _ in range(args.rounds):
            for sub in (True, False):
                results[sub].append((bare_loop(log, rclpy, sub),
                                     bridge(log, rclpy, 0, subscriber=sub)))
        lags, unspaced = [], []   # min_spacing as configured, and 0 (the player's own)
        jitter_log = head_of(long_log(args.log), args.jitter_cycles)
        bridge(jitter_log, rclpy, 1.0, lags, subscriber=False)
        bridge(jitter_log, rclpy, 1.0, unspaced, subscriber=False, min_spacing=0.0)
    finally:
        rclpy.try_shutdown()
    print(f'log: {log}, {args.rounds} rounds')
    for sub, label in ((True, 'with a subscriber in another process (end to end)'),
                       (False, 'without subscribers (publishing cost only)')):
        rounds = results[sub]
        ratios = [o[0] / b[0] for b, o in rounds]
        rates = ', '.join(f'{b[1] / b[0]:,.0f} vs {o[1] / o[0]:,.0f}' for b, o in rounds)
        got = ''
        if sub:
            got = '; subscriber got ' + ', '.join(f'{b[2]} / {o[2]}' for b, o in rounds)
        print(f'{label}: bare rclpy loop vs replay node rate 0, msg/s by round: {rates}{got}; '
              f'bridge overhead {statistics.median(ratios):.2f}x (median of '
              f'{", ".join(f"{r:.2f}x" for r in ratios)}{"; target 1.3x" if sub else ""})')
    for samples, what in ((lags, 'min_spacing as default'), (unspaced, 'min_spacing 0')):
        lags_ms = sorted(x * 1e3 for x in samples)
        p99 = lags_ms[int(len(lags_ms) * 0.99) - 1]
        print(f'rate 1 lateness over {len(lags_ms)} messages ({args.jitter_cycles} cycles, '
              f'{what}): p50 {statistics.median(lags_ms):.3f} ms, p99 {p99:.3f} ms')


if __name__ == '__main__':
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
    main()
