# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
echo, convert, replay and tail resolve the other corpora as the library does.

A few logs of each corpus, picked for what they hold (anonymous models, a
name in a binary String, the free_event mode, times that go backwards, an
older Roby's failures and actions), go through each path with real rclpy;
test_mapping and test_resolution hold the library's output to expected.json.
"""

import time

import pytest

from conftest import load_scenario, OTHER_SCENARIOS
from logtools import write_live
from mapped import cli, echo, mapped
from test_convert import by_topic, read_mcap
import test_live
from test_live import expected_of, received, stop, tail, total
from test_replay import replay


def _backwards(exp):
    times = [m['time'] for cycle in exp['messages'] for m in cycle]
    return any(b < a for a, b in zip(times, times[1:]))


# what makes a log worth a slow path: (corpus, what it must hold)
_WANTED = [
    ('roby-testsuite', lambda e: any(t['model'].endswith('#') for t in e['final_tasks'])),
    ('roby-testsuite', lambda e: any('#<Class:' in t['model'] for t in e['final_tasks'])),
    ('roby-testsuite', lambda e: any(x['mode'] == 'free_event' for x in e['exceptions'])),
    ('roby-testsuite', _backwards),
    ('roby-old', lambda e: e['failed_to_start'] and e['emit_failed']),
    ('roby-old', lambda e: 'scheduler_report_action' in e['message_counts']),
]


def _pick():
    picked = []
    for corpus, wanted in _WANTED:
        name = next(n for n in OTHER_SCENARIOS if n.startswith(f'{corpus}/')
                    and n not in picked and wanted(load_scenario(n)['expected']))
        picked.append(name)
    return picked


PATH_LOGS = _pick()
collector = test_live.collector   # a subscriber to every contract topic


@pytest.fixture(params=PATH_LOGS, ids=str)
def log(request):
    return load_scenario(request.param)['log']


def test_echo_prints_what_the_library_maps(log):
    assert echo(log) == [m.to_json() for m in mapped(log)]


def test_convert_writes_what_echo_prints(log, tmp_path):
    bag = tmp_path / 'bag'
    out = cli('convert', log, '-o', bag)
    assert out.returncode == 0, out.stderr
    assert by_topic(read_mcap(bag)[0]) == by_topic(echo(log))


@pytest.mark.ros
def test_replay_publishes_what_echo_prints(collector, log):
    expected = expected_of(log)
    proc = replay(log, '--rate', 0, '--wait-for-subscribers', 1)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0, err
    assert collector.wait_for(total(expected), timeout=30)
    time.sleep(0.2)
    assert received(collector) == expected


@pytest.mark.ros
def test_tail_publishes_what_echo_prints(collector, log, tmp_path):
    expected = expected_of(log)
    dst = tmp_path / 'run.log'
    proc = tail(dst)
    try:
        write_live(log, dst, pace=0.005)
        assert collector.wait_for(total(expected), timeout=30)
        time.sleep(0.3)   # nothing more may come: none twice
    finally:
        stop(proc)
    assert received(collector) == expected
