# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The chronicle of a plan: one row per task, its life, its events, its errors.

Read once through the plan model, as ``roby-log display`` replays a log: a
task's row holds when it was added, started, stopped and finalized (seconds
after the first message of the log, the origin of ``convert``'s window), its
emitted events and its state at finalization or at the end of the log.
Exceptions are placed on the task where they happened (their failure point).
"""

import dataclasses
from dataclasses import dataclass, field
import json
import os
from typing import Any, Optional, Sequence, overload

from ...droby.v5 import EventDump
from ...errors import RobyLogError, StrPath
from ...logfile import Cycle, LogReader
from ...mapping.values import Resolver
from ...plan import PlanModel, Task, TaskEvent
from ...plan.model import ErrorReport, Fired, TaskUpdate
from ...plan.objects import Model

TERMINAL = ('success', 'failed', 'finished', 'failed_to_start')
STATES = ('success', 'failed', 'finished', 'failed_to_start', 'running', 'pending')
MODES = ('fatal', 'nonfatal', 'handled', 'free_event', 'emit_failed', 'failed_to_start')
VALUE_MAX = 120   # characters of one argument's value: hover text, not a dump


@dataclass(slots=True)
class TaskRow:
    """One task over the log: times in seconds after the log's first message."""

    id: int
    model: str
    arguments: str
    added: float
    start: Optional[float] = None
    stop: Optional[float] = None
    finalized: Optional[float] = None
    state: str = 'pending'
    mission: bool = False
    permanent: bool = False
    mission_ever: bool = False
    permanent_ever: bool = False
    quarantined: bool = False
    # (time, symbol), in log order
    events: list[tuple[float, Optional[str]]] = field(default_factory=list)
    model_events: str = ''   # every event of the task's model, emitted or not


@dataclass(slots=True)
class ErrorMark:
    """An exception where it happened: ``task`` is a task id, or None (the plan)."""

    time: float
    mode: str
    exception_class: Optional[str]   # None: an anonymous class, or a reason that is none
    message: str
    task: Optional[int] = None
    involved: list[int] = field(default_factory=list)


@dataclass(slots=True)
class Timeline:
    """What a timeline shows: the window ``start``..``end`` of one log."""

    name: str
    origin_ns: int
    start: float
    end: float
    tasks: list[TaskRow]
    errors: list[ErrorMark]
    cycles: int = 0
    error: Optional[RobyLogError] = None


class _Builder:
    """Follows the plan message by message and fills the task rows."""

    def __init__(self) -> None:
        self.plan = PlanModel()
        self.resolver = Resolver(self.plan)
        self.rows: dict[int, TaskRow] = {}
        self.tasks: dict[int, Task] = {}    # id -> the latest Task object of that id
        self.errors: list[ErrorMark] = []
        self.origin_ns: Optional[int] = None
        self.now = 0.0

    def cycle(self, cycle: Cycle) -> None:
        plan = self.plan
        plan.begin_cycle(cycle.index, cycle.models)
        for msg in cycle.messages:
            if self.origin_ns is None:
                self.origin_ns = msg.stamp_ns
            self.now = t = (msg.stamp_ns - self.origin_ns) / 1e9
            rec = plan.apply(msg)
            what: Any = rec.what   # told apart by type(), once: mypy does not narrow that
            kind = type(what)
            if kind is Fired:
                gen = what.generator
                if type(gen) is TaskEvent:
                    self.sync(gen.task, t).events.append((t, gen.symbol))
            elif kind is ErrorReport:
                self.error(what, t)
            elif kind is TaskUpdate:
                self.sync(what.task, t)
            elif rec.name == 'merged_plan' and len(msg.args) > 1:
                for rid in (getattr(msg.args[1], 'tasks', None) or [])[::2]:
                    self.sync(plan.resolve(rid), t)
            elif rec.name == 'finalized_task' and len(msg.args) > 1:
                row = self.sync(plan.resolve(msg.args[1]), t)
                if row is not None:
                    row.finalized = t
        for task, _ in plan.end_cycle():
            self.sync(task, self.now)

    @overload
    def sync(self, task: Task, t: float) -> TaskRow:
        ...

    @overload
    def sync(self, task: object, t: float) -> Optional[TaskRow]:
        ...

    def sync(self, task: object, t: float) -> Optional[TaskRow]:
        """Bring the row of a task up to date at time t; return it (None: not a task)."""
        if not isinstance(task, Task):
            return None
        row = self.rows.get(task.id)
        if row is None:
            row = self.rows[task.id] = TaskRow(task.id, model_text(task), '', t)
        self.tasks[task.id] = task
        if task.state != row.state:
            if task.state == 'running' and row.start is None:
                row.start = t
            elif task.state in TERMINAL and row.stop is None:
                row.stop = t
            row.state = task.state
        return row

    def error(self, report: ErrorReport, t: float) -> None:
        r = self.resolver
        dump = report.exception
        point = report.failure_point or r.failure_point(dump)
        task = report.task if isinstance(report.task, Task) else _task_of(self.plan, point)
        involved = [o.id for o in report.involved if isinstance(o, Task)]
        if task is None and involved:
            task = self.tasks.get(involved[0])
        if task is not None:
            self.sync(task, t)
        self.errors.append(ErrorMark(t, report.mode, r.exception_class(dump),
                                     r.exception_message(dump),
                                     task.id if task is not None else None, involved))

    def finish(self, name: str, cycles: int, error: Optional[RobyLogError]) -> Timeline:
        """Return the Timeline of everything read."""
        json_of = self.resolver.json
        interfaces: dict[int, tuple[list[str], str]] = {}   # per model: arguments, events
        for ident, row in self.rows.items():
            task = self.tasks[ident]
            row.model = model_text(task)
            declared: list[str] = []
            if isinstance(task.model, Model):   # walked once per model, not once per task
                known = interfaces.get(id(task.model))
                if known is None:
                    known = interfaces[id(task.model)] = (task.model.all_arguments(),
                                                          ', '.join(task.model.events))
                declared, row.model_events = known
            row.arguments = arguments_text(json_of(task.arguments), _unset(declared, task))
            row.mission, row.permanent = task.mission, task.permanent
            row.mission_ever, row.permanent_ever = task.mission_ever, task.permanent_ever
            row.quarantined = task.quarantined
        rows = sorted(self.rows.values(), key=lambda row: (row.added, row.id))
        return Timeline(name, self.origin_ns or 0, 0.0, self.now, rows, self.errors,
                        cycles, error)


