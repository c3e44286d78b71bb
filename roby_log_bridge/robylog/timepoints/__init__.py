# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Roby's timepoints, as ``roby-log timepoints`` shows them.

They are ``timepoint``, ``timepoint_group_start`` and
``timepoint_group_end`` messages, each ``[thread id, thread name, name]``.

:mod:`.source` reads them from a log, :mod:`.raw` prints them as they come,
:mod:`.analysis` nests them per thread and group, :mod:`.flamegraph` and
:mod:`.ctf` render that nesting as an HTML flame graph and a CTF trace.
"""

from .analysis import Analysis
from .source import read_timepoints, Timepoint

__all__ = ['Analysis', 'Timepoint', 'read_timepoints']
