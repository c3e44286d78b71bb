# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Mixed ROS/Roby test rigs: wait on and assert Roby activity from ROS.

``RobyRig`` starts a bridge (``tail`` on a live log file, directory or
server, or ``replay`` on a finished log) as a subprocess, subscribes to the
contract topics and answers questions about what arrived::

    with RobyRig('logs/current') as rig:           # tail the live log
        rig.wait_for_event(task='Demo::Worker', event='success', timeout=5.0)
        rig.expect_no_exception(mode='fatal')

The pytest plugin (``pytest_plugin.py``) gives the ``roby_rig`` fixture,
which makes rigs and stops them after the test. rclpy is imported when a
rig starts, not before.
"""

import json
import os
import subprocess
import sys
import tempfile
import threading
import time

from .mapping import Contract
from .ros_types import RclpyBuilder


def plain(msg):
    """Return an rclpy message as plain dicts (byte fields as int)."""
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


class Subscriptions:
    """Subscribes to contract topics and records (topic, plain msg, receive time)."""

    def __init__(self, name, topics=None, prefix=None, extra=()):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        if not rclpy.ok():
            rclpy.init()
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                         reliability=ReliabilityPolicy.RELIABLE)
        self.node = rclpy.create_node(name)
        self.received = []
        self._lock = threading.Lock()
        self._arrived = threading.Condition(self._lock)
        builder = RclpyBuilder()
        self.contract = Contract(prefix, topics)
        # <prefix>/events last: bridges wait for a subscriber there
        for topic in sorted(self.contract, key=lambda t: t.key == 'events'):
            self._subscribe(builder.message_class(topic.type), topic.name, qos)
        for cls, topic, profile in extra:
            self._subscribe(cls, topic, profile)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _subscribe(self, cls, topic, qos):
        def callback(msg, topic=topic):
            with self._arrived:
                self.received.append((topic, plain(msg), time.monotonic()))
                self._arrived.notify_all()
        self.node.create_subscription(cls, topic, callback, qos)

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

    def wait_until(self, predicate, timeout):
        """Wait until predicate() returns something true; return it (None at timeout)."""
        end = time.monotonic() + timeout
        with self._arrived:
            while True:
                self._lock.release()
                try:
                    found = predicate()
                finally:
                    self._lock.acquire()
                if found:
                    return found
                left = end - time.monotonic()
                if left <= 0:
                    return None
                self._arrived.wait(min(left, 0.1))

    def wait_for(self, count, timeout=30.0, topic=None):
        """Wait until ``count`` messages arrived; return whether they did."""
        return bool(self.wait_until(lambda: len(self.messages(topic)) >= count, timeout))

    def wait_for_publishers(self, timeout=15.0):
        """Wait until every subscribed contract topic has a matched publisher."""
        def matched():
            return all(self.node.count_publishers(t.name) >= 1 for t in self.contract)
        return bool(self.wait_until(matched, timeout))

    def close(self):
        """Stop spinning and destroy the node."""
        self._stop = True
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()


def _statuses(msgs):
    return [dict(s, values={v['key']: v['value'] for v in s['values']})
            for m in msgs for s in m['status']]


class RobyRig:
    """A bridge process and subscriptions to its topics."""

    def __init__(self, source, mode='tail', prefix='/roby', options=(), name=None):
        self.source = str(source)
        self.mode = mode
        self.prefix = prefix.rstrip('/')
        self.options = [str(o) for o in options]
        self.name = name or f'roby_rig_{os.getpid()}_{id(self) % 10000}'
        self.subs = None
        self.process = None
        self._output = None
        self.printed = ''

    def start(self):
        """
        Subscribe, then start the bridge; return self.

        The bridge is started with ``--wait-for-subscribers 1``: it reads the
        log only once our subscriptions are matched, so nothing Roby writes
        meanwhile is lost to discovery.
        """
        self.subs = Subscriptions(self.name, prefix=self.prefix)
        cmd = [sys.executable, '-m', 'roby_log_bridge', self.mode]
        if self.mode == 'tail' and ':' in self.source and not os.path.exists(self.source):
            cmd += ['--server', self.source]
        else:
            cmd.append(self.source)
        if '--wait-for-subscribers' not in self.options:
            cmd += ['--wait-for-subscribers', '1']   # the bridge waits for our subscriptions
        cmd += ['--prefix', self.prefix, *self.options]
        # a file, not a pipe: a chatty bridge would block once a pipe is full
        self._output = tempfile.TemporaryFile('w+')
        # no terminal for the bridge: its keyboard controls stay off
        self.process = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=self._output,
                                        stderr=subprocess.STDOUT, text=True)
        return self

    def output(self):
        """Return what the bridge printed so far (stdout and stderr)."""
        if self._output is None:
            return self.printed
        self._output.seek(0)
        return self._output.read()

    def stop(self):
        """Stop the bridge (SIGINT, as a user would) and the subscriptions."""
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(2)
            try:
                self.process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        if self._output is not None:
            self.printed = self.output()
            self._output.close()
            self._output = None
        if self.subs is not None:
            self.subs.close()
            self.subs = None

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()

    def events(self):
        """Return every /events payload received so far."""
        return [json.loads(m['data']) for m in self.subs.messages(f'{self.prefix}/events')]

    def task_statuses(self):
        """Return every task status received so far (values as a dict)."""
        return _statuses(self.subs.messages(f'{self.prefix}/tasks'))

    def exceptions(self):
        """Return every exception status received so far (values as a dict)."""
        return _statuses(self.subs.messages(f'{self.prefix}/exceptions'))

    def _wait(self, find, timeout, what):
        found = self.subs.wait_until(find, timeout)
        if found is None:
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')
        return found

    def wait_for_event(self, task=None, event=None, timeout=5.0, where=None):
        """Return the first /events payload matching task model, event, predicate."""
        def find():
            for e in self.events():
                if (task is None or e['task'] == task) and \
                        (event is None or e['event'] == event) and (where is None or where(e)):
                    return e
            return None
        return self._wait(find, timeout, f'event {task or "*"}/{event or "*"}')

    def wait_for_task_state(self, model=None, state=None, task_id=None, timeout=5.0):
        """Return the values of the first task status with that model, state and id."""
        def find():
            for s in self.task_statuses():
                v = s['values']
                if (model is None or v['model'] == model) and \
                        (state is None or v['state'] == state) and \
                        (task_id is None or v['id'] == str(task_id)):
                    return v
            return None
        return self._wait(find, timeout, f'task {model or "*"} in state {state or "*"}')

    def wait_for_exception(self, exception_class=None, mode=None, timeout=5.0):
        """Return the values of the first exception of that class and mode."""
        def find():
            for s in self.exceptions():
                v = s['values']
                if (exception_class is None or v['exception_class'] == exception_class) \
                        and (mode is None or v['mode'] == mode):
                    return v
            return None
        return self._wait(find, timeout, f'exception {exception_class or "*"}')

    def expect_no_exception(self, mode=None, exception_class=None, within=0.0):
        """Assert no exception (of that mode / class) arrived, watching ``within`` s more."""
        if within:
            time.sleep(within)
        bad = [s['values'] for s in self.exceptions()
               if (mode is None or s['values']['mode'] == mode)
               and (exception_class is None or s['values']['exception_class'] == exception_class)]
        if bad:
            first = bad[0]
            raise AssertionError(f"{len(bad)} Roby exception(s), first: "
                                 f"{first['exception_class']} ({first['mode']}): "
                                 f"{first['message']}")
