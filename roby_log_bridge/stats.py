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

from .errors import IndexFileError, RobyLogError
from .logfile import LogReader, index_path_for, read_index
from .logfile.index import index_entry
from .rubyfmt import format_fixed, format_int

CSV_HEADER = ','.join((
    '0_actual_start', '1_cycle_index', '2_log_queue_size', '3_plan_task_count',
    '4_plan_event_count', '5_utime', '6_stime', '7_dump_time', '8_duration',
    '9_total_allocated_objects', '10_minor', '11_major', '12_live_object_count',
    '13_oob_removed', '14_gc_total_time'))


@dataclass
class CycleInfos:
    """The index entries of a log, and the error that ended them early, if any."""

    entries: list
    error: RobyLogError = None


def cycle_infos(path):
    """
    Return the log's index entries, as Roby's ``Reader#index`` would.

    A valid ``.idx`` next to the log is read; a missing, stale or invalid one
    is rebuilt in memory (never written: the log's folder is the user's). A
    damaged log gives the entries of its complete cycles and the error.
    """
    idx = index_path_for(path)
    reader = LogReader(path)
    if os.path.exists(idx):
        try:
            index = read_index(idx)
            if index.valid_for(path):
                return CycleInfos(index.entries)
        except IndexFileError:
            pass
    entries = []
    try:
        for cycle in reader.cycles():
            entries.append(index_entry(cycle))
    except RobyLogError as exc:
        return CycleInfos(entries, exc)
    return CycleInfos(entries)


def _field(info, name, entry):
    """``info[name]``; a missing field ends the report, naming the cycle's offset."""
    value = info.get(name) if isinstance(info, dict) else None
    if value is None:
        raise RobyLogError(f'cycle {entry.get("cycle_index")} has no {name} in its '
                           'cycle_end timing information', None, entry.get('pos'))
    return value


def _given(value, default):
    """Ruby's ``value || default``: only nil and false give the default."""
    return default if value is None or value is False else value


def _start(entry):
    sec, usec = _field(entry, 'start', entry)
    return Fraction(sec) + Fraction(usec, 1_000_000)


def _to_hms(t):
    """Ruby's ``Time#to_hms``: hours since the epoch, minutes, seconds, ms (cut)."""
    sec = math.floor(t)
    ms = math.floor((t - sec) * 1_000_000) // 1000
    return f'{sec // 3600}:{sec % 3600 // 60:02d}:{sec % 60:02d}.{ms:03d}'


def _seconds(delta):
    """Convert a Time difference as Ruby's ``Time#-`` does: nanoseconds over 1e9."""
    ns = delta * 1_000_000_000
    if ns.denominator == 1:
        return float(ns.numerator) / 1e9
    if delta.denominator < 2 ** 53 and abs(delta.numerator) < 2 ** 62:
        return float(delta.numerator) / float(delta.denominator)   # Rational#to_f
    return float(delta)


def summary_lines(entries):
    """Return the three lines before the CSV (``empty log file`` without cycles)."""
    count = len(entries)
    if not count:
        return ['empty log file']
    first = _start(entries[0])
    last = _start(entries[-1]) + Fraction(_field(entries[-1], 'end', entries[-1]))
    utime = sum(_field(e, 'utime', e) for e in entries)
    stime = sum(_field(e, 'stime', e) for e in entries)
    real = _seconds(last - first)
    ratio = (utime + stime) / real if real else 0.0
    events = [_field(e, 'event_count', e) for e in entries]
    total = sum(events)
    return [
        f'{count} cycles between {_to_hms(first)} and {_to_hms(last)}',
        f'Time: {format_fixed(utime, 2)}s user / {format_fixed(stime, 2)}s sys / '
        f'{format_fixed(real, 2)}s real ({format_int(ratio * 100)}% CPU use)',
        f'{total} log events, {total // count} events/cycle '
        f'(min: {min(events)}, max: {max(events)})',
    ]


def _local_hms_ms(t):
    """``strftime('%H:%M:%S.%3N')`` of a local Time: cut to the millisecond."""
    sec = math.floor(t)
    ms = math.floor((t - sec) * 1000)
    return time.strftime('%H:%M:%S', time.localtime(sec)) + f'.{ms:03d}'


def csv_row(entry):
    """One cycle's CSV line, with Roby's quirk of a space after the time column."""
    def field(name, info=entry):
        return _field(info, name, entry)
    gc = field('gc')
    oob = _given(entry.get('pre_oob_gc'), gc)   # no out-of-band GC: nothing removed
    start = _start(entry) + Fraction(field('actual_start'))
    ints = [field(k) for k in ('cycle_index', 'log_queue_size', 'plan_task_count',
                               'plan_event_count')]
    floats = [field(k) for k in ('utime', 'stime', 'dump_time', 'end')]
    allocated, freed = field('total_allocated_objects', gc), field('total_freed_objects', gc)
    gc_ints = [allocated, field('minor_gc_count', gc), field('major_gc_count', gc),
               allocated - freed, freed - field('total_freed_objects', oob)]
    columns = ([format_int(v) for v in ints] + [format_fixed(v, 3) for v in floats]
               + [format_int(v) for v in gc_ints]
               + [format_fixed(_given(entry.get('gc_total_time'), 0), 3)])
    return _local_hms_ms(start) + ' ' + ','.join(columns)


def as_json(entries):
    """Return the report's figures as plain numbers (times in s since the epoch)."""
    rows = []
    for entry in entries:
        gc = _field(entry, 'gc', entry)
        oob = _given(entry.get('pre_oob_gc'), gc)
        start = _start(entry)
        rows.append({
            'actual_start': float(start + Fraction(_field(entry, 'actual_start', entry))),
            **{k: _field(entry, k, entry) for k in (
                'cycle_index', 'log_queue_size', 'plan_task_count', 'plan_event_count',
                'utime', 'stime', 'dump_time')},
            'duration': _field(entry, 'end', entry),
            'total_allocated_objects': gc['total_allocated_objects'],
            'minor_gc_count': gc['minor_gc_count'], 'major_gc_count': gc['major_gc_count'],
            'live_object_count': gc['total_allocated_objects'] - gc['total_freed_objects'],
            'oob_removed': gc['total_freed_objects'] - oob['total_freed_objects'],
            'gc_total_time': _given(entry.get('gc_total_time'), 0),
            'event_count': _field(entry, 'event_count', entry),
        })
    out = {'cycles': len(rows)}
    if rows:
        first = _start(entries[0])
        last = _start(entries[-1]) + Fraction(_field(entries[-1], 'end', entries[-1]))
        user = sum(r['utime'] for r in rows)
        system = sum(r['stime'] for r in rows)
        real = _seconds(last - first)
        events = [r['event_count'] for r in rows]
        out.update({
            'start': float(first), 'end': float(last), 'user_time': user,
            'sys_time': system, 'real_time': real,
            'cpu_use': (user + system) / real if real else 0.0,
            'log_events': sum(events), 'events_per_cycle': {
                'mean': sum(events) / len(events), 'min': min(events), 'max': max(events)}})
    out['per_cycle'] = rows
    return out
