# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""JSON forms of decoded values with Roby references resolved through the plan."""

from typing import Any, Optional

from ..droby.canonical import Canonical, to_canonical
from ..droby import v5
from ..plan import FreeEvent, Model, Plan, PlanModel, Task, TaskEvent, Unknown
from ..plan.text import ruby_text
from ..ruby_marshal.types import RubyTime
from .encoding import JsonEncoder, LogRun


def ref(obj: Any) -> Optional[dict[str, Any]]:
    """Return the JSON reference of a plan object (expected.json's conventions)."""
    t = type(obj)
    if t is Task:
        return {'_task': obj.id, 'model': obj.model_name}
    if t is TaskEvent:
        return {'_task_event': obj.id, 'task': obj.task.id, 'model': obj.task.model_name,
                'symbol': obj.symbol}
    if t is FreeEvent:
        return {'_free_event': obj.id, 'model': obj.model_name}
    if t is Model:
        return {'_model': obj.name}
    if t is Plan:
        return {'_plan': obj.id, 'kind': obj.kind}
    if t is Unknown:
        return {'_droby_id': obj.id, 'unknown': True}
    return None


# the classes ref() knows, in its order: the compiled encoder writes a
# (Remote)DRobyID of the plan's objects of these classes itself, as
# ref(plan.resolve(id)) (an unknown id goes to the hook, which counts it)
REF_KINDS = {Task: 0, TaskEvent: 1, FreeEvent: 2, Model: 3, Plan: 4}


def time_of(value: object) -> Optional[float]:
    """Return float seconds of a Ruby Time, None for anything else."""
    return value.to_float() if isinstance(value, RubyTime) else None


_EXCEPTION_DUMPS = (v5.ExceptionDump, v5.LocalizedErrorDump, v5.PlanningFailedErrorDump)


def _reported(reason: Any) -> list[Any]:
    """
    Return the exceptions a failure reason reports, as Roby's ``report_exceptions_from``.

    An exception reports itself; an emitted event (the planning task's
    failure, say), the exceptions of its context.
    """
    if type(reason) in _EXCEPTION_DUMPS:
        return [reason]
    if type(reason) is v5.EventDump and isinstance(reason.context, list):
        return [e for c in reason.context for e in _reported(c)]
    return []


