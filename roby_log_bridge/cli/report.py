# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Warnings of the commands that read logs: one line each, or with --strict an error."""

import sys


def add_strict(parser):
    """Add ``--strict`` to a sub-command's parser."""
    parser.add_argument('--strict', action='store_true',
                        help='content the bridge cannot apply is an error (exit 1) '
                             'instead of a warning')


def warn(warning, strict, out=None):
    """Print a ContentWarning on one line, or raise it when strict."""
    if strict:
        raise warning
    print(f'roby-log-bridge: warning: {warning}', file=out or sys.stderr)


def warner(strict):
    """Return ``warn(warning)`` for the ``--strict`` option given."""
    return lambda warning: warn(warning, strict)
