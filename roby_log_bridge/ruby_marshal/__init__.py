# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Ruby Marshal 4.8: decoding (``loads``) and encoding (``dumps``)."""

from .decoder import ClassRegistry, DEFAULT_MAX_DEPTH, loads
from .encoder import dumps

__all__ = ['ClassRegistry', 'DEFAULT_MAX_DEPTH', 'dumps', 'loads']
