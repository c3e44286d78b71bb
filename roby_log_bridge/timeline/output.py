# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Write an output file whole or not at all, never over the input or unasked."""

import os
import secrets

from ..errors import OutputError


def check_output(path, overwrite=False, inputs=()):
    """Raise OutputError unless ``path`` may be written (before any work is done)."""
    if any(os.path.exists(i) and os.path.exists(path) and os.path.samefile(i, path)
           for i in inputs):
        raise OutputError('output is the input log: refusing to replace it', path)
    if os.path.lexists(path) and not overwrite:
        raise OutputError('output exists (use --overwrite to replace it)', path)
    if os.path.isdir(path):
        raise OutputError('output is a directory', path)
    parent = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(parent):
        raise OutputError('output directory does not exist', parent)


def write_atomically(path, text, overwrite=False, inputs=()):
    """
    Write text to path through a temporary file beside it, renamed when complete.

    Without ``overwrite`` the rename is a hard link, which fails if the path
    appeared meanwhile: an existing file is never replaced.
    """
    check_output(path, overwrite, inputs)
    parent = os.path.dirname(os.path.abspath(path))
    tmp = os.path.join(parent, f'.{os.path.basename(path)}.{secrets.token_hex(6)}.partial')
    try:   # mode 0666 less the umask, as for any new file
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    except OSError as exc:
        raise OutputError(f'cannot write here: {exc.strerror}', parent) from None
    try:
        with os.fdopen(fd, 'w', encoding='utf-8') as io:
            io.write(text)
        if overwrite:
            os.replace(tmp, path)
        else:
            os.link(tmp, path)
    except OSError as exc:
        raise OutputError(f'cannot write: {exc.strerror}', path) from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
