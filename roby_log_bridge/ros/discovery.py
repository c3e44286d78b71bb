# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The wait for DDS discovery before the first publication.

The contract topics are volatile: what is published before discovery has
matched a subscriber that already runs is lost to it, and nothing tells a
publisher that no more subscribers are coming: so the bridge
waits until the matched subscriptions have stayed the same for ``QUIET``
seconds after the first match, and at most ``bound`` seconds (no match at all).

A Fast DDS participant that starts after a subscriber's often learns of it
only at that subscriber's next announcement, which Fast DDS sends every 3 s
(its lease announcement period): matched 0-2.9 s after the publishers were
created here, and within 0.22 s when the subscriber announced every 0.5 s.
The bound covers one whole period.
"""

import time
from typing import Callable, Optional

from rcl_interfaces.msg import FloatingPointRange, ParameterType
from rclpy.node import Node

from .common import ContractPublishers, descriptor

# the bound's default: Fast DDS's 3 s announcement period, and a margin for a loaded machine
DISCOVERY_WAIT = 3.5
# how long the matched subscriptions stay the same before playback starts
QUIET = 0.25
MAX_DISCOVERY_WAIT = 60.0

PARAMETER = ('discovery_wait', DISCOVERY_WAIT, descriptor(
    'before the first publication, wait up to this many seconds for DDS discovery to '
    'match the subscribers that already run (0: no wait)', ParameterType.PARAMETER_DOUBLE,
    floating_point_range=[FloatingPointRange(from_value=0.0, to_value=MAX_DISCOVERY_WAIT)]))


class DiscoveryWait:
    """
    Tells, when polled, whether discovery has settled enough to publish.

    Settled: something is matched, the matched counts did not change for
    ``QUIET`` s, and every subscriber the graph shows is matched on its topic
    (``ContractPublishers.ready``); or ``bound`` seconds passed.
    """

    def __init__(self, node: Node, publishers: ContractPublishers, bound: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._node = node
        self._publishers = publishers
        self.bound = bound
        self._clock = clock
        self.started = clock()
        self._counts: Optional[tuple[int, ...]] = None
        self._changed = self.started

    def counts(self) -> tuple[int, ...]:
        """Return the matched subscription count of every contract topic."""
        return tuple(pub.get_subscription_count() for pub in self._publishers.pubs.values())

    def settled(self) -> bool:
        """Poll: return True once playback may start."""
        now = self._clock()
        counts = self.counts()
        if counts != self._counts:
            self._counts, self._changed = counts, now
        if now - self.started >= self.bound:
            return True
        return any(counts) and now - self._changed >= QUIET \
            and self._publishers.all_matched(self._node)

    def outcome(self) -> str:
        """Return the line that says how the wait ended (logged once)."""
        waited = self._clock() - self.started
        topics = sum(1 for n in (self._counts or ()) if n)
        if not topics:
            return f'discovery: no subscriber matched within {waited:.2f} s'
        return (f'discovery: {max(self._counts or (0,))} subscriber(s) matched on '
                f'{topics} topic(s) after {waited:.2f} s')
