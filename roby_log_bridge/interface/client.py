# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A client of Roby's remote interface V2 (what ``roby shell`` uses), without Ruby.

The protocol (lib/roby/interface/v2/{channel,server,client}.rb): one
``Marshal.dump`` per WebSocket frame on a bare TCP stream (``framing``); a
call is ``[path, method, args, keywords]``, answered in order by
``[:reply, value]`` or ``[:bad_call, Protocol::Error]``; the first call is
``handshake(client_id, [:actions, :commands])``. Between replies the server
pushes ``[tag, payload]`` messages (``protocol.pushed``), at every cycle end.

A background thread reads the connection: replies go to the one call
waiting (calls are made one at a time, as Roby's client does), pushed
messages to the callbacks registered with ``on_message`` and to the jobs'
histories that ``wait_for_job`` waits on. Every failure is one
``InterfaceError`` naming ``HOST:PORT``; once the connection failed, every
call and wait raises that error. Reconnecting is the caller's choice.
"""

import queue
import socket
import threading
import time
from dataclasses import dataclass, field
from types import TracebackType
from typing import Any, Callable, Collection, Iterator, Optional, Sequence, Union

from ..errors import (
    BadCall, DecodeError, InterfaceClosed, InterfaceError, InterfaceProtocolError,
    InterfaceTimeout, InterfaceUnreachable, JobFailed,
)
from ..live.address import server_address
from ..ruby_marshal import dumps, make_loads
from ..ruby_marshal.types import Symbol
from .framing import ClientFramer, MAX_MESSAGE
from .protocol import (
    ActionModel, CycleEnd, Error, ExceptionReport, JobProgress, Pushed, REGISTRY, Task,
    pushed,
)

# Roby's Interface::DEFAULT_PORT_V2 (V1 listens on DEFAULT_PORT, 20201)
DEFAULT_PORT = 20203
V1_PORT = 20201
# Roby's own Interface.terminal_state? (interface.rb)
TERMINAL_STATES = frozenset({'planning_failed', 'failed', 'success', 'finished', 'finalized'})
ERROR_STATES = frozenset({'planning_failed', 'failed'})
# the states of which a job reaches one at most (finalized comes after any of them)
ENDS = TERMINAL_STATES - {'finalized'}
# a Marshal dump's values, links expanded, may be this many times its size (as the log reader)
_EXPANSION = (1_000_000, 4)
# waits sleep in steps (a huge timeout would overflow the lock's C timeout), and a
# connection timeout beyond what a socket holds means none
_WAIT_STEP = 1.0
_SOCKET_TIMEOUT_MAX = 1e9
# called with each pushed message (of the classes it was registered for)
Callback = Callable[[Any], None]


@dataclass(frozen=True)
class JobInfo:
    """One job as ``jobs()`` lists it: its state, placeholder task and job task."""

    job_id: int
    state: str
    placeholder: Any
    task: Any

    @property
    def action(self) -> Optional[str]:
        """Return the name of the job's action, when the job task says it."""
        if isinstance(self.task, Task):
            model = self.task.arguments.get('action_model')
            if isinstance(model, ActionModel):
                return model.name
        return None

    @property
    def arguments(self) -> Any:
        """Return the keyword arguments the job was started with, when its job task says them."""
        if isinstance(self.task, Task):
            return self.task.arguments.get('action_arguments')
        return None


@dataclass
class _JobHistory:
    name: Optional[str] = None
    states: list[str] = field(default_factory=list)
    exceptions: list[ExceptionReport] = field(default_factory=list)
    cycles_after_error: int = 0


class RobyInterface:
    """
    A connection to a Roby app's V2 interface: calls, jobs, pushed messages.

    Use it as a context manager (or ``connect()`` / ``close()``)::

        with RobyInterface('localhost', 20203, timeout=10) as roby:
            job_id = roby.start_job('succeeds', duration=0.5)
            roby.wait_for_job(job_id)          # 'success', or raises JobFailed

    ``timeout`` bounds the connection, each call and, by default, each wait;
    ``math.inf`` waits as long as it takes.
    """

    def __init__(self, host: str = 'localhost', port: int = DEFAULT_PORT, *,
                 timeout: float = 10.0, max_message: int = MAX_MESSAGE) -> None:
        self.host = host
        self.port = port
        self.name = server_address(host, port)
        self.timeout = _checked_timeout(timeout, 'timeout', self.name)
        self.max_message = max_message
        self.handshake: dict[str, Any] = {}
        self._framer = ClientFramer(self.name, max_message)
        self._loads = make_loads(REGISTRY, expansion=_EXPANSION)
        self._sock: Optional[socket.socket] = None
        self._thread: Optional[threading.Thread] = None
        self._lock = threading.Lock()
        self._changed = threading.Condition(self._lock)
        self._call_lock = threading.Lock()
        self._send_lock = threading.Lock()   # a call's frame and the reader's pongs
        self._replies: list[tuple[str, Any]] = []
        self._abandoned = 0          # calls given up on (timed out): their replies are dropped
        self._error: Optional[InterfaceError] = None
        self._callbacks: list[tuple[Callback, Optional[frozenset[type]]]] = []
        self._jobs: dict[int, _JobHistory] = {}
        self._received = 0

    # -- the connection

    def connect(self) -> 'RobyInterface':
        """Connect and handshake; return self (one connection per object: make another)."""
        if self._thread is not None:
            raise RuntimeError(f'{self.name}: this RobyInterface was connected already')
        try:
            sock = socket.create_connection(
                (self.host, self.port),
                timeout=None if self.timeout > _SOCKET_TIMEOUT_MAX else self.timeout)
        except socket.timeout:
            raise InterfaceUnreachable(f'no connection within {self.timeout} s', self.name) \
                from None
        except OSError as exc:
            raise InterfaceUnreachable(self._unreachable(exc), self.name) from None
        sock.settimeout(None)
        self._sock = sock
        self._thread = threading.Thread(target=self._read, name=f'roby-interface {self.name}',
                                        daemon=True)
        self._thread.start()
        local = sock.getsockname()
        try:
            reply = self.call([], 'handshake', server_address(*local[:2]),
                              [Symbol('actions'), Symbol('commands')])
        except BadCall as exc:
            self.close()
            raise InterfaceProtocolError(
                f'the handshake was refused ({exc.class_name}: {exc.roby_message}): '
                f'{self._not_v2()}', self.name) from None
        except InterfaceError:
            self.close()
            raise
        if not isinstance(reply, dict) or not isinstance(reply.get('actions'), list):
            self.close()
            raise InterfaceProtocolError(f'the handshake reply has no actions: '
                                         f'{self._not_v2()}', self.name)
        self.handshake = {str(k): v for k, v in reply.items()}
        return self

    def _unreachable(self, exc: OSError) -> str:
        why = exc.strerror or str(exc)
        if isinstance(exc, ConnectionRefusedError):
            return (f'{why}: is Roby running with its V2 interface on port {self.port} '
                    f'(roby run --v2, or --interface-versions=2)?')
        return why

    def _not_v2(self) -> str:
        hint = ' (Roby\'s V1 interface listens there)' if self.port == V1_PORT else ''
        return (f'this is not Roby\'s V2 interface{hint}; start roby run with --v2 and '
                f'connect to its V2 port ({DEFAULT_PORT} by default)')

    def close(self) -> None:
        """Close the connection (Roby sees the client go); calls then raise InterfaceClosed."""
        sock, self._sock = self._sock, None
        if sock is not None:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            sock.close()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5)
        self._fail(InterfaceClosed('the connection was closed by this client', self.name))

    def __enter__(self) -> 'RobyInterface':
        return self.connect()

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.close()

    @property
    def error(self) -> Optional[InterfaceError]:
        """Return what ended the connection, None while it is up."""
        return self._error

    # -- calls

    def call(self, path: Sequence[str], method: str, *args: Any, **keywords: Any) -> Any:
        """
        Call ``method`` of the interface object at ``path`` and return its reply.

        Strings given as ``method`` and keyword names are sent as Symbols.
        Raises BadCall with Roby's exception, InterfaceTimeout when there is
        no reply within ``timeout`` (a late reply is then dropped), or the
        error that ended the connection.
        """
        frame = dumps([[Symbol(p) for p in path], Symbol(method), list(args),
                       {Symbol(k): v for k, v in keywords.items()}])
        with self._call_lock:
            with self._lock:
                self._check()
            self._send(self._framer.encode(frame))
            end = time.monotonic() + self.timeout
            with self._changed:
                while not self._replies:
                    self._check()
                    left = end - time.monotonic()
                    if left <= 0:
                        self._abandoned += 1
                        raise InterfaceTimeout(f'no reply to {method} within {self.timeout} s',
                                               self.name)
                    self._changed.wait(min(left, _WAIT_STEP))
                tag, value = self._replies.pop(0)
        if tag == 'reply':
            return value
        raise self._bad_call(method, value)

    def _bad_call(self, method: str, value: Any) -> BadCall:
        if isinstance(value, Error):
            lines = str(value.message).strip().splitlines() or ['']
            return BadCall(f'{method}: Roby raised {value.class_name}: {lines[0].strip()}',
                           self.name, None, str(value.class_name), str(value.message))
        return BadCall(f'{method}: Roby raised {value!r}', self.name, None, '', repr(value))

    def _send(self, data: bytes) -> None:
        sock = self._sock
        if sock is None:
            raise InterfaceClosed('the connection is closed', self.name)
        try:
            with self._send_lock:
                sock.sendall(data)
        except OSError as exc:
            error = InterfaceClosed(f'cannot send: {exc.strerror or exc} (did Roby quit?)',
                                    self.name)
            self._fail(error)
            raise error from None

    def _check(self) -> None:
        if self._error is not None:
            raise self._error

    # -- commands

    def actions(self) -> list[ActionModel]:
        """Return the actions Roby offers (as the handshake gave them)."""
        return [a for a in self.handshake.get('actions', []) if isinstance(a, ActionModel)]

    def action(self, name: str) -> Optional[ActionModel]:
        """Return the action of that name, None if Roby has none."""
        return next((a for a in self.actions() if a.name == name), None)

    def start_job(self, action: str, **arguments: Any) -> int:
        """Start a job of ``action`` with its arguments; return its job id."""
        job_id = self.call([], 'start_job', action, **arguments)
        if not isinstance(job_id, int) or isinstance(job_id, bool):
            raise InterfaceProtocolError(f'start_job replied {job_id!r}, not a job id',
                                         self.name)
        with self._lock:
            self._jobs.setdefault(job_id, _JobHistory())
        return job_id

    def kill_job(self, job_id: int) -> bool:
        """Kill a job; return whether Roby had it (False: no such job)."""
        return self.call([], 'kill_job', job_id) is True

    def jobs(self) -> dict[int, JobInfo]:
        """Return the jobs Roby has that are not finalized, by job id."""
        reply = self.call([], 'jobs')
        if not isinstance(reply, dict):
            raise InterfaceProtocolError(f'jobs replied {reply!r}, not a Hash', self.name)
        out = {}
        for job_id, value in reply.items():
            if not isinstance(job_id, int) or not isinstance(value, list) or not value:
                raise InterfaceProtocolError(f'jobs replied {job_id!r} => {value!r}, not '
                                             'job id => [state, placeholder, job task]',
                                             self.name)
            rest = list(value[1:3]) + [None, None]
            out[job_id] = JobInfo(job_id, str(value[0]), rest[0], rest[1])
        return out

    # -- pushed messages

    def on_message(self, callback: Callback,
                   kinds: Optional[Sequence[type]] = None) -> Callable[[], None]:
        """
        Call ``callback(message)`` for every pushed message (of those classes); return a remover.

        Callbacks run in the reader thread, in arrival order: one that raises
        ends the connection with that error, and one must not make calls (their
        replies come through that thread: use ``messages()`` to act on them).
        """
        entry = (callback, None if kinds is None else frozenset(kinds))
        with self._lock:
            self._callbacks.append(entry)

        def remove() -> None:
            with self._lock:
                if entry in self._callbacks:
                    self._callbacks.remove(entry)
        return remove

    def on_job_progress(self, callback: Callable[[JobProgress], None]) -> Callable[[], None]:
        """Call ``callback(JobProgress)`` at each job state change; return a remover."""
        return self.on_message(callback, [JobProgress])

    def on_exception(self, callback: Callable[[ExceptionReport], None]) -> Callable[[], None]:
        """Call ``callback(ExceptionReport)`` for each plan exception; return a remover."""
        return self.on_message(callback, [ExceptionReport])

    def messages(self, kinds: Optional[Sequence[type]] = None,
                 timeout: Optional[float] = None) -> 'Messages':
        """
        Return an iterator over what Roby pushes from now on (messages of those classes).

        The messages are queued from this call on, so none is lost before
        the first ``next()``. It ends after ``timeout`` s without a message
        (None: never) or at ``close()``, and raises the error that ends the
        connection once what arrived before it is given.
        """
        if timeout is not None:
            timeout = _checked_timeout(timeout, 'timeout', self.name)
        return Messages(self, kinds, timeout)

    def job_states(self, job_id: int) -> list[str]:
        """Return the states job_id went through so far, as Roby named them."""
        with self._lock:
            history = self._jobs.get(job_id)
            return list(history.states) if history else []

    def job_exceptions(self, job_id: int) -> list[ExceptionReport]:
        """Return the exceptions that involved job_id so far."""
        with self._lock:
            history = self._jobs.get(job_id)
            return list(history.exceptions) if history else []

    def wait_for_job(self, job_id: int, state: Union[str, Collection[str]] = 'success',
                     timeout: Optional[float] = None) -> str:
        """
        Wait until the job reaches ``state`` (as Roby names it; or one of several); return it.

        When the job fails first (``failed``, ``planning_failed``), JobFailed
        carries Roby's exception, which Roby pushes after the job's progress in
        the same cycle (so it is waited for until that cycle's end); unless
        ``finalized`` is waited for: the job's end, however it ends. Another of
        Roby's terminal states (``success finished``) when one of them was
        waited for, or the job finalized without reaching ``state``, raise
        JobFailed too; nothing in ``timeout`` s, InterfaceTimeout.
        """
        if timeout is None:
            timeout = self.timeout
        else:
            timeout = _checked_timeout(timeout, 'timeout', self.name)
        wanted = {state} if isinstance(state, str) else set(state)
        end = time.monotonic() + timeout
        with self._changed:
            while True:
                history = self._jobs.setdefault(job_id, _JobHistory())
                reached = self._reached(history, wanted)
                if reached is not None:
                    if reached in wanted:
                        return reached
                    if reached not in ERROR_STATES or history.exceptions \
                            or history.cycles_after_error >= 1:
                        raise self._job_failed(job_id, reached, history)
                if self._error is not None:
                    raise self._error
                left = end - time.monotonic()
                if left <= 0:
                    seen = ' '.join(history.states) or 'nothing'
                    states = ' or '.join(sorted(wanted))
                    raise InterfaceTimeout(f'job {job_id} did not reach {states} within '
                                           f'{timeout} s (seen: {seen})', self.name)
                self._changed.wait(min(left, _WAIT_STEP))

    @staticmethod
    def _reached(history: _JobHistory, wanted: set[str]) -> Optional[str]:
        """Return the state that ends the wait: wanted, or one that rules it out; None yet."""
        for state in history.states:
            if state in wanted or (state in ENDS and wanted & ENDS) \
                    or (state in ERROR_STATES and 'finalized' not in wanted):
                return state
        return 'finalized' if 'finalized' in history.states else None

    def _job_failed(self, job_id: int, state: str, history: _JobHistory) -> JobFailed:
        name = f' ({history.name})' if history.name else ''
        report = next((e for e in history.exceptions if e.kind == 'fatal'),
                      history.exceptions[0] if history.exceptions else None)
        why = f': {report.summary()}' if report is not None \
            else f" (states: {' '.join(history.states)})"
        return JobFailed(f'job {job_id}{name} ended {state}{why}', self.name, None,
                         job_id, state, report)

    # -- the reader thread

    def _read(self) -> None:
        sock = self._sock
        assert sock is not None
        try:
            while True:
                try:
                    data = sock.recv(1 << 16)
                except OSError as exc:
                    if self._error is None and self._sock is not None:
                        raise InterfaceClosed(f'{exc.strerror or exc} (did Roby quit?)',
                                              self.name) from None
                    return
                if not data:
                    if self._sock is None:
                        return   # close(): it tells the waiters
                    held = ' in the middle of a frame' if self._framer.holding else ''
                    raise InterfaceClosed(f'Roby closed the connection{held} (did it quit?)',
                                          self.name, self._received)
                self._received += len(data)
                received = self._framer.feed(data)
                for reply in received.replies:
                    self._send(reply)
                for offset, message in received.messages:
                    self._message(offset, message)
                if received.closed is not None:
                    code, reason = received.closed
                    raise InterfaceClosed(f'Roby closed the interface (code {code}'
                                          f'{", " + reason if reason else ""})', self.name)
        except InterfaceError as exc:
            self._fail(exc)
        except Exception as exc:   # a bug: the connection ends, told, and waits with it
            self._fail(InterfaceClosed(f'the reader failed: {type(exc).__name__}: {exc}',
                                       self.name))

    def _message(self, offset: int, data: bytes) -> None:
        try:
            value = self._loads(data)
        except DecodeError as exc:
            raise InterfaceProtocolError(f'a message is no Marshal data Roby would send: '
                                         f'{exc.message}', self.name, offset) from None
        if not (isinstance(value, list) and len(value) == 2 and isinstance(value[0], Symbol)):
            raise InterfaceProtocolError(f'a message is not [tag, payload]: {value!r:.200}',
                                         self.name, offset)
        tag, payload = str(value[0]), value[1]
        if tag in ('reply', 'bad_call', 'protocol_error'):
            with self._changed:
                if self._abandoned:
                    self._abandoned -= 1
                else:
                    self._replies.append((tag, payload))
                self._changed.notify_all()
            return
        try:
            message = pushed(tag, payload)
        except ValueError as exc:
            raise InterfaceProtocolError(f'{exc}'[:300], self.name, offset) from None
        with self._changed:
            self._record(message)
            callbacks = [c for c, kinds in self._callbacks
                         if kinds is None or type(message) in kinds]
            self._changed.notify_all()
        for callback in callbacks:
            try:
                callback(message)
            except Exception as exc:
                raise InterfaceClosed(f'a message callback raised {type(exc).__name__}: '
                                      f'{exc}', self.name) from exc

    def _record(self, message: Pushed) -> None:
        if isinstance(message, JobProgress):
            history = self._jobs.setdefault(message.job_id, _JobHistory())
            history.name = message.job_name or history.name
            history.states.append(message.kind)
        elif isinstance(message, ExceptionReport):
            for job_id in message.job_ids:
                self._jobs.setdefault(job_id, _JobHistory()).exceptions.append(message)
        elif isinstance(message, CycleEnd):
            for history in self._jobs.values():
                if any(s in ERROR_STATES for s in history.states):
                    history.cycles_after_error += 1

    def _fail(self, error: InterfaceError) -> None:
        with self._changed:
            if self._error is None:
                self._error = error
            self._changed.notify_all()


