# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
How an MCAP bag is written: zstd chunks by default, or one of rosbag2's storage presets.

rosbag2's MCAP storage compresses chunks with zstd unless told otherwise
(``ros2 bag record --storage-preset-profile``: ``fastwrite``, ``zstd_fast``,
``zstd_small``); so do we. The SDK takes zstd levels 1-22 only, not zstd's
negative levels that rosbag2's ``zstd_fast`` asks for, so its fastest is 1,
which is also what rosbag2 writes without a preset. Both MCAP writers take
the same options; rosbags' writer cannot change its chunks (1 MiB, always
chunked) nor compress in a thread of its own, so for it a preset sets the
compression only. The default was measured on long.log (the README's
"Converting to a bag"): level 1 is the cheapest; 0, 1 or 2 threads did not
differ beyond the machine's noise.
"""

from dataclasses import dataclass
from typing import Optional

# zstd levels the SDK accepts (rosbag2 asks zstd's minimum for zstd_fast, its maximum
# for zstd_small)
FASTEST_LEVEL = 1
SMALLEST_LEVEL = 22


@dataclass(frozen=True)
class McapOptions:
    """The MCAP writer's options that rosbag2's presets set."""

    compressed: bool = True            # zstd chunks
    level: int = FASTEST_LEVEL         # zstd level
    threads: int = 1                   # the SDK's zstd worker threads
    chunked: bool = True
    chunk_size: int = 1 << 20          # uncompressed bytes per chunk (SDK)
    summary_crc: bool = True


DEFAULT = McapOptions()
UNCOMPRESSED = McapOptions(compressed=False)
# rosbag2_storage_mcap's presets, as the SDK can write them
PRESETS = {
    'fastwrite': McapOptions(compressed=False, chunked=False, summary_crc=False),
    'zstd_fast': McapOptions(level=FASTEST_LEVEL),
    'zstd_small': McapOptions(level=SMALLEST_LEVEL, chunk_size=4 << 20),
}


def mcap_options(compress: Optional[bool] = None, preset: Optional[str] = None) -> McapOptions:
    """
    Return the options of ``compress`` (None: the default, True: zstd, False: none) or a preset.

    Raise ValueError for an unknown preset, or one that contradicts ``compress``.
    """
    if preset is None:
        return UNCOMPRESSED if compress is False else DEFAULT
    if preset not in PRESETS:
        raise ValueError(f'unknown MCAP storage preset profile {preset!r} '
                         f'(expected one of {", ".join(PRESETS)})')
    options = PRESETS[preset]
    if compress is not None and compress != options.compressed:
        given = '--compress' if compress else '--no-compress'
        raise ValueError(f'{given} contradicts the storage preset profile {preset}')
    return options
