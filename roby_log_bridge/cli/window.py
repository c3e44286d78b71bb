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
from typing import Optional


def add_window(parser: argparse.ArgumentParser, what: str) -> None:
    """Add ``--start`` and ``--end`` to a sub-command: ``what`` they leave out."""
    parser.add_argument('--start', type=seconds, metavar='S',
                        help=f'{what} earlier than S seconds after the log start')
    parser.add_argument('--end', type=seconds, metavar='S',
                        help=f'{what} later than S seconds after the log start')


def seconds(text: str) -> float:
    """Parse a time offset: a finite number of seconds >= 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f'not a number of seconds: {text!r}') from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f'must be a finite number of seconds >= 0: {text!r}')
    return value


def window_problem(start: Optional[float], end: Optional[float]) -> Optional[str]:
    """Return why ``--start`` and ``--end`` make no window, or None."""
    if start is not None and end is not None and end < start:
        return f'--end {end:g} is before --start {start:g}'
    return None
