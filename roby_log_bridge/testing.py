# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Mixed ROS/Roby test rigs: wait on and assert Roby activity from ROS.

``RobyRig`` starts a bridge (``tail`` on a live log file, directory or
server, or ``replay`` on a finished log) as a subprocess, subscribes to the
contract topics and answers questions about what arrived::

    with RobyRig('logs/current') as rig:           # tail the live log
        rig.wait_for_event(task='Demo::Worker', event='success', timeout=5.0)
        rig.expect_no_exception(mode='fatal')

``RigSink`` answers the same questions in-process, without ROS: it is a
``Sink`` that records the OutMessages written to it (``record_log`` plays a
finished log into one), so a test of a Roby application's log needs no
bridge process nor DDS::

    rig = record_log('logs/current/app.log')
    rig.wait_for_task_state(model='Demo::Worker', state='success')

``RobyInterface`` makes Roby do things, through its remote interface V2
(``roby_log_bridge.interface``): start a job, wait for its end, kill it::

    with RobyInterface('localhost:20203') as roby:
        job = roby.start_job('succeeds', duration=0.5)
        job.wait()                        # 'success', or JobFailed with Roby's exception

A ``RobyRig`` given ``interface='HOST[:PORT]'`` does both: it starts jobs
and waits for what the bridge publishes.

