# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""launch_ros: the part roby_log_bridge uses (no wheel of it is on PyPI)."""
