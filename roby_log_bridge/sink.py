# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Where mapped messages go: the last step of the data flow (a bag, a publisher, a test)."""

from typing import Iterable, Protocol

from .mapping import OutMessage


class Sink(Protocol):
    """Takes the OutMessages of each cycle, in publication order, and is closed once."""

    def write(self, messages: Iterable[OutMessage]) -> None:
        """Take one cycle's messages."""

    def close(self) -> None:
        """Finish: everything written is kept (a bag is moved to its name)."""
