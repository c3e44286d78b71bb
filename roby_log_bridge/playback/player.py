# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Timed playback of a log's mapped messages, without ROS.

``LogClock`` is the bridge's time source: Roby log time advancing with a
monotonic clock at a rate, pausable and steppable (the controls of
``ros2 bag play``). ``Player`` walks a log, maps it and writes each message to
a ``Sink`` when the clock reaches its log time. The rclpy node is a thin layer
over both (its sink: the contract's publishers).
"""

from dataclasses import dataclass
import threading
import time
from typing import Callable, Optional, Sequence

from ..errors import ContentWarning, Location, RobyLogError, StrPath
from ..logfile import Cycle, LogReader
from ..mapping import Contract, Mapper, OutMessage
from ..mapping.sink import BuildsAhead, Sink

# the most min_spacing may add to a message's delay past its due time (wall seconds)
SPACING_SLACK = 0.1
# the longest the clock waits at once (wall seconds): then it looks again
MAX_WAIT = 60.0


def unpublished(source: Location, cycle: Cycle, exc: BaseException,
                what: str = 'cycle') -> RobyLogError:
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

    def __init__(self, rate: float = 1.0, paused: bool = False,
                 monotonic: Callable[[], float] = time.monotonic) -> None:
        self._cond = threading.Condition()
        self._mono = monotonic
        self._rate = rate
        self._paused = paused
        self._base_log: Optional[int] = None   # the log time at _base_mono; None: not started
        self._base_mono = 0.0
        self._steps = 0
        self._stopped = False
        self._interrupts = 0

    @property
    def rate(self) -> float:
        """Return the playback rate."""
        return self._rate

    @property
    def paused(self) -> bool:
        """Return whether the clock is paused."""
        return self._paused

    def _now(self) -> Optional[int]:
        if self._base_log is None:
            return None
        if self._paused or self._rate == 0:
            return self._base_log
        return self._base_log + int((self._mono() - self._base_mono) * 1e9 * self._rate)

    def _rebase(self) -> None:
        self._base_log = self._now()
        self._base_mono = self._mono()

    def start(self, log_ns: int) -> None:
        """Set the clock to log time ``log_ns`` (playback start, loop restart)."""
        with self._cond:
            self._base_log = log_ns
            self._base_mono = self._mono()
            self._cond.notify_all()

    def now(self) -> Optional[int]:
        """Return the current log time in ns (None before ``start``)."""
        with self._cond:
            return self._now()

    def set_rate(self, rate: float) -> None:
        """Change the rate; log time is continuous across the change."""
        with self._cond:
            if self._base_log is not None:
                self._rebase()
            self._rate = rate
            self._cond.notify_all()

    def pause(self) -> None:
        """Freeze log time."""
        with self._cond:
            if not self._paused and self._base_log is not None:
                self._rebase()
            self._paused = True
            self._cond.notify_all()

    def resume(self) -> None:
        """Let log time run again from where it was frozen."""
        with self._cond:
            self._paused = False
            self._base_mono = self._mono()
            self._cond.notify_all()

    def step(self) -> bool:
        """Release exactly one message while paused; False if not paused."""
        with self._cond:
            if not self._paused:
                return False
            self._steps += 1
            self._cond.notify_all()
            return True

    def stop(self) -> None:
        """Wake every waiter for good (shutdown)."""
        with self._cond:
            self._stopped = True
            self._cond.notify_all()

    def interrupt(self) -> None:
        """Make the current ``wait_until`` return False (a seek)."""
        with self._cond:
            self._interrupts += 1
            self._cond.notify_all()

    def wait_until(self, log_ns: int) -> bool:
        """Block until log time reaches log_ns; False if stopped or interrupted first."""
        with self._cond:
            interrupts = self._interrupts
            while not self._stopped and self._interrupts == interrupts:
                now = self._now()
                if self._paused:
                    if self._steps:
                        self._steps -= 1
                        self._base_log = log_ns if now is None else max(now, log_ns)
                        return True
                    self._cond.wait()
                    continue
                if self._rate == 0:
                    self._base_log = log_ns if now is None else max(now, log_ns)
                    self._base_mono = self._mono()
                    return True
                if now is None:   # not started: nothing is due
                    self._cond.wait()
                    continue
                if now >= log_ns:
                    return True
                # (capped: at a tiny rate the wait would pass what a timeout can hold;
                # the loop looks again)
                self._cond.wait(timeout=min((log_ns - now) / 1e9 / self._rate, MAX_WAIT))
            return False

    def lateness(self, log_ns: int) -> float:
        """Return how late (wall seconds) the clock is past log_ns, 0 at rate 0."""
        with self._cond:
            now = self._now()
            if self._rate == 0 or self._paused or now is None:
                return 0.0
            return (now - log_ns) / 1e9 / self._rate


@dataclass
class PlayerState:
    """What the player did so far (read by the node's diagnostics)."""

    cycles: int = 0
    published: int = 0
    loops: int = 0
    warnings: int = 0
    origin_ns: Optional[int] = None     # the log time of the first message
    position_ns: Optional[int] = None   # the log time of the last one published
    last_lag: float = 0.0
    failed: int = 0
    error: Optional[Exception] = None
    finished: bool = False
    note: Optional[str] = None   # why playback ended early (nothing to play, or to loop over)


@dataclass(frozen=True)
class Window:
    """
    What to play of a log, as ``ros2 bag play`` selects it.

    ``start_offset``: log seconds after the first message; ``duration``: log
    seconds after that start (None: to the end); ``until_ns``: the last log
    time to play (None: no limit); ``delay``: wall seconds to wait before
    each pass; ``min_spacing``: at a rate > 0, the fewest wall seconds between
    two publications, so that a burst of the log reaches a subscriber with a
    short history one message at a time (0: exactly at the log times).
    """

    start_offset: float = 0.0
    duration: Optional[float] = None
    until_ns: Optional[int] = None
    delay: float = 0.0
    min_spacing: float = 0.0

    def describe(self) -> str:
        """Return the window as the options give it (``start offset 5 s, duration 0 s``)."""
        parts = [f'start offset {self.start_offset:g} s'] if self.start_offset else []
        if self.duration is not None:
            parts.append(f'duration {self.duration:g} s')
        if self.until_ns is not None:
            parts.append(f'until {self.until_ns / 1e9:.6f}')
        return ', '.join(parts) or 'the whole log'

    def end_ns(self, start_ns: int) -> Optional[int]:
        """Return the last log time to play from ``start_ns`` (None: no end)."""
        ends = [e for e in (self.until_ns, None if self.duration is None
                            else start_ns + int(self.duration * 1e9)) if e is not None]
        return min(ends) if ends else None


# how a pass over the log ended
END, STOP, SEEK = 'end', 'stop', 'seek'


class Player:
    """
    Plays one log through a contract into a ``Sink``.

    Each message is written alone (``sink.write((message,))``) once the clock
    reaches its log time; the sink is not closed (the caller owns it). A
    cycle that cannot be mapped, or messages that the sink refuses, are counted in
    ``state.failed`` and handed to ``on_error`` (an ``unpublished`` error);
    playback goes on. An error of the log itself (truncation, a corrupt
    chunk) ends it in ``state.error``. ``on_warning`` gets each
    MessageWarning (what was published unresolved). Messages before the start
    (the start offset, or a seek) only rebuild the plan; the latest plan view
    among them (the contract's ``plan`` topic) is published at the start, so
    that the plan is current from there.
    """

    def __init__(self, path: StrPath, contract: Contract, clock: LogClock,
                 sink: Sink, loop: bool = False, window: Window = Window(),
                 on_loop: Optional[Callable[[int], None]] = None,
                 lag_samples: Optional[list[float]] = None,
                 on_error: Optional[Callable[[RobyLogError], None]] = None,
                 on_warning: Optional[Callable[[ContentWarning], None]] = None) -> None:
        self.path = path
        self.contract = contract
        self.clock = clock
        self.sink = sink
        self.loop = loop
        self.window = window
        self.on_loop = on_loop
        self.lag_samples = lag_samples
        self.on_error = on_error
        self.on_warning = on_warning
        self.state = PlayerState()
        self._stop = threading.Event()
        self._seek_ns: Optional[int] = None
        self._last_publication = 0.0
        self._spaced = 0.0   # what _space_out waited in the current burst
        # the earliest and latest log times the current pass published (None: none yet)
        self._span: Optional[tuple[int, int]] = None
        self._plan_topic = contract['plan'].name if 'plan' in contract else None

    def stop(self) -> None:
        """Ask the player to finish now (this also wakes it up)."""
        self._stop.set()
        self.clock.stop()

    def seek(self, log_ns: int) -> None:
        """Go on playing from log time ``log_ns`` (the plan is rebuilt up to it)."""
        self._seek_ns = log_ns
        self.clock.interrupt()

    def run(self) -> None:
        """Play until the end (or forever with loop); errors land in state.error."""
        try:
            start: Optional[int] = None   # the start offset
            while not self._stop.is_set():
                if start is None and self.window.delay > 0 \
                        and self._stop.wait(self.window.delay):
                    break
                outcome = self._play_once(start)
                if outcome == SEEK:
                    start, self._seek_ns = self._seek_ns, None
                    continue
                if outcome == STOP or not self._again(start is None):
                    break
                start = None
                self.state.loops += 1
                if self.on_loop is not None:
                    self.on_loop(self.state.loops)
        except Exception as exc:  # noqa: BLE001 - reported by the node, exit non-zero
            self.state.error = exc
        finally:
            self.clock.pause()   # log time stays where playback ended
            self.state.finished = True

    def _again(self, from_start: bool) -> bool:
        """
        Tell whether to play again after a pass that reached its end.

        Only with ``loop``, and only over a window that holds log time: a pass
        from the start that published nothing, or only messages of one
        instant, would restart at once, forever (``state.note`` says why not).
        """
        if from_start and self._span is None:
            self.state.note = f'nothing to play: no message in the window ' \
                              f'({self.window.describe()})'
            return False
        if not self.loop:
            return False
        if from_start and self._span is not None and self._span[0] == self._span[1]:
            self.state.note = f'not looped: the window ({self.window.describe()}) holds ' \
                              f'one instant of log time ({self._span[0] / 1e9:.6f})'
            return False
        return True

    def _play_once(self, seek_ns: Optional[int]) -> str:
        """Play one pass from the start offset or ``seek_ns``; return how it ended."""
        reader = LogReader(self.path)
        mapper = Mapper(self.contract, source=reader.path)
        state = self.state
        start: Optional[int] = None
        end: Optional[int] = None
        playing = False
        plan: Optional[OutMessage] = None   # the last plan view before the start, unpublished
        self._spaced = 0.0   # a pass starts a burst of its own
        self._span = None
        self._report(reader.warnings)
        for cycle in reader.cycles():
            try:
                outs = mapper.map_cycle(cycle)
            except Exception as exc:  # noqa: BLE001 - one cycle never stops playback
                self._failed(cycle, exc)
                continue
            finally:
                self._report(mapper.take_warnings())
            if start is None and cycle.messages:
                if state.origin_ns is None:
                    state.origin_ns = cycle.messages[0].stamp_ns
                first = state.origin_ns + int(self.window.start_offset * 1e9)
                start = first if seek_ns is None else seek_ns
                end = self.window.end_ns(first)
                self.clock.start(start)
            kept: list[OutMessage] = []
            for m in outs:
                # the pass starts at the first message due at or after the start;
                # from there on every message plays, in log order, even one whose
                # time goes backwards (a clock set back in Roby): published at once
                if playing or (start is not None and m.stamp_ns >= start):
                    playing = True
                    kept.append(m)
                elif m.topic == self._plan_topic:
                    plan = m
            if kept and plan is not None:
                kept.insert(0, plan)
                plan = None
            past_end = False
            if end is not None and any(m.stamp_ns > end for m in kept):
                past_end = True
                kept = [m for m in kept if m.stamp_ns <= end]
            outcome = self._publish_cycle(cycle, kept)
            if outcome != END or past_end:
                return outcome
        return END

    def _publish_cycle(self, cycle: Cycle, outs: list[OutMessage]) -> str:
        """Publish a cycle's messages at their log times; return END unless stopped or seeking."""
        state = self.state
        failure: Optional[Exception] = None
        if isinstance(self.sink, BuildsAhead):
            self.sink.ahead(outs)
        spaced = self.window.min_spacing > 0   # (else no lateness to look up per message)
        for m in outs:
            due = spaced and self.clock.lateness(m.stamp_ns) >= 0
            if not self.clock.wait_until(m.stamp_ns) or self._stop.is_set() \
                    or self._seek_ns is not None:
                return STOP if self._stop.is_set() else SEEK
            self._space_out(due)
            try:
                self.sink.write((m,))
            except Exception as exc:  # noqa: BLE001 - reported, the next one is tried
                if self._stop.is_set():
                    return STOP
                failure = failure or exc
                continue
            state.published += 1
            state.position_ns = m.stamp_ns
            self._span = (m.stamp_ns, m.stamp_ns) if self._span is None \
                else (min(self._span[0], m.stamp_ns), max(self._span[1], m.stamp_ns))
            state.last_lag = self.clock.lateness(m.stamp_ns)
            if self.lag_samples is not None:
                self.lag_samples.append(state.last_lag)
        if failure is not None:
            self._failed(cycle, failure, 'some messages')
        state.cycles += 1
        return SEEK if self._seek_ns is not None else END

    def _space_out(self, due: bool) -> None:
        """
        At a rate > 0, keep ``min_spacing`` wall seconds since the last publication.

        A burst is the run of messages that were due (or late) when their turn
        came; its waits add up to at most ``SPACING_SLACK``. So a burst is
        spread over the quiet time after it, a log that is dense throughout
        plays at its rate, as near as the slack allows, instead of falling
        further behind, and a player already late for another reason (a slow
        start, a stalled disk) still spaces out the backlog it catches up with.
        """
        spacing = self.window.min_spacing
        if spacing > 0 and self.clock.rate > 0 and not self.clock.paused:
            if not due:
                self._spaced = 0.0
            wait = self._last_publication + spacing - time.monotonic()
            if wait > 0 and self._spaced + wait <= SPACING_SLACK:
                # (what was asked: a loaded machine oversleeping does not end the spacing)
                time.sleep(wait)
                self._spaced += wait
        self._last_publication = time.monotonic()

    def _failed(self, cycle: Cycle, exc: BaseException, what: str = 'cycle') -> None:
        self.state.failed += 1
        if self.on_error is not None:
            self.on_error(unpublished(self.path, cycle, exc, what))

    def _report(self, warnings: Sequence[ContentWarning]) -> None:
        self.state.warnings += len(warnings)
        if self.on_warning is not None:
            for warning in warnings:
                self.on_warning(warning)
