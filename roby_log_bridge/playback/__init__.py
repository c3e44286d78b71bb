# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The player: a log's cycles on a clock (rate, pause, seek, loop) into a Sink."""
