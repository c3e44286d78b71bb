# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""msg_defs QoS profiles as rclpy QoSProfiles, and ``ros2 bag`` QoS override files."""

import yaml
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy,
)

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE,
               'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}
_HISTORY = {'keep_last': HistoryPolicy.KEEP_LAST, 'keep_all': HistoryPolicy.KEEP_ALL}
# the policies of a rosbag2 override file: short keys, as `ros2 topic info -v` prints them
_POLICIES = {'history': HistoryPolicy, 'reliability': ReliabilityPolicy,
             'durability': DurabilityPolicy, 'liveliness': LivelinessPolicy}
_DURATIONS = ('deadline', 'lifespan', 'liveliness_lease_duration')


def qos_profile(spec, override=None):
    """Return the rclpy QoSProfile of a msg_defs profile dict, with overridden policies."""
    kwargs = {'history': _HISTORY[spec['history']], 'depth': spec['depth'],
              'reliability': _RELIABILITY[spec['reliability']],
              'durability': _DURABILITY[spec['durability']]}
    kwargs.update(override or {})
    return QoSProfile(**kwargs)


def _policy(path, topic, key, value):
    """Return the QoSProfile keyword value of one policy of an override file."""
    where = f'{path}: {topic}: {key}'
    if key in _POLICIES:
        try:
            return _POLICIES[key].get_from_short_key(str(value))
        except KeyError:
            raise ValueError(f'{where}: unknown value {value!r} (one of '
                             f'{", ".join(_POLICIES[key].short_keys())})') from None
    if key == 'depth':
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ValueError(f'{where}: must be a non-negative integer, got {value!r}')
        return value
    if key in _DURATIONS:
        if not isinstance(value, dict) or set(value) != {'sec', 'nsec'} \
                or not all(isinstance(v, int) and v >= 0 for v in value.values()):
            raise ValueError(f'{where}: must be {{sec: int, nsec: int}}, got {value!r}')
        return Duration(seconds=value['sec'], nanoseconds=value['nsec'])
    if key == 'avoid_ros_namespace_conventions':
        if not isinstance(value, bool):
            raise ValueError(f'{where}: must be true or false, got {value!r}')
        return value
    raise ValueError(f'{where}: unknown QoS policy')


def load_overrides(path, topics):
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
            data = yaml.safe_load(f)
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
