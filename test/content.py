# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Real logs with unexpected content (test/oracle/mutate.rb), and the CLI run in-process."""

import json
import subprocess

from conftest import corpus_log, ORACLE
from mapped import run_main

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


def run(*args):
    """Run ``roby-log-bridge ARGS`` in this process: (exit status, stdout, stderr lines)."""
    code, out, err = run_main(args)
    return (code, out.decode('utf-8', 'backslashreplace'),
            err.decode('utf-8', 'backslashreplace').splitlines())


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
