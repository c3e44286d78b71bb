# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A Timeline as one static SVG picture, for reports: every task a row.

Each row is a ``<g class="task">`` with the task's id, model and state as
data attributes and its model, arguments and times in a ``<title>`` (the
hover text of SVG viewers). Events of a row are one path, to keep long logs
small.
"""

import datetime
import math
from typing import Callable, Iterable, Optional

from ...escape import markup_attribute, markup_text
from .data import ErrorMark, TaskRow, Timeline
from .style import (
    EVENT_COLOUR, LIFELINE_COLOUR, MODE_STYLE, nice_step, OTHER_MODE, STATE_STYLE,
)

WIDTH = 1200
LABEL_W = 300
ROW_H = 16
HEAD_H = 60
AXIS_H = 30
CHAR_W = 7      # an upper bound of a digit's width at font-size 11 (DejaVu Sans: 7.0)
FAILED_W = 24   # the block of a task that failed to start, ending where it failed


def _clock(origin_ns: int, t: float, step: float) -> str:
    when = datetime.datetime.fromtimestamp(origin_ns / 1e9 + t, datetime.timezone.utc)
    text = when.strftime('%H:%M:%S')
    digits = 3 if step >= 1e-3 else 6   # ticks are log times: not round clock times
    return text + f'.{when.microsecond:06d}'[:digits + 1]


def _mark(mode: str, x: float, y: float) -> str:
    """Return the SVG shape of an exception mark (the page draws the same shapes)."""
    colour = MODE_STYLE.get(mode, OTHER_MODE)[0]
    s = 5
    if mode == 'handled':
        return f'<circle cx="{x:.1f}" cy="{y:.1f}" r="{s - 1}" fill="{colour}" stroke="#000"/>'
    if mode == 'nonfatal':
        d = f'M{x:.1f} {y - s:.1f}l{s} {2 * s - 1}h{-2 * s}z'
    else:
        d = f'M{x:.1f} {y - s:.1f}l{s} {s}l{-s} {s}l{-s} {-s}z'
    fill = 'none' if mode == 'emit_failed' else colour
    return f'<path d="{d}" fill="{fill}" stroke="#000"/>'


def _when(t: Optional[float]) -> str:
    return '-' if t is None else f'+{t:.6f} s'


def _task_title(row: TaskRow) -> str:
    role = [name for name, on in (('mission', row.mission_ever),
                                  ('permanent', row.permanent_ever),
                                  ('quarantined', row.quarantined)) if on]
    head = f'{row.model} #{row.id}' + (f" ({', '.join(role)})" if role else '')
    return (f'{head}\narguments: {row.arguments or "-"}\nevents: {row.model_events or "-"}\n'
            f'state: {row.state}\n'
            f'added {_when(row.added)}, started {_when(row.start)}, '
            f'stopped {_when(row.stop)}, finalized {_when(row.finalized)}')


def render_svg(timeline: Timeline, width: int = WIDTH) -> str:
    """Return the SVG text of a timeline."""
    t0, t1 = timeline.start, max(timeline.end, timeline.start + 1e-3)
    margin = (t1 - t0) * 0.02
    t0, t1 = t0 - margin, t1 + margin
    plot_w = width - LABEL_W - 10
    top = HEAD_H + AXIS_H
    height = top + ROW_H * len(timeline.tasks) + 10

    def x_of(t: float) -> float:
        return LABEL_W + (t - t0) / (t1 - t0) * plot_w

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
           f'viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="11">',
           f'<title>{markup_text(timeline.name)}: timeline</title>',
           f'<rect width="{width}" height="{height}" fill="#fff"/>',
           f'<defs><clipPath id="plot"><rect x="{LABEL_W}" y="0" width="{plot_w}" '
           f'height="{height}"/></clipPath></defs>',
           f'<text x="6" y="16" font-size="14" font-weight="bold">{markup_text(timeline.name)}'
           f'</text><text x="{LABEL_W}" y="16">{len(timeline.tasks)} tasks, '
           f'{sum(len(r.events) for r in timeline.tasks)} events, '
           f'{len(timeline.errors)} exceptions; log start '
           f'{markup_text(_clock(timeline.origin_ns, 0, 1e-3))} UTC</text>']
    out.extend(_legend())
    out.extend(_axis(timeline, t0, t1, x_of, height, width))
    shown = {row.id for row in timeline.tasks}
    error_rows: dict[Optional[int], list[ErrorMark]] = {}
    for e in timeline.errors:   # on the row of their task, else above the rows
        error_rows.setdefault(e.task if e.task in shown else None, []).append(e)
    for i, row in enumerate(timeline.tasks):
        out.extend(_row(row, top + i * ROW_H, x_of, timeline.end, error_rows.get(row.id, ()),
                        LABEL_W + plot_w))
    for e in error_rows.get(None, ()):
        out.append(_error(e, x_of(e.time), top - 6))
    out.append('</svg>\n')
    return '\n'.join(out)


def _legend() -> list[str]:
    """Return the legend: the states on one line, the exception modes below."""
    out = []
    x = 6
    for state, (colour, text) in STATE_STYLE.items():
        out.append(f'<rect x="{x}" y="26" width="12" height="9" fill="{colour}" '
                   f'stroke="#0006"/><text x="{x + 15}" y="35">{markup_text(text)}</text>')
        x += 24 + 6 * len(text)
    x = 6
    for mode, (_, text) in MODE_STYLE.items():
        out.append(f'{_mark(mode, x + 6, 45)}<text x="{x + 15}" y="49">{markup_text(text)}</text>')
        x += 24 + 6 * len(text)
    out.append(f'<text x="{x + 2}" y="49" font-size="10" font-weight="bold">Q</text>'
               f'<text x="{x + 15}" y="49">quarantined</text>')
    return out


def _axis(timeline: Timeline, t0: float, t1: float, x_of: Callable[[float], float],
          height: int, width: int) -> list[str]:
    step = nice_step(t1 - t0, (width - LABEL_W) / 110)
    out = [f'<g class="axis" stroke="#ccc"><line x1="{LABEL_W}" y1="{HEAD_H + AXIS_H}" '
           f'x2="{width}" y2="{HEAD_H + AXIS_H}"/>']
    k = math.ceil(t0 / step)
    digits = 0 if step >= 1 else min(6, len(f'{step:.6f}'.rstrip('0').split('.')[1]))
    while k * step <= t1:
        t = k * step
        x = x_of(t)
        labels = (f'+{t:.{digits}f} s', _clock(timeline.origin_ns, t, step))
        # right of the tick, or left of it where the picture would cut them
        at = ' text-anchor="end"' if x + 3 + CHAR_W * max(map(len, labels)) > width else ''
        lx = x - 3 if at else x + 3
        out.append(f'<line x1="{x:.1f}" y1="{HEAD_H + AXIS_H - 6}" x2="{x:.1f}" '
                   f'y2="{height}" stroke-dasharray="2 4"/>'
                   f'<text x="{lx:.1f}" y="{HEAD_H + 10}" stroke="none" fill="#333"{at}>'
                   f'{labels[0]}</text><text x="{lx:.1f}" y="{HEAD_H + 22}" '
                   f'stroke="none" fill="#333"{at}>{labels[1]}</text>')
        k += 1
    out.append('</g>')
    return out


def _error(e: ErrorMark, x: float, y: float) -> str:
    """Return an exception's mark with its hover text."""
    involved = f"\ninvolved tasks: {', '.join(map(str, e.involved))}" if e.involved else ''
    title = f'{e.mode}: {e.exception_class}\n{e.message}\nat {_when(e.time)}{involved}'
    return (f'<g class="error" data-mode="{markup_attribute(e.mode)}"><title>'
            f'{markup_text(title)}</title>{_mark(e.mode, x, y)}</g>')


