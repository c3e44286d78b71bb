# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A Timeline as one self-contained HTML page (no network: script, style, data inline).

The data is columnar JSON (one array per field, times in integer microseconds
after the log's first message), so tens of thousands of tasks stay a few MB;
the page's script (page.js) draws only the rows in view.
"""

from importlib import resources
import re

from ...escape import markup_text, script_json
from .data import MODES, STATES
from .style import EVENT_COLOUR, LIFELINE_COLOUR, MODE_STYLE, OTHER_MODE, STATE_STYLE


def _us(t):
    return -1 if t is None else round(t * 1e6)


class _Interner:
    """Strings -> small integers, in first-seen order."""

    def __init__(self):
        self.index = {}

    def __call__(self, name):
        return self.index.setdefault(name, len(self.index))

    def names(self):
        return list(self.index)


def page_data(timeline):
    """Return the JSON-ready data of the page."""
    models, symbols, classes, model_events = _Interner(), _Interner(), _Interner(), _Interner()
    state_index = {s: i for i, s in enumerate(STATES)}
    modes = list(MODES) + sorted({e.mode for e in timeline.errors} - set(MODES))
    mode_index = {m: i for i, m in enumerate(modes)}
    tasks = {k: [] for k in ('id', 'model', 'args', 'modelEvents', 'added', 'start', 'stop',
                             'gone', 'state', 'flags')}
    events = {'task': [], 't': [], 'sym': []}
    row_of = {}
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
    errors = {'task': [], 't': [], 'mode': [], 'cls': [], 'msg': [], 'involved': []}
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


def _asset(name):
    return resources.files(__package__).joinpath(name).read_text(encoding='utf-8')


def render_html(timeline):
    """Return the page of a timeline, as text."""
    parts = {'TITLE': markup_text(f'{timeline.name}: timeline'), 'SCRIPT': _asset('page.js'),
             'DATA': script_json(page_data(timeline))}
    return re.sub(r'\{\{(TITLE|SCRIPT|DATA)\}\}', lambda m: parts[m.group(1)],
                  _asset('page.html'))