The pytest plugin (``pytest_plugin.py``) gives the ``roby_rig`` and
``roby_interface`` fixtures, which make rigs and interfaces and stop them
after the test. rclpy is imported when a rig starts, not before.
"""

import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from types import TracebackType
from typing import Any, Callable, IO, Iterable, Optional, Sequence, TypeVar

from .live.address import parse_address
from .errors import RobyLogError, StrPath
from .interface import (
    ActionModel, DEFAULT_PORT, ExceptionReport, JobInfo, Notification, Pushed,
)
from .interface import RobyInterface as Client
from .mapping import Contract, OutMessage
from .playback.player import LogClock, Player
from .mapping.messages import RclpyBuilder

T = TypeVar('T')
# a received message as plain data, a DiagnosticStatus with its values as a dict
Plain = Any
StatusValues = dict[str, str]


def plain(msg: object) -> Plain:
    """Return an rclpy message as plain dicts (byte fields as int)."""
    if isinstance(msg, (list, tuple)):
        return [plain(m) for m in msg]
    fields = getattr(type(msg), 'get_fields_and_field_types', None)
    if fields is None:
        return msg
    out: dict[str, Plain] = {}
    for name, ftype in fields().items():
        value = getattr(msg, name)
        if ftype in ('octet', 'byte'):
            value = value[0] if isinstance(value, bytes) else value
        out[name] = plain(value)
    return out


class Record:
    """
    What arrived so far, ``(topic, plain message, monotonic time)``, and waiting for more.

    ``end()`` says nothing more will come: a wait then returns at once.
    """

    def __init__(self) -> None:
        self.received: list[tuple[str, Plain, float]] = []
        self.ended = False
        self._lock = threading.Lock()
        self._arrived = threading.Condition(self._lock)

    def add(self, pairs: Iterable[tuple[str, Plain]]) -> None:
        """Record ``(topic, plain message)`` pairs, received now."""
        now = time.monotonic()
        with self._arrived:
            self.received.extend((topic, msg, now) for topic, msg in pairs)
            self._arrived.notify_all()

    def end(self) -> None:
        """Say that nothing more will arrive (waiters wake up)."""
        with self._arrived:
            self.ended = True
            self._arrived.notify_all()

    def messages(self, topic: Optional[str] = None) -> list[Plain]:
        """Return the plain messages received (on one topic)."""
        with self._lock:
            return [m for t, m, _ in self.received if topic is None or t == topic]

    def times(self, topic: Optional[str] = None) -> list[float]:
        """Return the monotonic receive times, of one topic or all."""
        with self._lock:
            return [r for t, _, r in self.received if topic is None or t == topic]

    def wait_until(self, predicate: Callable[[], Optional[T]], timeout: float) -> Optional[T]:
        """Wait until predicate() returns something true; return it (None at timeout or end)."""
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
                if left <= 0 or self.ended:
                    return None
                self._arrived.wait(min(left, 0.1))

    def wait_for(self, count: int, timeout: float = 30.0, topic: Optional[str] = None) -> bool:
        """Wait until ``count`` messages arrived; return whether they did."""
        return bool(self.wait_until(lambda: len(self.messages(topic)) >= count, timeout))


class Subscriptions(Record):
    """Subscribes to contract topics and records what arrives (with the receive time)."""

    def __init__(self, name: str, topics: Optional[Sequence[str]] = None,
                 prefix: Optional[str] = None,
                 extra: Iterable[tuple[type, str, Any]] = ()) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.utilities import ok
        if not ok():
            rclpy.init()
        qos = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                         reliability=ReliabilityPolicy.RELIABLE)
        super().__init__()
        self.node = rclpy.create_node(name)
        builder = RclpyBuilder()
        self.contract = Contract(prefix, topics)
        # <prefix>/events last: bridges wait for a subscriber there
        for topic in sorted(self.contract, key=lambda t: t.key == 'events'):
            self._subscribe(builder.message_class(topic.type), topic.name, qos)
        for cls, name, profile in extra:
            self._subscribe(cls, name, profile)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self._stop = False
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _subscribe(self, cls: type, topic: str, qos: Any) -> None:
        def callback(msg: object, topic: str = topic) -> None:
            self.add(((topic, plain(msg)),))
        self.node.create_subscription(cls, topic, callback, qos)

    def _spin(self) -> None:
        while not self._stop:
            self.executor.spin_once(timeout_sec=0.05)

    def wait_for_publishers(self, timeout: float = 15.0) -> bool:
        """Wait until every subscribed contract topic has a matched publisher."""
        def matched() -> bool:
            return all(self.node.count_publishers(t.name) >= 1 for t in self.contract)
        return bool(self.wait_until(matched, timeout))

    def close(self) -> None:
        """Stop spinning and destroy the node."""
        self._stop = True
        self._thread.join(timeout=5)
        self.executor.shutdown()
        self.node.destroy_node()
        self.end()


def _statuses(msgs: list[Plain]) -> list[dict[str, Any]]:
    return [dict(s, values={v['key']: v['value'] for v in s['values']})
            for m in msgs for s in m['status']]


class Questions:
    """
    What a test asks about the contract topics under ``prefix``: events, task states, exceptions.

    Shared by the rigs; each answers from the ``Record`` its ``_record()`` returns.
    """

    prefix: str

    def _record(self) -> Record:
        raise NotImplementedError

    def events(self) -> list[dict[str, Any]]:
        """Return every /events payload received so far."""
        return [json.loads(m['data']) for m in self._record().messages(f'{self.prefix}/events')]

    def task_statuses(self) -> list[dict[str, Any]]:
        """Return every task status received so far (values as a dict)."""
        return _statuses(self._record().messages(f'{self.prefix}/tasks'))

    def exceptions(self) -> list[dict[str, Any]]:
        """Return every exception status received so far (values as a dict)."""
        return _statuses(self._record().messages(f'{self.prefix}/exceptions'))

    def _wait(self, find: Callable[[], Optional[T]], timeout: float, what: str) -> T:
        record = self._record()
        found = record.wait_until(find, timeout)
        if found is None:
            if record.ended:
                raise AssertionError(f'no {what} in what was recorded')
            raise AssertionError(f'timed out after {timeout} s waiting for {what}')
        return found

    def wait_for_event(self, task: Optional[str] = None, event: Optional[str] = None,
                       timeout: float = 5.0,
                       where: Optional[Callable[[dict[str, Any]], bool]] = None
                       ) -> dict[str, Any]:
        """Return the first /events payload matching task model, event, predicate."""
        def find() -> Optional[dict[str, Any]]:
            for e in self.events():
                if (task is None or e['task'] == task) and \
                        (event is None or e['event'] == event) and (where is None or where(e)):
                    return e
            return None
        return self._wait(find, timeout, f'event {task or "*"}/{event or "*"}')

    def wait_for_task_state(self, model: Optional[str] = None, state: Optional[str] = None,
                            task_id: Optional[int] = None,
                            timeout: float = 5.0) -> StatusValues:
        """Return the values of the first task status with that model, state and id."""
        def find() -> Optional[StatusValues]:
            for s in self.task_statuses():
                v = s['values']
                if (model is None or v['model'] == model) and \
                        (state is None or v['state'] == state) and \
                        (task_id is None or v['id'] == str(task_id)):
                    return dict(v)
            return None
        return self._wait(find, timeout, f'task {model or "*"} in state {state or "*"}')

    def wait_for_exception(self, exception_class: Optional[str] = None,
                           mode: Optional[str] = None, timeout: float = 5.0) -> StatusValues:
        """Return the values of the first exception of that class and mode."""
        def find() -> Optional[StatusValues]:
            for s in self.exceptions():
                v = s['values']
                if (exception_class is None or v['exception_class'] == exception_class) \
                        and (mode is None or v['mode'] == mode):
                    return dict(v)
            return None
        return self._wait(find, timeout, f'exception {exception_class or "*"}')

    def expect_no_exception(self, mode: Optional[str] = None,
                            exception_class: Optional[str] = None, within: float = 0.0) -> None:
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


class Job:
    """
    A job started through a RobyInterface: its id, and waiting for its end.

    ``wait()`` returns the state reached (``'success'`` by default) and
    raises ``JobFailed`` with Roby's exception (``.exception``, an
    ``ExceptionReport``) when the job fails or its planning fails.
    """

    def __init__(self, client: Client, job_id: int, action: str,
                 arguments: dict[str, Any]) -> None:
        self.client = client
        self.job_id = job_id
        self.action = action
        self.arguments = arguments

    def wait(self, state: str = 'success', timeout: float = 30.0) -> str:
        """Wait until the job reaches ``state`` (as Roby names it); return it."""
        return self.client.wait_for_job(self.job_id, state, timeout)

    def states(self) -> list[str]:
        """Return the states the job went through so far."""
        return self.client.job_states(self.job_id)

    def exceptions(self) -> list[ExceptionReport]:
        """Return the exceptions that involved the job so far."""
        return self.client.job_exceptions(self.job_id)

    def kill(self) -> bool:
        """Kill the job; return whether Roby still had it."""
        return self.client.kill_job(self.job_id)

    def __repr__(self) -> str:
        return f'Job({self.job_id}, {self.action!r}, {self.arguments!r})'


class RobyInterface:
    """
    Roby's remote interface V2 for a rig: actions, jobs, what Roby pushes.

    ``address`` is ``HOST[:PORT]`` (default port 20203; Roby must run with
    ``--v2`` or ``--interface-versions=2``). A context manager; what Roby
    pushes (notifications, exceptions) is recorded from the connection on.
    """

    def __init__(self, address: str = 'localhost', timeout: float = 10.0) -> None:
        host, port = parse_address(address, DEFAULT_PORT)
        self.client = Client(host, port, timeout=timeout)
        self.pushed: list[Pushed] = []
        self.client.on_message(self.pushed.append, [ExceptionReport, Notification])

    def connect(self) -> 'RobyInterface':
        """Connect and handshake; return self."""
        self.client.connect()
        return self

    def close(self) -> None:
        """Close the connection."""
        self.client.close()

    def __enter__(self) -> 'RobyInterface':
        return self.connect()

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.close()

    def actions(self) -> list[ActionModel]:
        """Return what Roby can start as jobs: name, doc, arguments of each."""
        return self.client.actions()

    def start_job(self, action: str, **arguments: Any) -> Job:
        """Start a job of ``action``; return it (``job.wait()`` waits for its end)."""
        return Job(self.client, self.client.start_job(action, **arguments), action, arguments)

    def kill_job(self, job: 'Job | int') -> bool:
        """Kill a job (a Job or a job id); return whether Roby had it."""
        return self.client.kill_job(job.job_id if isinstance(job, Job) else job)

    def jobs(self) -> dict[int, JobInfo]:
        """Return Roby's jobs that are not finalized, by job id."""
        return self.client.jobs()

    def notifications(self) -> list[Notification]:
        """Return the notifications Roby sent so far (``Roby.app.notify``)."""
        return [m for m in self.pushed if isinstance(m, Notification)]

    def interface_exceptions(self) -> list[ExceptionReport]:
        """Return the plan exceptions Roby's interface reported so far."""
        return [m for m in self.pushed if isinstance(m, ExceptionReport)]


