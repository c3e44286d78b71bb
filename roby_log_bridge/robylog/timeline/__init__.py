# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The plan over time, as ``roby-log display`` shows it: an HTML or SVG timeline."""

from .data import ErrorMark, read_timeline, select, TaskRow, Timeline

__all__ = ['ErrorMark', 'TaskRow', 'Timeline', 'read_timeline', 'select']
