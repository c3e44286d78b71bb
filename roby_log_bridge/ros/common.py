# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What every bridge node shares: the contract's publishers and the main loop."""

import inspect
import json
import os
import re
import sys
import textwrap
import threading
from typing import (
    Any, Callable, ClassVar, Iterable, Mapping, Optional, Sequence, TYPE_CHECKING, TypedDict,
    Union,
)

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType,
)
import rclpy
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.exceptions import InvalidParameterValueException, ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.task import Future
from rclpy.time import Time
from rclpy.utilities import ok, try_shutdown

from ..mapping import Contract, OutMessage, select_topics
from ..mapping.contract import QosSpec
from ..mapping.messages import RclpyBuilder
from .fastdds import prompt_acknowledgements
from .publish import publish_reliably
from .qos import load_overrides, qos_profile

if TYPE_CHECKING:   # Python 3.11's (for mypy only: the package runs on 3.10)
    from typing import Unpack


class Ranges(TypedDict, total=False):
    """The ParameterDescriptor fields ``descriptor`` passes on when given."""

    dynamic_typing: bool
    additional_constraints: str
    floating_point_range: Sequence[FloatingPointRange]
    integer_range: Sequence[IntegerRange]


def descriptor(description: str, kind: int, read_only: bool = True,
               **ranges: 'Unpack[Ranges]') -> ParameterDescriptor:
    """Return a ParameterDescriptor (read-only unless said otherwise)."""
    return ParameterDescriptor(description=description, type=kind, read_only=read_only,
                               **ranges)


# a parameter's default value, as the nodes' tables give it
Default = Union[bool, int, float, str, list[str]]
# a node's parameter table: (name, default, descriptor)
Parameters = Sequence[tuple[str, Default, ParameterDescriptor]]
# the bounds of a descriptor's range: (low, high, the number types it takes)
Bounds = tuple[float, float, Union[tuple[type[int]], tuple[type[int], type[float]]]]


CONTRACT_PARAMETERS: tuple[tuple[str, Default, ParameterDescriptor], ...] = (
    ('topic_prefix', '/roby', descriptor('prefix of the contract topics',
                                         ParameterType.PARAMETER_STRING)),
    ('topics', [''], descriptor('only these topics (empty: all)',
                                ParameterType.PARAMETER_STRING_ARRAY)),
    ('exclude_topics', [''], descriptor('not these topics',
                                        ParameterType.PARAMETER_STRING_ARRAY)),
    ('topics_regex', '', descriptor('only the topics whose full name this regular '
                                    'expression matches (re.search; empty: all)',
                                    ParameterType.PARAMETER_STRING)),
    ('qos_profile_overrides_path', '', descriptor(
        'YAML file of QoS policies per topic, as ros2 bag play --qos-profile-overrides-path',
        ParameterType.PARAMETER_STRING)),
)


def shown(value: object) -> str:
    """Return a value as a user wrote it: ``-1`` for -1.0, ``1e+300``, ``'fast'``."""
    if isinstance(value, float):
        text = repr(value)
        return text[:-2] if text.endswith('.0') else text
    return str(value) if isinstance(value, int) else repr(value)


def _bounds(desc: ParameterDescriptor) -> Optional[Bounds]:
    """Return (low, high, kinds) of a descriptor's range, or None if it has none."""
    ranges: list[Union[FloatingPointRange, IntegerRange]] = [
        *desc.floating_point_range, *desc.integer_range]
    if not ranges:
        return None
    kinds: Union[tuple[type[int]], tuple[type[int], type[float]]] = \
        (int, float) if desc.floating_point_range else (int,)
    return (min(r.from_value for r in ranges), max(r.to_value for r in ranges), kinds)


def out_of_range(desc: ParameterDescriptor, value: object) -> Optional[str]:
    """
    Return why a value breaks a parameter's range, or None.

    One plain sentence without its subject (``must be between 0 and 1000,
    got -1``): the nodes name the parameter, the command line the option.
    """
    bounds = _bounds(desc)
    if bounds is None:
        return None
    low, high, kinds = bounds
    what = 'an integer ' if kinds == (int,) else ''
    span = f'at most {shown(float(high))} ({desc.additional_constraints})' \
        if low == float('-inf') else f'between {shown(low)} and {shown(high)}'
    if isinstance(value, bool) or not isinstance(value, kinds):
        return f"must be {what or 'a number '}{span}, got {shown(value)}"
    if low <= value <= high:
        return None
    return f'must be {what}{span}, got {shown(value)}'


