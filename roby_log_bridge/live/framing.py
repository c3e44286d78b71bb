# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Split size-prefixed chunks (u32 LE size, payload) out of data that may end mid-chunk."""

import struct

_SIZE = struct.Struct('<I')


def complete_chunks(data):
    """
    Yield ``(end, payload)`` for each complete chunk at the start of data.

    ``end`` is the offset just past the chunk: where to resume once more data
    arrived. A chunk still being written is left for the next call.
    """
    offset = 0
    while len(data) - offset >= 4:
        (length,) = _SIZE.unpack_from(data, offset)
        end = offset + 4 + length
        if end > len(data):
            return
        yield end, bytes(data[offset + 4:end])
        offset = end
