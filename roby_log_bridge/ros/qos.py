# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""msg_defs QoS profiles as rclpy QoSProfiles, and ``ros2 bag`` QoS override files."""

from typing import Collection, Mapping, Optional, Union

from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSPolicyEnum, QoSProfile,
    ReliabilityPolicy,
)
import yaml

from ..mapping.contract import qos_policies, QosSpec

# the policies of a rosbag2 override file: short keys, as `ros2 topic info -v` prints them
_POLICIES: dict[str, type[QoSPolicyEnum]] = {
    'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
    'durability': DurabilityPolicy, 'liveliness': LivelinessPolicy}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')
# what rclpy can hand to rcl: a depth is a C int, a duration int64 nanoseconds
MAX_DEPTH = 2**31 - 1
MAX_DURATION_NS = 2**63 - 1
# the QoSProfile keyword values of an override file's topic: {keyword: value}
Override = dict[str, Union[QoSPolicyEnum, int, bool, Duration]]


def qos_profile(spec: QosSpec, override: Optional[Override] = None) -> QoSProfile:
    """Return the rclpy QoSProfile of a msg_defs profile dict, with overridden policies."""
    history, reliability, durability = qos_policies(
        spec, HistoryPolicy, ReliabilityPolicy, DurabilityPolicy)
    kwargs: Override = {'history': history, 'depth': spec['depth'],
                        'reliability': reliability, 'durability': durability}
    kwargs.update(override or {})
    if kwargs['history'] == HistoryPolicy.KEEP_LAST and kwargs['depth'] == 0:
        # (rclpy would warn on two lines and take the middleware's default)
        raise ValueError('depth: 0 with history keep_last keeps no sample')
    return QoSProfile(**kwargs)


def _policy(path: str, topic: str, key: str,
            value: object) -> Union[QoSPolicyEnum, int, bool, Duration]:
    """Return the QoSProfile keyword value of one policy of an override file."""
    where = f'{path}: {topic}: {key}'
    if key in _POLICIES:
        try:
            policy: QoSPolicyEnum = _POLICIES[key].get_from_short_key(str(value))
        except KeyError:
            raise ValueError(f'{where}: unknown value {value!r} (one of '
                             f'{", ".join(_POLICIES[key].short_keys())})') from None
        return policy
    if key == 'depth':
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= MAX_DEPTH:
            raise ValueError(f'{where}: must be an integer from 0 to {MAX_DEPTH}, '
                             f'got {value!r}')
        return value
    if key in _DURATIONS:
        if not isinstance(value, dict) or set(value) != {'sec', 'nsec'} \
                or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                           for v in value.values()) \
                or value['sec'] * 10**9 + value['nsec'] > MAX_DURATION_NS:
            raise ValueError(f'{where}: must be {{sec: int, nsec: int}}, at most '
                             f'{MAX_DURATION_NS} ns in all, got {value!r}')
        return Duration(seconds=value['sec'], nanoseconds=value['nsec'])
    if key == 'avoid_ros_namespace_conventions':
        if not isinstance(value, bool):
            raise ValueError(f'{where}: must be true or false, got {value!r}')
        return value
    raise ValueError(f'{where}: unknown QoS policy')


def load_overrides(path: str, topics: Collection[str]) -> Mapping[str, Override]:
    """
    Read a ``--qos-profile-overrides-path`` file: {topic: {policy: value}}.

    The format of ``ros2 bag play``'s: policies by their short keys
    (``reliability: best_effort``), durations as ``{sec, nsec}``; a policy
    left out keeps the contract's. A topic outside ``topics`` is an error
    (a misspelt name would silently override nothing). Returns
    {topic: QoSProfile keyword arguments}; errors are one-line ValueErrors.
    """
    if not path:
        return {}
    try:
        with open(path, encoding='utf-8') as f:
            data: object = yaml.safe_load(f)
    except OSError as exc:
        raise ValueError(f'{path}: cannot read the QoS overrides: {exc.strerror}') from None
    except yaml.YAMLError as exc:
        raise ValueError(f'{path}: not YAML: {" ".join(str(exc).split())}') from None
    if data is None:
        return {}
    if not isinstance(data, dict) or not all(isinstance(v, dict) for v in data.values()):
        raise ValueError(f'{path}: QoS overrides must map topic names to policies')
    unknown = sorted(set(data) - set(topics))
    if unknown:
        raise ValueError(f'{path}: no such topic {", ".join(map(str, unknown))} '
                         f'(the topics are {", ".join(sorted(topics))})')
    return {topic: {key: _policy(path, topic, key, value) for key, value in policies.items()}
            for topic, policies in data.items()}
