# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Build test logs from real ones: longer logs and logs being written."""

import pathlib
import struct
import sys
import time

from roby_log_bridge.logfile import LogReader


def repeat_log(src, dst, times):
    """Write a log whose cycles are those of src, ``times`` times over (real chunks)."""
    reader = LogReader(src)
    with open(src, 'rb') as f:
        head = f.read(reader.data_pos)
    chunks = [payload for _, _, payload in reader.chunks()]
    with open(dst, 'wb') as out:
        out.write(head)
        for _ in range(times):
            for payload in chunks:
                out.write(struct.pack('<I', len(payload)))
                out.write(payload)
    return dst


def write_live(src, dst, pace=0.02, split_every=3, append=False, on_cycle=None):
    """
    Append the cycles of src to dst the way Roby does, at ``pace`` s per cycle.

    Every ``split_every``-th chunk is written in two halves with a pause in
    between, so a reader sees it half written. ``on_cycle(index)`` is called
    when a cycle is completely written.
    """
    reader = LogReader(src)
    with open(src, 'rb') as f:
        head = f.read(reader.data_pos)
    with open(dst, 'ab' if append else 'wb') as out:
        out.write(head[:5])
        out.flush()
        time.sleep(pace)
        out.write(head[5:])
        out.flush()
        for index, _, payload in reader.chunks():
            data = struct.pack('<I', len(payload)) + payload
            if split_every and index % split_every == 1:
                out.write(data[:len(data) // 2])
                out.flush()
                time.sleep(pace / 2)
                out.write(data[len(data) // 2:])
            else:
                out.write(data)
            out.flush()
            if on_cycle is not None:
                on_cycle(index)
            time.sleep(pace)


if __name__ == '__main__':
    # python test/logtools.py SRC DST PACE: a Roby-like writer process
    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))
    write_live(pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2]), float(sys.argv[3]))
