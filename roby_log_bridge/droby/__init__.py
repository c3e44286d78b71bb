# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Typed Python objects for the Roby classes found in event logs."""

from .v5 import REGISTRY

__all__ = ['REGISTRY']
