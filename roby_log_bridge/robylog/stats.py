# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The timing report of ``roby-log stats``, from a log's index entries.

Every figure is computed as Roby computes it (lib/roby/cli/log.rb): Ruby
Time arithmetic is exact (a Float added to a Time keeps its exact binary
value), times are cut, not rounded, to the millisecond, floats are printed
with Ruby's rounding (:mod:`.rubyfmt`), and the CSV's first column is the
local time of the cycle start, as Ruby's ``Time#strftime`` prints it.
"""

import math
import os
import time
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, NotRequired, Optional, overload, TypedDict, TypeVar, Union

from ..errors import IndexFileError, RobyLogError, StrPath
from ..logfile import LogReader, index_path_for, read_index
from ..logfile.index import Entry, index_entry
from ..logfile.reader import is_log_time, MAX_SEC
from .rubyfmt import format_fixed, format_int
from ..ruby_marshal.shapes import describe

CSV_HEADER = ','.join((
    '0_actual_start', '1_cycle_index', '2_log_queue_size', '3_plan_task_count',
    '4_plan_event_count', '5_utime', '6_stime', '7_dump_time', '8_duration',
    '9_total_allocated_objects', '10_minor', '11_major', '12_live_object_count',
    '13_oob_removed', '14_gc_total_time'))

# a figure as logged: a Ruby Integer or Float
Figure = Union[int, float]
# one cycle's values by column name (as_json's per_cycle); actual_start is exact
CycleValues = dict[str, Union[Figure, Fraction]]
T = TypeVar('T')


@dataclass
class CycleInfos:
    """The index entries of a log, and the error that ended them early, if any."""

    entries: list[Entry]
    error: RobyLogError | None = None
    bad_index: IndexFileError | None = None   # an index that lied: the log was read instead


def cycle_infos(path: StrPath) -> CycleInfos:
    """
    Return the log's index entries, as Roby's ``Reader#index`` would.

    A valid ``.idx`` next to the log is read; a missing, stale or invalid one
    is rebuilt in memory (never written: the log's folder is the user's). A
    damaged log gives the entries of its complete cycles and the error.
    """
    idx = index_path_for(path)
    reader = LogReader(path)
    bad_index: Optional[IndexFileError] = None
    if os.path.exists(idx):
        try:
            index = read_index(idx, path)
            if index.valid_for(path):
                return CycleInfos(index.entries)
        except IndexFileError as exc:   # a hint only: the log tells
            bad_index = exc
    entries: list[Entry] = []
    try:
        for cycle in reader.cycles():
            entries.append(index_entry(cycle))
    except RobyLogError as exc:
        return CycleInfos(entries, exc, bad_index)
    return CycleInfos(entries, None, bad_index)


# Figures no Roby run can log: seconds beyond a log time's range, counts beyond
# a machine word (GC.stat's). Roby would print 2**1000 or 1e308 in full, then
# fail on the sums (Infinity has no '%i'); a report of such figures is a lie.
SECONDS = frozenset(('utime', 'stime', 'dump_time', 'end', 'gc_total_time', 'actual_start'))
MAX_COUNT = 2 ** 64


def sound_prefix(entries: list[Entry]) -> tuple[list[Entry], Optional[RobyLogError]]:
    """
    Return the entries before the first one whose figures are bad, and its error (or None).

    Every report (text, CSV, JSON) is of these entries: each names the same
    first bad cycle, at the same offset, whatever order it computes in.
    """
    for i, entry in enumerate(entries):
        try:
            cycle_values(entry)
            _field(entry, 'event_count', entry)
        except RobyLogError as exc:
            return entries[:i], exc
    return entries, None


@overload
def _field(info: object, name: str, entry: Entry) -> Figure:
    ...


@overload
def _field(info: object, name: str, entry: Entry, types: tuple[type[T]]) -> T:
    ...


def _field(info: object, name: str, entry: Entry,
           types: tuple[type, ...] = (int, float)) -> Any:
    """
    ``info[name]``, a finite number in range (or of ``types``).

    A missing field, one of another type or out of range ends the report,
    naming the cycle's offset.
    """
    value = info.get(name) if isinstance(info, dict) else None
    if value is None:
        raise RobyLogError(f'{_cycle(entry)} has no {name} in its '
                           'cycle_end timing information', None, entry.get('pos'))
    if type(value) not in types or type(value) is float and not math.isfinite(value):
        raise RobyLogError(f'{_cycle(entry)} has {describe(value)} as {name} '
                           'in its cycle_end timing information', None, entry.get('pos'))
    if type(value) in (int, float) and abs(value) > (MAX_SEC if name in SECONDS
                                                     else MAX_COUNT):
        raise RobyLogError(f'{_cycle(entry)} has an out-of-range '
                           f'{name} in its cycle_end timing information', None,
                           entry.get('pos'))
    return value


def _cycle(entry: Entry) -> str:
    """Name an entry's cycle in a message (an absurd index is not printed in full)."""
    index = entry.get('cycle_index')
    return f'cycle {index}' if type(index) is not int or abs(index) <= MAX_COUNT \
        else 'a cycle'