def declare_parameters(node: Node, table: Parameters) -> dict[str, Any]:
    """
    Declare ``(name, default, descriptor)`` parameters; return their values by name.

    A value outside a descriptor's range is a ValueError saying so in one
    plain sentence (rclpy's own exception names neither range nor parameter
    plainly). Its value is read back by declaring the parameter without the
    range: the node is being given up anyway.
    """
    for name, default, desc in table:
        try:
            node.declare_parameter(name, default, desc)
        except InvalidParameterValueException:
            loose = ParameterDescriptor(description=desc.description, type=desc.type,
                                        dynamic_typing=desc.dynamic_typing)
            value = node.declare_parameter(name, default, loose).value
            raise ValueError(f'parameter {name} {out_of_range(desc, value)}') from None
        value = node.get_parameter(name).value
        if (why := out_of_range(desc, value)) is not None:   # a type no range applies to
            raise ValueError(f'parameter {name} {why}')
    return {name: node.get_parameter(name).value for name, _, _ in table}


def steady_clock(node: Node) -> Clock:
    """
    Return the steady clock that the node's own timers run on, and say so under sim time.

    With ``use_sim_time:=true`` timers on the node's clock wait for /clock,
    which may never come: the replay node is often the only /clock source.
    """
    if node.get_parameter('use_sim_time').value:
        node.get_logger().info(
            'use_sim_time is true: the bridge\'s own timing (playback, timers, /clock) '
            'stays on the steady clock; only /diagnostics stamps follow ROS time')
    return Clock(clock_type=ClockType.STEADY_TIME)


def contract_of(params: Mapping[str, Any]) -> Contract:
    """Return the Contract of ``topic_prefix``, ``topics``, ``exclude_topics`` and the regex."""
    prefix = params['topic_prefix']
    contract = select_topics(prefix, [t for t in params['topics'] if t] or None,
                             [t for t in params['exclude_topics'] if t] or None)
    if params['topics_regex']:
        try:
            pattern = re.compile(params['topics_regex'])
        except re.error as exc:
            raise ValueError(f"topics_regex '{params['topics_regex']}': {exc}") from None
        keep = [t.name for t in contract if pattern.search(t.name)]
        if not keep:
            raise ValueError(f"topics_regex '{params['topics_regex']}' matches no topic of "
                             f"{', '.join(t.name for t in contract)}")
        contract = Contract(prefix, keep)
    return contract


def warning_logger(node: Node) -> Callable[[object], None]:
    """Return ``log(warning)``: a content warning on the node's log (counted by the caller)."""
    return lambda warning: node.get_logger().warning(str(warning))


class ThreadLog:
    """
    The node's log for a worker thread (``info``, ``warning``, ``error``), silent once stopped.

    A log line is published on /rosout too: once a signal has shut the context
    down, rcl would print "Failed to publish log message to rosout" in its place.
    (One call line per severity: rclpy refuses another severity at a call site.)
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self._lock = threading.Lock()
        self._stopped = False

    def stop(self) -> None:
        """Log nothing more (the line being logged, if any, is finished first)."""
        with self._lock:
            self._stopped = True

    def _logger(self) -> Optional[RcutilsLogger]:
        """Return the node's logger while it may log, else None (call with the lock)."""
        return None if self._stopped or not self._node.context.ok() \
            else self._node.get_logger()

    def info(self, text: str) -> None:
        """Log at INFO."""
        with self._lock:
            if (logger := self._logger()) is not None:
                logger.info(text)

    def warning(self, text: str) -> None:
        """Log at WARN."""
        with self._lock:
            if (logger := self._logger()) is not None:
                logger.warning(text)

    def error(self, text: str) -> None:
        """Log at ERROR."""
        with self._lock:
            if (logger := self._logger()) is not None:
                logger.error(text)


