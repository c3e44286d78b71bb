# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Publishing with backpressure on reliable keep-all topics."""

import time

from rclpy.duration import Duration
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy


def publish_reliably(publisher, msg, timeout=30.0, acked_first=False):
    """
    Publish msg, waiting while the publisher's history is full.

    With reliable keep-all QoS, rmw_fastrtps refuses a sample when every
    history slot holds one that a subscriber has not acknowledged yet. Retrying
    until a slot frees up makes a slow subscriber slow the bridge down instead
    of losing messages; after ``timeout`` seconds the error is raised.
    ``acked_first`` (reliable keep-last-1 topics: the latched plan view):
    first wait up to ``timeout`` until subscribers acknowledged the last
    sample, which the new one would otherwise replace unseen. (Only for
    depth 1: with more samples held, rmw_fastrtps answers after its 3 s
    heartbeat period, measured.)
    """
    if acked_first:
        publisher.wait_for_all_acked(Duration(seconds=timeout))
    deadline = None
    delay = 0.0005
    while True:
        try:
            publisher.publish(msg)
            return
        except _rclpy.RCLError:
            now = time.monotonic()
            if deadline is None:
                deadline = now + timeout
            elif now > deadline:
                raise
            time.sleep(delay)
            delay = min(delay * 2, 0.002)
