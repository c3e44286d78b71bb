# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What a node says when it starts and when it ends, as a player does (``quiet``: nothing)."""

import time
from typing import Callable, Iterable, Optional

from rcl_interfaces.msg import ParameterType

from ..errors import one_line
from ..mapping import OutMessage
from .common import descriptor

PARAMETER = ('quiet', False, descriptor(
    'no start line, discovery line nor end summary on the log (errors and warnings stay)',
    ParameterType.PARAMETER_BOOL))


def start_line(doing: str, topics: Iterable[str]) -> str:
    """Return the start line: what is played or read (escaped to one line), then the topics."""
    names = list(topics)
    return one_line(f"{doing}, on {len(names)} topic(s): {', '.join(names)}")


class Tally:
    """
    What went out, for the end summary: messages per topic, log time, wall time, lateness.

    ``lateness(stamp_ns)`` (the replay's clock) tells how many wall seconds a
    message went out after its due time, None when it had none (rate 0,
    paused). ``gap()`` says that the next message does not follow the last
    one in the log (a loop, a seek): the log time between them is not played.
    """

    def __init__(self, topics: Iterable[str],
                 lateness: Optional[Callable[[int], Optional[float]]] = None) -> None:
        self.per_topic = {name: 0 for name in topics}
        self._lateness = lateness
        self.log_ns = 0
        self._last_ns: Optional[int] = None
        self.timed = 0
        self.late_max = 0.0
        self.late_sum = 0.0
        self.started = time.monotonic()
        self.last_publication: Optional[float] = None

    def start(self) -> None:
        """Start the wall time now (the first publication may come)."""
        self.started = time.monotonic()

    def add(self, out: OutMessage) -> None:
        """Count one published message."""
        self.per_topic[out.topic] = self.per_topic.get(out.topic, 0) + 1
        if self._last_ns is not None and out.stamp_ns > self._last_ns:
            self.log_ns += out.stamp_ns - self._last_ns
        self._last_ns = out.stamp_ns
        self.last_publication = time.monotonic()
        late = self._lateness(out.stamp_ns) if self._lateness is not None else None
        if late is not None:
            self.timed += 1
            self.late_sum += late
            self.late_max = max(self.late_max, late)

    def gap(self) -> None:
        """Say that the next message does not continue the log time of the last one."""
        self._last_ns = None

    def summary(self, what: str, acked: Optional[float] = None) -> str:
        """Return the end summary, the totals (``what`` escaped) then one line per topic."""
        total = sum(self.per_topic.values())
        end = self.last_publication if self.last_publication is not None else self.started
        line = (f'{one_line(what)}: {total} message(s), {self.log_ns / 1e9:.3f} s of log time in '
                f'{end - self.started:.3f} s of wall time')
        if acked is not None:
            line += f' (then {acked:.3f} s until subscribers acknowledged everything)'
        if self._lateness is not None:
            line += '; lateness ' + (
                f'max {self.late_max * 1e3:.1f} ms, mean {self.late_sum / self.timed * 1e3:.1f} '
                'ms' if self.timed else 'none (as fast as possible)')
        width = max(map(len, self.per_topic), default=0)
        return '\n'.join([line] + [f'  {name:<{width}}  {count}'
                                   for name, count in self.per_topic.items()])