def diagnostic_array(stamp: Time, level: bytes, name: str, message: str, hardware_id: str,
                     values: Mapping[str, str]) -> DiagnosticArray:
    """Return a /diagnostics message with one status whose values are a dict of str."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp.to_msg()
    msg.status = [DiagnosticStatus(
        level=level, name=name, message=message, hardware_id=hardware_id,
        values=[KeyValue(key=k, value=v) for k, v in values.items()])]
    return msg


class ContractPublishers:
    """One publisher per contract topic, with its QoS from msg_defs or an override file."""

    def __init__(self, node: Node, contract: Contract, overrides_path: str = '',
                 extra_topics: Iterable[str] = ()) -> None:
        self.builder = RclpyBuilder()
        self.contract = contract
        self.overrides_path = overrides_path
        self.overrides = load_overrides(overrides_path,
                                        [t.name for t in contract] + list(extra_topics))
        self.pubs: dict[str, Publisher] = {}
        # reliable keep-last-1 publishers (the latched plan view): acked before each sample
        self._keep_last: set[Publisher] = set()
        for t in contract:
            qos = self.qos(t.name, t.qos)
            pub = node.create_publisher(self.builder.message_class(t.type), t.name, qos)
            self.pubs[t.name] = pub
            if qos.history == HistoryPolicy.KEEP_LAST and qos.depth == 1 \
                    and qos.reliability == ReliabilityPolicy.RELIABLE:
                self._keep_last.add(pub)

    def qos(self, name: str, spec: QosSpec) -> QoSProfile:
        """Return the QoSProfile of a topic: its msg_defs profile with the overrides."""
        try:
            return qos_profile(spec, self.overrides.get(name))
        except ValueError as exc:   # what only an override can make
            raise ValueError(f'{self.overrides_path}: {name}: {exc}') from None

    def prepare(self, out: OutMessage) -> tuple[Publisher, Any]:
        """Build the ROS message of an OutMessage: (publisher, message)."""
        return self.pubs[out.topic], self.builder.build(out.type, out.msg)

    def publish(self, item: tuple[Publisher, Any],
                keep_going: Callable[[], bool] = lambda: True) -> None:
        """Publish a prepared (publisher, message), with backpressure, while ``keep_going()``."""
        pub, msg = item
        publish_reliably(pub, msg, acked_first=pub in self._keep_last, keep_going=keep_going)

    def subscribers(self, key: str) -> int:
        """Return the number of subscribers matched on a contract topic."""
        if key not in self.contract:
            return 0
        return self.pubs[self.contract[key].name].get_subscription_count()

    def ready(self, node: Node, key: str, count: int) -> bool:
        """
        Tell whether subscribers are matched enough to start publishing.

        That is: ``count`` subscribers matched on the topic ``key``, and on
        every topic each subscriber that discovery has seen matched too.
        Matching follows discovery: publishing before it completes would lose
        the first messages of the topics a subscriber is still being matched on.
        """
        return self.subscribers(key) >= count and self.all_matched(node)

    def all_matched(self, node: Node) -> bool:
        """Tell whether each subscriber the node's graph shows is matched on its topic."""
        return all(pub.get_subscription_count() >= node.count_subscribers(name)
                   for name, pub in self.pubs.items())

    def wait_for_all_acked(self, keep_waiting: Callable[[], bool]) -> None:
        """
        Wait until subscribers acknowledged everything (end of playback).

        However slow a reliable subscriber is, it gets every message: the wait
        ends early only when ``keep_waiting()`` turns false (a signal). A
        subscriber that vanished stops counting once discovery drops it.
        """
        step = rclpy.duration.Duration(seconds=0.5)
        for pub in self.pubs.values():
            while not pub.wait_for_all_acked(step) and keep_waiting():
                pass


class Finished:
    """
    The end of a node's work, set once by its worker thread.

    The main loop waits on ``future`` (``spin_until_future_complete`` wakes up
    when it is set) instead of polling a flag; ``bool()`` tells whether it is set.
    """

    def __init__(self) -> None:
        self.future = Future()
        self._lock = threading.Lock()

    def set(self) -> None:
        """Mark the work finished (again: no effect)."""
        with self._lock:
            if not self.future.done():
                self.future.set_result(True)

    def __bool__(self) -> bool:
        done: bool = self.future.done()
        return done


class BridgeNode(Node):
    """
    A bridge node (replay, tail, interface), as ``run`` and ``help_text`` take it.

    Its class attributes make its ``--help``; ``finished`` ends the main loop
    with ``exit_code``; ``stop`` ends its worker thread before it is destroyed.
    """

    EXECUTABLE: ClassVar[str]
    REQUIRED: ClassVar[str]
    PARAMETERS: ClassVar[Parameters]
    EXIT_STATUS: ClassVar[str]
    finished: Finished
    exit_code: int

    if TYPE_CHECKING:
        def __init__(self, node_name: str = ..., **kwargs: Any) -> None:
            """Name the node (``run`` makes each bridge node with no argument)."""

        def stop(self) -> None:
            """Stop the node's work (each bridge node has its own)."""

        # what rclpy's Node leaves unannotated, with the types it has
        def get_logger(self) -> RcutilsLogger:
            """Return the node's logger."""

        def destroy_node(self) -> None:
            """Destroy the node and what it created."""


