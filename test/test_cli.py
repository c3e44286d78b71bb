# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The roby-log-bridge command line, run as users do (a subprocess)."""

import json
import shutil

import pytest

from mapped import cli
from roby_log_bridge.logfile import read_index


def test_info_json_matches_expected(scenario):
    out = cli('info', scenario['log'], '--json')
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    exp = scenario['expected']
    assert info['cycles'] == exp['cycle_count']
    assert info['messages'] == exp['message_count']
    assert info['messages_by_name'] == exp['message_counts']
    assert info['tasks_seen'] == len(exp['final_tasks'])
    assert info['unknown_references'] == 0
    counts = [p['message_count'] for p in exp['per_cycle']]
    assert info['messages_per_cycle']['max'] == max(counts)
    assert info['plugins'] == [] and info['format_version'] == 5
    assert info['index'] == 'stale'   # a git checkout changes the mtime
    first = exp['messages'][0][0]['time']
    assert info['start'] == pytest.approx(first[0] + first[1] / 1e6)


def test_info_text_and_help(scenario):
    out = cli('info', scenario['log'])
    assert out.returncode == 0 and 'Cycles:' in out.stdout
    for sub in ('info', 'decode', 'rebuild-index'):
        assert cli(sub, '--help').returncode == 0


def test_decode_prints_every_message(scenario):
    out = cli('decode', scenario['log'])
    assert out.returncode == 0, out.stderr
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    expected = [m for cycle in scenario['expected']['messages'] for m in cycle]
    assert [(m['cycle'], m['name'], m['time']) for m in lines] == [
        (m['cycle'], m['name'], m['time']) for m in expected]


def test_rebuild_index(scenario, tmp_path):
    log = tmp_path / 'run.log'
    shutil.copyfile(scenario['log'], log)
    out = cli('rebuild-index', log)
    assert out.returncode == 0, out.stderr
    idx = read_index(tmp_path / 'run.idx')
    assert idx.valid_for(log) and len(idx.entries) == scenario['expected']['cycle_count']


def test_bad_input_is_one_line_and_exit_1(tmp_path, scenario):
    notlog = tmp_path / 'x.log'
    notlog.write_text('hello')
    cut = tmp_path / 'cut.log'
    data = scenario['log'].read_bytes()
    cut.write_bytes(data[:len(data) - 10])
    for args, what in [(('info', notlog), 'no ROBYLOG magic'),
                       (('info', tmp_path / 'none.log'), 'cannot read log'),
                       (('decode', cut), 'file ends inside cycle')]:
        out = cli(*args)
        assert out.returncode == 1
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1 and what in lines[0] and 'at byte' in lines[0] \
            or 'cannot read' in lines[0], lines
    # the complete cycles before the damage were still decoded
    out = cli('decode', cut)
    cycles = {json.loads(line)['cycle'] for line in out.stdout.splitlines()}
    assert cycles == set(range(scenario['expected']['cycle_count'] - 1))


def test_usage_errors_exit_2():
    assert cli().returncode == 2
    assert cli('info').returncode == 2
    assert cli('nope').returncode == 2
