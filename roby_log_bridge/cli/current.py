# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge current``: the log Roby is writing, for scripts."""

import argparse
import os
import sys

from ..errors import RobyLogError, StrPath
from ..live.follow import newest_log
from . import SUB_COMMANDS, Subparsers


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'current', help=SUB_COMMANDS['current'].help,
        description="Print the newest *-events.log of DIR's `current` log directory "
                    '(the symlink Roby keeps in its log base directory), or of DIR '
                    'itself, as the tail node finds it: '
                    '`roby-log-bridge tail $(roby-log-bridge current logs)`.')
    p.add_argument('dir', nargs='?', default='logs',
                   help='Roby log base directory or log directory (default: logs)')
    p.add_argument('-d', '--dir', dest='print_dir', action='store_true',
                   help='print the current log directory instead of the log file')
    p.set_defaults(run=run)


def current_dir(base: str) -> str:
    """Return the current log directory: ``BASE/current`` if it is one, else BASE."""
    if not os.path.isdir(base):
        raise RobyLogError('not a directory', base)
    current = os.path.join(base, 'current')
    if os.path.isdir(current):
        return os.path.realpath(current)
    if os.path.lexists(current):
        raise RobyLogError('`current` is not a directory (a dangling link?)', current)
    return os.path.realpath(base)


def run(args: argparse.Namespace) -> int:
    """Print one absolute path (symlinks resolved); exit 1 when there is no log."""
    base: str = args.dir
    print_dir: bool = args.print_dir
    directory = current_dir(base)
    if print_dir:
        return _print_path(directory)
    log = newest_log(directory)
    if log is None:
        raise RobyLogError('no *-events.log in this log directory', directory)
    return _print_path(log)


def _print_path(path: StrPath) -> int:
    """
    Print a path as its bytes and a newline, for ``$(roby-log-bridge current)``.

    A newline in it is refused (exit 1): the shell would read two lines, or
    drop the trailing one; an escape would name another file.
    """
    raw = os.fsencode(path)
    if b'\n' in raw:
        raise RobyLogError('the path holds a newline: a script cannot read it back from '
                           'the output; rename it', path)
    sys.stdout.buffer.write(raw + b'\n')
    return 0
