# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Helpers: the mapped messages of a log, the command line, and grouping by topic."""

import contextlib
import io
import json
import locale
import os
import subprocess
import sys
import time

from roby_log_bridge.cli import main
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper

# messages shown on a dedicated topic; every other name goes to /roby/log
ON_TOPICS = {'generator_fired', 'exception_notification', 'generator_emit_failed',
             'task_failed_to_start', 'cycle_end', 'task_status_change',
             'task_arguments_updated'}


def mapped(log):
    """Return every OutMessage of a log, in order."""
    mapper = Mapper()
    return [m for cycle in LogReader(log).cycles() for m in mapper.map_cycle(cycle)]


def payloads(messages, topic):
    """Return the decoded JSON of the String messages of one topic."""
    return [json.loads(m.msg['data']) for m in messages if m.topic == topic]


def statuses(messages, topic):
    """Return every DiagnosticStatus of a topic with its values as a dict."""
    return [dict(s, values={v['key']: v['value'] for v in s['values']})
            for m in messages if m.topic == topic for s in m.msg['status']]


# the command as a process runs it; the sub-commands that start rclpy run so only
COMMAND = [sys.executable, '-m', 'roby_log_bridge']
NODES = {'replay', 'tail'}


def cli(*args, env=None, cwd=None):
    """
    Run ``roby-log-bridge ARGS`` through its ``main``, in this process.

    The command line's own code runs (parsing, errors, exit status, both
    outputs), as the entry point runs it, without the 0.2-0.7 s of CPU a
    process of its own costs at each start (the interpreter, the imports):
    more than a thousand calls of the suite. ``env`` (a whole environment)
    and ``cwd`` hold for the call only. What only a process shows (signals,
    closed or full standard streams, the interpreter's exit, a hang stopped
    by a time-out) goes through ``cli_process``.
    """
    status, out, err = run_main(args, env, cwd)
    return subprocess.CompletedProcess([*COMMAND, *map(str, args)], status, _text(out),
                                       _text(err))


def run_main(args, env=None, cwd=None):
    """Run the command line's ``main`` in this process: (exit status, stdout, stderr bytes)."""
    argv = [str(a) for a in args]
    if NODES & set(argv[:1]):
        raise ValueError(f'{argv[0]} is a ROS node: run it with cli_process')
    out, err = _stream_like(sys.__stdout__), _stream_like(sys.__stderr__)
    with _environment(env), _directory(cwd), \
            contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:   # argparse: --help, usage errors
            status = _exit_status(exc.code, err)
    out.flush()
    err.flush()
    return status, out.buffer.getvalue(), err.buffer.getvalue()


@contextlib.contextmanager
def _environment(env):
    """Make ``env`` this process's environment for a block (the time zone too), then restore it."""
    if env is None:
        yield
        return
    saved = dict(os.environ)
    try:   # only what differs changes: the others (PATH, ROS_DOMAIN_ID...) never go away
        for name in saved.keys() - env.keys():
            del os.environ[name]
        os.environ.update(env)
        time.tzset()
        yield
    finally:
        for name in os.environ.keys() - saved.keys():
            del os.environ[name]
        os.environ.update(saved)
        time.tzset()


@contextlib.contextmanager
def _directory(cwd):
    """Work in ``cwd`` for a block, then go back (contextlib.chdir: Python 3.11 and later)."""
    if cwd is None:
        yield
        return
    before = os.getcwd()
    os.chdir(cwd)
    try:
        yield
    finally:
        os.chdir(before)


def _stream_like(stream):
    """Return an in-memory stream encoding as a child's would (this process's own, at start)."""
    return io.TextIOWrapper(io.BytesIO(), encoding=stream.encoding, errors=stream.errors)


def _exit_status(code, err):
    """Return the status ``sys.exit(code)`` ends a process with (a text is printed: 1)."""
    if code is None or isinstance(code, int):
        return code or 0
    print(code, file=err)
    return 1


def _text(data):
    """Return output bytes read back as ``subprocess.run(text=True)`` reads them."""
    text = data.decode(locale.getpreferredencoding(False))
    return text.replace('\r\n', '\n').replace('\r', '\n')


def cli_process(*args, **kw):
    """Run ``roby-log-bridge ARGS`` as a process of its own (``kw``: of subprocess.run)."""
    return subprocess.run([*COMMAND, *map(str, args)], capture_output=True, text=True, **kw)


def echo(log, *extra):
    """Return what ``echo`` prints for a log: the reference of every sink."""
    out = cli('echo', log, *extra)
    assert out.returncode == 0, out.stderr
    return [json.loads(line) for line in out.stdout.splitlines()]


def per_topic(pairs):
    """Group (topic, message) pairs by topic, keeping their order."""
    out = {}
    for topic, msg in pairs:
        out.setdefault(topic, []).append(msg)
    return out
