# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Real logs with unexpected content (test/oracle/mutate.rb), and the CLI run in-process."""

import contextlib
import io
import json
import subprocess

from conftest import corpus_log, ORACLE
from roby_log_bridge.cli import main

MUTATE = ORACLE / 'mutate.rb'
PREFIX = 'roby-log-bridge: '


def mutate(ruby, scenario, out, *mutation):
    """Write ``out``: the log of a corpus scenario with one mutation, re-dumped by Ruby."""
    subprocess.run([ruby, str(MUTATE), str(corpus_log(scenario)), str(out),
                    *map(str, mutation)], check=True, capture_output=True, timeout=120)
    return out


def mutate_random(ruby, scenario, outdir, count, seed, *family):
    """
    Write ``count`` seeded mutations of a scenario's log; return [(path, mutation)].

    ``family``: ``'surfaces'`` draws from the mutations of the roby-log surfaces too.
    """
    done = subprocess.run([ruby, str(MUTATE), str(corpus_log(scenario)), str(outdir),
                           '--random', str(count), str(seed), *family],
                          check=True, capture_output=True, text=True, timeout=600)
    return [(outdir / line.split(' ', 1)[0], line.split(' ', 1)[1])
            for line in done.stdout.splitlines()]


@contextlib.contextmanager
def _captured():
    # stdout as a real one is, with its binary buffer under it (timepoints --raw writes bytes)
    out, err = io.TextIOWrapper(io.BytesIO(), encoding='utf-8'), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        yield out, err


def run(*args):
    """Run ``roby-log-bridge ARGS`` in this process: (exit status, stdout, stderr lines)."""
    with _captured() as (out, err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:   # argparse
            code = exc.code
        out.flush()
        text = out.buffer.getvalue().decode('utf-8', 'backslashreplace')
    return code, text, err.getvalue().splitlines()


def split_stderr(lines):
    """Return (warning lines, error lines) of a command's stderr; fail on anything else."""
    warnings = [line for line in lines if line.startswith(PREFIX + 'warning: ')]
    errors = [line for line in lines if line.startswith(PREFIX + 'error: ')]
    assert len(warnings) + len(errors) == len(lines), lines
    assert len(errors) <= 1, errors
    return warnings, errors


def echo_lines(stdout):
    """Return the JSON objects ``echo`` printed."""
    return [json.loads(line) for line in stdout.splitlines()]
