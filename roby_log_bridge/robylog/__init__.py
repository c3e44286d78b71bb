# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What ``roby-log`` does, without Ruby: stats, timepoints, timeline, repair."""
