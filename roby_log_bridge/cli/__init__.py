# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The ``roby-log-bridge`` command line: one sub-command per module.

Exit status: 0 on success, 1 on bad input or output (one line on stderr
naming the file and byte offset), 2 on usage errors, 130 on SIGINT/SIGTERM/SIGHUP
(a closed terminal must not leave a half-written output behind either).
The sub-commands are imported inside ``main`` while these signals are only
remembered: a signal that comes while they load ends with status 130 and no
traceback (an exception raised inside the ``exec`` of a dataclass being made
would make CPython exit by SIGINT even once caught).
"""

import os
import signal
import sys

from ..errors import OutputError, RobyLogError
from ..gc_pacing import streaming_gc
from .rosargs import split_ros_args

INTERRUPTED = 130


def build_parser():
    """Build the argument parser with every sub-command."""
    import argparse

    from . import (
        convert, current, decode, echo, index, info, repair, replay, stats, tail, timeline,
        timepoints,
    )
    parser = argparse.ArgumentParser(
        prog='roby-log-bridge',
        description='Read Roby event logs (DRoby format 5) and bridge them to ROS 2.')
    subparsers = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for module in (info, decode, echo, convert, index, repair, replay, tail, stats,
                   timepoints, current, timeline):
        module.add_parser(subparsers)
    return parser


def main(argv=None):
    """Run the command line; return the exit status."""
    signals = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    pending = []
    previous = {sig: signal.signal(sig, lambda signum, frame: pending.append(signum))
                for sig in signals}
    try:
        try:
            parser = build_parser()
            ours, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
            args = parser.parse_args(ours)
        finally:
            signal.signal(signal.SIGINT, signal.default_int_handler)
            signal.signal(signal.SIGTERM, _interrupt)
            signal.signal(signal.SIGHUP, _interrupt)
        if pending:
            raise KeyboardInterrupt
        if ros_args and not getattr(args, 'takes_ros_args', False):
            return usage_error('--ros-args: only replay and tail are ROS nodes')
        args.ros_args = ros_args
        problem = decoder_problem()
        if problem is not None:
            return usage_error(problem)
        return _run(args)
    except KeyboardInterrupt:
        print('roby-log-bridge: interrupted', file=sys.stderr)
        return INTERRUPTED
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _interrupt(signum, frame):
    """SIGTERM or SIGHUP while a command runs: stop as SIGINT does."""
    raise KeyboardInterrupt


def _run(args):
    """Run the sub-command; bad input or output is one line and status 1."""
    stdout = sys.stdout
    sys.stdout = _Checked(stdout)
    try:
        with streaming_gc():   # every sub-command streams a log: pace the collector
            status = args.run(args) or 0
        sys.stdout.flush()
        return status
    except RobyLogError as exc:
        print(f'roby-log-bridge: error: {exc}', file=sys.stderr)
        if isinstance(exc, StdoutError):
            _silence(stdout)
        return 1
    except BrokenPipeError:   # the reader went away (`| head`): what it wanted was written
        _silence(stdout)
        return 0
    finally:
        sys.stdout = stdout


def convert_main():
    """``ros2 run roby_log_bridge convert``: the convert sub-command as an executable."""
    return main(['convert', *sys.argv[1:]])


def usage_error(message):
    """Report a usage error found after parsing (one line on stderr); return 2."""
    print(f'roby-log-bridge: error: {message}', file=sys.stderr)
    return 2


def decoder_problem():
    """Return why ``ROBY_LOG_BRIDGE_DECODER`` cannot be honoured, or None."""
    from ..ruby_marshal import compiled, default_implementation
    try:
        chosen = default_implementation()
    except ValueError as exc:
        return str(exc)
    if chosen == 'c' and not compiled.AVAILABLE:
        return 'ROBY_LOG_BRIDGE_DECODER=c: the compiled decoder was not built'
    return None


class StdoutError(OutputError):
    """The standard output cannot be written (a full disk, /dev/full, ...)."""


class _Checked:
    """
    Standard output whose write errors are OutputErrors (one line, exit 1).

    ``stream`` is None when the command was started with its standard output
    closed (``>&-``): writing to it is then such an error too.
    """

    def __init__(self, stream):
        self._stream = stream

    def write(self, text):
        if self._stream is None:
            raise StdoutError('cannot write: it is closed', '<stdout>')
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StdoutError(f'cannot write: {exc.strerror}', '<stdout>') from None

    def flush(self):
        if self._stream is None:
            return   # nothing was written to it
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StdoutError(f'cannot write: {exc.strerror}', '<stdout>') from None

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _silence(stream):
    """Point a failed standard output at /dev/null: its last flush must not fail again."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return   # not a real file (a test capture): nothing will flush it at exit
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)
