# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Writing ROS 2 bags (rosbags, MCAP or sqlite3)."""

from .sink import BagSink, STORAGES

__all__ = ['BagSink', 'STORAGES']
