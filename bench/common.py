# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Shared by the benchmarks: the long corpus log and Ruby's decode reference."""

import json
import lzma
import os
import pathlib
import shutil
import subprocess

BENCH = pathlib.Path(__file__).resolve().parent
OUT = BENCH / 'out'
SHARED_LONG = BENCH.parent.parent / 'shared' / 'roby-logs' / 'long' / 'long.log.xz'


def long_log(path=None):
    """Return the decompressed long.log (decompressed into bench/out once)."""
    source = pathlib.Path(path or os.environ.get('ROBY_LONG_LOG_XZ', SHARED_LONG))
    if source.suffix != '.xz':
        return source
    OUT.mkdir(exist_ok=True)
    target = OUT / source.stem
    if not target.exists():
        with lzma.open(source) as src, open(target, 'wb') as dst:
            shutil.copyfileobj(src, dst)
    return target


def ruby_decode_seconds(log):
    """Time Ruby's Marshal.load of every chunk of the log (decode only)."""
    out = subprocess.run(['ruby', str(BENCH / 'ruby_decode.rb'), str(log)],
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def roby_rebuild_seconds(log):
    """
    Time Roby's own Reader + PlanRebuilder pass over the log, or None without Roby.

    Roby and its dependencies are found on ``ROBY_RUBYLIB`` (a RUBYLIB path,
    see README.md); the pass must rebuild the plan Roby logged (its task count
    after every cycle).
    """
    rubylib = os.environ.get('ROBY_RUBYLIB')
    if not rubylib:
        return None
    out = subprocess.run(['ruby', str(BENCH / 'roby_rebuild.rb'), str(log)],
                         capture_output=True, text=True, check=True,
                         env={**os.environ, 'RUBYLIB': rubylib})
    result = json.loads(out.stdout.splitlines()[-1])
    if result['plan_task_count_mismatches']:
        raise RuntimeError(f'Roby\'s rebuild of {log} is not the plan it logged: {result}')
    return result['seconds']
