# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Live sources of cycles: a growing log file or directory, Roby's log server."""

from .follow import LogFollower
from .items import NewLog, Status
from .server import ServerSource

__all__ = ['LogFollower', 'NewLog', 'ServerSource', 'Status']
