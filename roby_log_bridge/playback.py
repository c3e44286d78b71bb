# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Timed playback of a log's mapped messages, without ROS.

``LogClock`` is the bridge's time source: Roby log time advancing with a
monotonic clock at a rate, pausable and steppable (the controls of
``ros2 bag play``). ``Player`` walks a log, maps it and hands each message to
a sink when the clock reaches its log time. The rclpy node is a thin layer
over both.
"""

from dataclasses import dataclass
import threading
import time

from .errors import RobyLogError
from .gc_pacing import streaming_gc
from .logfile import LogReader
from .mapping import Mapper


def unpublished(source, cycle, exc, what='cycle'):
    """
    Return the one-line error for a cycle (or some of its messages) left unpublished.

    A cycle that the plan model, mapping or message building cannot handle is
    an unexpected exception, not a reason to stop a live bridge: the nodes
    report it with this line (source, offset of the cycle's size prefix) and
    go on with the next cycle.
    """
    text = ' '.join(str(exc).split())
    if len(text) > 200:
        text = text[:200] + '...'
    return RobyLogError(f'cycle {cycle.index}: {what} not published: '
                        f'{type(exc).__name__}: {text}', source, cycle.pos)


class LogClock:
    """
    Log time in ns: advances at ``rate`` x the monotonic clock unless paused.

    Rate 0 means as fast as possible: the clock jumps to each message's time.
    """

    def __init__(self, rate=1.0, paused=False, monotonic=time.monotonic):
        self._cond = threading.Condition()
        self._mono = monotonic
        self._rate = rate
        self._paused = paused
        self._base_log = None
        self._base_mono = None
        self._steps = 0
        self._stopped = False

    @property
    def rate(self):
        """Return the playback rate."""
        return self._rate

    @property
    def paused(self):
        """Return whether the clock is paused."""
        return self._paused

    def _now(self):
        if self._base_log is None:
            return None
        if self._paused or self._rate == 0:
            return self._base_log
        return self._base_log + int((self._mono() - self._base_mono) * 1e9 * self._rate)

    def _rebase(self):
        self._base_log = self._now()
        self._base_mono = self._mono()

    def start(self, log_ns):
        """Set the clock to log time ``log_ns`` (playback start, loop restart)."""
        with self._cond:
            self._base_log = log_ns
            self._base_mono = self._mono()
            self._cond.notify_all()

    def now(self):
        """Return the current log time in ns (None before ``start``)."""
        with self._cond:
            return self._now()

    def set_rate(self, rate):
        """Change the rate; log time is continuous across the change."""
        with self._cond:
            if self._base_log is not None:
                self._rebase()
            self._rate = rate
            self._cond.notify_all()

    def pause(self):
        """Freeze log time."""
        with self._cond:
            if not self._paused and self._base_log is not None:
                self._rebase()
            self._paused = True
            self._cond.notify_all()

    def resume(self):
        """Let log time run again from where it was frozen."""
        with self._cond:
            self._paused = False
            self._base_mono = self._mono()
            self._cond.notify_all()

    def step(self):
        """Release exactly one message while paused; False if not paused."""
        with self._cond:
            if not self._paused:
                return False
            self._steps += 1
            self._cond.notify_all()
            return True

    def stop(self):
        """Wake every waiter for good (shutdown)."""
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    def wait_until(self, log_ns):
        """Block until log time reaches log_ns; False if stopped first."""
        with self._cond:
            while not self._stopped:
                if self._paused:
                    if self._steps:
                        self._steps -= 1
                        self._base_log = max(self._base_log, log_ns)
                        return True
                    self._cond.wait()
                    continue
                if self._rate == 0:
                    self._base_log = max(self._base_log, log_ns)
                    self._base_mono = self._mono()
                    return True
                now = self._now()
                if now >= log_ns:
                    return True
                self._cond.wait(timeout=(log_ns - now) / 1e9 / self._rate)
            return False

    def lateness(self, log_ns):
        """Return how late (wall seconds) the clock is past log_ns, 0 at rate 0."""
        with self._cond:
            if self._rate == 0 or self._paused:
                return 0.0
            return (self._now() - log_ns) / 1e9 / self._rate


@dataclass
class PlayerState:
    """What the player did so far (read by the node's diagnostics)."""

    cycles: int = 0
    published: int = 0
    loops: int = 0
    origin_ns: int = None
    position_ns: int = None
    last_lag: float = 0.0
    failed: int = 0
    error: Exception = None
    finished: bool = False


class Player:
    """
    Plays one log through a contract into ``publish``.

    ``prepare(OutMessage)``, if given, is applied to a whole cycle's messages
    before waiting for the first one is due (the node builds its ROS messages
    there), and ``publish`` then gets what it returned. A cycle that cannot be
    mapped, or messages that cannot be prepared or published, are counted in
    ``state.failed`` and handed to ``on_error`` (an ``unpublished`` error);
    playback goes on. An error of the log itself (truncation, a corrupt
    chunk) ends it in ``state.error``.
    """

    def __init__(self, path, contract, clock, publish, loop=False, start_offset=0.0,
                 on_loop=None, lag_samples=None, prepare=None, on_error=None):
        self.path = path
        self.contract = contract
        self.clock = clock
        self.publish = publish
        self.prepare = prepare
        self.loop = loop
        self.start_offset_ns = int(start_offset * 1e9)
        self.on_loop = on_loop
        self.lag_samples = lag_samples
        self.on_error = on_error
        self.state = PlayerState()
        self._stop = threading.Event()

    def stop(self):
        """Ask the player to finish now (this also wakes it up)."""
        self._stop.set()
        self.clock.stop()

    def run(self):
        """Play until the end (or forever with loop); errors land in state.error."""
        try:
            with streaming_gc():
                while not self._stop.is_set():
                    if not self._play_once() or not self.loop:
                        break
                    self.state.loops += 1
                    if self.on_loop is not None:
                        self.on_loop(self.state.loops)
        except Exception as exc:  # noqa: BLE001 - reported by the node, exit non-zero
            self.state.error = exc
        finally:
            self.clock.pause()   # log time stays where playback ended
            self.state.finished = True

    def _play_once(self):
        mapper = Mapper(self.contract)
        start = None
        state = self.state
        for cycle in LogReader(self.path).cycles():
            try:
                outs = mapper.map_cycle(cycle)
            except Exception as exc:  # noqa: BLE001 - one cycle never stops playback
                self._failed(cycle, exc)
                continue
            if start is None and cycle.messages:
                state.origin_ns = cycle.messages[0].stamp_ns
                start = state.origin_ns + self.start_offset_ns
                self.clock.start(start)
            ready, failure = self._prepared([m for m in outs if m.stamp_ns >= start])
            for m, item in ready:
                if not self.clock.wait_until(m.stamp_ns) or self._stop.is_set():
                    return False
                try:
                    self.publish(item)
                except Exception as exc:  # noqa: BLE001 - reported, the next one is tried
                    if self._stop.is_set():
                        return False
                    failure = failure or exc
                    continue
                state.published += 1
                state.position_ns = m.stamp_ns
                state.last_lag = self.clock.lateness(m.stamp_ns)
                if self.lag_samples is not None:
                    self.lag_samples.append(state.last_lag)
            if failure is not None:
                self._failed(cycle, failure, 'some messages')
            state.cycles += 1
        return True

    def _prepared(self, outs):
        """Return ``[(OutMessage, prepared)]`` and the first exception of ``prepare``."""
        if self.prepare is None:
            return [(m, m) for m in outs], None
        ready, failure = [], None
        for m in outs:
            try:
                ready.append((m, self.prepare(m)))
            except Exception as exc:  # noqa: BLE001 - reported by the caller
                failure = failure or exc
        return ready, failure

    def _failed(self, cycle, exc, what='cycle'):
        self.state.failed += 1
        if self.on_error is not None:
            self.on_error(unpublished(self.path, cycle, exc, what))
