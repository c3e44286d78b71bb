# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Typed objects for the ``Roby::DRoby::V5`` dumps and the Roby classes they carry.

Each class names the Ruby class it decodes (``RUBY_CLASS``) and the Marshal
ivars of its fields in order (``IVARS``, derived from the fields), so
decoding a dump of today's Roby is a positional call and the canonical JSON
form can be produced without the raw ivars.

A dump is recognised by its class, not by its exact ivars: other Roby
releases and plugins write an ivar more or less. A field whose ivar the dump
lacks takes the default Roby's own reader assumes (nil, as Ruby reads an
absent ivar, unless Roby's code says otherwise), and the ivars no field
holds are kept, in dump order, in ``extra_ivars``: nothing is lost.

The fields are typed ``Any``: the decoder gives what the dump holds without
checking it (a damaged or hostile log can hold anything); each comment says
what Roby writes there.
"""

from dataclasses import dataclass, field, fields
from typing import Any, Callable, ClassVar, TypeVar

from ..errors import DecodeError
from ..ruby_marshal import ClassRegistry
from ..ruby_marshal.types import RubyUserDefined

V5 = 'Roby::DRoby::V5::'

# ivar (or Struct member) name and value pairs, in dump order
Extras = tuple[tuple[str, Any], ...]


@dataclass(slots=True, eq=False)
class Dump:
    """Base of the typed dumps: what every class declares, and the ivars it has no field for."""

    RUBY_CLASS: ClassVar[str]
    IVARS: ClassVar[tuple[str, ...]]    # the Marshal ivar of each field, in order
    FIELDS: ClassVar[tuple[str, ...]]   # the fields, in the same order
    extra_ivars: Extras = field(default=(), kw_only=True, compare=False)


D = TypeVar('D', bound=type[Dump])


def _register(ruby_class: str, hidden: dict[str, str] | None = None) -> Callable[[D], D]:
    """Name a dump class's Ruby class; ``hidden``: fields whose ivar has no ``@``."""
    def wrap(cls: D) -> D:
        names = tuple(f.name for f in fields(cls) if not f.kw_only)
        cls.RUBY_CLASS = ruby_class
        cls.FIELDS = names
        cls.IVARS = tuple((hidden or {}).get(n, '@' + n) for n in names)
        return cls
    return wrap


@_register(V5 + 'DRobyID')
@dataclass(unsafe_hash=True, slots=True)
class DRobyID(Dump):
    """A droby id: ``id`` is what identifies an object; ``hash`` is Ruby noise."""

    id: Any = None                      # Integer
    hash: Any = field(default=None, compare=False)


@_register(V5 + 'RemoteDRobyID')
@dataclass(unsafe_hash=True, slots=True)
class RemoteDRobyID(Dump):
    """A reference to an object of a peer (``peer_id`` nil: the log's own)."""

    peer_id: Any = None                 # PeerID or nil
    droby_id: Any = None                # DRobyID
    hash: Any = field(default=None, compare=False)


@_register(V5 + 'DRobyConstant')
@dataclass(slots=True, eq=False)
class DRobyConstant(Dump):
    """An object dumped by its constant name (a Class, a relation graph)."""

    name: Any = None                    # String
    remote_siblings: Any = None         # Hash PeerID => DRobyID
    # [[from, to], ...]; Roby's reader takes an absent one (older Roby) as []
    constant_renaming: Any = field(default_factory=list)


@_register(V5 + 'DRobyClass')
@dataclass(slots=True, eq=False)
class DRobyClass(Dump):
    """A class that is not a Roby model: its name and superclass."""

    name: Any = None                    # String
    remote_siblings: Any = None         # Hash PeerID => DRobyID
    superclass: Any = None              # DRobyClass, DRobyConstant


@_register(V5 + 'DRobyModel')
@dataclass(slots=True, eq=False)
class DRobyModel(Dump):
    """A Roby model (task service, action interface, ...)."""

    name: Any = None                    # String, nil for an anonymous model
    remote_siblings: Any = None         # Hash PeerID => DRobyID
    supermodel: Any = None              # a model dump or DRobyConstant
    provided_models: Any = None         # Array of model dumps


@_register(V5 + 'Models::TaskDumper::DRoby')
@dataclass(slots=True, eq=False)
class TaskModelDump(Dump):
    """A task model: a DRobyModel with its arguments and events."""

    name: Any = None                    # String, nil for an anonymous model
    remote_siblings: Any = None         # Hash PeerID => DRobyID
    supermodel: Any = None              # a model dump or DRobyConstant
    provided_models: Any = None         # Array of model dumps
    arguments: Any = None               # Array of argument names (Symbol)
    events: Any = None                  # Array of [symbol, controlable, terminal]