ANONYMOUS_MODEL = '(anonymous model)'
NO_MODEL = '(no model)'


def model_text(task: Task) -> str:
    """
    Return the model name a row shows: always a text, the writers take no other.

    Roby names an anonymous model after its supermodel (the plan model does
    too); one with no supermodel, or a task dumped without a model, gets a
    name that no Ruby constant can have.
    """
    model = task.model
    if isinstance(model, Model):
        return model.name if isinstance(model.name, str) else ANONYMOUS_MODEL
    return NO_MODEL


def _task_of(plan: PlanModel, point: object) -> Optional[Task]:
    """Return the task a failure point (task, task event, emitted event) belongs to."""
    if type(point) is EventDump:
        point = plan.resolve(point.generator)
    if isinstance(point, Task):
        return point
    task = getattr(point, 'task', None)
    return task if isinstance(task, Task) else None


def read_timeline(path: StrPath) -> Timeline:
    """
    Read a log into its Timeline.

    A bad header raises; damage later on ends the reading after the last
    complete cycle, with the error kept in ``Timeline.error``.
    """
    reader = LogReader(path)
    builder = _Builder()
    cycles = 0
    error: Optional[RobyLogError] = None
    try:
        for cycle in reader.cycles():
            builder.cycle(cycle)
            cycles += 1
    except RobyLogError as exc:
        error = exc
    return builder.finish(os.path.basename(reader.path), cycles, error)


def select(timeline: Timeline, start: Optional[float] = None,
           end: Optional[float] = None) -> Timeline:
    """
    Return the part of a timeline between start and end (seconds after its origin).

    As ``convert`` keeps the messages in its window, this keeps the tasks in
    the plan at some time of it (their bars whole) and the events and
    exceptions within it. A window past the log's end shows its end, empty
    (not 1e308 s, which no axis can draw).
    """
    if start is None and end is None:
        return timeline
    lo = timeline.start if start is None else min(max(start, timeline.start), timeline.end)
    hi = timeline.end if end is None else min(end, timeline.end)
    tasks = []
    for row in timeline.tasks:
        gone = row.finalized if row.finalized is not None else timeline.end
        if row.added <= hi and gone >= lo:
            tasks.append(dataclasses.replace(
                row, events=[e for e in row.events if lo <= e[0] <= hi]))
    errors = [e for e in timeline.errors if lo <= e.time <= hi]
    return dataclasses.replace(timeline, start=lo, end=max(lo, hi), tasks=tasks,
                               errors=errors)


def arguments_text(value: object, unset: Sequence[str] = ()) -> str:
    """Return a task's arguments (their canonical JSON) and those ``unset`` as short text."""
    pairs = value.get('_hash', []) if isinstance(value, dict) else []
    return ', '.join([_pair_text(k, v) for k, v in pairs] + [f'{n}: (not set)' for n in unset])


def _unset(declared: list[str], task: Task) -> list[str]:
    """
    Return the arguments ``declared`` by a task's model that the task has no value for.

    Roby dumps a task's assigned arguments only: a default or delayed one
    is not set until the task starts, a missing one never.
    """
    given = {str(k) for k in task.arguments}
    return [name for name in declared if name not in given]


def _short(text: str) -> str:
    return text if len(text) <= VALUE_MAX else text[:VALUE_MAX - 1] + '…'


_FLOATS = {'nan': 'NaN', 'inf': 'Infinity', '-inf': '-Infinity', '-0.0': '-0.0'}


def value_text(v: object) -> str:
    """Return the Ruby-like text of a canonical JSON value (``:sym``, ``{k: v}``)."""
    if v is None:
        return 'nil'
    if v is True or v is False:
        return 'true' if v else 'false'
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return '[' + ', '.join(value_text(x) for x in v) + ']'
    if isinstance(v, dict):
        if '_sym' in v and len(v) == 1:
            return ':' + str(v['_sym'])
        if '_hash' in v:
            return '{' + ', '.join(_pair_text(k, x) for k, x in v['_hash']) + '}'
        if '_str' in v:
            return json.dumps(v['_str'], ensure_ascii=False)
        if '_float' in v:
            return _FLOATS.get(v['_float'], str(v['_float']))
        if '_task' in v:
            return f"{v.get('model')}#{v['_task']}"
        if '_default_argument' in v:
            return f"default({value_text(v['_default_argument'])})"
        if '_module' in v:
            return str(v['_module'])
        if '_object' in v or '_struct' in v:
            name = (v.get('ivars') or {}).get('@name') or (v.get('members') or {}).get('name')
            name = f' {value_text(name)}' if name is not None else ''
            return f"#<{v.get('_object') or v.get('_struct')}{name}>"
    return json.dumps(v, ensure_ascii=False, separators=(',', ':'))


def _pair_text(key: object, value: object) -> str:
    if isinstance(key, dict) and '_sym' in key and len(key) == 1:
        return f"{key['_sym']}: {_short(value_text(value))}"
    return f'{_short(value_text(key))} => {_short(value_text(value))}'
