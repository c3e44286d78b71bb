# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Typed objects for the ``Roby::DRoby::V5`` dumps and the Roby classes they carry.

Each class names the Ruby class it decodes (``RUBY_CLASS``) and the Marshal
ivars of its fields in order (``IVARS``), so decoding is a positional call
and the canonical JSON form can be produced without the raw ivars. An object
whose ivars do not match exactly decodes as a generic ``RubyObject`` instead:
nothing is lost.
"""

from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

from ..ruby_marshal import ClassRegistry
from ..ruby_marshal.types import RubyStruct

V5 = 'Roby::DRoby::V5::'


def _ivars(cls):
    hidden = {'message': 'mesg', 'backtrace': 'bt'} if cls.HIDDEN_IVARS else {}
    return tuple(hidden.get(f.name, '@' + f.name) for f in fields(cls))


def _register(ruby_class, hidden_ivars=False):
    def wrap(cls):
        cls.RUBY_CLASS = ruby_class
        cls.HIDDEN_IVARS = hidden_ivars
        cls.IVARS = _ivars(cls)
        return cls
    return wrap


@dataclass(unsafe_hash=True, slots=True)
class DRobyID:
    """A droby id: ``id`` is what identifies an object; ``hash`` is Ruby noise."""

    RUBY_CLASS: ClassVar[str]
    IVARS: ClassVar[tuple]
    HIDDEN_IVARS: ClassVar[bool]
    id: int
    hash: Any = field(default=None, compare=False)


@dataclass(unsafe_hash=True, slots=True)
class RemoteDRobyID:
    """A reference to an object of a peer (``peer_id`` nil: the log's own)."""

    RUBY_CLASS: ClassVar[str]
    IVARS: ClassVar[tuple]
    HIDDEN_IVARS: ClassVar[bool]
    peer_id: Any
    droby_id: Any
    hash: Any = field(default=None, compare=False)


def _droby(name, *names, frozen=False, hidden=False):
    """Declare a plain typed dump class: every field is an Any."""
    ns = {'__annotations__': {n: Any for n in names}}
    ns['__annotations__'].update(RUBY_CLASS=ClassVar[str], IVARS=ClassVar[tuple],
                                 HIDDEN_IVARS=ClassVar[bool])
    ns['__doc__'] = f'The Ruby ``{name}`` object, field for ivar.'
    cls = type(name.rsplit('::', 2)[-2] if name.endswith('::DRoby')
               else name.rsplit('::', 1)[-1], (), ns)
    cls.__module__ = __name__
    return _register(name, hidden)(dataclass(eq=False, slots=True)(cls))


DRobyID = _register(V5 + 'DRobyID')(DRobyID)
RemoteDRobyID = _register(V5 + 'RemoteDRobyID')(RemoteDRobyID)
DRobyConstant = _droby(V5 + 'DRobyConstant', 'name', 'remote_siblings',
                       'constant_renaming')
DRobyClass = _droby(V5 + 'DRobyClass', 'name', 'remote_siblings', 'superclass')
DRobyModel = _droby(V5 + 'DRobyModel', 'name', 'remote_siblings', 'supermodel',
                    'provided_models')
TaskModelDump = _droby(V5 + 'Models::TaskDumper::DRoby', 'name', 'remote_siblings',
                       'supermodel', 'provided_models', 'arguments', 'events')
TaskDump = _droby(V5 + 'TaskDumper::DRoby', 'remote_siblings', 'owners', 'model',
                  'plan_id', 'arguments', 'data', 'flags')
TaskEventGeneratorDump = _droby(V5 + 'TaskEventGeneratorDumper::DRoby',
                                'remote_siblings', 'emitted', 'task', 'symbol')
EventGeneratorDump = _droby(V5 + 'EventGeneratorDumper::DRoby', 'remote_siblings',
                            'owners', 'model', 'plan_id', 'controlable', 'emitted')
EventDump = _droby(V5 + 'EventDumper::DRoby', 'propagation_id', 'time',
                   'generator', 'context')
PlanDump = _droby(V5 + 'PlanDumper::DRoby', 'plan_class', 'droby_id', 'tasks',
                  'task_events', 'free_events', 'mission_tasks', 'permanent_tasks',
                  'permanent_events', 'task_relation_graphs', 'event_relation_graphs')
DefaultArgumentDump = _droby(V5 + 'DefaultArgumentDumper::DRoby', 'value')
DelayedArgumentFromObjectDump = _droby(
    V5 + 'DelayedArgumentFromObjectDumper::DRoby', 'klass', 'object', 'methods', 'weak')
ExceptionDump = _droby(V5 + 'Builtins::ExceptionDumper::DRoby', 'formatted_message',
                       'exception_class', 'message', 'backtrace', hidden=True)
LocalizedErrorDump = _droby(V5 + 'LocalizedErrorDumper::DRoby', 'model',
                            'failure_point', 'fatal', 'message', 'backtrace',
                            'original_exceptions', 'formatted_message')
PlanningFailedErrorDump = _droby(V5 + 'PlanningFailedErrorDumper::DRoby',
                                 'planned_task', 'planning_task', 'failure_reason')
ExecutionExceptionDump = _droby(V5 + 'ExecutionExceptionDumper::DRoby', 'trace',
                                'exception', 'handled')
BidirectionalGraphDump = _droby(V5 + 'BidirectionalGraphDumper::DRoby',
                                'vertices', 'edges')
MethodAction = _droby('Roby::Actions::Models::MethodAction',
                      'name', 'doc', 'arguments', 'returned_type', 'advanced',
                      'action_interface_model', 'returned_task_type')
CoordinationAction = _droby('Roby::Actions::Models::CoordinationAction',
                            'name', 'doc', 'arguments', 'returned_type', 'advanced',
                            'coordination_model', 'returned_task_type',
                            'action_interface_model')
_PREDICATE = 'Roby::EventConstraints::UnboundTaskPredicate::'
PredicateFalse = _droby(_PREDICATE + 'False', 'compiled_predicate')
PredicateNever = _droby(_PREDICATE + 'Never', 'predicate', 'compiled_predicate')
PredicateOr = _droby(_PREDICATE + 'Or', 'predicates', 'compiled_predicate')
PredicateAnd = _droby(_PREDICATE + 'And', 'predicates', 'compiled_predicate')
PredicateNot = _droby(_PREDICATE + 'Not', 'predicate', 'compiled_predicate')
PredicateSingleEvent = _droby(_PREDICATE + 'SingleEvent', 'event_name',
                              'required_events', 'deadline', 'compiled_predicate')
TemporalConstraintSet = _droby('Roby::EventStructure::TemporalConstraintSet',
                               'intervals', 'occurence_constraints')
VoidClass = _droby('Roby::VoidClass')


@dataclass(eq=False, slots=True)
class CompiledPredicate:
    """A predicate's compiled cache: dumped with ``marshal_dump`` as nil."""

    RUBY_CLASS: ClassVar[str] = _PREDICATE + 'CompiledPredicate'
    data: Any = None


@dataclass(eq=False, slots=True)
class ActionArgument:
    """``Roby::Actions::Models::Action::Argument``, a Struct."""

    RUBY_CLASS: ClassVar[str] = 'Roby::Actions::Models::Action::Argument'
    name: Any = None
    doc: Any = None
    required: Any = None
    default: Any = None
    example: Any = None


@dataclass(eq=False, slots=True)
class StateSpace:
    """
    ``Roby::StateSpace`` / ``Roby::StateField``: a tree of named values.

    Its ``_dump`` payload is a Marshal dump of ``[[[name, dump], ...],
    aliases]`` whose values are dumped one by one; ``fields`` holds them
    decoded (sub-fields are StateSpace too), ``payload`` the raw bytes.
    """

    ruby_class: str
    payload: bytes
    fields: dict
    aliases: Any = None


def _struct_factory(cls):
    order = tuple(f.name for f in fields(cls))

    def make(members):
        if tuple(members) == order:
            return cls(*members.values())
        return RubyStruct(cls.RUBY_CLASS, members)
    return make


def _state_factory(ruby_class):
    def make(payload, ivars, load):
        members, aliases = load(payload)
        values = {}
        for name, dumped in members:
            values[name] = load(dumped)
        return StateSpace(ruby_class, payload, values, aliases)
    return make


OBJECT_CLASSES = (
    DRobyID, RemoteDRobyID, DRobyConstant, DRobyClass, DRobyModel, TaskModelDump,
    TaskDump, TaskEventGeneratorDump, EventGeneratorDump, EventDump, PlanDump,
    DefaultArgumentDump, DelayedArgumentFromObjectDump, ExceptionDump,
    LocalizedErrorDump, PlanningFailedErrorDump, ExecutionExceptionDump,
    BidirectionalGraphDump, MethodAction, CoordinationAction, PredicateFalse,
    PredicateNever, PredicateOr, PredicateAnd, PredicateNot, PredicateSingleEvent,
    TemporalConstraintSet, VoidClass,
)

REGISTRY = ClassRegistry(
    positional={cls.RUBY_CLASS: (cls.IVARS, cls) for cls in OBJECT_CLASSES},
    user_defined={name: _state_factory(name)
                  for name in ('Roby::StateSpace', 'Roby::StateField')},
    user_marshal={CompiledPredicate.RUBY_CLASS: CompiledPredicate},
    structs={ActionArgument.RUBY_CLASS: _struct_factory(ActionArgument)},
)
