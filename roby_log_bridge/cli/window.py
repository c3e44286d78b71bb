# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The time window of the commands that take one (``--start S --end S``): one rule.

An offset is seconds after the log's first message: a finite number >= 0
(past the log's end, a window selects nothing, as ``ros2 bag convert``'s
does). NaN or an infinity would only reach the writers (a tick step that
never grows past NaN) as a hang or a traceback.
"""

import argparse
import math


def add_window(parser, what):
    """Add ``--start`` and ``--end`` to a sub-command: ``what`` they leave out."""
    parser.add_argument('--start', type=seconds, metavar='S',
                        help=f'{what} earlier than S seconds after the log start')
    parser.add_argument('--end', type=seconds, metavar='S',
                        help=f'{what} later than S seconds after the log start')


def seconds(text):
    """Parse a time offset: a finite number of seconds >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number of seconds: {text!r}') from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f'must be a finite number of seconds >= 0: {text!r}')
    return value


def window_problem(args):
    """Return why ``args.start`` and ``args.end`` make no window, or None."""
    if args.start is not None and args.end is not None and args.end < args.start:
        return f'--end {args.end:g} is before --start {args.start:g}'
    return None
