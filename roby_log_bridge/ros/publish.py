# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Publishing with backpressure on reliable keep-all topics; the publishers as a Sink."""

import time
from types import TracebackType
from typing import Any, Callable, Iterable, Literal, Optional, Protocol, Sequence

from rclpy.duration import Duration
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.publisher import Publisher

from ..mapping import OutMessage


class Publishers(Protocol):
    """What a PublisherSink needs of the node's publishers (``common.ContractPublishers``)."""

    def prepare(self, out: OutMessage) -> Any:
        """Build the ROS message of out: what ``publish`` takes."""

    def publish(self, item: Any, keep_going: Callable[[], bool] = ...) -> None:
        """Publish a prepared message, with backpressure, while ``keep_going()``."""

    def wait_for_all_acked(self, keep_waiting: Callable[[], bool]) -> None:
        """Return once subscribers acknowledged everything, or keep_waiting() fails."""


def publish_reliably(publisher: Publisher, msg: Any, timeout: float = 30.0,
                     acked_first: bool = False,
                     keep_going: Callable[[], bool] = lambda: True) -> None:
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
    heartbeat period, measured.) The retries end as soon as ``keep_going()``
    turns false (a signal: the publisher then refuses every sample).
    """
    if acked_first:
        publisher.wait_for_all_acked(Duration(seconds=timeout))
    deadline: Optional[float] = None
    delay = 0.0005
    while True:
        try:
            publisher.publish(msg)
            return
        except _rclpy.RCLError:
            now = time.monotonic()
            if deadline is None:
                deadline = now + timeout
            elif now > deadline or not keep_going():
                raise
            time.sleep(delay)
            delay = min(delay * 2, 0.002)


class PublisherSink:
    """
    The contract's publishers as a Sink: each OutMessage built and published reliably.

    ``keep_going()`` tells that the node is not shutting down. While it
    holds, ``write`` tries every message of a batch even when one fails (it
    cannot be built or published) and then raises the first failure, so one
    bad message costs no other; ``close`` waits until subscribers
    acknowledged everything (the end of a replay). ``published`` counts what
    went out, and ``on_published`` gets each message that did. The publishers
    stay the node's.
    """

    def __init__(self, publishers: Publishers,
                 keep_going: Callable[[], bool] = lambda: True,
                 on_published: Optional[Callable[[OutMessage], None]] = None) -> None:
        self.publishers = publishers
        self.keep_going = keep_going
        self.on_published = on_published
        self.published = 0
        # id(OutMessage) -> (it, its ROS message or why it could not be built)
        self._built: dict[int, tuple[OutMessage, Any, Optional[Exception]]] = {}

    def __enter__(self) -> 'PublisherSink':
        return self

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> Literal[False]:
        if kind is None:
            self.close()
        return False

    def ahead(self, messages: Sequence[OutMessage]) -> None:
        """Build the ROS messages of the next ones to write (those of an earlier call go)."""
        built = self._built = {}
        prepare = self.publishers.prepare
        for out in messages:
            try:
                built[id(out)] = (out, prepare(out), None)
            except Exception as exc:  # noqa: BLE001 - raised when it is written
                built[id(out)] = (out, None, exc)

    def _prepared(self, out: OutMessage) -> Any:
        entry = self._built.pop(id(out), None)
        if entry is None or entry[0] is not out:
            return self.publishers.prepare(out)
        if entry[2] is not None:
            raise entry[2]
        return entry[1]

    def write(self, messages: Iterable[OutMessage]) -> None:
        """Publish each OutMessage in turn (with backpressure); raise the first failure."""
        publishers = self.publishers
        failure: Optional[Exception] = None
        for out in messages:
            try:
                publishers.publish(self._prepared(out), self.keep_going)
            except Exception as exc:  # noqa: BLE001 - raised once the others went out
                if not self.keep_going():
                    raise
                failure = failure or exc
                continue
            self.published += 1
            if self.on_published is not None:
                self.on_published(out)
        if failure is not None:
            raise failure

    def close(self) -> None:
        """Wait until subscribers acknowledged what was published (while ``keep_going()``)."""
        self.publishers.wait_for_all_acked(self.keep_going)
