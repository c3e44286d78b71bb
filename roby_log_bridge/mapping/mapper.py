# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Map decoded cycles onto the contract topics, as plain data.

Every message of a cycle goes to exactly one topic (events, exceptions,
cycle, tasks, or log for everything else), so nothing is dropped; the plan
topic is a view derived from the plan model (every task with its state,
latched), for subscribers that join late. The output
is plain dicts in ROS field names; ``ros_types`` turns them into rosbags or
rclpy messages, so bags and nodes cannot drift apart. A message the plan
model or the mapping cannot apply is published on the log topic unresolved
(with a ``warning``), and recorded as a MessageWarning in ``warnings``.
"""

from dataclasses import dataclass
from typing import Any, Callable, Optional, TypedDict

from ..droby.v5 import EventDump, StateSpace
from ..errors import MessageWarning
from ..logfile.reader import Cycle, is_log_time, Message, out_of_range
from ..plan import PlanModel, Task
from ..plan.model import (
    CONTENT_ERRORS, droby_id, ErrorReport, Fired, Record, serving, TaskUpdate, Transition,
)
from ..ruby_marshal.types import Symbol
from ..ruby_marshal.shapes import describe
from .contract import Contract
from .encoding import dumps, python_json, python_json_in
from .values import ref, Resolver, time_of

OK, WARN, ERROR = 0, 1, 2
# How map_cycle takes a message of a name: None, through the plan model's apply
# and the general dispatch; (handler or None, arity): to the log topic as is,
# after the handler (its only effect is on the plan), without a Record.
Route = Optional[tuple[Optional[Callable[[list[Any]], Any]], int]]
_AS_IS: Route = (None, 0)
_MODE_LEVEL = {'fatal': ERROR, 'nonfatal': WARN, 'free_event': WARN, 'handled': OK}
_FAILED_STATES = ('failed', 'failed_to_start')


class KeyValue(TypedDict):
    """A diagnostic_msgs/KeyValue."""

    key: str
    value: str


class Status(TypedDict):
    """A diagnostic_msgs/DiagnosticStatus."""

    level: int
    name: str
    message: str
    hardware_id: str
    values: list[KeyValue]


@dataclass(slots=True)
class OutMessage:
    """One message for one topic, stamped with its Roby log time."""

    topic: str
    type: str
    stamp_ns: int
    msg: dict[str, Any]   # the message's fields, by their ROS names

    def to_json(self) -> dict[str, Any]:
        """Return the echo form: ``{"topic", "type", "stamp_ns", "msg"}``."""
        return {'topic': self.topic, 'type': self.type, 'stamp_ns': self.stamp_ns,
                'msg': self.msg}


def header(sec: int, usec: int) -> dict[str, Any]:
    """Return a std_msgs/Header at a log time."""
    return {'stamp': {'sec': sec, 'nanosec': usec * 1000}, 'frame_id': ''}


def kv(key: str, value: Optional[str]) -> KeyValue:
    """Return a diagnostic_msgs/KeyValue; '' where there is no value (a class without a name)."""
    return {'key': key, 'value': '' if value is None else value}


def text(value: object) -> str:
    """Return the string form of a scalar for a KeyValue."""
    if value is True:
        return 'true'
    if value is False:
        return 'false'
    if value is None:
        return ''
    return str(value)


class Mapper:
    """Maps the cycles of one log, in order, through one plan model."""

    def __init__(self, contract: Optional[Contract] = None, plan: Optional[PlanModel] = None,
                 source: Optional[str] = None) -> None:
        self.contract = contract or Contract()
        self.plan = plan or PlanModel()
        self.resolver = Resolver(self.plan)
        self._last_status: dict[Any, Status] = {}   # task id -> its last status (plan view)
        self.source = source
        self.warnings: list[MessageWarning] = []
        self._routes = routes(self.plan)
        self._log_run = self.resolver.log_run(Message, OutMessage, _AS_IS, CONTENT_ERRORS)

    def take_warnings(self) -> list[MessageWarning]:
        """Return the MessageWarnings of the cycles mapped since the last call."""
        warnings, self.warnings = self.warnings, []
        return warnings

    def _warn(self, cycle: Cycle, index: int, problem: str) -> None:
        msg = cycle.messages[index]
        self.warnings.append(MessageWarning(problem, self.source, cycle.pos, cycle.index,
                                            index, str(msg.name)))

    def map_cycle(self, cycle: Cycle) -> list[OutMessage]:
        """Return the OutMessages of one decoded cycle, in publication order."""
        self.plan.begin_cycle(cycle.index, cycle.models)
        messages = cycle.messages
        info = _cycle_info(messages)
        cycle_index = info.get('cycle_index')
        if cycle_index is not None and (type(cycle_index) is not int
                                        or not 0 <= cycle_index < 2**64):
            self._warn(cycle, len(messages) - 1, serving(
                f'the cycle_index is {describe(cycle_index)}, not an Integer in range: read '
                'as nil', 'cycle_end', messages[-1].args))
            cycle_index = None
        out: list[OutMessage] = []
        ended = False
        routes = self._routes
        log = self.contract.topics.get('log')
        log_name, log_type = (log.name, log.type) if log is not None else ('', '')
        log_text = self.resolver.log_text
        chunk = cycle.index
        append = out.append
        models = cycle.models   # the plan model registers them (apply)
        # the compiled loop takes the messages logged as is, up to the next one for
        # the general path (or one it leaves to this loop)
        run = self._log_run if log is not None and not models else None
        index, count = 0, len(messages)
        while index < count:
            if run is not None:
                index, error = run(messages, index, routes, chunk, cycle_index, log_name,
                                   log_type, out)
                if error is not None:
                    self._as_is_failed(out, cycle, index, cycle_index, error)
                    index += 1
                    continue
                if index == count:
                    break
            msg = messages[index]
            name = msg.name
            route = routes.get(name, _AS_IS)
            if route is None or log is None or msg.raw_time is not None or models \
                    or (route is _AS_IS and name.startswith('timepoint')):
                ended |= self._map_message(out, cycle, index, cycle_index, info)
                index += 1
                continue
            # the common case, a message logged as is (its handler at most updates
            # the plan): as apply then _log do, without a Record
            handler, arity = route
            args = msg.args
            sec, usec = msg.sec, msg.usec
            try:
                if handler is not None and len(args) >= arity:
                    handler(args)
                append(OutMessage(log_name, log_type, sec * 1_000_000_000 + usec * 1000, {
                    'data': log_text(name, sec, usec, chunk, cycle_index, args)}))
            except CONTENT_ERRORS as exc:
                self._as_is_failed(out, cycle, index, cycle_index, exc)
            index += 1
        if not ended and messages:
            last = messages[-1]
            self._flush_tasks(out, last.sec, last.usec, cycle, len(messages) - 1)
        return out

    def _as_is_failed(self, out: list[OutMessage], cycle: Cycle, index: int,
                      cycle_index: Optional[int], exc: Exception) -> None:
        """Append a message logged as is whose handler or text failed: warned, unresolved."""
        msg = cycle.messages[index]
        name = str(msg.name)
        problem = serving(exc, name, msg.args)
        self._warn(cycle, index, problem)
        out.append(self._unresolved(msg, name, cycle.index, cycle_index, problem))

    def _map_message(self, out: list[OutMessage], cycle: Cycle, index: int,
                     cycle_index: Optional[int], info: dict[Any, Any]) -> bool:
        """Append the OutMessages of one message through the plan model; True at cycle_end."""
        msg = cycle.messages[index]
        wants = self.contract.topics
        rec = self.plan.apply(msg)
        what = rec.what
        problem = rec.problem
        if msg.raw_time is not None:
            self._warn(cycle, index, serving(out_of_range(msg.raw_time), rec.name, msg.args))
        if problem is None:
            try:
                if type(what) is Fired:
                    if 'events' in wants:
                        out.append(self._event(msg, what, cycle.index, cycle_index))
                elif type(what) is ErrorReport:
                    if 'exceptions' in wants:
                        out.append(self._exception(msg, rec.name, what, cycle_index))
                elif type(what) is TaskUpdate:
                    pass  # shown on the tasks topic at the end of the cycle
                elif rec.name == 'cycle_end':
                    self._flush_tasks(out, msg.sec, msg.usec, cycle, index)
                    if 'cycle' in wants:
                        out.append(self._cycle(msg, info))
                    return True
                elif 'log' in wants:
                    out.append(self._log(msg, rec, cycle.index, cycle_index))
                return False
            except CONTENT_ERRORS as exc:
                problem = serving(exc, rec.name, msg.args)
        self._warn(cycle, index, problem)
        if 'log' in wants:
            out.append(self._unresolved(msg, rec.name, cycle.index, cycle_index, problem))
        return False

    def _unresolved(self, msg: Message, name: str, cycle: int, cycle_index: Optional[int],
                    problem: str) -> OutMessage:
        """Return the log topic message of a message that could not be applied."""
        topic = self.contract['log']
        head = {'name': name, 'time': msg.time, 'cycle': cycle, 'cycle_index': cycle_index,
                'warning': problem}
        return OutMessage(topic.name, topic.type, msg.stamp_ns,
                          {'data': python_json_in(head, 'args', msg.args)})

    def _flush_tasks(self, out: list[OutMessage], sec: int, usec: int, cycle: Cycle,
                     index: int) -> None:
        changed = self.plan.end_cycle()
        if not changed:
            return
        statuses = [self._status_of(t, tr, cycle, index) for t, tr in changed]
        stamp = sec * 10**9 + usec * 1000
        wants = self.contract.topics
        if 'tasks' in wants:
            topic = self.contract['tasks']
            out.append(OutMessage(topic.name, topic.type, stamp, {
                'header': header(sec, usec), 'status': statuses}))
        if 'plan' in wants:
            self._plan_view(out, changed, statuses, stamp, sec, usec)

    def _plan_view(self, out: list[OutMessage], changed: list[tuple[Task, list[Transition]]],
                   statuses: list[Status], stamp: int, sec: int, usec: int) -> None:
        """Append the plan view: the last status of every task still in the plan."""
        last = self._last_status
        for (task, _), status in zip(changed, statuses):
            last[task.id] = status
        objects = self.plan.objects
        for ident in [i for i in last if not isinstance(objects.get(i), Task)]:
            del last[ident]   # finalized: out of the plan
        topic = self.contract['plan']
        out.append(OutMessage(topic.name, topic.type, stamp, {
            'header': header(sec, usec), 'status': list(last.values())}))

    def _status_of(self, task: Task, transitions: list[Transition], cycle: Cycle,
                   index: int) -> Status:
        """Return a task's status; its arguments unresolved if they cannot be resolved."""
        try:
            return self._task_status(task, transitions)
        except CONTENT_ERRORS as exc:
            self._warn(cycle, index, serving(
                f'task {task.id}: {exc}: its arguments shown unresolved',
                str(cycle.messages[index].name), cycle.messages[index].args))
            return self._task_status(task, transitions, python_json)

    def _task_status(self, task: Task, transitions: list[Transition],
                     json_text: Optional[Callable[[object], str]] = None) -> Status:
        values = [kv('id', str(task.id)), kv('model', task.model_name),
                  kv('state', task.state),
                  kv('state_code', str(self.contract.state_codes[task.state])),
                  kv('mission', text(task.mission)),
                  kv('permanent', text(task.permanent)),
                  kv('quarantined', text(task.quarantined)),
                  kv('garbage', text(task.garbage)),
                  kv('finalized', text(task.finalized)),
                  kv('transitions', dumps([list(t) for t in transitions]))]
        json_text = json_text or self.resolver.json_text
        for name, value in task.arguments.items():
            values.append(kv(f'argument.{name}', json_text(value)))
        return {'level': ERROR if task.state in _FAILED_STATES else OK,
                'name': f'roby: {task.model_name} {task.id}', 'message': task.state,
                'hardware_id': 'roby', 'values': values}

    def _event(self, msg: Message, fired: Fired, cycle: int,
               cycle_index: Optional[int]) -> OutMessage:
        topic = self.contract['events']
        gen = fired.generator
        task = getattr(gen, 'task', None)
        if task is not None:
            task_id, task_model, event, model = task.id, task.model_name, gen.symbol, None
        else:
            model = getattr(gen, 'model_name', None) or getattr(gen, 'name', None)
            task_id, task_model, event = None, None, model
        payload = {
            'task_id': task_id, 'task': task_model, 'event': event,
            'generator_id': gen.id, 'generator': model,
            'propagation_id': fired.propagation_id, 'emitted': time_of(fired.emitted),
            'time': msg.time, 'context': None, 'cycle_index': cycle_index, 'cycle': cycle}
        return OutMessage(topic.name, topic.type, msg.stamp_ns, {
            'data': self.resolver.json_text_with(payload, 'context', fired.context)})

    def _exception(self, msg: Message, name: str, report: ErrorReport,
                   cycle_index: Optional[int]) -> OutMessage:
        topic = self.contract['exceptions']
        r = self.resolver
        dump = report.exception
        cls = r.exception_class(dump)
        exc = r.exception(dump)
        point = report.failure_point or r.failure_point(dump)
        task = report.task
        if task is None and point is not None:
            holder = self.plan.resolve(point.generator) if type(point) is EventDump \
                else point
            task = holder if isinstance(holder, Task) else getattr(holder, 'task', None)
        involved = [t for t in report.involved if isinstance(t, Task)]
        level = _MODE_LEVEL.get(report.mode, ERROR) if name == 'exception_notification' \
            else ERROR
        values = [
            kv('kind', name), kv('mode', report.mode), kv('exception_class', cls),
            kv('message', exc['message']), kv('handled', text(report.handled)),
            kv('failure_point', dumps(exc.get('failure_point'))),
            kv('task_id', text(task.id if task is not None else None)),
            kv('task_model', task.model_name if task is not None else ''),
            kv('involved_task_ids', dumps([t.id for t in involved])),
            kv('involved_models', dumps([t.model_name for t in involved])),
            kv('involved', dumps([ref(o) or self.resolver.json(o) for o in report.involved])),
            kv('trace', dumps([ref(t) for t in report.trace])),
            kv('original_exceptions', dumps(exc.get('original_exceptions', []))),
            kv('cycle_index', text(cycle_index))]
        return OutMessage(topic.name, topic.type, msg.stamp_ns, {
            'header': header(msg.sec, msg.usec),
            'status': [{'level': level, 'name': f'roby: {cls or name}', 'message': exc['message'],
                        'hardware_id': 'roby', 'values': values}]})

    def _cycle(self, msg: Message, info: dict[Any, Any]) -> OutMessage:
        topic = self.contract['cycle']
        values: list[KeyValue] = []
        _flatten(values, '', info, self.resolver.json_text)
        return OutMessage(topic.name, topic.type, msg.stamp_ns, {
            'header': header(msg.sec, msg.usec),
            'status': [{'level': OK, 'name': 'roby: cycle',
                        'message': f"cycle {info.get('cycle_index')}",
                        'hardware_id': 'roby', 'values': values}]})

    def _log(self, msg: Message, rec: Record, cycle: int,
             cycle_index: Optional[int]) -> OutMessage:
        topic = self.contract['log']
        head = {'name': rec.name, 'time': msg.time, 'cycle': cycle, 'cycle_index': cycle_index}
        if rec.name == 'merged_plan' and len(msg.args) > 1:
            args = [self.resolver.json(msg.args[0]), self._merged_summary(msg.args[1])]
            data = dumps(dict(head, args=args))
        elif rec.name.startswith('timepoint') and msg.args \
                and droby_id(msg.args[0]) is not None:
            # [thread id, thread name, timepoint name]: a thread, not a plan object
            args = [{'_thread': droby_id(msg.args[0])}, *self.resolver.json(msg.args[1:])]
            data = dumps(dict(head, args=args))
        else:   # the common case: the whole payload written in one pass
            data = self.resolver.json_text_in(head, 'args', msg.args)
        return OutMessage(topic.name, topic.type, msg.stamp_ns, {'data': data})

    def _merged_summary(self, dump: Any) -> dict[str, Any]:
        plan = self.plan
        json_of = self.resolver.json
        tasks: list[Any] = []
        for rid in (getattr(dump, 'tasks', None) or [])[::2]:
            task = plan.resolve(rid)
            entry = ref(task) or json_of(rid)
            if isinstance(task, Task):
                entry = dict(entry, arguments={str(k): json_of(v)
                                               for k, v in task.arguments.items()})
            tasks.append(entry)
        free_ids = (getattr(dump, 'free_events', None) or [])[::2]
        free = [ref(plan.resolve(rid)) for rid in free_ids]
        return {'_merged_plan': True, 'tasks': tasks, 'free_events': free,
                'task_event_count': len(getattr(dump, 'task_events', None) or []) // 2}


def routes(plan: PlanModel) -> dict[str, Route]:
    """
    Return the Route of each message name that has one other than as is.

    Logged as is: any name the plan model does nothing with (but a timepoint
    of a thread, see ``_log``), and those it only updates the plan with.
    """
    table: dict[str, Route] = {name: None for name in plan.special_names()}
    table.update(plan.quiet_handlers())
    table['cycle_end'] = table['merged_plan'] = None
    return table


def _cycle_info(messages: list[Message]) -> dict[Any, Any]:
    if messages and messages[-1].name == 'cycle_end' and messages[-1].args \
            and isinstance(messages[-1].args[0], dict):
        return messages[-1].args[0]
    return {}


def _flatten(values: list[KeyValue], prefix: str, value: Any,
             json_text: Callable[[object], str]) -> None:
    """Append the KeyValues of a cycle_end info tree, keys joined with '.'."""
    if isinstance(value, StateSpace):
        value = value.fields
    if isinstance(value, dict):
        for key, item in value.items():
            name = f'{prefix}.{key}' if prefix else str(key)
            if name == 'start' and is_log_time(item):
                values.append(kv(name, text(item[0] + item[1] / 1e6)))
            else:
                _flatten(values, name, item, json_text)
        return
    if value is None or isinstance(value, (bool, int, float)) \
            or (isinstance(value, str) and not isinstance(value, Symbol)):
        values.append(kv(prefix, text(value)))
    else:
        values.append(kv(prefix, json_text(value)))
