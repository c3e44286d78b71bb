# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Helpers: the mapped messages of a log, the command line, and grouping by topic."""

import json
import subprocess
import sys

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


def cli(*args, **kw):
    """Run ``roby-log-bridge ARGS`` as users do (a subprocess)."""
    return subprocess.run([sys.executable, '-m', 'roby_log_bridge', *map(str, args)],
                          capture_output=True, text=True, **kw)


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
