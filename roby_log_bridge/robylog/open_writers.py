# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Which processes hold a file open for writing: Linux's ``/proc/PID/fd``, where readable.

A log that a process still writes is not damaged, only unfinished: a tool
that cuts it (``repair``) would cut it under its writer, which then goes on
at its own offset and leaves a hole of zeros. What cannot be read (another
user's processes, no ``/proc``) is not seen: the caller also compares the
file before and after it read it.
"""

import os
from typing import List

from ..errors import StrPath

_ACCESS = 0o3   # O_ACCMODE: O_WRONLY is 1, O_RDWR 2


def open_writers(path: StrPath) -> List[int]:
    """Return the ids of the other processes that have ``path`` open for writing."""
    try:
        st = os.stat(path)
    except OSError:
        return []
    me, found = os.getpid(), []
    try:
        pids = [int(p) for p in os.listdir('/proc') if p.isdigit()]
    except OSError:
        return []
    for pid in pids:
        if pid != me and _writes(pid, st):
            found.append(pid)
    return found


def _writes(pid: int, st: os.stat_result) -> bool:
    base = f'/proc/{pid}'
    try:
        fds = os.listdir(f'{base}/fd')
    except OSError:   # gone, or not ours to look at
        return False
    for fd in fds:
        try:
            target = os.stat(f'{base}/fd/{fd}')
            if (target.st_dev, target.st_ino) != (st.st_dev, st.st_ino):
                continue
            with open(f'{base}/fdinfo/{fd}') as io:
                flags = next((line.split()[1] for line in io if line.startswith('flags:')),
                             '0')
        except (OSError, IndexError):
            continue
        if int(flags, 8) & _ACCESS:
            return True
    return False