class RobyRig(Questions):
    """
    A bridge process and subscriptions to its topics; with ``interface``, Roby's commands too.

    ``interface='HOST[:PORT]'`` connects a RobyInterface when the rig starts:
    ``start_job``, ``kill_job``, ``jobs`` and ``actions`` are then the rig's.
    """

    def __init__(self, source: StrPath, mode: str = 'tail', prefix: str = '/roby',
                 options: Iterable[object] = (), name: Optional[str] = None,
                 interface: Optional[str] = None) -> None:
        self.source = str(source)
        self.mode = mode
        self.prefix = prefix.rstrip('/')
        self.options = [str(o) for o in options]
        self.name = name or f'roby_rig_{os.getpid()}_{id(self) % 10000}'
        self.subs: Optional[Subscriptions] = None
        self.process: Optional[subprocess.Popen[str]] = None
        self._output: Optional[IO[str]] = None
        self.printed = ''
        self.interface = None if interface is None else RobyInterface(interface)

    def start(self) -> 'RobyRig':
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
        if self.interface is not None:
            try:
                self.interface.connect()
            except RobyLogError:
                self.stop()
                raise
        return self

    def output(self) -> str:
        """Return what the bridge printed so far (stdout and stderr)."""
        if self._output is None:
            return self.printed
        self._output.seek(0)
        return self._output.read()

    def stop(self) -> None:
        """Stop the bridge (SIGINT, as a user would), the subscriptions and the interface."""
        if self.interface is not None:
            self.interface.close()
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

    def __enter__(self) -> 'RobyRig':
        return self.start()

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.stop()

    def _commands(self) -> RobyInterface:
        if self.interface is None:
            raise RuntimeError("the rig has no interface (RobyRig(..., interface='HOST[:PORT]'))")
        return self.interface

    def actions(self) -> list[ActionModel]:
        """Return what Roby can start as jobs (the rig's interface)."""
        return self._commands().actions()

    def start_job(self, action: str, **arguments: Any) -> Job:
        """Start a job of ``action`` (the rig's interface); return it."""
        return self._commands().start_job(action, **arguments)

    def kill_job(self, job: 'Job | int') -> bool:
        """Kill a job (the rig's interface); return whether Roby had it."""
        return self._commands().kill_job(job)

    def jobs(self) -> dict[int, JobInfo]:
        """Return Roby's jobs that are not finalized (the rig's interface)."""
        return self._commands().jobs()

    def _record(self) -> Subscriptions:
        if self.subs is None:
            raise RuntimeError('the rig is not started (use start() or a with block)')
        return self.subs