@_register(V5 + 'TaskDumper::DRoby')
@dataclass(slots=True, eq=False)
class TaskDump(Dump):
    """A task: its model, plan, arguments and status flags."""

    remote_siblings: Any = None         # Hash PeerID => DRobyID
    owners: Any = None                  # Array of PeerID
    model: Any = None                   # TaskModelDump or a link to it
    plan_id: Any = None                 # DRobyID of its plan
    arguments: Any = None               # Hash Symbol => dumped value
    data: Any = None
    flags: Any = None                   # Hash: mission, started, finished, success


@_register(V5 + 'TaskEventGeneratorDumper::DRoby')
@dataclass(slots=True, eq=False)
class TaskEventGeneratorDump(Dump):
    """An event generator of a task, named by its symbol."""

    remote_siblings: Any = None         # Hash PeerID => DRobyID
    emitted: Any = None                 # true, false
    task: Any = None                    # TaskDump or a reference to it
    symbol: Any = None                  # Symbol


@_register(V5 + 'EventGeneratorDumper::DRoby')
@dataclass(slots=True, eq=False)
class EventGeneratorDump(Dump):
    """A free event generator."""

    remote_siblings: Any = None         # Hash PeerID => DRobyID
    owners: Any = None                  # Array of PeerID
    model: Any = None                   # its model's dump
    plan_id: Any = None                 # DRobyID of its plan
    controlable: Any = None             # true, false
    emitted: Any = None                 # true, false


@_register(V5 + 'EventDumper::DRoby')
@dataclass(slots=True, eq=False)
class EventDump(Dump):
    """An emitted event."""

    propagation_id: Any = None          # Integer
    time: Any = None                    # Time
    generator: Any = None               # a generator dump or reference
    context: Any = None                 # Array of dumped values, or nil


@_register(V5 + 'PlanDumper::DRoby')
@dataclass(slots=True, eq=False)
class PlanDump(Dump):
    """A whole plan: its objects, missions, permanents and relation graphs."""

    plan_class: Any = None              # DRobyConstant of the plan's class
    droby_id: Any = None                # DRobyID
    tasks: Any = None                   # Array of TaskDump
    task_events: Any = None             # Array of TaskEventGeneratorDump
    free_events: Any = None             # Array of EventGeneratorDump
    mission_tasks: Any = None           # Array of task references
    permanent_tasks: Any = None         # Array of task references
    permanent_events: Any = None        # Array of event references
    task_relation_graphs: Any = None    # Array of [graph class, flat edge Array]
    event_relation_graphs: Any = None   # Array of [graph class, flat edge Array]


@_register(V5 + 'DefaultArgumentDumper::DRoby')
@dataclass(slots=True, eq=False)
class DefaultArgumentDump(Dump):
    """A task argument left to its default value."""

    value: Any = None


@_register(V5 + 'DelayedArgumentFromObjectDumper::DRoby')
@dataclass(slots=True, eq=False)
class DelayedArgumentFromObjectDump(Dump):
    """A task argument read later from an object (``from(obj).meth``)."""

    klass: Any = None                   # the expected class's dump
    object: Any = None                  # the object's dump
    methods: Any = None                 # Array of Symbol
    weak: Any = None                    # true, false


@_register(V5 + 'Builtins::ExceptionDumper::DRoby',
           hidden={'message': 'mesg', 'backtrace': 'bt'})
@dataclass(slots=True, eq=False)
class ExceptionDump(Dump):
    """A plain exception: an Exception subclass whose message and backtrace are hidden ivars."""

    formatted_message: Any = None       # Array of String
    exception_class: Any = None         # the class's dump
    message: Any = None                 # String (ivar ``mesg``)
    backtrace: Any = None               # Array of String (ivar ``bt``)


@_register(V5 + 'LocalizedErrorDumper::DRoby')
@dataclass(slots=True, eq=False)
class LocalizedErrorDump(Dump):
    """A Roby LocalizedError: its class, failure point and original exceptions."""

    model: Any = None                   # the exception class's dump
    failure_point: Any = None           # a task or event dump or reference
    fatal: Any = None                   # true, false
    message: Any = None                 # String
    backtrace: Any = None               # Array of String
    original_exceptions: Any = None     # Array of exception dumps
    formatted_message: Any = None       # Array of String


@_register(V5 + 'PlanningFailedErrorDumper::DRoby')
@dataclass(slots=True, eq=False)
class PlanningFailedErrorDump(Dump):
    """A PlanningFailedError: the planned and planning tasks and why."""

    planned_task: Any = None
    planning_task: Any = None
    failure_reason: Any = None


