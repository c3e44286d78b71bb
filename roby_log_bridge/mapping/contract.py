# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The topic contract, read from msg_defs/topics.json (its one written form)."""

from dataclasses import dataclass
from enum import Enum
from importlib import resources
import json
from typing import Any, Collection, Iterator, Optional, Sequence, TypedDict, TypeVar

from .topic_names import topic_name_problem


class QosSpec(TypedDict):
    """A QoS profile of the contract (``qos_profiles`` of topics.json)."""

    history: str
    depth: int
    reliability: str
    durability: str


# the version of topics.json this mapper implements: a contract of another is refused
CONTRACT_VERSION = 1

H = TypeVar('H', bound=Enum)
R = TypeVar('R', bound=Enum)
D = TypeVar('D', bound=Enum)


@dataclass(frozen=True)
class Topic:
    """One topic of the contract: full name, ROS type and offered QoS."""

    key: str
    name: str
    type: str
    qos: QosSpec
    sources: tuple[str, ...]


def qos_policies(spec: QosSpec, history: type[H], reliability: type[R],
                 durability: type[D]) -> tuple[H, R, D]:
    """
    Return the members of the given policy enums that a contract QoS profile names.

    The contract spells a policy as the enum member's name in lower case
    (``'transient_local'``), which is how both rclpy and rosbags name theirs.
    """
    return (history[spec['history'].upper()], reliability[spec['reliability'].upper()],
            durability[spec['durability'].upper()])


def check_version(spec: Any) -> None:
    """Refuse a contract of a version other than the one the mapping implements."""
    if spec.get('version') != CONTRACT_VERSION:
        raise ValueError(f"msg_defs/topics.json is version {spec.get('version')!r}; this "
                         f'mapping implements version {CONTRACT_VERSION}')


class Contract:
    """The topics under a prefix (default ``/roby``), optionally only some of them."""

    def __init__(self, prefix: Optional[str] = None,
                 only: Optional[Collection[str]] = None) -> None:
        spec = self.spec()
        check_version(spec)
        prefix = (prefix if prefix is not None else spec['default_prefix']).rstrip('/')
        self.prefix = prefix
        self.clock_qos: QosSpec = spec['qos_profiles']['clock']
        self.state_codes: dict[str, int] = spec['state_codes']
        topics: dict[str, Topic] = {}
        for t in spec['topics']:
            topics[t['name']] = Topic(t['name'], f"{prefix}/{t['name']}", t['type'],
                                      spec['qos_profiles'][t['qos']], tuple(t['sources']))
            problem = topic_name_problem(topics[t['name']].name)
            if problem is not None:
                raise ValueError(f"topic prefix {prefix!r} gives the topic name "
                                 f"{topics[t['name']].name!r}, which {problem}")
        if only:
            wanted = {name.rstrip('/') for name in only}
            unknown = wanted - {t.name for t in topics.values()} - set(topics)
            if unknown:
                raise ValueError(f'unknown topics {sorted(unknown)}; the contract has '
                                 f'{sorted(t.name for t in topics.values())}')
            topics = {k: t for k, t in topics.items() if t.name in wanted or k in wanted}
        self.topics = topics

    @staticmethod
    def spec() -> Any:
        """Return the parsed msg_defs/topics.json."""
        text = resources.files('roby_log_bridge.msg_defs').joinpath('topics.json').read_text()
        return json.loads(text)

    def __contains__(self, key: object) -> bool:
        return key in self.topics

    def __getitem__(self, key: str) -> Topic:
        return self.topics[key]

    def __iter__(self) -> Iterator[Topic]:
        return iter(self.topics.values())


def interface_topics(prefix: Optional[str] = None) -> dict[str, Topic]:
    """
    Return the topics of the interface node (``interface_topics`` of topics.json), by key.

    They come from Roby's remote interface, not from a log: apart from the
    log topics of ``Contract``, so that no log node advertises them.
    """
    spec = Contract.spec()
    check_version(spec)
    prefix = (prefix if prefix is not None else spec['default_prefix']).rstrip('/')
    topics = {}
    for t in spec['interface_topics']:
        name = f"{prefix}/{t['name']}"
        problem = topic_name_problem(name)
        if problem is not None:
            raise ValueError(f'topic prefix {prefix!r} gives the topic name {name!r}, '
                             f'which {problem}')
        topics[t['name']] = Topic(t['name'], name, t['type'], spec['qos_profiles'][t['qos']],
                                  tuple(t['sources']))
    return topics


def select_topics(prefix: Optional[str] = None, topics: Optional[Sequence[str]] = None,
                  exclude: Optional[Sequence[str]] = None) -> Contract:
    """Return the contract with only ``topics`` (if given) and without ``exclude``."""
    contract = Contract(prefix, topics)
    if exclude:
        drop = {t.name for t in Contract(prefix, exclude)}
        keep = [t.name for t in contract if t.name not in drop]
        if not keep:
            raise ValueError('every topic is excluded')
        contract = Contract(prefix, keep)
    return contract
