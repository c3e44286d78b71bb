# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The rclpy layer: nodes over the core (imports rclpy; the core does not)."""
