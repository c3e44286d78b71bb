# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The ``roby-log-bridge`` command line: one sub-command per module.

Exit status: 0 on success, 1 on bad input or output (one line on stderr
naming the file and byte offset), 2 on usage errors, 130 on SIGINT/SIGTERM/SIGHUP
(a closed terminal must not leave a half-written output behind either); a
signal the caller ignores (``nohup``: SIGHUP) stays ignored.
The sub-commands are imported inside ``main`` while these signals are only
remembered: a signal that comes while they load ends with status 130 and no
traceback (an exception raised inside the ``exec`` of a dataclass being made
would make CPython exit by SIGINT even once caught).
"""

import os
import signal
import sys
from types import FrameType
from typing import (
    Any, AnyStr, Callable, cast, Generic, IO, NamedTuple, NoReturn, Optional, Sequence,
    TextIO, TYPE_CHECKING, TypeAlias,
)

from ..errors import OutputError, RobyLogError
from ..gc_pacing import streaming_gc
from .rosargs import split_ros_args
from .signals import stop_signals

if TYPE_CHECKING:   # argparse is loaded with the sub-commands, signals held (see above)
    import argparse

INTERRUPTED = 130

# what a sub-command's module registers (``add_parser(subparsers)``) and runs
Subparsers: TypeAlias = 'argparse._SubParsersAction[argparse.ArgumentParser]'
Run: TypeAlias = 'Callable[[argparse.Namespace], int]'


class Command(NamedTuple):
    """A sub-command: the module that defines it, and its line of the top-level help."""

    module: str
    help: str


# every sub-command, in the order of the top-level help
SUB_COMMANDS = {
    'info': Command('info', 'summarize a log'),
    'decode': Command('decode', 'print every message as JSON Lines'),
    'echo': Command('echo', 'print the ROS messages the bridge would publish'),
    'convert': Command('convert', 'write a ROS 2 bag with the topics the bridge publishes'),
    'rebuild-index': Command('index', "write the log's .idx index file"),
    'repair': Command('repair', 'truncate a partly written log after its last complete cycle'),
    'replay': Command('replay', 'publish a log on ROS topics (the replay node)'),
    'tail': Command('tail', 'publish a log while Roby writes it (the tail node)'),
    'stats': Command('stats', 'timing statistics, as `roby-log stats`'),
    'timepoints': Command('timepoints', 'timepoint analysis, as `roby-log timepoints`'),
    'current': Command('current', 'print the path of the current log of a Roby log directory'),
    'timeline': Command('timeline', 'write the plan over time as an HTML page or an SVG picture'),
    'interface': Command('interface',
                         "drive Roby through its remote interface V2 (as roby shell)"),
}


def build_parser(only: Optional[str] = None) -> 'argparse.ArgumentParser':
    """
    Build the argument parser with every sub-command, or with ``only`` one defined.

    With ``only``, that sub-command's module alone is loaded, and so only what
    it runs on (the bag writers, Roby's interface client...): the others are
    listed by name and help line. A process runs one command.
    """
    import argparse
    import importlib

    parser = argparse.ArgumentParser(
        prog='roby-log-bridge',
        description='Read Roby event logs (DRoby format 5) and bridge them to ROS 2.')
    subparsers = parser.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for name, command in SUB_COMMANDS.items():
        if only is None or name == only:
            importlib.import_module(f'.{command.module}', __package__).add_parser(subparsers)
        else:
            subparsers.add_parser(name, help=command.help)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the command line; return the exit status."""
    signals = stop_signals()
    pending: list[int] = []
    previous = {sig: signal.signal(sig, lambda signum, frame: pending.append(signum))
                for sig in signals}
    try:
        try:
            ours, ros_args = split_ros_args(sys.argv[1:] if argv is None else argv)
            given = next((a for a in ours if not a.startswith('-')), None)
            parser = build_parser(given if given in SUB_COMMANDS else None)
            args = parser.parse_args(ours)
        finally:
            for sig in signals:
                signal.signal(sig, signal.default_int_handler if sig == signal.SIGINT
                              else _interrupt)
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


def _interrupt(signum: int, frame: Optional[FrameType]) -> NoReturn:
    """SIGTERM or SIGHUP while a command runs: stop as SIGINT does."""
    raise KeyboardInterrupt


def _run(args: 'argparse.Namespace') -> int:
    """Run the sub-command; bad input or output is one line and status 1."""
    run: Run = args.run
    stdout: Optional[TextIO] = sys.stdout   # None: started with it closed
    sys.stdout = cast(TextIO, _CheckedText(stdout))   # the rest of TextIO: delegated
    try:
        with streaming_gc():   # every sub-command streams a log: pace the collector
            status = run(args)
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


def convert_main() -> int:
    """``ros2 run roby_log_bridge convert``: the convert sub-command as an executable."""
    return main(['convert', *sys.argv[1:]])


def usage_error(message: str) -> int:
    """Report a usage error found after parsing (one line on stderr); return 2."""
    print(f'roby-log-bridge: error: {message}', file=sys.stderr)
    return 2


def decoder_problem() -> Optional[str]:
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


class _Checked(Generic[AnyStr]):
    """
    Standard output whose write errors are OutputErrors (one line, exit 1).

    ``stream`` is None when the command was started with its standard output
    closed (``>&-``): writing to it is then such an error too.
    """

    def __init__(self, stream: Optional[IO[AnyStr]]) -> None:
        self._stream: Optional[IO[AnyStr]] = stream

    def write(self, data: AnyStr) -> int:
        if self._stream is None:
            raise StdoutError('cannot write: it is closed', '<stdout>')
        try:
            return self._stream.write(data)
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StdoutError(f'cannot write: {exc.strerror}', '<stdout>') from None

    def flush(self) -> None:
        if self._stream is None:
            return   # nothing was written to it
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as exc:
            raise StdoutError(f'cannot write: {exc.strerror}', '<stdout>') from None

    def __getattr__(self, name: str) -> Any:
        return getattr(self._stream, name)


class _CheckedText(_Checked[str]):
    """The checked standard output (text); its ``buffer`` (for bytes) is checked the same way."""

    _stream: Optional[TextIO]

    def __init__(self, stream: Optional[TextIO]) -> None:
        super().__init__(stream)

    @property
    def buffer(self) -> _Checked[bytes]:
        """Return the binary stream under this one, checked alike (the text written first)."""
        if self._stream is None:
            return _Checked(None)
        self.flush()
        return _Checked(self._stream.buffer)


def _silence(stream: Optional[TextIO]) -> None:
    """Point a failed standard output at /dev/null: its last flush must not fail again."""
    if stream is None:
        return   # started with it closed: nothing will flush it at exit
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return   # not a real file (a test capture): nothing will flush it at exit
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)
