# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
What Roby's V2 interface sends, as typed values: the Protocol structs and the pushed messages.

``Roby::Interface::V2::Protocol`` (lib/roby/interface/v2/protocol.rb)
marshals Roby's objects into a few Structs; the registry here makes the
decoder build them as frozen dataclasses. A Struct of one of these names
whose members differ (another Roby version) stays a generic ``RubyStruct``,
as does every other Struct: nothing unexpected is forced into a type.
Values inside are as the Marshal decoder gives them (``Symbol`` is a str,
``RubyTime``, ``RubySet``...). A pushed message is ``[tag, payload]``;
``pushed`` turns it into one of the message classes below, checking its shape.
"""

from dataclasses import dataclass, fields
from typing import Any, Callable, Optional, Union

from ..droby.canonical import Canonical, to_canonical
from ..ruby_marshal import ClassRegistry
from ..ruby_marshal.types import RubyObject, RubySet, RubyStruct, Symbol

PROTOCOL = 'Roby::Interface::V2::Protocol::'
# a Ruby value as the decoder gives it
Ruby = Any


class VoidType:
    """``Protocol::VoidClass``: Roby's "no value" (an argument without an example)."""

    _instance: Optional['VoidType'] = None

    def __new__(cls) -> 'VoidType':
        """Return the one instance: Void is a value, like None."""
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return 'Void'


VOID = VoidType()


@dataclass(frozen=True)
class ActionArgument:
    """One argument of an action: its doc, whether it is required, default and example."""

    name: str
    doc: Ruby
    required: bool
    default: Ruby
    example: Ruby


@dataclass(frozen=True)
class ActionModel:
    """An action Roby can start as a job (``start_job(name, **arguments)``)."""

    planner_name: Ruby
    name: str
    doc: Ruby
    arguments: list[ActionArgument]
    advanced: bool


@dataclass(frozen=True)
class Task:
    """A task of Roby's plan: its droby id, model name, state, start time, arguments."""

    id: int
    model: str
    state: str
    started_since: Ruby
    arguments: dict[Any, Ruby]


@dataclass(frozen=True)
class TaskEventGenerator:
    """One event (by symbol) of a task."""

    task: Task
    symbol: str


@dataclass(frozen=True)
class TaskEvent:
    """An emission of a task event."""

    generator: TaskEventGenerator
    time: Ruby
    propagation_id: int
    context: Ruby


@dataclass(frozen=True)
class Error:
    """An exception: its class name, ``PP.pp`` message and backtrace."""

    class_name: str
    message: str
    backtrace: list[str]


@dataclass(frozen=True)
class ExecutionException:
    """An exception of the plan: the error, the task that failed, the tasks it reached."""

    exception: Error
    failed_task: Optional[Task]
    involved_tasks: list[Task]


@dataclass(frozen=True)
class StructObject:
    """Any other Ruby Struct, as ``marshal_struct_generic`` sends it: its class and contents."""

    klass: str
    contents: dict[Any, Ruby]


@dataclass(frozen=True)
class DelayedArgumentFromState:
    """A task argument read from Roby's state when the task starts."""

    object: Ruby
    path: Ruby


@dataclass(frozen=True)
class Action:
    """An action and its arguments (a job's planning)."""

    model: Ruby
    arguments: Ruby


STRUCTS: tuple[type, ...] = (ActionArgument, ActionModel, Task, TaskEventGenerator, TaskEvent,
                             Error, ExecutionException, StructObject,
                             DelayedArgumentFromState, Action)


def _struct(cls: type) -> Callable[[dict[str, Ruby]], Any]:
    name = PROTOCOL + cls.__name__
    members = [f.name for f in fields(cls)]

    def make(values: dict[str, Ruby]) -> Any:
        if list(values) != members:
            return RubyStruct(name, values)
        return cls(**values)
    return make


REGISTRY = ClassRegistry(
    structs={PROTOCOL + cls.__name__: _struct(cls) for cls in STRUCTS},
    objects={PROTOCOL + 'VoidClass': lambda ivars: VOID})


# -- pushed messages ([tag, payload] sent without a call)

@dataclass(frozen=True)
class JobProgress:
    """
    A job changed state: ``kind`` as Roby names it (``monitored``, ``started``, ``success``...).

    ``extra`` holds what some kinds add: ``monitored`` its placeholder and
    job Tasks, ``replaced`` the new Task.
    """

    kind: str
    job_id: int
    job_name: Optional[str]
    extra: tuple[Ruby, ...] = ()


@dataclass(frozen=True)
class Notification:
    """A notification (``Roby.app.notify``): its source, level and message."""

    source: Ruby
    level: Ruby
    message: Ruby


