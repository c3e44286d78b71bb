# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Where mapped messages go: the last step of the data flow (a bag, a publisher, a test)."""

from typing import Iterable, Protocol, runtime_checkable, Sequence

from . import OutMessage


class Sink(Protocol):
    """
    Takes OutMessages in publication order, a batch at a time, and is closed once.

    A batch is one cycle's messages (convert, tail), or one message when it
    is due (the Player). Implemented by ``bag.BagSink``,
    ``ros.publish.PublisherSink`` and ``testing.RigSink``.
    """

    def write(self, messages: Iterable[OutMessage]) -> None:
        """Take a batch of messages."""

    def close(self) -> None:
        """Finish: everything written is kept (a bag is moved to its name)."""


@runtime_checkable
class BuildsAhead(Protocol):
    """
    A sink that turns each OutMessage into something else before writing it.

    The Player hands it a cycle's messages before the first is due, so that
    building them (a plan view's rclpy message takes milliseconds) does not
    make them late: ``ros.publish.PublisherSink``.
    """

    def ahead(self, messages: Sequence[OutMessage]) -> None:
        """Build the messages that ``write`` will take next."""
