# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""msg_defs QoS profiles as rclpy QoSProfiles."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

_RELIABILITY = {'reliable': ReliabilityPolicy.RELIABLE,
                'best_effort': ReliabilityPolicy.BEST_EFFORT}
_DURABILITY = {'volatile': DurabilityPolicy.VOLATILE,
               'transient_local': DurabilityPolicy.TRANSIENT_LOCAL}
_HISTORY = {'keep_last': HistoryPolicy.KEEP_LAST, 'keep_all': HistoryPolicy.KEEP_ALL}


def qos_profile(spec):
    """Return the rclpy QoSProfile of a msg_defs profile dict."""
    return QoSProfile(history=_HISTORY[spec['history']], depth=spec['depth'],
                      reliability=_RELIABILITY[spec['reliability']],
                      durability=_DURABILITY[spec['durability']])
