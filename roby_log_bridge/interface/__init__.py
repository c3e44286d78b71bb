# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A client of Roby's remote interface V2, without Ruby and without rclpy.

``RobyInterface`` (client.py) connects, handshakes and reads in the
background; ``framing`` is RFC 6455 without the HTTP upgrade; ``protocol``
the typed values Roby sends.
"""

from .client import DEFAULT_PORT, JobInfo, Messages, RobyInterface, TERMINAL_STATES
from .protocol import (
    ActionArgument, ActionModel, CycleEnd, Error, ExceptionReport, ExecutionException,
    JobProgress, LogEvent, Notification, OtherMessage, Pushed, StructObject, Task, to_json,
    UiEvent, VOID,
)

__all__ = ['ActionArgument', 'ActionModel', 'CycleEnd', 'DEFAULT_PORT', 'Error',
           'ExceptionReport', 'ExecutionException', 'JobInfo', 'JobProgress', 'LogEvent',
           'Messages', 'Notification', 'OtherMessage', 'Pushed', 'RobyInterface',
           'StructObject', 'Task', 'TERMINAL_STATES', 'to_json', 'UiEvent', 'VOID']
