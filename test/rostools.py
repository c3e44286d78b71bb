# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The tests' subscriber: the one of roby_log_bridge.testing."""

from roby_log_bridge.testing import Subscriptions as Collector

__all__ = ['Collector']
