# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Where a command may write: the one output-path rule of every writing command.

No command destroys a user's file. An existing output may be replaced only by
an output of the same kind (a bag by a bag, an index by an index), only when
the caller allows it, and never when it is an input, a directory holding an
input, or anything that is not an earlier output of that kind. The rule is
checked before any work, so a refusal costs nothing.

An output is written in a staging directory beside its target and appears
under its name only by ``commit()``, once the writer has closed it cleanly;
``discard()`` (on any failure or interruption) leaves nothing behind.
"""

import contextlib
import os
import pathlib
import re
import shutil
import stat
import tempfile
from dataclasses import dataclass
from types import TracebackType
from typing import Callable, Iterable, Literal, Optional, Union

from .errors import OutputError, StrPath


@dataclass(frozen=True)
class OutputKind:
    """
    What a command writes: its name, and how to recognise an earlier one.

    ``not_ours(path)`` returns None when the existing ``path`` is an earlier
    output of this kind (safe to replace), else why it is not.
    """

    name: str
    not_ours: Callable[[pathlib.Path], Optional[str]]


@dataclass(frozen=True)
class Target:
    """An output path that passed the rule: where to write, what to replace."""

    given: pathlib.Path     # as the user wrote it (for messages)
    path: pathlib.Path      # symbolic links resolved: where the output goes
    kind: OutputKind
    replaces: bool          # an earlier output of the kind is there

    def stage(self) -> 'Staging':
        """Return a Staging beside the target; OutputError if none can be created."""
        return Staging(self)


def plan_output(path: StrPath, inputs: Iterable[StrPath], kind: OutputKind,
                overwrite: bool) -> Target:
    """
    Check an output path against the rule; return its Target or raise OutputError.

    ``inputs`` are the files the command reads (compared with symbolic links
    resolved); ``overwrite`` allows replacing an earlier output of ``kind``.
    """
    given = pathlib.Path(os.fspath(path))
    if not os.fspath(path):
        raise OutputError('empty output path', "''")
    if os.path.islink(given) and not os.path.exists(given):
        raise OutputError('output is a dangling symbolic link (to '
                          f'{os.readlink(given)}); remove it or give another path', given)
    real = pathlib.Path(os.path.realpath(given))
    for source in inputs:
        source_real = pathlib.Path(os.path.realpath(source))
        if source_real == real or _same_file(source, real):
            raise OutputError(f'it is the input log {source}: refusing to replace it',
                              given)
        if real in source_real.parents:
            raise OutputError(f'it is a directory that holds the input {source}: '
                              'refusing to replace it', given)
    replaces = os.path.lexists(real)
    if replaces:
        if not overwrite:
            raise OutputError(f'output exists (use --overwrite to replace an earlier '
                              f'{kind.name})', given)
        why = _why_not_ours(kind, real)
        if why is not None:
            raise OutputError(f'not an earlier {kind.name} ({why}): refusing to replace it',
                              given)
    if not real.parent.is_dir():
        raise OutputError(f'cannot write the {kind.name} here: the directory does not exist '
                          'or is not a directory', given.parent)
    return Target(given, real, kind, replaces)


def _why_not_ours(kind: OutputKind, path: pathlib.Path) -> Optional[str]:
    try:
        return kind.not_ours(path)
    except OSError as exc:
        return f'cannot be read: {exc.strerror}'


def _same_file(a: StrPath, b: StrPath) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


class Staging:
    """
    A private directory beside a target, where its output is written.

    As a context manager it gives the path to write: the output is moved into
    place when the block ends normally, and dropped on any exception (an
    OSError becomes one OutputError).
    """

    def __init__(self, target: Target) -> None:
        self.target = target
        remove_stale_staging(target.path)
        try:
            self.directory = pathlib.Path(tempfile.mkdtemp(
                prefix=f'.{target.path.name}.{os.getpid()}.', suffix='.partial',
                dir=target.path.parent))
        except OSError as exc:
            raise OutputError(f'cannot write here: {exc.strerror}',
                              target.given.parent) from None
        self.path = self.directory / target.path.name   # what the writer creates

    def commit(self) -> None:
        """
        Move the written output to its name, replacing an earlier output.

        The rule is checked once more: the target may have changed while the
        output was written. The earlier output is moved into the staging
        directory first, so a crash never leaves the name without an output.
        """
        target = self.target
        replaced: Optional[pathlib.Path] = None
        try:
            if os.path.lexists(target.path):
                why = _why_not_ours(target.kind, target.path) if target.replaces \
                    else 'it appeared while writing'
                if why is not None:
                    raise OutputError(f'not an earlier {target.kind.name} ({why}): '
                                      'refusing to replace it', target.given)
                if self.path.is_dir() or target.path.is_dir():
                    replaced = self.directory / f'{target.path.name}.replaced'
                    os.rename(target.path, replaced)
            os.replace(self.path, target.path)
        except BaseException as exc:
            if replaced is not None and not os.path.lexists(target.path):
                with contextlib.suppress(OSError):
                    os.rename(replaced, target.path)   # put the earlier output back
            self.discard()
            if isinstance(exc, OSError):
                raise OutputError(f'cannot move the output into place: {exc.strerror}',
                                  target.given) from None
            raise
        self.discard()

    def discard(self) -> None:
        """Remove the staging directory and all it holds."""
        shutil.rmtree(self.directory, ignore_errors=True)

    def __enter__(self) -> pathlib.Path:
        return self.path

    def __exit__(self, kind: Optional[type[BaseException]], exc: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> Literal[False]:
        if kind is None:
            self.commit()
            return False
        self.discard()
        if isinstance(exc, OSError):
            raise OutputError(f'cannot write the {self.target.kind.name}: {exc.strerror}',
                              self.target.given) from None
        return False


def remove_stale_staging(path: pathlib.Path) -> None:
    """
    Remove what a killed writer left beside ``path``: its staging directories.

    A staging directory is named after its target and the id of the process
    that made it (``.NAME.PID.XXXXXXXX.partial``, mkdtemp's random part); it
    is stale once that process is gone (SIGKILL, a crash: nothing else runs
    ``discard``). Only directories of that form, of this target, whose owner
    no longer runs are removed (a reused id keeps one: harmless).
    """
    pattern = re.compile(re.escape(f'.{path.name}.') + r'(\d+)\.[a-z0-9_]{8}\.partial')
    try:
        names = os.listdir(path.parent)
    except OSError:
        return
    for name in names:
        match = pattern.fullmatch(name)
        if match is None or _running(int(match.group(1))):
            continue
        stale = path.parent / name
        with contextlib.suppress(OSError):   # gone already: another run cleaned it
            if stat.S_ISDIR(os.lstat(stale).st_mode):
                shutil.rmtree(stale, ignore_errors=True)


def _running(pid: int) -> bool:
    """Return whether a process of that id exists (ours to signal or not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True   # another user's: running; an absurd id: not ours to judge
    return True


def beginning_as(name: str, pattern: bytes, size: int = 4096) -> OutputKind:
    """
    Return the kind of an output file whose first ``size`` bytes match ``pattern``.

    For outputs of a common format (an HTML page, an SVG picture) whose
    first bytes alone would also be a user's file: ``pattern`` holds what
    only our writer puts there (its title). An empty file is one too.
    """
    regex = re.compile(pattern)

    def not_ours(path: pathlib.Path) -> Optional[str]:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return 'not a regular file'
        with open(path, 'rb') as io:
            head = io.read(size)
        if head and not regex.match(head):
            return 'it does not begin as ours'
        return None
    return OutputKind(name, not_ours)


def write_file(path: StrPath, data: Union[str, bytes], kind: OutputKind, overwrite: bool,
               inputs: Iterable[StrPath] = ()) -> None:
    """Write ``data`` (str or bytes) to ``path`` whole or not at all, by the rule."""
    binary = isinstance(data, bytes)
    target = plan_output(path, inputs, kind, overwrite)
    with target.stage() as staged, open(staged, 'wb' if binary else 'w',
                                        encoding=None if binary else 'utf-8') as io:
        io.write(data)
