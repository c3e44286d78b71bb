# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``python -m roby_log_bridge``: the same as the ``roby-log-bridge`` command."""

import sys

from .cli import main

sys.exit(main())
