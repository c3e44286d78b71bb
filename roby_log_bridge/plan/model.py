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
from typing import Any

from ..droby import v5
from .objects import FreeEvent, Model, Plan, Task, TaskEvent, Unknown

# Message names of Roby's 2016 releases -> current names.
OLD_NAMES = {
    'notify_plan_status_change': 'task_status_change',
    'generator_propagate_event': 'generator_propagate_events',
}
_MODEL_DUMPS = (v5.TaskModelDump, v5.DRobyModel, v5.DRobyClass, v5.DRobyConstant)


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
    involved: list = field(default_factory=list)
    trace: list = field(default_factory=list)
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
    what: Any


def _constant_name(name):
    """Return a Ruby constant name without the leading '::' Roby sometimes writes."""
    name = getattr(name, 'name', name)
    return str(name).lstrip(':') if str(name).startswith('::') else str(name)


def droby_id(obj):
    """Return the droby id an object denotes, or None."""
    t = type(obj)
    if t is v5.DRobyID:
        return obj.id
    if t is v5.RemoteDRobyID:
        inner = obj.droby_id   # a DRobyID, in every log seen: no recursion then
        return inner.id if type(inner) is v5.DRobyID else droby_id(inner)
    return None


def sibling_id(dump):
    """Return the droby id of a dump from its ``remote_siblings`` ({nil => id})."""
    siblings = getattr(dump, 'remote_siblings', None)
    if isinstance(siblings, dict):
        for peer, rid in siblings.items():
            if peer is None:
                return droby_id(rid)
    return None


