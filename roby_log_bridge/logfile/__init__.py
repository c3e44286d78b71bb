# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Roby event log files (format version 5) and their ``.idx`` index files."""

from .index import LogIndex, build_index, index_path_for, read_index, write_index
from .reader import Cycle, LogReader, Message

__all__ = ['Cycle', 'LogIndex', 'LogReader', 'Message', 'build_index',
           'index_path_for', 'read_index', 'write_index']