def _given(value: object, default: object) -> object:
    """Ruby's ``value || default``: only nil and false give the default."""
    return default if value is None or value is False else value


def _start(entry: Entry) -> Fraction:
    start = _field(entry, 'start', entry, (list,))
    if not is_log_time(start):
        raise RobyLogError(f'{_cycle(entry)} has {describe(start)} as start '
                           'in its cycle_end timing information, not [sec, usec] in range',
                           None, entry.get('pos'))
    sec, usec = start
    return Fraction(sec) + Fraction(usec, 1_000_000)


def _to_hms(t: Fraction) -> str:
    """Ruby's ``Time#to_hms``: hours since the epoch, minutes, seconds, ms (cut)."""
    sec = math.floor(t)
    ms = math.floor((t - sec) * 1_000_000) // 1000
    return f'{sec // 3600}:{sec % 3600 // 60:02d}:{sec % 60:02d}.{ms:03d}'


def _seconds(delta: Fraction) -> float:
    """Convert a Time difference as Ruby's ``Time#-`` does: nanoseconds over 1e9."""
    ns = delta * 1_000_000_000
    if ns.denominator == 1:
        return float(ns.numerator) / 1e9
    if delta.denominator < 2 ** 53 and abs(delta.numerator) < 2 ** 62:
        return float(delta.numerator) / float(delta.denominator)   # Rational#to_f
    return float(delta)


@dataclass(frozen=True)
class Summary:
    """The figures of the report's first lines; times are exact (Fractions)."""

    cycles: int
    first: Fraction
    last: Fraction
    utime: float
    stime: float
    real: float
    events: tuple[Figure, ...]

    @property
    def cpu_use(self) -> float:
        """Return (user + sys) / real, as Roby divides them (0 for a zero span)."""
        return (self.utime + self.stime) / self.real if self.real else 0.0


def summarize(entries: list[Entry]) -> Summary:
    """Return the Summary of a non-empty list of index entries."""
    last = _start(entries[-1]) + Fraction(_field(entries[-1], 'end', entries[-1]))
    first = _start(entries[0])
    return Summary(
        len(entries), first, last, sum(_field(e, 'utime', e) for e in entries),
        sum(_field(e, 'stime', e) for e in entries), _seconds(last - first),
        tuple(_field(e, 'event_count', e) for e in entries))


def summary_lines(entries: list[Entry]) -> list[str]:
    """Return the three lines before the CSV (``empty log file`` without cycles)."""
    if not entries:
        return ['empty log file']
    s = summarize(entries)
    total = sum(s.events)
    return [
        f'{s.cycles} cycles between {_to_hms(s.first)} and {_to_hms(s.last)}',
        f'Time: {format_fixed(s.utime, 2)}s user / {format_fixed(s.stime, 2)}s sys / '
        f'{format_fixed(s.real, 2)}s real ({format_int(s.cpu_use * 100)}% CPU use)',
        f'{total} log events, {total // s.cycles} events/cycle '
        f'(min: {min(s.events)}, max: {max(s.events)})',
    ]