class Resolver:
    """Turns decoded values into JSON, resolving droby references in a plan."""

    def __init__(self, plan: PlanModel) -> None:
        self.plan = plan
        self.encoder = JsonEncoder((v5.DRobyID, v5.RemoteDRobyID, plan.objects, plan.models,
                                    REF_KINDS, v5.EventDump, RubyTime))

    def json(self, value: object) -> Canonical:
        """Return the JSON form of value (canonical, references resolved)."""
        return to_canonical(value, self._hook)

    def json_text(self, value: object) -> str:
        """Return ``dumps(self.json(value))``, the compact JSON text, in one pass."""
        return self.encoder.encode(value, self._hook)

    def json_text_in(self, head: dict[str, Any], key: str, value: object) -> str:
        """Return ``dumps(dict(head, key=self.json(value)))``, in one pass."""
        return self.encoder.encode_in(head, key, value, self._hook)

    def json_text_with(self, head: dict[str, Any], key: str, value: object) -> str:
        """Return ``dumps(dict(head, key=self.json(value)))``, key in head already, in one pass."""
        return self.encoder.encode_with(head, key, value, self._hook)

    def log_text(self, name: str, sec: int, usec: int, cycle: int,
                 cycle_index: Optional[int], args: object) -> str:
        """Return the log topic's text of a message (its head, its args resolved), in one pass."""
        return self.encoder.encode_log(name, sec, usec, cycle, cycle_index, args, self._hook)

    def log_run(self, message_type: type, out_type: type, as_is: object,
                errors: tuple[type[Exception], ...]) -> Optional[LogRun]:
        """Return the compiled loop over messages logged as is (``JsonEncoder.log_run``)."""
        return self.encoder.log_run(message_type, out_type, as_is, errors, self._hook)

    def exception_class(self, dump: Any) -> Optional[str]:
        """
        Return the Ruby class name of an exception dump.

        None for an anonymous class, and for a reason that is no exception
        (Roby lets a task fail to start for a String, or nil).
        """
        t = type(dump)
        if t is v5.LocalizedErrorDump:
            return self._name(dump.model)
        if t is v5.ExceptionDump:
            return self._name(dump.exception_class)
        if t is v5.PlanningFailedErrorDump:
            return 'Roby::PlanningFailedError'
        name = getattr(dump, 'class_name', None)   # an exception of a class not typed here
        return str(name) if name is not None else None

    def exception_message(self, dump: Any) -> str:
        """Return the message of an exception dump, or the text of a reason that is none."""
        if type(dump) is v5.PlanningFailedErrorDump:
            return self.exception_class(dump) or ''
        if type(dump) in _EXCEPTION_DUMPS or hasattr(dump, 'class_name'):
            message = ruby_text(getattr(dump, 'message', None))
            return message if message is not None else self.exception_class(dump) or ''
        if dump is None:
            return ''
        message = ruby_text(dump)
        return message if message is not None else self.json_text(dump)

    def failure_point(self, dump: Any) -> Any:
        """Return the plan object an exception dump points at, or None."""
        if type(dump) is v5.PlanningFailedErrorDump:
            return self.plan.resolve(dump.planned_task)
        point = getattr(dump, 'failure_point', None)
        return self.plan.resolve(point) if point is not None else None

    def original_exceptions(self, dump: Any) -> list[Any]:
        """Return the exceptions an exception dump wraps."""
        if type(dump) is v5.PlanningFailedErrorDump:
            return _reported(dump.failure_reason)
        return list(getattr(dump, 'original_exceptions', None) or [])

    def exception(self, dump: Any) -> dict[str, Any]:
        """Return the JSON form of an exception dump, as expected.json's ``_exception``."""
        out: dict[str, Any] = {'_exception': self.exception_class(dump),
                               'message': self.exception_message(dump)}
        point = self.failure_point(dump)
        if point is not None:
            out['failure_point'] = ref(point) or self.json(point)
        originals = self.original_exceptions(dump)
        if originals:
            out['original_exceptions'] = [self.exception(e) for e in originals]
        return out

    def _name(self, model_ref: Any) -> Optional[str]:
        """Return a class name: None for an anonymous class, as Roby's rebuilt one."""
        if model_ref is None:
            return '<unknown>'
        return getattr(self.plan.model(model_ref), 'name', '<unknown>')

    def _hook(self, value: Any) -> Any:
        t = type(value)
        if t is v5.DRobyID or t is v5.RemoteDRobyID or t is v5.TaskDump \
                or t is v5.TaskEventGeneratorDump or t is v5.EventGeneratorDump:
            return ref(self.plan.resolve(value))
        if t is v5.TaskModelDump or t is v5.DRobyModel or t is v5.DRobyClass \
                or t is v5.DRobyConstant:
            return {'_model': self.plan.model(value).name}
        if t is v5.EventDump:
            when = value.time
            return {'_emitted': ref(self.plan.resolve(value.generator)),
                    'propagation_id': value.propagation_id,
                    'time': [when.sec, when.usec] if isinstance(when, RubyTime)
                    else self.json(when)}
        if t is v5.DefaultArgumentDump:
            return {'_default_argument': self.json(value.value)}
        if t is v5.DelayedArgumentFromObjectDump:
            return {'_delayed_argument': self.json(value.object),
                    'methods': self.json(value.methods)}
        if t in (v5.ExceptionDump, v5.LocalizedErrorDump, v5.PlanningFailedErrorDump):
            return self.exception(value)
        return None
