# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Helpers: the mapped messages of a log, decoded back into Python values."""

import json

from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper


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