COLUMNS = ('cycle_index', 'log_queue_size', 'plan_task_count', 'plan_event_count',
           'utime', 'stime', 'dump_time', 'duration', 'total_allocated_objects',
           'minor_gc_count', 'major_gc_count', 'live_object_count', 'oob_removed',
           'gc_total_time')
_FLOAT_COLUMNS = {'utime', 'stime', 'dump_time', 'duration', 'gc_total_time'}


def cycle_values(entry: Entry) -> CycleValues:
    """
    Return the CSV's values of one cycle, derived as Roby derives them.

    ``actual_start`` is exact (a Fraction); live objects are allocated minus
    freed; out-of-band GC removed what ``pre_oob_gc`` had not freed yet (0
    without it); a missing ``gc_total_time`` is 0.
    """
    def field(name: str, info: object = entry) -> Figure:
        return _field(info, name, entry)
    gc = _field(entry, 'gc', entry, (dict,))
    oob = _given(entry.get('pre_oob_gc'), gc)
    allocated, freed = field('total_allocated_objects', gc), field('total_freed_objects', gc)
    actual_start = _start(entry) + Fraction(field('actual_start'))
    if not 0 <= actual_start <= MAX_SEC:
        raise RobyLogError(f'{_cycle(entry)} has an out-of-range '
                           'actual_start in its cycle_end timing information', None,
                           entry.get('pos'))
    values: CycleValues = {'actual_start': actual_start}
    values.update((k, field(k)) for k in COLUMNS[:7])
    values.update(
        duration=field('end'), total_allocated_objects=allocated,
        minor_gc_count=field('minor_gc_count', gc), major_gc_count=field('major_gc_count', gc),
        live_object_count=allocated - freed,
        oob_removed=freed - field('total_freed_objects', oob),
        gc_total_time=field('gc_total_time', {'gc_total_time': _given(
            entry.get('gc_total_time'), 0)}))
    return values


def _local_hms_ms(t: Union[Figure, Fraction]) -> str:
    """Format like ``strftime("%H:%M:%S.%3N")`` of a local Time: cut to the ms."""
    sec = math.floor(t)
    ms = math.floor((t - sec) * 1000)
    return time.strftime('%H:%M:%S', time.localtime(sec)) + f'.{ms:03d}'


def csv_row(entry: Entry) -> str:
    """Return one cycle's CSV line (Roby puts a space, not a comma, after the time)."""
    values = cycle_values(entry)
    columns = [format_fixed(values[k], 3) if k in _FLOAT_COLUMNS else format_int(values[k])
               for k in COLUMNS]
    return _local_hms_ms(values['actual_start']) + ' ' + ','.join(columns)


class EventsPerCycle(TypedDict):
    """The log events per cycle of ``--json``."""

    mean: float
    min: Figure
    max: Figure


class StatsJson(TypedDict):
    """The figures of ``--json``, in their order; a log without cycles has none but two."""

    cycles: int
    start: NotRequired[float]
    end: NotRequired[float]
    user_time: NotRequired[float]
    sys_time: NotRequired[float]
    real_time: NotRequired[float]
    cpu_use: NotRequired[float]
    log_events: NotRequired[Figure]
    events_per_cycle: NotRequired[EventsPerCycle]
    per_cycle: list[CycleValues]


def as_json(entries: list[Entry]) -> StatsJson:
    """Return the report's figures as plain numbers (times in s since the epoch)."""
    rows = []
    for entry in entries:
        values = cycle_values(entry)
        values['actual_start'] = float(values['actual_start'])
        values['event_count'] = _field(entry, 'event_count', entry)
        rows.append(values)
    if not entries:
        return {'cycles': len(rows), 'per_cycle': rows}
    s = summarize(entries)
    return {
        'cycles': len(rows),
        'start': float(s.first), 'end': float(s.last), 'user_time': s.utime,
        'sys_time': s.stime, 'real_time': s.real, 'cpu_use': s.cpu_use,
        'log_events': sum(s.events), 'events_per_cycle': {
            'mean': sum(s.events) / s.cycles, 'min': min(s.events),
            'max': max(s.events)},
        'per_cycle': rows}