def _row(row: TaskRow, y: int, x_of: Callable[[float], float], log_end: float,
         errors: Iterable[ErrorMark], right: int) -> list[str]:
    mid = y + ROW_H / 2
    end = row.finalized if row.finalized is not None else log_end
    colour = STATE_STYLE[row.state][0]
    label = ('[M] ' if row.mission_ever else '') + ('[P] ' if row.permanent_ever else '')
    weight = ' font-weight="bold"' if row.mission_ever else ''
    out = [f'<g class="task" data-id="{row.id}" data-model="{markup_attribute(row.model)}" '
           f'data-state="{row.state}" data-mission="{str(row.mission_ever).lower()}" '
           f'data-permanent="{str(row.permanent_ever).lower()}">'
           f'<title>{markup_text(_task_title(row))}</title>',
           f'<text x="6" y="{mid + 4:.1f}"{weight}>{label}{markup_text(row.model)} '
           f'<tspan fill="#777">#{row.id}</tspan></text><g clip-path="url(#plot)">',
           f'<line x1="{x_of(row.added):.1f}" y1="{mid:.1f}" x2="{x_of(end):.1f}" '
           f'y2="{mid:.1f}" stroke="{LIFELINE_COLOUR}"/>']
    if row.start is not None:
        x0 = x_of(row.start)
        x1 = max(x_of(row.stop if row.stop is not None else end), x0 + 2)
        outline = ' stroke="#1a237e" stroke-width="2"' if row.mission_ever else \
            ' stroke="#00838f" stroke-width="2" stroke-dasharray="4 2"' \
            if row.permanent_ever else ''
        out.append(f'<rect class="bar" x="{x0:.1f}" y="{y + 3}" width="{x1 - x0:.1f}" '
                   f'height="{ROW_H - 6}" fill="{colour}"{outline}/>')
    elif row.stop is not None:   # failed to start: the legend's block, up to where it failed
        out.append(f'<rect class="failed-start" x="{x_of(row.stop) - FAILED_W:.1f}" y="{y + 3}" '
                   f'width="{FAILED_W}" height="{ROW_H - 6}" fill="{colour}" stroke="#0006"/>')
    if row.events:
        ticks = ''.join(f'M{x_of(t):.1f} {y + 1}v{ROW_H - 2}' for t, _ in row.events)
        out.append(f'<path class="events" d="{ticks}" stroke="{EVENT_COLOUR}" '
                   f'stroke-width="1.5"><title>'
                   + markup_text(', '.join(f'{s} {_when(t)}' for t, s in row.events))
                   + '</title></path>')
    for e in errors:
        out.append(_error(e, x_of(e.time), mid))
    if row.quarantined:
        out.append(f'<text class="quarantined" x="{min(right - 10, x_of(end) + 8):.1f}" '
                   f'y="{mid + 4:.1f}" font-size="10" font-weight="bold">Q</text>')
    out.append('</g></g>')
    return out
