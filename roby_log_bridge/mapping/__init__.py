# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Decoded cycles -> plain ROS messages, following the topic contract (msg_defs)."""

from .contract import Contract, select_topics, Topic
from .mapper import Mapper, OutMessage

__all__ = ['Contract', 'Mapper', 'OutMessage', 'select_topics', 'Topic']
