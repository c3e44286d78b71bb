# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""roby_log_bridge: Roby event logs as ROS 2 data."""
