# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The tests' subscribers: roby_log_bridge.testing's, here or in a process; a counting process."""

import json
import os
import subprocess
import sys

from conftest import own_profile, TEST_PROFILE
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


# A user's subscriber, in a process of its own with Fast DDS's defaults (not the
# tests' profile, conftest.py): subscribes to every contract topic as the tests'
# Collector does and prints "ready". For each line "COUNT TIMEOUT SETTLE" read,
# it waits until COUNT more messages came (or TIMEOUT s passed), SETTLE s more,
# then prints the (topic, message) pairs received since the last line as JSON.
SUBSCRIBER_PROCESS = r'''
import json, sys, time
from roby_log_bridge.testing import Subscriptions
c = Subscriptions(sys.argv[1])
print('ready', flush=True)
seen = 0
for line in sys.stdin:
    count, timeout, settle = line.split()
    c.wait_for(seen + int(count), timeout=float(timeout))
    time.sleep(float(settle))
    got = c.received[seen:]
    seen += len(got)
    print(json.dumps([[t, m] for t, m, _ in got]), flush=True)
c.close()
'''


class SubscriberProcess:
    """SUBSCRIBER_PROCESS, subscribed once made; ``received(...)`` what came since the last."""

    def __init__(self, name):
        self.proc = subprocess.Popen([sys.executable, '-c', SUBSCRIBER_PROCESS, name],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True)
        if self.proc.stdout.readline() != 'ready\n':
            self.close()
            raise AssertionError(f'the subscriber process {name} did not start')

    def received(self, count, timeout, settle):
        """Wait for ``count`` messages (at most ``timeout`` s), ``settle`` s more; return them."""
        self.proc.stdin.write(f'{count} {timeout} {settle}\n')
        self.proc.stdin.flush()
        return [tuple(pair) for pair in json.loads(self.proc.stdout.readline())]

    def close(self):
        self.proc.kill()
        self.proc.wait()


def subscriber_env():
    """Return the environment of a test's subscriber process: this process' profile too."""
    env = dict(os.environ)
    if own_profile():   # matched at once by a bridge started after it (conftest.py)
        env['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(TEST_PROFILE)
    return env


def counting_subscriber(expected):
    """Start the counting subscriber process (its stdout: "first", then the count)."""
    return subprocess.Popen([sys.executable, '-c', COUNTING_SUBSCRIBER, str(expected)],
                            stdout=subprocess.PIPE, text=True, env=subscriber_env())


def final_count(proc, timeout=60):
    """Return the count the counting subscriber printed last."""
    return int(proc.communicate(timeout=timeout)[0].split()[-1])


__all__ = ['Collector', 'counting_subscriber', 'final_count', 'SubscriberProcess',
           'subscriber_env']