@_register(V5 + 'ExecutionExceptionDumper::DRoby')
@dataclass(slots=True, eq=False)
class ExecutionExceptionDump(Dump):
    """An exception as it propagates: the tasks it went through, and whether handled."""

    trace: Any = None                   # Array of task references
    exception: Any = None               # an exception dump
    handled: Any = None                 # true, false, or the handling object


@_register(V5 + 'BidirectionalGraphDumper::DRoby')
@dataclass(slots=True, eq=False)
class BidirectionalGraphDump(Dump):
    """A relation graph: vertices and a flat [from, to, info, ...] edge Array."""

    vertices: Any = None
    edges: Any = None


@_register('Roby::Actions::Models::MethodAction')
@dataclass(slots=True, eq=False)
class MethodAction(Dump):
    """An action model defined by a method of an action interface."""

    name: Any = None                    # String
    doc: Any = None                     # String or nil
    arguments: Any = None               # Array of ActionArgument
    returned_type: Any = None           # a model dump
    advanced: Any = None                # true, false
    action_interface_model: Any = None  # a model dump
    returned_task_type: Any = None      # a model dump


@_register('Roby::Actions::Models::CoordinationAction')
@dataclass(slots=True, eq=False)
class CoordinationAction(Dump):
    """An action model defined by a coordination model (state machine, script)."""

    name: Any = None                    # String
    doc: Any = None                     # String or nil
    arguments: Any = None               # Array of ActionArgument
    returned_type: Any = None           # a model dump
    advanced: Any = None                # true, false
    coordination_model: Any = None
    returned_task_type: Any = None      # a model dump
    action_interface_model: Any = None  # a model dump


_PREDICATE = 'Roby::EventConstraints::UnboundTaskPredicate::'


@_register(_PREDICATE + 'False')
@dataclass(slots=True, eq=False)
class PredicateFalse(Dump):
    """The predicate that never holds."""

    compiled_predicate: Any = None      # CompiledPredicate


@dataclass(slots=True, eq=False)
class _PredicateOfOne(Dump):
    """A predicate made of another one."""

    predicate: Any = None
    compiled_predicate: Any = None      # CompiledPredicate


@dataclass(slots=True, eq=False)
class _PredicateOfMany(Dump):
    """A predicate made of others."""

    predicates: Any = None              # Array of predicates
    compiled_predicate: Any = None      # CompiledPredicate


@_register(_PREDICATE + 'Never')
@dataclass(slots=True, eq=False)
class PredicateNever(_PredicateOfOne):
    """``never(predicate)``."""


@_register(_PREDICATE + 'Not')
@dataclass(slots=True, eq=False)
class PredicateNot(_PredicateOfOne):
    """The negation of a predicate."""


@_register(_PREDICATE + 'Or')
@dataclass(slots=True, eq=False)
class PredicateOr(_PredicateOfMany):
    """A disjunction of predicates."""


@_register(_PREDICATE + 'And')
@dataclass(slots=True, eq=False)
class PredicateAnd(_PredicateOfMany):
    """A conjunction of predicates."""


@_register(_PREDICATE + 'SingleEvent')
@dataclass(slots=True, eq=False)
class PredicateSingleEvent(Dump):
    """The emission of one event of the task."""

    event_name: Any = None              # Symbol
    required_events: Any = None         # Set of Symbol
    deadline: Any = None                # Float or nil
    compiled_predicate: Any = None      # CompiledPredicate


@_register('Roby::EventStructure::TemporalConstraintSet')
@dataclass(slots=True, eq=False)
class TemporalConstraintSet(Dump):
    """The info of a TemporalConstraints edge."""

    intervals: Any = None               # Array of [min, max]
    occurence_constraints: Any = None   # Hash of occurence bounds


@_register('Roby::VoidClass')
@dataclass(slots=True, eq=False)
class VoidClass(Dump):
    """``Roby::Void``: the value of an argument or example left unset."""


@dataclass(eq=False, slots=True)
class CompiledPredicate:
    """A predicate's compiled cache: dumped with ``marshal_dump`` as nil."""

    RUBY_CLASS: ClassVar[str] = _PREDICATE + 'CompiledPredicate'
    data: Any = None


@dataclass(eq=False, slots=True)
class ActionArgument:
    """
    ``Roby::Actions::Models::Action::Argument``, a Struct.

    Older Roby releases wrote it without ``example`` (Roby's reader then
    redefines the Struct without it): the member is nil then. Members no
    field holds are kept in ``extra_members``.
    """

    RUBY_CLASS: ClassVar[str] = 'Roby::Actions::Models::Action::Argument'
    MEMBERS: ClassVar[tuple[str, ...]]  # the members, in order (not extra_members)
    name: Any = None                    # String
    doc: Any = None                     # String or nil
    required: Any = None                # true, false
    default: Any = None
    example: Any = None
    extra_members: Extras = field(default=(), kw_only=True)