class Messages:
    """What ``RobyInterface.messages`` returns: a queue of pushed messages, iterable."""

    def __init__(self, roby: RobyInterface, kinds: Optional[Sequence[type]],
                 timeout: Optional[float]) -> None:
        self._roby = roby
        self._timeout = timeout
        self._queue: 'queue.Queue[Pushed]' = queue.Queue()
        self._remove: Optional[Callable[[], None]] = roby.on_message(self._queue.put, kinds)

    def __iter__(self) -> Iterator[Pushed]:
        return self

    def __next__(self) -> Pushed:
        end = None if self._timeout is None else time.monotonic() + self._timeout
        while self._remove is not None:
            left = 0.1 if end is None else min(end - time.monotonic(), _WAIT_STEP)
            try:
                return self._queue.get(timeout=max(left, 0.0))
            except queue.Empty:
                self._roby._check()
                if end is not None and time.monotonic() >= end:
                    break
        self.close()
        raise StopIteration

    def close(self) -> None:
        """Stop queueing messages."""
        if self._remove is not None:
            self._remove()
            self._remove = None

    def __enter__(self) -> 'Messages':
        return self

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.close()


def _checked_timeout(value: float, what: str, name: str) -> float:
    """Return a timeout in seconds: positive, ``math.inf`` for none; else raise ValueError."""
    if not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0:
        raise ValueError(f'{name}: {what} must be a positive number of seconds '
                         f'(math.inf: no bound), got {value!r}')
    return float(value)
