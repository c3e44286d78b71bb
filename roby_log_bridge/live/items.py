# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What live sources yield besides cycles: a new log begins, a state change."""

from dataclasses import dataclass
from typing import Union

from ..logfile.reader import Cycle


@dataclass(frozen=True)
class NewLog:
    """A new log starts (first file, Roby restarted, file replaced): rebuild the plan."""

    name: str
    reason: str


@dataclass(frozen=True)
class Status:
    """A change of the source's state (waiting, connected, disconnected, ...)."""

    state: str
    detail: str = ''


# what a live source yields
Item = Union[Cycle, NewLog, Status]
