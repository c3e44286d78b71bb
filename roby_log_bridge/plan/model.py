# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Rebuild Roby's plan from log messages, as Roby's own PlanRebuilder does.

Objects are introduced by ``merged_plan`` dumps and model dumps, referred to by
droby id afterwards, and forgotten when finalized (at the end of the cycle,
as Roby applies finalization), so memory follows the live plan, not the log.
``apply`` updates the plan with one message and returns a record of what it
meant; the mapping turns records into ROS messages.
"""

from dataclasses import dataclass, field
import gc
from typing import Any, Callable, Optional, Union

from ..droby import v5
from ..logfile.reader import Message
from ..ruby_marshal.expansion import containers
from ..ruby_marshal.shapes import describe, expect, UnexpectedShape
from .objects import FreeEvent, Model, Plan, Task, TaskEvent, Unknown
from .text import ruby_text

# Message names of Roby's 2016 releases -> current names.
OLD_NAMES = {
    'notify_plan_status_change': 'task_status_change',
    'generator_propagate_event': 'generator_propagate_events',
}
_MODEL_DUMPS = (v5.TaskModelDump, v5.DRobyModel, v5.DRobyClass, v5.DRobyConstant)
# the model dumps that a chunk's class names announce (logfile.reader.holds_models)
_ANNOUNCED_MODELS = (v5.TaskModelDump, v5.DRobyModel, v5.DRobyClass)
_REFS = (v5.DRobyID, v5.RemoteDRobyID)
# What a handler raises on content of an unexpected shape that its checks missed:
# the message is then reported (Record.problem) and published unresolved.
CONTENT_ERRORS = (AttributeError, TypeError, ValueError, KeyError, IndexError,
                  OverflowError, RecursionError)


@dataclass(slots=True)
class Fired:
    """A generator_fired: the emitted event, resolved."""

    generator: Any
    propagation_id: Any
    emitted: Any
    context: Any


@dataclass(slots=True)
class ErrorReport:
    """An exception_notification, generator_emit_failed or task_failed_to_start."""

    kind: str
    mode: str
    exception: Any
    failure_point: Any = None
    involved: list[Any] = field(default_factory=list)
    trace: list[Any] = field(default_factory=list)
    handled: Any = None
    task: Any = None


@dataclass(slots=True)
class TaskUpdate:
    """A status or arguments change of a task: shown on the tasks topic."""

    task: Any


@dataclass(slots=True)
class Record:
    """
    One message in human terms: its name (current vocabulary), what it meant.

    ``what`` is a Fired, ErrorReport or TaskUpdate, or None for a message
    with no meaning of its own on a topic (it goes to the log topic).
    """

    name: str
    what: Optional['Meaning']
    problem: Optional[str] = None


# what a message meant, on its topic
Meaning = Union[Fired, ErrorReport, TaskUpdate]
# the arguments of a logged message, as decoded
Args = list[Any]
# a task's state change: (state before, state after, the event that made it or None)
Transition = tuple[str, str, Optional[str]]


def _constant_name(name: object) -> Optional[str]:
    """
    Return the text of a dumped model name (a String, or a Class by name), or None.

    The leading '::' Roby sometimes writes is dropped; None is an anonymous model.
    """
    text = ruby_text(getattr(name, 'name', name))   # a Class by name: its name
    return text.lstrip(':') if text is not None and text.startswith('::') else text


def droby_id(obj: Any) -> Any:
    """Return the droby id an object denotes, or None."""
    t = type(obj)
    if t is v5.DRobyID:
        return obj.id
    if t is v5.RemoteDRobyID:
        inner = obj.droby_id   # a DRobyID, in every log seen: no recursion then
        return inner.id if type(inner) is v5.DRobyID else droby_id(inner)
    return None


def sibling_id(dump: object) -> Any:
    """Return the droby id of a dump from its ``remote_siblings`` ({nil => id})."""
    siblings = getattr(dump, 'remote_siblings', None)
    if isinstance(siblings, dict):
        for peer, rid in siblings.items():
            if peer is None:
                return droby_id(rid)
    return None


class PlanModel:
    """The plan of one log, rebuilt message by message."""

    def __init__(self) -> None:
        self.objects: dict[Any, Union[Task, TaskEvent, FreeEvent]] = {}
        self.models: dict[Any, Union[Model, Plan]] = {}
        self.unknown_refs = 0
        self.tasks_seen = 0
        self.cycle = 0
        self._changed: dict[Any, Task] = {}
        self._finalized: list[Any] = []
        self._models_here = True
        # message name -> its handler, the methods _on_<name>
        self._handlers: dict[str, Callable[[Args], Optional[Meaning]]] = {
            attr[4:]: getattr(self, attr) for attr in dir(self) if attr.startswith('_on_')}

    # -- resolution ---------------------------------------------------------

    def resolve(self, obj: Any) -> Any:
        """Return the plan object, model or value a dumped reference denotes."""
        t = type(obj)
        if t is v5.DRobyID or t is v5.RemoteDRobyID:
            ident = obj.id if t is v5.DRobyID else droby_id(obj)
            found = self.objects.get(ident) or self.models.get(ident)
            if found is None:
                self.unknown_refs += 1
                return Unknown(ident)
            return found
        if t in _MODEL_DUMPS:
            return self.model(obj)
        if t is v5.TaskDump or t is v5.TaskEventGeneratorDump \
                or t is v5.EventGeneratorDump:
            ident = sibling_id(obj)
            found = self.objects.get(ident)
            return found if found is not None else Unknown(ident)
        return obj

    def model(self, dump: Any) -> Any:
        """Register (once) and return the Model of a model or class dump."""
        if type(dump) not in _MODEL_DUMPS:
            return self.resolve(dump) if droby_id(dump) is not None else dump
        ident = sibling_id(dump)
        known = self.models.get(ident)
        if known is not None:
            return known
        _check_model_dump(dump)
        parent = getattr(dump, 'supermodel', None)
        if parent is None:
            parent = getattr(dump, 'superclass', None)
        m = Model(ident, _constant_name(dump.name))
        if ident is not None:
            self.models[ident] = m
        m.supermodel = self.model(parent) if parent is not None else None
        if m.name is None and type(dump) is not v5.DRobyClass and m.supermodel is not None:
            # Roby's DRobyModel#create_new_proxy_model names an anonymous model
            # after its supermodel; an anonymous class (DRobyClass) stays unnamed
            m.name = f"{getattr(m.supermodel, 'name', None) or ''}#"
        for provided in getattr(dump, 'provided_models', None) or []:
            self.model(provided)   # known by id from here on: later messages refer to it
        m.arguments = [str(a[0]) for a in getattr(dump, 'arguments', None) or []
                       if isinstance(a, list) and a]
        m.events = [str(e[0]) for e in getattr(dump, 'events', None) or []
                    if isinstance(e, list) and e]
        return m

    # -- messages -----------------------------------------------------------

    def begin_cycle(self, index: int, models: bool = True) -> None:
        """Start a cycle (its chunk number); ``models``: its messages may hold model dumps."""
        self.cycle = index
        self._models_here = models

    def end_cycle(self) -> list[tuple[Task, list[Transition]]]:
        """
        Return (task, its transitions) for each task changed in this cycle.

        Then apply finalization: finalized objects are forgotten.
        """
        changed = [(task, task.transitions) for task in self._changed.values()]
        for task in self._changed.values():
            task.transitions = []
        self._changed = {}
        for ident in self._finalized:
            self.objects.pop(ident, None)
        self._finalized = []
        return changed

    def apply(self, msg: Message) -> Record:
        """
        Update the plan with one Message; return its Record.

        A message the plan cannot apply gives a Record with no meaning and its
        ``problem`` named as Roby's PlanRebuilder#process_one_event names it.
        """
        name = OLD_NAMES.get(msg.name, str(msg.name))
        args = msg.args
        try:
            if name == 'garbage':
                name = 'garbage_task' if isinstance(self._arg_object(args, 1), Task) \
                    else 'garbage_event'
            handler = self._handlers.get(name)
            what = handler(args) if handler is not None and _valid(name, args) else None
            if self._models_here:
                self._register_models(args)
        except CONTENT_ERRORS as exc:
            return Record(name, None, serving(exc, name, args))
        return Record(name, what)

    def _register_models(self, args: Args) -> None:
        """
        Register the models dumped anywhere in a message's arguments.

        Roby's rebuilder registers them as it unmarshals each message; doing
        the same keeps the names of later references by id independent of
        which topics are mapped. A walk through what each value holds (the
        values are a tree of bounded size, links expanded: see
        ruby_marshal.expansion), once per shared value.
        """
        seen: set[int] = set()
        level: list[Any] = [args]
        while level:
            found = [v for v in containers(gc.get_referents(*level)) if id(v) not in seen]
            seen.update(map(id, found))
            for value in found:
                if type(value) in _ANNOUNCED_MODELS:
                    self.model(value)
            level = found

    def quiet_handlers(self) -> dict[str, tuple[Callable[[Args], Optional[Meaning]], int]]:
        """
        Return the handler and arity of each message that changes the plan but means nothing.

        Such a message (a finalization, say) goes to the log topic as is;
        ``handler(args)`` (if ``len(args) >= arity``) is what ``apply`` does
        with it, without the Record.
        """
        return {name: (self._handlers[name], _ARITY[name]) for name in _QUIET}

    def special_names(self) -> frozenset[str]:
        """Return the message names ``apply`` does anything with (any other means nothing)."""
        return frozenset(self._handlers).union(OLD_NAMES, ('garbage',))

    def _arg_object(self, args: Args, i: int) -> Any:
        return self.resolve(args[i]) if len(args) > i else None

    def _touch(self, task: object) -> None:
        if isinstance(task, Task):
            self._changed[task.id] = task

    def _on_register_executable_plan(self, args: Args) -> Optional[Meaning]:
        ident = _ident(args[0], 'the plan id')
        if ident is not None:
            self.models[ident] = Plan(ident)
        return None

    def _on_merged_plan(self, args: Args) -> Optional[Meaning]:
        dump = args[1]
        if not isinstance(dump, v5.PlanDump):
            return None
        _check_plan_dump(dump)
        ident = droby_id(dump.droby_id)
        if ident is not None and ident not in self.models:
            _model_ref(dump.plan_class, '@plan_class', refs=False)
            kind = self.model(dump.plan_class).name if dump.plan_class is not None else None
            self.models[ident] = Plan(ident, kind or 'Roby::Plan')
        tasks = dump.tasks or []
        for rid, tdump in zip(tasks[::2], tasks[1::2]):
            self._add_task(droby_id(rid), tdump)
        events = dump.task_events or []
        for rid, edump in zip(events[::2], events[1::2]):
            task = self.resolve(edump.task)
            if isinstance(task, Task):
                self.objects[droby_id(rid)] = TaskEvent(droby_id(rid), task,
                                                        ruby_text(edump.symbol))
        free = dump.free_events or []
        for rid, fdump in zip(free[::2], free[1::2]):
            ident = droby_id(rid)
            self.objects[ident] = FreeEvent(ident, self.model(fdump.model))
        for graphs in (dump.task_relation_graphs, dump.event_relation_graphs):
            for graph in graphs or []:
                if isinstance(graph, list) and graph:
                    self.model(graph[0])   # the relation: referred to by id later
        for ref in dump.mission_tasks or []:
            self._set_status(self.resolve(ref), 'mission')
        for ref in dump.permanent_tasks or []:
            self._set_status(self.resolve(ref), 'permanent')
        return None

    def _add_task(self, ident: Any, tdump: v5.TaskDump) -> None:
        args = tdump.arguments if isinstance(tdump.arguments, dict) else {}
        task = Task(ident, self.model(tdump.model), dict(args), self.cycle)
        flags = tdump.flags if isinstance(tdump.flags, dict) else {}
        if flags.get('started'):
            task.state = 'running'
        if flags.get('finished'):
            success = flags.get('success')
            task.state = 'success' if success else 'failed' if success is False \
                else 'finished'
        if ident not in self.objects:
            self.tasks_seen += 1
        self.objects[ident] = task
        self._touch(task)

    def _set_status(self, task: object, status: str) -> None:
        if not isinstance(task, Task):
            return
        task.mission = status == 'mission'
        task.permanent = status == 'permanent'
        task.mission_ever |= task.mission
        task.permanent_ever |= task.permanent
        self._touch(task)

    def _on_task_status_change(self, args: Args) -> Optional[Meaning]:
        target = self.resolve(args[0])   # a free event in 2016's logs: no task status
        self._set_status(target, str(args[1]))
        return TaskUpdate(target) if isinstance(target, Task) else None

    def _on_task_arguments_updated(self, args: Args) -> Optional[Meaning]:
        task = self.resolve(args[0])
        if isinstance(task, Task):
            task.arguments[args[1]] = args[2]
            self._touch(task)
            return TaskUpdate(task)
        return None

    def _on_generator_fired(self, args: Args) -> Optional[Meaning]:
        event = args[0]
        if not isinstance(event, v5.EventDump):
            return None
        _int64(expect(event.propagation_id, int, '@propagation_id'), '@propagation_id')
        generator = self.resolve(event.generator)
        if not isinstance(generator, (TaskEvent, FreeEvent, Unknown)):
            raise UnexpectedShape(f'@generator is {describe(event.generator)}, '
                                  'not an event generator')
        if isinstance(generator, TaskEvent):
            self._transition(generator.task, generator.symbol)
        return Fired(generator, event.propagation_id, event.time, event.context)

    def _transition(self, task: Task, symbol: Optional[str]) -> None:
        task.emitted.add(symbol)
        before = task.state
        if symbol == 'start' and before == 'pending':
            task.state = 'running'
        elif symbol == 'stop' and before in ('pending', 'running'):
            task.state = ('success' if 'success' in task.emitted else
                          'failed' if 'failed' in task.emitted else 'finished')
        if task.state != before:
            self._touch(task)
            task.transitions.append((before, task.state, symbol))

    def _on_task_failed_to_start(self, args: Args) -> Optional[Meaning]:
        task = self.resolve(args[0])
        if isinstance(task, Task):
            task.transitions.append((task.state, 'failed_to_start', None))
            task.state = 'failed_to_start'
            self._touch(task)
        return ErrorReport('task_failed_to_start', 'failed_to_start', args[1],
                           task=task, involved=[task])

    def _on_generator_emit_failed(self, args: Args) -> Optional[Meaning]:
        generator = self.resolve(args[0])
        task = generator.task if isinstance(generator, TaskEvent) else None
        return ErrorReport('generator_emit_failed', 'emit_failed', args[1],
                           failure_point=generator, task=task,
                           involved=[task] if task is not None else [])

    def _on_exception_notification(self, args: Args) -> Optional[Meaning]:
        error = args[2]
        involved = [self.resolve(o) for o in args[3]] \
            if isinstance(args[3], list) else []
        if not isinstance(error, v5.ExecutionExceptionDump):
            return ErrorReport('exception_notification', str(args[1]), error,
                               involved=involved)
        trace: list[Any] = []
        graph = error.trace
        if isinstance(graph, v5.BidirectionalGraphDump):
            expect(graph.vertices, list, 'the trace\'s @vertices')
            vertices = graph.vertices or []
            trace = [self.resolve(v) for v in vertices[::2]]
        return ErrorReport('exception_notification', str(args[1]), error.exception,
                           involved=involved, trace=trace, handled=error.handled)

    def _on_garbage_task(self, args: Args) -> Optional[Meaning]:
        # Roby's garbage collector took the task: finalized now, or once it can
        # be (ExecutablePlan#garbage_task; can_finalize, args[2], says which)
        task = self.resolve(args[1])
        if isinstance(task, Task):
            task.garbage = True
            self._touch(task)
        return None

    def _on_quarantined_task(self, args: Args) -> Optional[Meaning]:
        task = self.resolve(args[1])
        if isinstance(task, Task):
            task.quarantined = True
            self._touch(task)
        return None

    def _on_finalized_task(self, args: Args) -> Optional[Meaning]:
        task = self.resolve(args[1])
        if isinstance(task, Task):
            task.finalized = True
            self._touch(task)
            self._finalized.append(task.id)
        return None

    def _on_finalized_event(self, args: Args) -> Optional[Meaning]:
        ident = droby_id(args[1])
        if ident in self.objects:
            self._finalized.append(ident)
        return None


_ARITY = {
    'register_executable_plan': 1, 'merged_plan': 2, 'task_status_change': 2,
    'task_arguments_updated': 3, 'generator_fired': 1,
    'task_failed_to_start': 2, 'generator_emit_failed': 2, 'exception_notification': 4,
    'garbage_task': 2, 'quarantined_task': 2, 'finalized_task': 2,
    'finalized_event': 2,
}


# the handlers that only change the plan: they never return a Meaning
_QUIET = ('register_executable_plan', 'garbage_task', 'quarantined_task', 'finalized_task',
          'finalized_event')


def serving(exc: Union[BaseException, str], name: str, args: Args) -> str:
    """Return ``<problem> while serving name(args)``, as Roby's PlanRebuilder says it."""
    shown = ', '.join(_display(a) for a in args)
    if len(shown) > 120:
        shown = shown[:117] + '...'
    return f'{exc} while serving {name}({shown})'


