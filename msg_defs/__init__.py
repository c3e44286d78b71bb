# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The topic contract, installed as ``roby_log_bridge.msg_defs`` (data only)."""
