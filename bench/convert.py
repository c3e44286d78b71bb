# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: convert long.log to MCAP and sqlite3, against Ruby's decode-only time of the same file.

Prints the conversion times divided by Ruby's decode-only time (measured in
the same run): MCAP through the Foxglove SDK (the default), MCAP through
rosbags' writer (``ROBY_LOG_BRIDGE_MCAP_WRITER=rosbags``) and sqlite3; and
the peak memory of converting long.log and a synthetic log three times
longer made from its real cycles: the peak must not grow. Also the floors
that the writers set: the time rosbags' writer and the Foxglove SDK take to
write the same messages, already serialized (read back from the bag, reading
not timed; the SDK through the channels the bag sink logs to). With Roby
on ``ROBY_RUBYLIB``, also the conversion against Roby's own Reader +
PlanRebuilder pass over the log (``roby_rebuild.rb``: the work ``convert``
does, in Roby's terms). Each round times Ruby and each conversion back to
back; ratios are of the best time of each (this machine's speed drifts
between runs).

With ``--compression [CHOICE,...]``, instead: the time (wall and CPU) and
bag size of MCAP compression choices of ``convert`` (``CHOICES``: the
default, which is also ``zstd_fast``, with its zstd worker threads, 1, or 0
or 2; ``--no-compress``; ``fastwrite``; ``zstd_small``, which takes minutes),
alternated within each round.
Usage: python bench/convert.py [LOG or LOG.xz] [--times N] [--rounds N]
       python bench/convert.py [LOG or LOG.xz] --compression [CHOICE,...] [--rounds N]
"""

import argparse
import itertools
import json
import os
import pathlib
import resource
import shutil
import subprocess
import sys
import tempfile
import time

from common import BENCH, long_log, roby_rebuild_seconds, ruby_decode_seconds

sys.path.insert(0, str(BENCH.parent / 'test'))
from logtools import repeat_log  # noqa: E402


def peak_rss_mb():
    """Return this process's peak resident set size in MB (VmHWM)."""
    with open('/proc/self/status') as f:
        kib = next(int(line.split()[1]) for line in f if line.startswith('VmHWM:'))
    return kib / 1024


# convert's MCAP compression choices timed by --compression: the command line's
# options, and the default's zstd worker threads (None: the default's own), which
# is how the default was picked
CHOICES = {'default': ([], None), 'default-0-threads': ([], 0), 'default-2-threads': ([], 2),
           '--no-compress': (['--no-compress'], None),
           'fastwrite': (['--storage-preset-profile', 'fastwrite'], None),   # zstd_fast: default
           'zstd_small': (['--storage-preset-profile', 'zstd_small'], None)}


def bag_mib(path):
    """Return the size of a bag directory in MiB (as convert's summary gives it)."""
    return sum(f.stat().st_size for f in pathlib.Path(path).rglob('*') if f.is_file()) / 2**20


def child(log, out, storage='mcap', options='[[], null]'):
    """
    Convert in this process as the command line does; print seconds and peak RSS as JSON.

    It is the CLI's own ``main`` (``convert LOG -o OUT``, its collector
    policy and summary included), timed from the call to its return. The peak is the
    kernel's high-water mark of this program (VmHWM, which exec resets), not
    ru_maxrss, which Linux carries over from the parent across exec, nor a
    sampling of the RSS, which misses short peaks: the final cycle of
    long.log (9,336 messages) lasts a fraction of a second.
    """
    import contextlib
    import dataclasses
    import io
    from roby_log_bridge.bag import mcap_options
    from roby_log_bridge.cli import build_parser, main
    options, threads = json.loads(options)
    if threads is not None:
        mcap_options.DEFAULT = dataclasses.replace(mcap_options.DEFAULT, threads=threads)
    build_parser()   # its imports are not timed (nor are Ruby's)
    printed = io.StringIO()
    start = time.perf_counter()
    with contextlib.redirect_stdout(printed):
        status = main(['convert', str(log), '-o', str(out), '--storage', storage,
                       '--no-progress', *options])
    seconds = time.perf_counter() - start
    usage = resource.getrusage(resource.RUSAGE_SELF)   # every thread's, the SDK's zstd too
    if status != 0:
        sys.exit(f'convert exited with {status}')
    messages = next(int(line.split()[1]) for line in printed.getvalue().splitlines()
                    if line.startswith('Messages:'))
    print(json.dumps({'seconds': seconds, 'messages': messages, 'peak_rss_mb': peak_rss_mb(),
                      'cpu_seconds': usage.ru_utime + usage.ru_stime, 'bag_mib': bag_mib(out)}))


def batches(reader, writer, of=lambda connection: connection, batch=20000):
    """Yield a bag's messages as ``(of(writer's connection), stamp, data)``, a batch at a time."""
    conns = {c.id: of(writer.add_connection(c.topic, c.msgtype, msgdef=c.msgdef.data,
                                            rihs01=c.digest))
             for c in reader.connections}
    messages = reader.messages()
    while todo := [(conns[c.id], t, d) for c, t, d in itertools.islice(messages, batch)]:
        yield todo


def writer_floor(bag, out):
    """Print the seconds rosbags' Writer takes to write the messages of ``bag`` again."""
    from rosbags.rosbag2 import Reader, Writer
    from roby_log_bridge.bag.sink import STORAGES
    seconds = 0.0
    with Reader(bag) as reader, Writer(out, version=9,
                                       storage_plugin=STORAGES['mcap']) as writer:
        for todo in batches(reader, writer):
            write = writer.write
            start = time.perf_counter()
            for conn, stamp, data in todo:
                write(conn, stamp, data)
            seconds += time.perf_counter() - start
    print(json.dumps({'seconds': seconds}))


def sdk_floor(bag, out):
    """Print the seconds the Foxglove SDK takes to log the messages of ``bag`` again."""
    from rosbags.rosbag2 import Reader
    from roby_log_bridge.bag.foxglove import FoxgloveWriter
    from roby_log_bridge.bag.sink import STORAGES
    seconds = 0.0
    with Reader(bag) as reader, FoxgloveWriter(out, storage_plugin=STORAGES['mcap']) as writer:
        for todo in batches(reader, writer, writer.logger):
            start = time.perf_counter()
            for log, stamp, data in todo:
                log(data, stamp)
            seconds += time.perf_counter() - start
    print(json.dumps({'seconds': seconds}))


def measure(log, workdir, floor=False, storage='mcap', writer='foxglove', options=((), None)):
    """Convert ``log`` in a child process; with ``floor``, time both writers' floors too."""
    out = pathlib.Path(workdir) / f'{log.stem}.bag'
    shutil.rmtree(out, ignore_errors=True)
    result = json.loads(subprocess.run(
        [sys.executable, __file__, '--child', str(log), str(out), storage,
         json.dumps(options)],
        capture_output=True, text=True, check=True,
        env={**os.environ, 'ROBY_LOG_BRIDGE_MCAP_WRITER': writer}).stdout)
    if floor:
        again = pathlib.Path(workdir) / 'again.bag'
        for key, option in [('floor_seconds', '--writer-floor'),
                            ('sdk_floor_seconds', '--sdk-floor')]:
            shutil.rmtree(again, ignore_errors=True)
            result[key] = json.loads(subprocess.run(
                [sys.executable, __file__, option, str(out), str(again)],
                capture_output=True, text=True, check=True).stdout)['seconds']
        shutil.rmtree(again, ignore_errors=True)
    shutil.rmtree(out, ignore_errors=True)
    return result


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--times', type=int, default=3)
    parser.add_argument('--rounds', type=int, default=2)
    parser.add_argument('--compression', nargs='?', const=','.join(CHOICES),
                        metavar='CHOICE,...')
    parser.add_argument('--child', nargs=4, help=argparse.SUPPRESS)
    parser.add_argument('--writer-floor', nargs=2, help=argparse.SUPPRESS)
    parser.add_argument('--sdk-floor', nargs=2, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(*args.child)
    if args.writer_floor:
        return writer_floor(*args.writer_floor)
    if args.sdk_floor:
        return sdk_floor(*args.sdk_floor)
    log = long_log(args.log)
    if args.compression:
        return compression(log, args.rounds,
                           {name: CHOICES[name] for name in args.compression.split(',')})
    rubies, rebuilds, ones, via_rosbags, sqlites = [], [], [], [], []
    with tempfile.TemporaryDirectory(dir=log.parent) as workdir:
        for _ in range(args.rounds):
            rubies.append(ruby_decode_seconds(log)['seconds'])
            rebuilds.append(roby_rebuild_seconds(log))
            ones.append(measure(log, workdir))
            via_rosbags.append(measure(log, workdir, floor=True, writer='rosbags'))
            sqlites.append(measure(log, workdir, storage='sqlite3'))
        longer = repeat_log(log, pathlib.Path(workdir) / f'long-x{args.times}.log', args.times)
        many = measure(longer, workdir)
    ruby = min(rubies)
    print(f'log: {log}: {ones[0]["messages"]} ROS messages; best of {args.rounds} rounds')
    print(f'ruby decode only: {ruby:.2f} s (rounds: {", ".join(f"{r:.2f}" for r in rubies)})')
    for what, results in [('convert to MCAP (Foxglove SDK)', ones),
                          ('convert to MCAP (rosbags writer)', via_rosbags),
                          ('convert to sqlite3 (rosbags)', sqlites)]:
        best = min(r['seconds'] for r in results)
        rounds = ', '.join(f'{r["seconds"]:.2f}' for r in results)
        print(f'{what}: {best:.2f} s = {best / ruby:.2f}x Ruby decode-only (rounds: {rounds})')
    floor = min(r['floor_seconds'] for r in via_rosbags)
    print(f'rosbags Writer alone, same messages pre-serialized: {floor:.2f} s = '
          f'{floor / ruby:.2f}x Ruby decode-only')
    floor = min(r['sdk_floor_seconds'] for r in via_rosbags)
    print(f'Foxglove SDK alone, same messages pre-serialized: {floor:.2f} s = '
          f'{floor / ruby:.2f}x Ruby decode-only')
    if rebuilds[0] is not None:
        rebuild = min(rebuilds)
        best = min(r['seconds'] for r in ones)
        print(f"Roby's Reader + PlanRebuilder pass: {rebuild:.2f} s (rounds: "
              f"{', '.join(f'{r:.2f}' for r in rebuilds)}); convert to MCAP: "
              f'{best / rebuild:.2f}x of it')
    peak = min(ones, key=lambda r: r['seconds'])['peak_rss_mb']
    print(f'peak RSS: {peak:.0f} MB for long.log, {many["peak_rss_mb"]:.0f} MB '
          f'for a log {args.times}x longer ({many["seconds"]:.1f} s)')


def compression(log, rounds, choices):
    """Print the wall and CPU seconds and the bag size of each choice, alternated per round."""
    results = {name: [] for name in choices}
    with tempfile.TemporaryDirectory(dir=log.parent) as workdir:
        for _ in range(rounds):
            for name, options in choices.items():
                results[name].append(measure(log, workdir, options=options))
    first = next(iter(results.values()))[0]
    print(f'log: {log}: {first["messages"]} ROS messages; {rounds} rounds, '
          f'alternated; load average {os.getloadavg()[0]:.1f} at the end')
    for name, runs in results.items():
        walls = ', '.join(f'{r["seconds"]:.2f}' for r in runs)
        cpus = ', '.join(f'{r["cpu_seconds"]:.2f}' for r in runs)
        print(f'{name}: bag {runs[0]["bag_mib"]:.1f} MiB; wall best '
              f'{min(r["seconds"] for r in runs):.2f} s (rounds: {walls}); CPU best '
              f'{min(r["cpu_seconds"] for r in runs):.2f} s (rounds: {cpus})')


if __name__ == '__main__':
    main()