class PlanModel:
    """The plan of one log, rebuilt message by message."""

    def __init__(self):
        self.objects = {}
        self.models = {}
        self.unknown_refs = 0
        self.tasks_seen = 0
        self.cycle = 0
        self._changed = {}
        self._finalized = []
        # message name -> its handler, the methods _on_<name>
        self._handlers = {attr[4:]: getattr(self, attr) for attr in dir(self)
                          if attr.startswith('_on_')}

    # -- resolution ---------------------------------------------------------

    def resolve(self, obj):
        """Return the plan object, model or value a dumped reference denotes."""
        t = type(obj)
        if t is v5.DRobyID or t is v5.RemoteDRobyID:
            ident = obj.id if t is v5.DRobyID else droby_id(obj)
            found = self.objects.get(ident)
            if found is None:
                found = self.models.get(ident)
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

    def model(self, dump):
        """Register (once) and return the Model of a model or class dump."""
        if type(dump) not in _MODEL_DUMPS:
            return self.resolve(dump) if droby_id(dump) is not None else dump
        ident = sibling_id(dump)
        known = self.models.get(ident)
        if known is not None:
            return known
        parent = getattr(dump, 'supermodel', None)
        if parent is None:
            parent = getattr(dump, 'superclass', None)
        m = Model(ident, _constant_name(dump.name))
        if ident is not None:
            self.models[ident] = m
        m.supermodel = self.model(parent) if parent is not None else None
        m.provided = [self.model(p) for p in getattr(dump, 'provided_models', None) or []]
        m.arguments = [str(a[0]) for a in getattr(dump, 'arguments', None) or []
                       if isinstance(a, list) and a]
        m.events = [str(e[0]) for e in getattr(dump, 'events', None) or []
                    if isinstance(e, list) and e]
        return m

    # -- messages -----------------------------------------------------------

    def begin_cycle(self, index):
        """Start a cycle (its chunk number)."""
        self.cycle = index

    def end_cycle(self):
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

    def apply(self, msg):
        """Update the plan with one Message; return its Record."""
        name = OLD_NAMES.get(msg.name, str(msg.name))
        args = msg.args
        if name == 'garbage':
            name = 'garbage_task' if isinstance(self._arg_object(args, 1), Task) \
                else 'garbage_event'
        handler = self._handlers.get(name)
        what = handler(args) if handler is not None and _valid(name, args) else None
        return Record(name, what)

    def _arg_object(self, args, i):
        return self.resolve(args[i]) if len(args) > i else None

    def _touch(self, task):
        if isinstance(task, Task):
            task.last_cycle = self.cycle
            self._changed[task.id] = task

    def _on_register_executable_plan(self, args):
        ident = droby_id(args[0])
        if ident is not None:
            self.models[ident] = Plan(ident)
        return None

    def _on_merged_plan(self, args):
        dump = args[1]
        if not isinstance(dump, v5.PlanDump):
            return None
        ident = droby_id(dump.droby_id)
        if ident is not None and ident not in self.models:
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
                                                        str(edump.symbol))
        free = dump.free_events or []
        for rid, fdump in zip(free[::2], free[1::2]):
            ident = droby_id(rid)
            self.objects[ident] = FreeEvent(ident, self.model(fdump.model),
                                            fdump.controlable)
        for graphs in (dump.task_relation_graphs, dump.event_relation_graphs):
            for graph in graphs or []:
                if isinstance(graph, list) and graph:
                    self.model(graph[0])   # the relation: referred to by id later
        for ref in dump.mission_tasks or []:
            self._set_status(self.resolve(ref), 'mission')
        for ref in dump.permanent_tasks or []:
            self._set_status(self.resolve(ref), 'permanent')
        for ref in dump.permanent_events or []:
            event = self.resolve(ref)
            if isinstance(event, FreeEvent):
                event.permanent = True
        return None

    def _add_task(self, ident, tdump):
        args = tdump.arguments if isinstance(tdump.arguments, dict) else {}
        task = Task(ident, self.model(tdump.model), dict(args), self.cycle)
        flags = tdump.flags if isinstance(tdump.flags, dict) else {}
        if flags.get('started'):
            task.state = 'running'
        if flags.get('finished'):
            success = flags.get('success')
            task.state = 'success' if success else 'failed' if success is False \
                else 'finished'
        if flags.get('mission'):
            task.mission = task.mission_ever = True
        if ident not in self.objects:
            self.tasks_seen += 1
        self.objects[ident] = task
        self._touch(task)

    def _set_status(self, task, status):
        if not isinstance(task, Task):
            return
        task.mission = status == 'mission'
        task.permanent = status == 'permanent'
        task.mission_ever |= task.mission
        task.permanent_ever |= task.permanent
        self._touch(task)

    def _on_task_status_change(self, args):
        target = self.resolve(args[0])
        status = str(args[1])
        if isinstance(target, FreeEvent):
            target.permanent = status == 'permanent'
            return None
        self._set_status(target, status)
        return TaskUpdate(target) if isinstance(target, Task) else None

    def _on_event_status_change(self, args):
        event = self.resolve(args[0])
        if isinstance(event, FreeEvent):
            event.permanent = str(args[1]) == 'permanent'
        return None

    def _on_task_arguments_updated(self, args):
        task = self.resolve(args[0])
        if isinstance(task, Task):
            task.arguments[args[1]] = args[2]
            self._touch(task)
            return TaskUpdate(task)
        return None

    def _on_generator_fired(self, args):
        event = args[0]
        if not isinstance(event, v5.EventDump):
            return None
        generator = self.resolve(event.generator)
        if isinstance(generator, TaskEvent):
            self._transition(generator.task, generator.symbol)
        return Fired(generator, event.propagation_id, event.time, event.context)

    def _transition(self, task, symbol):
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

    def _on_task_failed_to_start(self, args):
        task = self.resolve(args[0])
        if isinstance(task, Task):
            task.transitions.append((task.state, 'failed_to_start', None))
            task.state = 'failed_to_start'
            self._touch(task)
        return ErrorReport('task_failed_to_start', 'failed_to_start', args[1],
                           task=task, involved=[task])

    def _on_generator_emit_failed(self, args):
        generator = self.resolve(args[0])
        task = generator.task if isinstance(generator, TaskEvent) else None
        return ErrorReport('generator_emit_failed', 'emit_failed', args[1],
                           failure_point=generator, task=task,
                           involved=[task] if task is not None else [])

    def _on_exception_notification(self, args):
        error = args[2]
        involved = [self.resolve(o) for o in args[3]] \
            if isinstance(args[3], list) else []
        if not isinstance(error, v5.ExecutionExceptionDump):
            return ErrorReport('exception_notification', str(args[1]), error,
                               involved=involved)
        trace = []
        graph = error.trace
        if isinstance(graph, v5.BidirectionalGraphDump):
            vertices = graph.vertices or []
            trace = [self.resolve(v) for v in vertices[::2]]
        return ErrorReport('exception_notification', str(args[1]), error.exception,
                           involved=involved, trace=trace, handled=error.handled)

    def _on_garbage_task(self, args):
        task = self.resolve(args[1])
        if isinstance(task, Task):
            task.garbage = True
        return None

    def _on_garbage_event(self, args):
        event = self.resolve(args[1])
        if isinstance(event, FreeEvent):
            event.garbage = True
        return None

    def _on_quarantined_task(self, args):
        task = self.resolve(args[1])
        if isinstance(task, Task):
            task.quarantined = True
            self._touch(task)
        return None

    def _on_finalized_task(self, args):
        task = self.resolve(args[1])
        if isinstance(task, Task):
            task.finalized = True
            self._touch(task)
            self._finalized.append(task.id)
        return None

    def _on_finalized_event(self, args):
        ident = droby_id(args[1])
        if ident in self.objects:
            self._finalized.append(ident)
        return None


_ARITY = {
    'register_executable_plan': 1, 'merged_plan': 2, 'task_status_change': 2,
    'event_status_change': 2, 'task_arguments_updated': 3, 'generator_fired': 1,
    'task_failed_to_start': 2, 'generator_emit_failed': 2, 'exception_notification': 4,
    'garbage_task': 2, 'garbage_event': 2, 'quarantined_task': 2, 'finalized_task': 2,
    'finalized_event': 2,
}


def _valid(name, args):
    """Check a message has the arguments its handler reads (else: logged raw)."""
    return len(args) >= _ARITY.get(name, 0)
