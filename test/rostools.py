# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Real rclpy subscribers for the tests: collect what bridge processes publish."""

import threading
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from roby_log_bridge.mapping import Contract
from roby_log_bridge.ros_types import RclpyBuilder

RELIABLE_ALL = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)


def plain(msg):
    """Return an rclpy message as the mapping's plain dicts (byte fields as int)."""
    if isinstance(msg, (list, tuple)):
        return [plain(m) for m in msg]
    fields = getattr(type(msg), 'get_fields_and_field_types', None)
    if fields is None:
        return msg
    out = {}
    for name, ftype in fields().items():
        value = getattr(msg, name)
        if ftype in ('octet', 'byte'):
            value = value[0] if isinstance(value, bytes) else value
        out[name] = plain(value)
    return out


class Collector:
    """Subscribes to topics and records (topic, plain msg, monotonic receive time)."""

    def __init__(self, name, topics=None, prefix=None, extra=()):
        self.node = rclpy.create_node(name)
        self.received = []
        self._lock = threading.Lock()
        builder = RclpyBuilder()
        contract = Contract(prefix, topics)
        # /roby/events last: the bridge waits for a subscriber there
        for topic in sorted(contract, key=lambda t: t.key == 'events'):
            self._subscribe(builder.message_class(topic.type), topic.name, RELIABLE_ALL)
        for cls, name, qos in extra:
            self._subscribe(cls, name, qos)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _subscribe(self, cls, name, qos):
        def callback(msg, topic=name):
            with self._lock:
                self.received.append((topic, plain(msg), time.monotonic()))
        self.node.create_subscription(cls, name, callback, qos)

    def _spin(self):
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.05)

    def messages(self, topic=None):
        """Return the plain messages received (on one topic)."""
        with self._lock:
            return [m for t, m, _ in self.received if topic is None or t == topic]

    def times(self, topic=None):
        """Return the monotonic receive times, of one topic or all."""
        with self._lock:
            return [r for t, _, r in self.received if topic is None or t == topic]

    def wait_for(self, count, timeout=30.0, topic=None):
        """Wait until ``count`` messages arrived; return whether they did."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if len(self.messages(topic)) >= count:
                return True
            time.sleep(0.02)
        return False

    def close(self):
        """Stop spinning and destroy the node."""
        self._stop = True
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
