# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The nodes on a log with unexpected content: published unresolved, counted on /diagnostics."""

import json
import os
import subprocess
import sys

import pytest
from rclpy.qos import QoSProfile

from content import mutate
from rostools import Collector

pytestmark = pytest.mark.ros


def node(*args):
    return subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize('command', ['replay', 'tail'])
def test_warnings_are_logged_counted_and_still_published(ros, ruby, tmp_path, command):
    from diagnostic_msgs.msg import DiagnosticArray
    log = mutate(ruby, 'basic', tmp_path / 'bad.log', 'set_ivar', 'EventDumper::DRoby',
                 '@generator', 'int')
    c = Collector(f'content_{command}_{os.getpid()}', topics=['/roby/events', '/roby/log'],
                  extra=[(DiagnosticArray, '/diagnostics', QoSProfile(depth=100))])
    options = ('--rate', 0.5) if command == 'replay' else ()
    proc = node(command, log, *options, '--wait-for-subscribers', 1)

    def warned_and_delivered():
        # the count and the unresolved message come on two topics, in either order
        return any(v['key'] == 'warnings' and v['value'] == '1'
                   for d in c.messages('/diagnostics') for s in d['status']
                   for v in s['values']) \
            and any('warning' in json.loads(m['data']) for m in c.messages('/roby/log'))
    try:
        assert c.wait_until(warned_and_delivered, timeout=30)
    finally:
        proc.send_signal(2)
        _, err = proc.communicate(timeout=30)
        c.close()
    assert proc.returncode == 130 and 'Traceback' not in err   # stopped by the signal
    [line] = [line for line in err.splitlines() if 'WARN' in line]
    assert f'{log} at byte ' in line and '@generator is an Integer' in line
    logged = [json.loads(m['data']) for m in c.messages('/roby/log')]
    [unresolved] = [p for p in logged if 'warning' in p]
    assert unresolved['name'] == 'generator_fired' and line.endswith(unresolved['warning'])
