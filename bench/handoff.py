# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: whether the MCAP writing could go to the second core.

The Foxglove SDK's ``Channel.log`` holds the GIL, so a writer thread cannot
overlap it; a writer process could, if handing it the serialized messages
cost the converting process less than the SDK's own writing. This times,
in alternating rounds on the same messages (a bag that ``convert`` wrote,
read back with rosbags, reading not timed):

- the SDK writing them through the bag sink's writer and options (what a
  writer process would take off), and
- handing them to a child process that only reads them: 200 messages at a
  time framed (channel, stamp, size) and their bytes joined, written to a
  pipe (what the converting process would pay instead).

Usage: python bench/handoff.py [BAG] [--rounds N]
(without a bag, long.log is converted first into bench/out)
"""

import argparse
import os
import pathlib
import shutil
import struct
import subprocess
import sys
import time

from common import long_log, OUT
from convert import batches

_FRAME = struct.Struct('<IqI')   # channel id, log time, size
_DRAIN = ('import sys\nprint(flush=True)\nr = sys.stdin.buffer.raw\n'
          'while r.read(1 << 20):\n    pass\n')


def read_bag(bag, workdir):
    """Return the bag's messages in batches of (the SDK's log of its channel, stamp, data)."""
    from rosbags.rosbag2 import Reader
    from roby_log_bridge.bag.foxglove import FoxgloveWriter
    from roby_log_bridge.bag.sink import STORAGES
    out = pathlib.Path(workdir) / 'sdk.bag'
    shutil.rmtree(out, ignore_errors=True)
    writer = FoxgloveWriter(out, storage_plugin=STORAGES['mcap'])
    writer.open()
    with Reader(bag) as reader:
        return writer, list(batches(reader, writer, writer.logger, batch=200))


def sdk_seconds(writer, todo):
    """Time the SDK logging the messages, as the bag sink does (its options, its channels)."""
    start = time.perf_counter()
    for batch in todo:
        for log, stamp, data in batch:
            log(data, stamp)
    writer.close()
    return time.perf_counter() - start


def pipe_seconds(todo):
    """Time handing the messages to a child process through a pipe, framed."""
    child = subprocess.Popen([sys.executable, '-c', _DRAIN], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE)
    child.stdout.readline()   # started: its start-up is not timed
    pack = _FRAME.pack
    start = time.perf_counter()
    with child.stdin as pipe:
        for batch in todo:
            pipe.write(b''.join([pack(0, s, len(d)) for _, s, d in batch]))
            pipe.write(b''.join([d for _, _, d in batch]))
    child.wait()
    child.stdout.close()
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('bag', nargs='?')
    parser.add_argument('--rounds', type=int, default=3)
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    if args.bag:
        bag = pathlib.Path(args.bag)
    else:
        out = OUT / 'handoff_bag'
        shutil.rmtree(out, ignore_errors=True)
        subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'convert', str(long_log()),
                        '-o', str(out)], check=True, stdout=subprocess.DEVNULL)
        bag = out
    for _ in range(args.rounds):
        writer, todo = read_bag(bag, OUT)
        count = sum(map(len, todo))
        size = sum(len(d) for batch in todo for _, _, d in batch)
        sdk = sdk_seconds(writer, todo)
        shutil.rmtree(OUT / 'sdk.bag')
        pipe = pipe_seconds(todo)
        del writer, todo
        print(f'{count} messages, {size / 1e6:.0f} MB: SDK writing: {sdk:.2f} s; '
              f'handing over through a pipe: {pipe:.2f} s ({pipe / sdk:.2f}x the SDK)', flush=True)
    if not args.bag:
        shutil.rmtree(bag)


if __name__ == '__main__':
    os.chdir(pathlib.Path(__file__).resolve().parent)
    main()
