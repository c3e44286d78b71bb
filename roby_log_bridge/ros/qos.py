# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""msg_defs QoS profiles as rclpy QoSProfiles."""

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..mapping.contract import qos_policies


def qos_profile(spec):
    """Return the rclpy QoSProfile of a msg_defs profile dict."""
    history, reliability, durability = qos_policies(
        spec, HistoryPolicy, ReliabilityPolicy, DurabilityPolicy)
    return QoSProfile(history=history, depth=spec['depth'], reliability=reliability,
                      durability=durability)
