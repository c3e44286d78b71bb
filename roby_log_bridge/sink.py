# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Where mapped messages go: the last step of the data flow (a bag, a publisher, a test)."""

from typing import Iterable, Protocol

from .mapping import OutMessage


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
