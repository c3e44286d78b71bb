# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The keyboard controls of ``ros2 bag play``, on the terminal the replay runs in.

Space pauses or resumes, the right arrow plays the next message (while
paused), the up and down arrows multiply or divide the rate by 1.1. The
terminal is put in cbreak mode (keys one by one, no echo; Ctrl-C still
interrupts) while the controls run, and restored by ``close``.
"""

import os
import select
import termios
import threading
import tty
from typing import Callable, Optional, TextIO

# key sequences -> action names (an arrow is ESC [ X, or ESC O X in keypad mode)
KEYS = {b' ': 'toggle_paused', b'\x1b[C': 'play_next', b'\x1bOC': 'play_next',
        b'\x1b[A': 'faster', b'\x1bOA': 'faster', b'\x1b[B': 'slower', b'\x1bOB': 'slower'}
HELP = ('keyboard controls: SPACE pause/resume, RIGHT ARROW play next (paused), '
        'UP ARROW rate x1.1, DOWN ARROW rate /1.1')


def on_a_terminal(stream: Optional[TextIO]) -> bool:
    """
    Tell whether ``stream`` is a terminal this process may read keys from.

    That is, a terminal whose foreground process group is ours: a process in
    the background (``replay LOG &``) would be stopped (SIGTTOU) when it
    changes the terminal's mode, and would steal the keys of the shell.
    """
    if stream is None or not stream.isatty():
        return False
    try:
        return os.tcgetpgrp(stream.fileno()) == os.getpgrp()
    except OSError:
        return False


def actions(data: bytes) -> list[str]:
    """Return the action names of the keys in ``data`` (other keys are ignored)."""
    found: list[str] = []
    i = 0
    while i < len(data):
        for length in (3, 1):
            action = KEYS.get(data[i:i + length])
            if action is not None:
                found.append(action)
                i += length
                break
        else:
            i += 1
    return found


class Keyboard:
    """Reads keys from a terminal in a thread and calls ``handle(action)`` for each."""

    def __init__(self, fd: int, handle: Callable[[str], None]) -> None:
        self.fd = fd
        self.handle = handle
        self._saved = termios.tcgetattr(fd)
        tty.setcbreak(fd)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._read, name='roby-keyboard', daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while not self._stop.is_set():
            ready, _, _ = select.select([self.fd], [], [], 0.1)
            if not ready:
                continue
            data = os.read(self.fd, 64)
            if not data:
                return   # end of input: nothing more to read
            for action in actions(data):
                self.handle(action)

    def close(self) -> None:
        """Stop reading and give the terminal back its settings."""
        self._stop.set()
        self._thread.join(timeout=1)
        termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