@dataclass(frozen=True)
class ExceptionReport:
    """An exception of the plan: its kind (``fatal``, ``handled``, ``nonfatal``) and the jobs."""

    kind: str
    exception: Ruby            # an ExecutionException, as Roby sends it
    tasks: list[Ruby]
    job_ids: list[int]

    @property
    def error(self) -> Optional[Error]:
        """Return the Roby exception (class, message), if it has Roby's shape."""
        inner = getattr(self.exception, 'exception', None)
        return inner if isinstance(inner, Error) else None

    @property
    def failed_task(self) -> Optional[Task]:
        """Return the task that failed, if Roby named one."""
        task = getattr(self.exception, 'failed_task', None)
        return task if isinstance(task, Task) else None

    def summary(self) -> str:
        """Return ``Class: first line of the message`` (``kind``), for one-line reports."""
        error = self.error
        if error is None:
            return f'{self.kind} exception {self.exception!r}'
        lines = str(error.message).strip().splitlines() or ['']
        return f'{error.class_name}: {lines[0].strip()} ({self.kind})'


@dataclass(frozen=True)
class CycleEnd:
    """The end of one of Roby's execution cycles (about 10 Hz)."""

    index: int
    start: Ruby


@dataclass(frozen=True)
class LogEvent:
    """A log event the client subscribed to (``log_event_subscribe``)."""

    name: str
    values: list[Ruby]


@dataclass(frozen=True)
class UiEvent:
    """A UI event (``Roby.app.ui_event``)."""

    name: Ruby
    args: list[Ruby]


@dataclass(frozen=True)
class OtherMessage:
    """A pushed message of a tag this client does not know: passed on as is."""

    tag: str
    payload: Ruby


Pushed = Union[JobProgress, Notification, ExceptionReport, CycleEnd, LogEvent, UiEvent,
               OtherMessage]


def _is_int(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _items(value: object) -> Optional[list[Ruby]]:
    return list(value) if isinstance(value, (list, RubySet)) else None


def pushed(tag: str, payload: Ruby) -> Pushed:
    """Return the message of ``[tag, payload]``; ValueError says what is not of Roby's shape."""
    items = _items(payload)
    if tag == 'job_progress':
        if items is None or len(items) < 3 or not isinstance(items[0], str) \
                or not _is_int(items[1]) or not (items[2] is None or isinstance(items[2], str)):
            raise ValueError(f'job_progress is not [kind, job id, job name, ...]: {payload!r}')
        return JobProgress(str(items[0]), items[1], items[2], tuple(items[3:]))
    if tag == 'notification':
        if items is None or len(items) != 3:
            raise ValueError(f'notification is not [source, level, message]: {payload!r}')
        return Notification(*items)
    if tag == 'exception':
        tasks, jobs = (_items(items[2]), _items(items[3])) if items and len(items) == 4 \
            else (None, None)
        if items is None or tasks is None or jobs is None or not isinstance(items[0], str) \
                or not all(_is_int(j) for j in jobs):
            raise ValueError('exception is not [kind, exception, tasks, job ids]: '
                             f'{payload!r}')
        return ExceptionReport(str(items[0]), items[1], tasks, jobs)
    if tag == 'cycle_end':
        if items is None or len(items) != 2 or not _is_int(items[0]):
            raise ValueError(f'cycle_end is not [cycle index, start time]: {payload!r}')
        return CycleEnd(items[0], items[1])
    if tag == 'log_event':
        values = _items(items[1]) if items and len(items) == 2 else None
        if items is None or values is None or not isinstance(items[0], str):
            raise ValueError(f'log_event is not [name, values]: {payload!r}')
        return LogEvent(str(items[0]), values)
    if tag == 'ui_event':
        if not items:
            raise ValueError(f'ui_event is not [name, *args]: {payload!r}')
        return UiEvent(items[0], items[1:])
    return OtherMessage(tag, payload)


def to_json(value: Ruby) -> Canonical:
    """
    Return value as JSON data for people and tools: readable first, exact where it must be.

    The dataclasses above are objects of their fields, a Symbol is its name
    (a job's state, an event), Void is null, a Set a list, a Hash whose keys
    are all Strings or Symbols an object; what remains (a Time, a Hash of
    other keys, an unknown object...) has the canonical JSON form of Ruby
    values (README).
    """
    if value is None or isinstance(value, (bool, int, float, str)) and \
            type(value) in (bool, int, str, Symbol):
        return str(value) if type(value) is Symbol else value
    if value is VOID:
        return None
    if hasattr(value, '__dataclass_fields__'):
        return {f.name: to_json(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, dict) and type(value) is dict:
        if all(type(k) in (str, Symbol) for k in value):
            return {str(k): to_json(v) for k, v in value.items()}
        return {'_hash': [[to_json(k), to_json(v)] for k, v in value.items()]}
    if isinstance(value, RubyStruct):
        return {'_struct': str(value.class_name),
                'members': {str(k): to_json(v) for k, v in value.members.items()}}
    if isinstance(value, RubyObject):
        return {'_object': str(value.class_name),
                'ivars': {str(k): to_json(v) for k, v in value.ivars.items()}}
    try:
        return to_canonical(value)
    except TypeError:   # a container of ours inside what canonical knows: shown as Ruby would
        return {'_inspect': repr(value)}
