# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A Timeline as one self-contained HTML page (no network: script, style, data inline).

The data is columnar JSON (one array per field, times in integer microseconds
after the log's first message), so tens of thousands of tasks stay a few MB;
the page's script (page.js) draws only the rows in view.
"""

from importlib import resources
import re
from typing import Generic, Hashable, Optional, TypedDict, TypeVar

from ...escape import markup_text, script_json
from .data import MODES, STATES, Timeline
from .style import EVENT_COLOUR, LIFELINE_COLOUR, MODE_STYLE, OTHER_MODE, STATE_STYLE

K = TypeVar('K', bound=Hashable)


def _us(t: Optional[float]) -> int:
    return -1 if t is None else round(t * 1e6)


class _Interner(Generic[K]):
    """Names (None too) -> small integers, in first-seen order."""

    def __init__(self) -> None:
        self.index: dict[K, int] = {}

    def __call__(self, name: K) -> int:
        return self.index.setdefault(name, len(self.index))

    def names(self) -> list[K]:
        return list(self.index)


class TaskColumns(TypedDict):
    """One array per field of the task rows; times in µs, -1 for none."""

    id: list[int]
    model: list[int]    # index in PageData.models
    args: list[str]
    modelEvents: list[int]   # index in PageData.modelEvents
    added: list[int]
    start: list[int]
    stop: list[int]
    gone: list[int]
    state: list[int]    # index in PageData.states
    flags: list[int]    # bits: mission ever, permanent ever, mission, permanent, quarantined


class EventColumns(TypedDict):
    """The emitted events: their row, time (µs) and symbol (index in PageData.symbols)."""

    task: list[int]
    t: list[int]
    sym: list[int]


class ErrorColumns(TypedDict):
    """The exceptions: their row (-1: none shown), time (µs), mode, class, message."""

    task: list[int]
    t: list[int]
    mode: list[int]     # index in PageData.modes
    cls: list[int]      # index in PageData.classes
    msg: list[str]
    involved: list[list[int]]   # task ids


class PageData(TypedDict):
    """What the page's script reads (its JSON), in the page's own names."""

    name: str
    origin: float
    start: float
    end: float
    cycles: int
    error: Optional[str]
    states: list[str]
    modes: list[str]
    stateColour: dict[str, str]
    stateText: dict[str, str]
    modeColour: dict[str, str]
    modeText: dict[str, str]
    eventColour: str
    lifeline: str
    models: list[str]
    symbols: list[Optional[str]]
    classes: list[Optional[str]]
    modelEvents: list[str]
    tasks: TaskColumns
    events: EventColumns
    errors: ErrorColumns


def page_data(timeline: Timeline) -> PageData:
    """Return the JSON-ready data of the page."""
    models: _Interner[str] = _Interner()
    symbols: _Interner[Optional[str]] = _Interner()
    classes: _Interner[Optional[str]] = _Interner()
    model_events: _Interner[str] = _Interner()
    state_index = {s: i for i, s in enumerate(STATES)}
    modes = list(MODES) + sorted({e.mode for e in timeline.errors} - set(MODES))
    mode_index = {m: i for i, m in enumerate(modes)}
    tasks: TaskColumns = {'id': [], 'model': [], 'args': [], 'modelEvents': [], 'added': [],
                          'start': [], 'stop': [], 'gone': [], 'state': [], 'flags': []}
    events: EventColumns = {'task': [], 't': [], 'sym': []}
    row_of: dict[Optional[int], int] = {}   # task id -> row (looked up with None too)
    for i, row in enumerate(timeline.tasks):
        row_of[row.id] = i
        tasks['id'].append(row.id)
        tasks['model'].append(models(row.model))
        tasks['args'].append(row.arguments)
        tasks['modelEvents'].append(model_events(row.model_events))
        tasks['added'].append(_us(row.added))
        tasks['start'].append(_us(row.start))
        tasks['stop'].append(_us(row.stop))
        tasks['gone'].append(_us(row.finalized))
        tasks['state'].append(state_index[row.state])
        tasks['flags'].append(row.mission_ever | row.permanent_ever << 1 | row.mission << 2
                              | row.permanent << 3 | row.quarantined << 4)
        for t, symbol in row.events:
            events['task'].append(i)
            events['t'].append(_us(t))
            events['sym'].append(symbols(symbol))
    errors: ErrorColumns = {'task': [], 't': [], 'mode': [], 'cls': [], 'msg': [],
                            'involved': []}
    for e in timeline.errors:
        errors['task'].append(row_of.get(e.task, -1))
        errors['t'].append(_us(e.time))
        errors['mode'].append(mode_index[e.mode])
        errors['cls'].append(classes(e.exception_class))
        errors['msg'].append(e.message)
        errors['involved'].append(e.involved)
    return {
        'name': timeline.name, 'origin': timeline.origin_ns / 1e9,
        'start': timeline.start, 'end': timeline.end, 'cycles': timeline.cycles,
        'error': str(timeline.error) if timeline.error is not None else None,
        'states': list(STATES), 'modes': modes,
        'stateColour': {s: c for s, (c, _) in STATE_STYLE.items()},
        'stateText': {s: t for s, (_, t) in STATE_STYLE.items()},
        'modeColour': {m: MODE_STYLE.get(m, OTHER_MODE)[0] for m in modes},
        'modeText': {m: MODE_STYLE.get(m, (None, m))[1] for m in modes},
        'eventColour': EVENT_COLOUR, 'lifeline': LIFELINE_COLOUR,
        'models': models.names(), 'symbols': symbols.names(), 'classes': classes.names(),
        'modelEvents': model_events.names(),
        'tasks': tasks, 'events': events, 'errors': errors,
    }


def _asset(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding='utf-8')


def render_html(timeline: Timeline) -> str:
    """Return the page of a timeline, as text."""
    parts = {'TITLE': markup_text(f'{timeline.name}: timeline'), 'SCRIPT': _asset('page.js'),
             'DATA': script_json(page_data(timeline))}
    return re.sub(r'\{\{(TITLE|SCRIPT|DATA)\}\}', lambda m: parts[m.group(1)],
                  _asset('page.html'))
