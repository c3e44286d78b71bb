# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Wait for changes in a directory: inotify where available, else polling."""

import ctypes
import ctypes.util
import os
import select
import time
from typing import Optional

from ..errors import StrPath

_IN_MODIFY, _IN_ATTRIB, _IN_CLOSE_WRITE = 0x002, 0x004, 0x008
_IN_MOVED_TO, _IN_CREATE, _IN_DELETE = 0x080, 0x100, 0x200
_MASK = _IN_MODIFY | _IN_ATTRIB | _IN_CLOSE_WRITE | _IN_MOVED_TO | _IN_CREATE | _IN_DELETE


class DirectoryWatch:
    """``wait(timeout)`` returns when something in the directory changed, or at timeout."""

    def __init__(self, directory: StrPath, use_inotify: bool = True) -> None:
        self.fd: Optional[int] = None
        if use_inotify and hasattr(select, 'poll'):
            self.fd = self._inotify(os.fspath(directory))

    @staticmethod
    def _inotify(directory: str) -> Optional[int]:
        name = ctypes.util.find_library('c')
        try:
            libc = ctypes.CDLL(name, use_errno=True)
            fd: int = libc.inotify_init1(os.O_NONBLOCK | os.O_CLOEXEC)
        except (OSError, AttributeError):
            return None
        if fd < 0:
            return None
        if libc.inotify_add_watch(fd, directory.encode(), _MASK) < 0:
            os.close(fd)
            return None
        return fd

    @property
    def uses_inotify(self) -> bool:
        """Tell whether change notification is used (else polling)."""
        return self.fd is not None

    def wait(self, timeout: float) -> None:
        """Block until a change (inotify) or for timeout seconds (polling)."""
        if self.fd is None:
            time.sleep(timeout)
            return
        ready, _, _ = select.select([self.fd], [], [], timeout)
        if ready:
            try:
                while os.read(self.fd, 65536):
                    pass
            except BlockingIOError:
                pass

    def close(self) -> None:
        """Release the inotify descriptor."""
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None