_KINDS = {ParameterType.PARAMETER_STRING: 'string', ParameterType.PARAMETER_BOOL: 'bool',
          ParameterType.PARAMETER_DOUBLE: 'double', ParameterType.PARAMETER_INTEGER: 'integer',
          ParameterType.PARAMETER_STRING_ARRAY: 'string array',
          ParameterType.PARAMETER_NOT_SET: 'double or integer'}


def help_text(node_class: type[BridgeNode]) -> str:
    """
    Return a node executable's ``--help``: usage, what it does, its parameters, exit status.

    Made from the node's own parameter table (defaults, ranges), so it says
    what the node declares. ``node_class`` has ``EXECUTABLE``, ``REQUIRED``
    (the usage's parameters), ``PARAMETERS`` and ``EXIT_STATUS``; its module's
    docstring says what it does.
    """
    doc = inspect.cleandoc(sys.modules[node_class.__module__].__doc__ or '')
    lines = [f'usage: ros2 run roby_log_bridge {node_class.EXECUTABLE} [--help]',
             f'         --ros-args {node_class.REQUIRED} [-p NAME:=VALUE ...]',
             '         [--params-file FILE] [-r __node:=NAME] [-r __ns:=NAMESPACE]', '',
             *doc.split('\n\n', 1)[-1:], '', 'parameters (-p NAME:=VALUE):']
    for name, default, desc in node_class.PARAMETERS:
        facts = [_KINDS.get(desc.type, 'value'), f'default {_yaml(default)}']
        if (bounds := _bounds(desc)) is not None:
            low, high, _ = bounds
            facts.append(f'at most {shown(float(high))} ({desc.additional_constraints})'
                         if low == float('-inf') else f'{shown(low)} to {shown(high)}')
        if not desc.read_only:
            facts.append('settable while running')
        lines += [f"  {name} ({', '.join(facts)})",
                  textwrap.fill(desc.description, 79, initial_indent=' ' * 6,
                                subsequent_indent=' ' * 6)]
    lines += ['', textwrap.fill(f'exit status: {node_class.EXIT_STATUS}', 79)]
    return '\n'.join(lines)


def _yaml(value: Default) -> str:
    """Return a default value as it is written after ``-p NAME:=``."""
    if isinstance(value, bool):
        return str(value).lower()
    return json.dumps(value) if isinstance(value, (str, list)) else repr(value)


HELP = ('-h', '--help')


def run(node_class: type[BridgeNode], args: Optional[list[str]] = None,
        interrupted: int = 0) -> int:
    """
    Run a bridge node until it finishes or a signal; return the exit code.

    ``-h`` or ``--help`` anywhere in the arguments (``--ros-args`` included,
    where rcl would refuse it) prints the node's help instead, status 0.
    ``interrupted`` is the status of a stop by SIGINT or SIGTERM: 0 for the
    node executables, as ROS nodes do (launch then says "process has
    finished cleanly"); the command line gives its own (130).
    """
    if any(arg in HELP for arg in (sys.argv if args is None else args)[1:]):
        try:
            print(help_text(node_class), flush=True)
        except BrokenPipeError:   # the reader took what it wanted (`| head`):
            # the exit's last flush goes to /dev/null instead of failing again
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    prompt_acknowledgements()   # before rclpy starts Fast DDS, which reads it then
    try:
        rclpy.init(args=args)
    except RuntimeError as exc:   # rcl refused the --ros-args (it said why above, too)
        text = ' '.join(str(exc).split())
        print(f'{node_class.__name__}: error: {text}', file=sys.stderr)
        return 2
    node: Optional[BridgeNode] = None
    code = 0
    try:
        node = node_class()
        rclpy.spin_until_future_complete(node, node.finished.future)
        # (a signal shuts the context down: the spin may also just return)
        code = node.exit_code if node.context.ok() else interrupted
    except (KeyboardInterrupt, ExternalShutdownException):
        code = interrupted
    except (ValueError, ParameterException) as exc:   # a usage error: one line
        text = ' '.join(str(exc).split())
        print(f'{node_class.__name__}: error: {text}', file=sys.stderr)
        code = 2
    except Exception:
        # a signal shuts the context down from its handler, under a running callback
        # (publisher's context is invalid) or while the node is being made (its
        # parameter service's): that is a stop, not an error
        if ok():
            raise
        code = interrupted
    finally:
        if node is not None:
            node.stop()
            node.destroy_node()
        try_shutdown()
    return code
