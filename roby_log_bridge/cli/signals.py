# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The signals that stop a command, less those its caller ignores."""

import signal

STOPPING = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def stop_signals() -> tuple[int, ...]:
    """
    Return SIGINT, SIGTERM and SIGHUP, less those ignored now.

    A signal its caller ignores stays ignored, as Python does for SIGINT:
    ``nohup`` ignores SIGHUP so that a long conversion outlives its terminal,
    and a shell's background ``&`` ignores SIGINT. Called before any handler
    of ours is set, so what is ignored is what the caller chose.
    """
    return tuple(s for s in STOPPING if signal.getsignal(s) is not signal.SIG_IGN)
