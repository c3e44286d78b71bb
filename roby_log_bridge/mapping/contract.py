# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The topic contract, read from msg_defs/topics.json (its one written form)."""

from dataclasses import dataclass
from importlib import resources
import json

from ..topic_names import topic_name_problem


@dataclass(frozen=True)
class Topic:
    """One topic of the contract: full name, ROS type and offered QoS."""

    key: str
    name: str
    type: str
    qos: dict
    sources: tuple


class Contract:
    """The topics under a prefix (default ``/roby``), optionally only some of them."""

    def __init__(self, prefix=None, only=None):
        spec = self.spec()
        prefix = (prefix if prefix is not None else spec['default_prefix']).rstrip('/')
        self.prefix = prefix
        self.clock_qos = spec['qos_profiles']['clock']
        self.state_codes = spec['state_codes']
        topics = {}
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
    def spec():
        """Return the parsed msg_defs/topics.json."""
        text = resources.files('roby_log_bridge.msg_defs').joinpath('topics.json').read_text()
        return json.loads(text)

    def __contains__(self, key):
        return key in self.topics

    def __getitem__(self, key):
        return self.topics[key]

    def __iter__(self):
        return iter(self.topics.values())