def _display(value: Any) -> str:
    if value is None or value is True or value is False:
        return {None: 'nil', True: 'true', False: 'false'}[value]
    t = type(value)
    if t is int and abs(value) >= 10**40:
        return f'<a {value.bit_length()}-bit Integer>'
    if t is int or t is float:
        return repr(value)[:40]
    if isinstance(value, str):   # Symbols and Strings as Ruby's to_s shows them
        return str(value)[:40]
    return f'#<{describe(value).split(" ", 1)[1]}>'


def _int64(value: object, what: str) -> Optional[int]:
    """Check an id (or nil): an Integer of 64 bits at most, as Ruby's object ids."""
    if value is not None and type(value) is not int:
        raise UnexpectedShape(f'{what} is {describe(value)}, not an Integer')
    if value is not None and not -2**63 <= value < 2**64:
        raise UnexpectedShape(f'{what} is a {value.bit_length()}-bit Integer, not a '
                              '64-bit one')
    return value


def _ident(ref: object, what: str) -> Optional[int]:
    """Return the droby id of a reference; raise UnexpectedShape if it is not an Integer."""
    return _int64(droby_id(ref), what)


def _model_ref(dumped: object, what: str, refs: bool = True) -> None:
    """Check that a dumped model is a model dump (or, if refs, a reference to one)."""
    if type(dumped) not in _MODEL_DUMPS and (not refs or type(dumped) not in _REFS) \
            and dumped is not None:
        raise UnexpectedShape(f'{what} is {describe(dumped)}, not a model')


