# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: whether the MCAP writing could go to the second core.

The Foxglove SDK's ``Channel.log`` holds the GIL, so a writer thread cannot
overlap it; a writer process could, if handing it the serialized messages
cost the converting process less than the SDK's own writing. This times,
in alternating rounds on the same messages (a bag that ``convert`` wrote,
read back with ``mcap``, reading not timed):

- the SDK writing them (what a writer process would take off), and
- handing them to a child process that only reads them: each cycle's
  messages framed (channel, stamp, size) and their bytes joined, written to
  a pipe (what the converting process would pay instead).

Usage: python bench/handoff.py [BAG.mcap] [--rounds N]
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

_FRAME = struct.Struct('<IqI')   # channel id, log time, size
_DRAIN = ('import sys\nprint(flush=True)\nr = sys.stdin.buffer.raw\n'
          'while r.read(1 << 20):\n    pass\n')


def read_bag(path):
    """Return the bag's messages as (channel id, log time, data), and its topics by channel."""
    from mcap.reader import make_reader
    messages, topics = [], {}
    with open(path, 'rb') as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            topics[channel.id] = channel.topic
            messages.append((channel.id, message.log_time, message.data))
    return messages, topics


def by_cycle(messages):
    """Return the messages in batches of one stamp's worth, as convert hands them over."""
    batches, batch, stamp = [], [], None
    for message in messages:
        if batch and message[1] != stamp and len(batch) >= 100:
            batches.append(batch)
            batch = []
        batch.append(message)
        stamp = message[1]
    return batches + [batch] if batch else batches


def sdk_seconds(batches, topics, workdir):
    """Time the SDK writing the batches into an MCAP file (as bag.foxglove does)."""
    import foxglove
    from foxglove.mcap import MCAPWriteOptions
    path = pathlib.Path(workdir) / 'sdk.mcap'
    path.unlink(missing_ok=True)
    context = foxglove.Context()
    with open(path, 'xb', buffering=0) as output:
        writer = foxglove.open_mcap(output, context=context, writer_options=MCAPWriteOptions(
            compression=None, profile='ros2'))
        schema = foxglove.Schema(name='std_msgs/msg/String', encoding='ros2msg', data=b'')
        channels = {i: context._create_channel(topic, message_encoding='cdr', schema=schema,
                                               metadata={}) for i, topic in topics.items()}
        start = time.perf_counter()
        for batch in batches:
            for channel, stamp, data in batch:
                channels[channel].log(data, log_time=stamp)
        writer.close()
        seconds = time.perf_counter() - start
    path.unlink()
    return seconds


def pipe_seconds(batches):
    """Time handing the batches to a child process through a pipe, framed."""
    child = subprocess.Popen([sys.executable, '-c', _DRAIN], stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE)
    child.stdout.readline()   # started: its start-up is not timed
    pack = _FRAME.pack
    start = time.perf_counter()
    with child.stdin as pipe:
        for batch in batches:
            pipe.write(b''.join([pack(c, s, len(d)) for c, s, d in batch]))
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
        bag = out / f'{out.name}.mcap'
    messages, topics = read_bag(bag)
    batches = by_cycle(messages)
    size = sum(len(d) for _, _, d in messages)
    print(f'{bag}: {len(messages)} messages, {size / 1e6:.0f} MB, {len(batches)} batches')
    for _ in range(args.rounds):
        sdk = sdk_seconds(batches, topics, OUT)
        pipe = pipe_seconds(batches)
        print(f'SDK writing: {sdk:.2f} s; handing over through a pipe: {pipe:.2f} s '
              f'({pipe / sdk:.2f}x the SDK)', flush=True)
    if not args.bag:
        shutil.rmtree(bag.parent)


if __name__ == '__main__':
    os.chdir(pathlib.Path(__file__).resolve().parent)
    main()