class RigSink(Record, Questions):
    """
    A Sink that records the OutMessages written to it and answers a rig's questions.

    The same questions as ``RobyRig``, in-process and without ROS: what is
    recorded is each message's plain data, as a subscriber of the bridge
    receives it. Waits wake up as messages are written (from another thread,
    e.g. a ``Player``); once closed, a question that finds nothing fails at
    once. As a context manager, the sink is closed when the block ends.
    """

    def __init__(self, prefix: str = '/roby') -> None:
        super().__init__()
        self.prefix = prefix.rstrip('/')

    def __enter__(self) -> 'RigSink':
        return self

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.close()

    def write(self, messages: Iterable[OutMessage]) -> None:
        """Record one cycle's messages, received now."""
        self.add((out.topic, out.msg) for out in messages)

    def close(self) -> None:
        """Record nothing more: questions are answered from what is there."""
        self.end()

    def _record(self) -> 'RigSink':
        return self


def record_log(log: StrPath, prefix: str = '/roby') -> RigSink:
    """
    Return a closed RigSink holding every message of a finished log (no ROS).

    The log is played at rate 0 through the same Player as the replay node.
    A log the bridge cannot play whole raises its one-line RobyLogError: the
    damage (file and offset), or the first cycle that could not be mapped.
    """
    errors: list[RobyLogError] = []
    with RigSink(prefix) as sink:
        player = Player(log, Contract(prefix), LogClock(rate=0.0), sink, on_error=errors.append)
        player.run()
    if player.state.error is not None:
        raise player.state.error
    if errors:
        raise errors[0]
    return sink