def _pairs(dump: object, ivar: str, dump_types: type, what: str) -> list[Any]:
    """Check an Array of id, dump pairs (@tasks, @task_events, @free_events); return the dumps."""
    pairs = expect(getattr(dump, ivar[1:]), list, ivar) or []
    for i, (rid, item) in enumerate(zip(pairs[::2], pairs[1::2])):
        ident = droby_id(rid)
        if not isinstance(item, dump_types) or not (
                ident is None or type(ident) is int and -2**63 <= ident < 2**64):
            # the checks again, to say what is wrong (their texts made only then)
            _ident(rid, f'{ivar}[{2 * i}]')
            expect(item, dump_types, f'{ivar}[{2 * i + 1}] ({what})', optional=False)
    return pairs[1::2]


def _check_plan_dump(dump: v5.PlanDump) -> None:
    """Check the shape of a PlanDump before merging it."""
    _ident(dump.droby_id, '@droby_id')
    for tdump in _pairs(dump, '@tasks', v5.TaskDump, 'a task'):
        _model_ref(tdump.model, "a task's @model")
    _pairs(dump, '@task_events', v5.TaskEventGeneratorDump, 'a task event')
    for fdump in _pairs(dump, '@free_events', v5.EventGeneratorDump, 'a free event'):
        _model_ref(fdump.model, "a free event's @model")
    for ivar in ('@mission_tasks', '@permanent_tasks', '@permanent_events',
                 '@task_relation_graphs', '@event_relation_graphs'):
        expect(getattr(dump, ivar[1:]), list, ivar)


def _check_model_dump(dump: object) -> None:
    for ivar in ('@provided_models', '@arguments', '@events'):
        expect(getattr(dump, ivar[1:], None), list, ivar)


def _valid(name: str, args: Args) -> bool:
    """Check a message has the arguments its handler reads (else: logged raw)."""
    return len(args) >= _ARITY.get(name, 0)
