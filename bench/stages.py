# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Benchmark: what each stage of ``convert`` costs, against Ruby's decode-only time.

Runs the pipeline of ``convert`` cut after each stage, in the CLI's
collector policy (``streaming_gc``), each in a process of its own, and times
Ruby's decode-only pass in the same round:

- read: ``LogReader.cycles()`` (compiled decode, expansion bound, Messages);
- map: + plan model and mapping (``Mapper.map_cycle``);
- cdr: + the CDR of every message (the bag sink's serializers);
- write: + writing them through the bag sink (the whole ``convert``).

A stage's cost is its time minus the one before. Rounds alternate; the
figures are the best of each.
Usage: python bench/stages.py [LOG or LOG.xz] [--rounds N]
"""

import argparse
import json
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

from common import long_log, ruby_decode_seconds

STAGES = ('read', 'map', 'cdr', 'write')


def child(log, stage, workdir):
    """Run the pipeline up to ``stage`` over the log; print seconds and counts as JSON."""
    from roby_log_bridge.bag import BagSink
    from roby_log_bridge.gc_pacing import streaming_gc
    from roby_log_bridge.logfile import LogReader
    from roby_log_bridge.mapping import Contract, Mapper
    from roby_log_bridge.mapping.messages import RosbagsBuilder
    contract = Contract()
    out = pathlib.Path(workdir) / 'stage.bag'
    with streaming_gc():
        start = time.perf_counter()
        reader = LogReader(log)
        mapper = Mapper(contract, source=reader.path)
        messages = nbytes = 0
        if stage == 'read':
            messages = sum(len(cycle.messages) for cycle in reader.cycles())
        elif stage == 'map':
            messages = sum(len(mapper.map_cycle(cycle)) for cycle in reader.cycles())
        elif stage == 'cdr':
            builder = RosbagsBuilder()
            serializers = {t.name: builder.serializer(t.type) for t in contract}
            for cycle in reader.cycles():
                for message in mapper.map_cycle(cycle):
                    nbytes += len(serializers[message.topic](message.msg))
                    messages += 1
        else:
            with BagSink(out, contract) as sink:
                for cycle in reader.cycles():
                    mapped = mapper.map_cycle(cycle)
                    sink.write(mapped)
                    messages += len(mapped)
        seconds = time.perf_counter() - start
    print(json.dumps({'seconds': seconds, 'messages': messages, 'bytes': nbytes}))


def measure(log, stage, workdir):
    """Run one stage in a child process; return its JSON."""
    shutil.rmtree(pathlib.Path(workdir) / 'stage.bag', ignore_errors=True)
    result = json.loads(subprocess.run(
        [sys.executable, __file__, '--child', str(log), stage, workdir],
        capture_output=True, text=True, check=True).stdout)
    shutil.rmtree(pathlib.Path(workdir) / 'stage.bag', ignore_errors=True)
    return result


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument('log', nargs='?')
    parser.add_argument('--rounds', type=int, default=2)
    parser.add_argument('--child', nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(*args.child)
    log = long_log(args.log)
    rubies = []
    times: dict[str, list[float]] = {stage: [] for stage in STAGES}
    with tempfile.TemporaryDirectory(dir=log.parent) as workdir:
        for _ in range(args.rounds):
            rubies.append(ruby_decode_seconds(log)['seconds'])
            for stage in STAGES:
                times[stage].append(measure(log, stage, workdir)['seconds'])
    ruby = min(rubies)
    print(f'log: {log}; best of {args.rounds} rounds')
    print(f'ruby decode only: {ruby:.2f} s (rounds: {", ".join(f"{r:.2f}" for r in rubies)})')
    before = 0.0
    for stage in STAGES:
        best = min(times[stage])
        rounds = ', '.join(f'{t:.2f}' for t in times[stage])
        print(f'up to {stage}: {best:.2f} s = {best / ruby:.2f}x Ruby decode-only; '
              f'the stage: {best - before:.2f} s = {(best - before) / ruby:.2f}x '
              f'(rounds: {rounds})')
        before = best


if __name__ == '__main__':
    main()
