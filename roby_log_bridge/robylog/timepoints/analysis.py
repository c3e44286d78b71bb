# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Timepoints nested per thread and per group, as Roby's ``Timepoints::Analysis``.

Each thread has a root; a group start opens a group in the thread's current
group, a timepoint is recorded with its duration since the previous thing
that happened in its group (its start, a timepoint or a nested group's end).
Durations and the :meth:`Analysis.format` text follow Roby's exactly.

Roby raises on two things real logs have; here they are defined:

- an end whose group is not open in its thread (its start was logged before
  logging began, e.g. Roby's ``roby run bootup``) closes a group *opened
  before the log*: it starts at the thread's first timepoint and encloses
  everything the thread logged before its end (its duration is a lower
  bound). An end also closes the groups opened inside its group that are
  still open (their own ends were not logged).
- a group still open at the end of the log (older Roby logs, a log cut
  short) is closed at the last time logged for its thread.
"""

from typing import Hashable, Iterator, Optional, Union

from .source import ruby_to_s, Timepoint
from ..rubyfmt import format_fixed

# a flame graph's stack: the thread's name, its groups' and a timepoint's
Stack = tuple[str, ...]


def seconds(delta_usec: int) -> float:
    """Convert a µs difference to float seconds, as Ruby's ``Time#-`` does."""
    return delta_usec * 1000 / 1e9


class Point:
    """A timepoint: its name, time (integer µs) and duration (float s)."""

    __slots__ = ('name', 'time', 'duration')

    def __init__(self, name: object, time: int, duration: float) -> None:
        self.name, self.time, self.duration = name, time, duration

    @property
    def start_time(self) -> int:
        """Return the point's time: a point starts and ends there."""
        return self.time

    end_time = start_time


class Group:
    """A group of timepoints; a thread's root is a Group without parent."""

    def __init__(self, name: object, parent: Optional['Group'] = None,
                 time: Optional[int] = None) -> None:
        self.name = name
        self.parent = parent
        self.items: list[Union[Point, Group]] = []
        self.opened_at = time          # None for a root: it starts at its first item
        self.current_time = time
        self.opened_before_log = False
        self.closed_by_log_end = False

    @property
    def start_time(self) -> int:
        """Return when the group was opened; for a root, when its first item started."""
        if self.parent is None or self.opened_at is None:   # only a root has no time
            return self.items[0].start_time
        return self.opened_at

    @property
    def end_time(self) -> int:
        """Return when the group was closed; for a root, when its last item ended."""
        if self.parent is None or self.current_time is None:   # only a root has no time
            return self.items[-1].end_time
        return self.current_time

    @property
    def duration(self) -> float:
        """End minus start, in float seconds."""
        return seconds(self.end_time - self.start_time)

    def add(self, time: int, name: object) -> None:
        """Record a timepoint."""
        last = time if self.current_time is None else self.current_time
        self.items.append(Point(name, time, seconds(time - last)))
        self.current_time = time

    def open(self, time: int, name: object) -> 'Group':
        """Open a group in this one and return it."""
        group = Group(name, self, time)
        self.items.append(group)
        return group

    def close_child(self, time: int) -> None:
        """Close this group's last item (the open child group) at ``time``."""
        child = self.items[-1]
        assert isinstance(child, Group)   # a group is closed while it is the last item
        child.current_time = time
        self.current_time = time

    def groups(self) -> Iterator['Group']:
        """Yield every group nested in this one, depth first."""
        for item in self.items:
            if isinstance(item, Group):
                yield item
                yield from item.groups()


class Analysis:
    """Feed it Timepoints (:meth:`feed`), then :meth:`finish` before reading."""

    def __init__(self) -> None:
        # thread id -> root Group, in order of appearance
        self.roots: dict[Hashable, Group] = {}
        self.thread_names: dict[Hashable, object] = {}
        self._current: dict[Hashable, Group] = {}
        self._last_time: dict[Hashable, int] = {}

    def feed(self, timepoint: Timepoint) -> None:
        """Add one Timepoint."""
        tid = timepoint.thread_id
        if tid not in self.roots:
            self.roots[tid] = self._current[tid] = Group(ruby_to_s(tid))
            self.thread_names[tid] = timepoint.thread_name
        last = self._last_time.get(tid, timepoint.time)
        self._last_time[tid] = max(last, timepoint.time)
        current = self._current[tid]
        if timepoint.kind == 'point':
            current.add(timepoint.time, timepoint.name)
        elif timepoint.kind == 'start':
            self._current[tid] = current.open(timepoint.time, timepoint.name)
        else:
            self._end(tid, timepoint.time, timepoint.name)

    def _end(self, tid: Hashable, time: int, name: object) -> None:
        root = self.roots[tid]
        target = self._current[tid]
        while target.parent is not None and target.name != name:   # up to the root
            target = target.parent
        if target is root:
            self._close_up_to(tid, None, time)
            target = self._opened_before_log(tid, time, name)
        self._close_up_to(tid, target, time)

    def _close_up_to(self, tid: Hashable, target: Optional[Group], time: int) -> None:
        """Close the thread's open groups from the innermost up to ``target``."""
        group = self._current[tid]
        while group.parent is not None:
            group.parent.close_child(time)
            self._current[tid] = group.parent
            if group is target:
                return
            group = group.parent

    def _opened_before_log(self, tid: Hashable, time: int, name: object) -> Group:
        root = self.roots[tid]
        start = root.items[0].start_time if root.items else time
        group = Group(name, root, start)
        group.opened_before_log = True
        group.items, root.items = root.items, [group]
        for item in group.items:
            if isinstance(item, Group):
                item.parent = group
        self._current[tid] = group
        return group

    def finish(self) -> 'Analysis':
        """Close the groups still open, at the last time of their thread."""
        for tid in self.roots:
            group = self._current[tid]
            while group.parent is not None:
                group.closed_by_log_end = True
                group = group.parent
            self._close_up_to(tid, None, self._last_time[tid])
        return self

    def format(self) -> str:
        """Roby's ``Analysis#format``: per root, one line per start, timepoint and end."""
        if not self.roots:
            return ''
        base = min(root.start_time for root in self.roots.values())
        lines: list[str] = []
        for root in self.roots.values():
            _format(root, 0, root.start_time, base, lines)
        return '\n'.join(lines)

    def flamegraph(self) -> list[tuple[Stack, float]]:
        """
        Return ``[(path, seconds)]`` sorted by path: the time spent in each path.

        A timepoint's path is its group's path plus its name and counts its
        duration; a group's own path counts its duration minus its items'.
        Equal paths (a group run every cycle) are summed. Roby's intended
        folding (its own crashes on a log with more or fewer than two threads).
        """
        folded: dict[Stack, float] = {}
        for root in self.roots.values():
            for path, value in _flame(root, ()):
                folded[path] = folded.get(path, 0) + value
        return sorted(folded.items())


def _f(value: float) -> str:
    return format_fixed(value, 3).rjust(5)


def _format(group: Group, indent: int, last_time: int, base: int, lines: list[str]) -> None:
    pad = ' ' * indent
    start, name = group.start_time, ruby_to_s(group.name)
    lines.append(f'{_f(seconds(start - base))} {_f(seconds(start - last_time))}       '
                 f'{pad}{name}:start')
    last = last_time
    for item in group.items:
        if isinstance(item, Group):
            _format(item, indent + 2, last, base, lines)
            last = item.end_time
        else:
            lines.append(f'{_f(seconds(item.time - base))} {_f(seconds(item.time - last))}'
                         f'       {pad}  {ruby_to_s(item.name)}')
            last = item.time
    end = group.end_time
    lines.append(f'{_f(seconds(end - base))} {_f(seconds(end - last))} '
                 f'{_f(group.duration)} {pad}{name}:end')


def _flame(group: Group, prefix: Stack) -> Iterator[tuple[Stack, float]]:
    path = prefix + (ruby_to_s(group.name),)
    inner: float = 0
    for item in group.items:
        if isinstance(item, Group):
            yield from _flame(item, path)
        else:
            yield path + (ruby_to_s(item.name),), item.duration
        inner = inner + item.duration
    yield path, group.duration - inner