ActionArgument.MEMBERS = tuple(f.name for f in fields(ActionArgument) if not f.kw_only)


@dataclass(eq=False, slots=True)
class StateSpace:
    """
    ``Roby::StateSpace`` / ``Roby::StateField``: a tree of named values.

    Its ``_dump`` payload is a Marshal dump of ``[[[name, dump], ...],
    aliases]`` whose values are dumped one by one; ``fields`` holds them
    decoded (sub-fields are StateSpace too), ``payload`` the raw bytes. A
    payload of another shape decodes to a RubyUserDefined instead (see
    ``_state_factory``).
    """

    ruby_class: str
    payload: bytes
    fields: dict[Any, Any]
    aliases: Any = None


def _by_name(cls: type[Dump]) -> Callable[[dict[str, Any]], Dump]:
    """Return the factory of ``cls`` from ivars by name, whatever ivars a dump has."""
    field_of = dict(zip(cls.IVARS, cls.FIELDS))

    def make(ivars: dict[str, Any]) -> Dump:
        values = {}
        extras = []
        for ivar, value in ivars.items():
            name = field_of.get(ivar)
            if name is None:
                extras.append((ivar, value))
            else:
                values[name] = value
        return cls(**values, extra_ivars=tuple(extras))
    return make


def _struct_factory(cls: type[ActionArgument]) -> Callable[[dict[str, Any]], ActionArgument]:
    """Return the factory of a Struct class from its members, whatever members a dump has."""
    order = cls.MEMBERS

    def make(members: dict[str, Any]) -> ActionArgument:
        if tuple(members) == order:
            return cls(*members.values())
        values = {k: v for k, v in members.items() if k in order}
        extras = tuple((k, v) for k, v in members.items() if k not in order)
        return cls(**values, extra_members=extras)
    return make


def _state_fields(payload: bytes, load: Callable[[bytes], Any]) -> tuple[dict[str, Any], Any]:
    """Decode a StateSpace payload as Roby writes it; ValueError if it is not so."""
    outer = load(payload)
    if type(outer) is not list or len(outer) != 2 or type(outer[0]) is not list:
        raise ValueError('not [members, aliases]')
    values = {}
    for member in outer[0]:
        if type(member) is not list or len(member) != 2 or not isinstance(member[0], str) \
                or not isinstance(member[1], bytes):
            raise ValueError('a member is not [name, Marshal dump]')
        values[member[0]] = load(member[1])
    return values, outer[1]


def _state_factory(ruby_class: str) -> Callable[[bytes, dict[str, Any], Any], Any]:
    """
    Return the ``_dump`` factory of a StateSpace class.

    A payload that is not what Roby writes (not Marshal, not ``[[[name,
    String], ...], aliases]``, a field dump that is not a String or not
    Marshal) is passed on whole as a RubyUserDefined with its raw payload,
    as a class without a type would be: never half-read, never refused. Both
    decoders call this, with their own nested loader (which raises
    DecodeError on bad Marshal), so they agree.
    """
    def make(payload: bytes, ivars: dict[str, Any], load: Any) -> Any:
        try:
            values, aliases = _state_fields(payload, load)
        except (DecodeError, ValueError):
            return RubyUserDefined(ruby_class, payload, ivars)
        return StateSpace(ruby_class, payload, values, aliases)
    return make


OBJECT_CLASSES: tuple[type[Dump], ...] = (
    DRobyID, RemoteDRobyID, DRobyConstant, DRobyClass, DRobyModel, TaskModelDump,
    TaskDump, TaskEventGeneratorDump, EventGeneratorDump, EventDump, PlanDump,
    DefaultArgumentDump, DelayedArgumentFromObjectDump, ExceptionDump,
    LocalizedErrorDump, PlanningFailedErrorDump, ExecutionExceptionDump,
    BidirectionalGraphDump, MethodAction, CoordinationAction, PredicateFalse,
    PredicateNever, PredicateOr, PredicateAnd, PredicateNot, PredicateSingleEvent,
    TemporalConstraintSet, VoidClass,
)

# positional: today's ivars, decoded as a call; objects: any other ivars
REGISTRY = ClassRegistry(
    positional={cls.RUBY_CLASS: (cls.IVARS, cls) for cls in OBJECT_CLASSES},
    objects={cls.RUBY_CLASS: _by_name(cls) for cls in OBJECT_CLASSES},
    user_defined={name: _state_factory(name)
                  for name in ('Roby::StateSpace', 'Roby::StateField')},
    user_marshal={CompiledPredicate.RUBY_CLASS: CompiledPredicate},
    structs={ActionArgument.RUBY_CLASS: _struct_factory(ActionArgument)},
)
