# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What the log-reading commands report: one-line warnings (errors with --strict), times."""

import argparse
import datetime
import sys
from typing import Callable, Optional, TextIO

from ..errors import ContentWarning


def add_strict(parser: argparse.ArgumentParser) -> None:
    """Add ``--strict`` to a sub-command's parser."""
    parser.add_argument('--strict', action='store_true',
                        help='content the bridge cannot apply is an error (exit 1) '
                             'instead of a warning')


def warn(warning: ContentWarning, strict: bool, out: Optional[TextIO] = None) -> None:
    """Print a ContentWarning on one line, or raise it when strict."""
    if strict:
        raise warning
    print(f'roby-log-bridge: warning: {warning}', file=out or sys.stderr)


def warner(strict: bool) -> Callable[[ContentWarning], None]:
    """Return ``warn(warning)`` for the ``--strict`` option given."""
    return lambda warning: warn(warning, strict)


def when(t: Optional[float]) -> str:
    """Return the ISO 8601 UTC form of t (seconds since the epoch), '-' for None."""
    if t is None:
        return '-'
    return datetime.datetime.fromtimestamp(t, datetime.timezone.utc).isoformat()
