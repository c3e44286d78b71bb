# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The one error hierarchy of roby_log_bridge.

Every error names the file and the byte offset where it was detected, so a
CLI can print it as a single line and exit non-zero: what is not printable (a
newline in a file name, in what a log holds) is escaped.
"""

import os
from typing import Optional, TypeVar, Union

# a file's path, as the functions that open files take it
StrPath = Union[str, 'os.PathLike[str]']
# where an error was found: a file (its path), a stream's name ('<stdout>'), or unknown
Location = Optional[StrPath]
E = TypeVar('E', bound='RobyLogError')
C = TypeVar('C', bound='CorruptChunk')
M = TypeVar('M', bound='MessageWarning')


def one_line(text: str) -> str:
    """Return ``text`` with what is not printable escaped as ``ascii()`` escapes it."""
    return ''.join(c if c.isprintable() else ascii(c)[1:-1] for c in text)


class RobyLogError(Exception):
    """Base of every error raised for bad input or bad output."""

    def __init__(self, message: str, path: Location = None,
                 offset: Optional[int] = None) -> None:
        super().__init__(message)
        self.message = message
        self.path = path
        self.offset = offset

    def __str__(self) -> str:
        where = str(self.path) if self.path is not None else '<data>'
        if self.offset is not None:
            where += f' at byte {self.offset}'
        return one_line(f'{where}: {self.message}')

    def located(self: E, path: Location, base: int = 0) -> E:
        """Return this error relocated into a file: path set, offset shifted by base."""
        offset = None if self.offset is None else self.offset + base
        err = type(self)(self.message, path, offset)
        err.__cause__ = self.__cause__
        return err


class DecodeError(RobyLogError):
    """Ruby Marshal data is malformed, truncated or exceeds a safety bound."""


class NotARobyLog(RobyLogError):
    """The file does not start with Roby's ROBYLOG magic."""


class UnsupportedVersion(RobyLogError):
    """The log is a Roby log in a format version other than 5."""


class TruncatedLog(RobyLogError):
    """The log ends in the middle of its header or of a cycle chunk."""


class CorruptChunk(RobyLogError):
    """A complete cycle chunk could not be decoded."""

    def __init__(self, message: str, path: Location = None, offset: Optional[int] = None,
                 cycle: Optional[int] = None) -> None:
        super().__init__(message, path, offset)
        self.cycle = cycle

    @classmethod
    def undecodable(cls, exc: DecodeError, path: Location, pos: int,
                    cycle: int) -> 'CorruptChunk':
        """Return the error of cycle's chunk at pos whose payload raised exc (a DecodeError)."""
        return cls(f'cycle {cycle} cannot be decoded: {exc.message}',
                   path, pos + 4 + (exc.offset or 0), cycle)

    def located(self: C, path: Location, base: int = 0) -> C:
        """Keep the cycle number when relocating."""
        err = super().located(path, base)
        err.cycle = self.cycle
        return err


class IndexFileError(RobyLogError):
    """A .idx index file is missing, unreadable or does not match its log."""


class OutputError(RobyLogError):
    """An output location cannot be written."""


class ContentWarning(RobyLogError):
    """
    Valid Marshal with content of an unexpected shape: reported, not fatal.

    The data is still published, unresolved; ``--strict`` makes it an error.
    What the log holds is quoted in the message, escaped to keep it one line.
    """

    def __init__(self, message: str, path: Location = None,
                 offset: Optional[int] = None) -> None:
        super().__init__(one_line(message), path, offset)


class MessageWarning(ContentWarning):
    """A message the plan model or the mapping cannot apply, named as Roby names it."""

    def __init__(self, message: str, path: Location = None, offset: Optional[int] = None,
                 cycle: Optional[int] = None, index: Optional[int] = None,
                 name: Optional[str] = None) -> None:
        super().__init__(message, path, offset)
        self.cycle = cycle
        self.index = index
        self.name = name

    def __str__(self) -> str:
        where = RobyLogError(f'cycle {self.cycle}, message {self.index}', self.path,
                             self.offset)
        return one_line(f'{where}: {self.message}')

    def located(self: M, path: Location, base: int = 0) -> M:
        """Keep the cycle, message index and name when relocating."""
        err = super().located(path, base)
        err.cycle, err.index, err.name = self.cycle, self.index, self.name
        return err


class InterfaceError(RobyLogError):
    """
    Roby's remote interface (V2) failed us; located at ``HOST:PORT`` (and a stream offset).

    The subclasses say what a user can do about it.
    """


class InterfaceUnreachable(InterfaceError):
    """No connection could be made (refused, unknown host, timed out)."""


class InterfaceProtocolError(InterfaceError):
    """The peer does not speak Roby's V2 interface: bad frames or Marshal, V1, another server."""


class InterfaceClosed(InterfaceError):
    """The connection ended (Roby quit, or the peer closed it)."""


class InterfaceTimeout(InterfaceError):
    """Roby did not answer, or a job did not reach a state, in time."""


class BadCall(InterfaceError):
    """Roby raised on a call (``:bad_call``): its exception's class and message."""

    def __init__(self, message: str, path: Location = None, offset: Optional[int] = None,
                 class_name: str = '', roby_message: str = '') -> None:
        super().__init__(message, path, offset)
        self.class_name = class_name
        self.roby_message = roby_message

    def located(self, path: Location, base: int = 0) -> 'BadCall':
        """Keep Roby's exception when relocating."""
        err = BadCall(self.message, path, self.offset if self.offset is None
                      else self.offset + base, self.class_name, self.roby_message)
        err.__cause__ = self.__cause__
        return err


class JobFailed(InterfaceError):
    """
    A job ended in failure (failed, planning_failed) or otherwise than waited for.

    ``state`` is the job's final state as Roby names it; ``exception`` the
    interface exception that involved the job (``protocol.ExceptionReport``), if any.
    """

    def __init__(self, message: str, path: Location = None, offset: Optional[int] = None,
                 job_id: int = 0, state: str = '', exception: object = None) -> None:
        super().__init__(message, path, offset)
        self.job_id = job_id
        self.state = state
        self.exception = exception

    def located(self, path: Location, base: int = 0) -> 'JobFailed':
        """Keep the job, its state and exception when relocating."""
        err = JobFailed(self.message, path, self.offset if self.offset is None
                        else self.offset + base, self.job_id, self.state, self.exception)
        err.__cause__ = self.__cause__
        return err
