# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``python -m roby_log_bridge``: the same as the ``roby-log-bridge`` command."""

import sys

try:
    from .cli import main
except KeyboardInterrupt:   # a SIGINT while Python loads the command line
    sys.exit(130)

sys.exit(main())
