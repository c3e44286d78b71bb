# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Build test logs from real ones: longer logs and logs being written."""

import struct

from roby_log_bridge.logfile import LogReader


def repeat_log(src, dst, times):
    """Write a log whose cycles are those of src, ``times`` times over (real chunks)."""
    reader = LogReader(src)
    head = src.read_bytes()[:reader.data_pos]
    chunks = [payload for _, _, payload in reader.chunks()]
    with open(dst, 'wb') as out:
        out.write(head)
        for _ in range(times):
            for payload in chunks:
                out.write(struct.pack('<I', len(payload)))
                out.write(payload)
    return dst
