# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The tests' subscribers: the one of roby_log_bridge.testing, and a counting process."""

import subprocess
import sys

from roby_log_bridge.testing import Subscriptions as Collector

# Subscribes to every contract topic (reliable, keep-all), prints "first" at
# the first message, then the count once it reached argv[1] or 20 s passed idle.
COUNTING_SUBSCRIBER = r'''
import sys, time, rclpy
from rclpy.qos import QoSProfile, HistoryPolicy, ReliabilityPolicy
from roby_log_bridge.mapping import Contract
from roby_log_bridge.mapping.messages import RclpyBuilder
rclpy.init()
node = rclpy.create_node('counting_subscriber')
qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
count = [0]
def cb(msg):
    count[0] += 1
    if count[0] == 1:
        print('first', flush=True)
b = RclpyBuilder()
for t in sorted(Contract(), key=lambda t: t.key == 'events'):
    node.create_subscription(b.message_class(t.type), t.name, cb, qos)
expected, last = int(sys.argv[1]), time.monotonic()
while count[0] < expected and time.monotonic() - last < 20:
    n = count[0]
    rclpy.spin_once(node, timeout_sec=0.1)
    if count[0] != n:
        last = time.monotonic()
print(count[0], flush=True)
'''


def counting_subscriber(expected):
    """Start the counting subscriber process (its stdout: "first", then the count)."""
    return subprocess.Popen([sys.executable, '-c', COUNTING_SUBSCRIBER, str(expected)],
                            stdout=subprocess.PIPE, text=True)


def final_count(proc, timeout=60):
    """Return the count the counting subscriber printed last."""
    return int(proc.communicate(timeout=timeout)[0].split()[-1])


__all__ = ['Collector', 'counting_subscriber', 'final_count']
