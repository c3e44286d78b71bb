# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Size-prefixed chunks (u32 LE size, Marshal payload) in data that grows.

A live source cannot wait for the end of a chunk whose size prefix is a lie:
a chunk larger than ``MAX_CHUNK`` or whose payload does not start with
Marshal's 4.8 version bytes is refused as soon as its first bytes are there,
so that garbage is reported at once instead of being waited on forever.
"""

import struct
from typing import Iterator, Union

from ..errors import DecodeError

# Roby writes one chunk per execution cycle: a few KiB, a few MiB for the
# first cycle of a large plan. 128 MiB is far above any real cycle and bounds
# what a live source ever buffers.
MAX_CHUNK = 128 << 20
MARSHAL_VERSION = b'\x04\x08'
_SIZE = struct.Struct('<I')


def check_frame(head: Union[bytes, bytearray], offset: int = 0) -> int:
    """
    Check the start of a chunk: its size prefix and up to two payload bytes.

    Returns the chunk's payload length; raises DecodeError located at
    ``offset`` (the size prefix) when the chunk cannot be a Marshal chunk.
    """
    length: int = _SIZE.unpack_from(head)[0]
    if length > MAX_CHUNK:
        raise DecodeError(f'chunk size prefix {length} exceeds the {MAX_CHUNK}-byte bound '
                          '(not a chunk boundary)', offset=offset)
    start = head[4:4 + min(length, 2)]
    if start != MARSHAL_VERSION[:len(start)]:
        raise DecodeError(f'chunk does not start with Marshal 4.8 (bytes {start.hex()})',
                          offset=offset)
    return length


def complete_chunks(data: bytearray) -> Iterator[tuple[int, bytes]]:
    """
    Yield ``(end, payload)`` for each complete chunk at the start of data.

    ``end`` is the offset just past the chunk: where to resume once more data
    arrived. A chunk still being written is left for the next call, once its
    start passed ``check_frame`` (else DecodeError, after the good chunks).
    """
    offset = 0
    while len(data) - offset >= 4:
        length = check_frame(data[offset:offset + 6], offset)
        end = offset + 4 + length
        if end > len(data):
            return
        with memoryview(data) as view:   # one copy: a slice of data would be another
            payload = bytes(view[offset + 4:end])
        yield end, payload
        offset = end
