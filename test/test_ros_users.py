# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What the README tells ROS users, checked on a real bag: message paths, bag metadata."""

import hashlib
import json
import pathlib
import re

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
import yaml

from conftest import DATA
from mapped import cli

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOG = DATA / 'failure' / 'failure.log'
EXPECTED = json.loads((DATA / 'failure' / 'expected.json').read_text())
STATE_CODES = json.loads((ROOT / 'msg_defs' / 'topics.json').read_text())['state_codes']
# one step of a Foxglove message path: .field, [:], [N], {field=="value"}
STEP = re.compile(r'\.(\w+)|\[(:|\d+)\]|\{(\w+)=="([^"]*)"\}')


def readme_paths(kind):
    """Return the lines of the README's ```text KIND block."""
    text = (ROOT / 'README.md').read_text()
    block = re.search(rf'```text {kind}\n(.*?)```', text, re.DOTALL)
    assert block, kind
    return block.group(1).splitlines()


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    """failure.log converted to MCAP: (metadata, [(topic, log time, decoded message)])."""
    out = tmp_path_factory.mktemp('users') / 'bag'
    run = cli('convert', LOG, '-o', out)
    assert run.returncode == 0, run.stderr
    [path] = out.glob('*.mcap')
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        msgs = [(c.topic, m.log_time, ros) for _, c, m, ros in reader.iter_decoded_messages()]
    meta = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return meta, msgs


def evaluate(path, msgs):
    """Evaluate a Foxglove message path: [(log time, [values])] per message of its topic."""
    topic, rest = path[:path.index('.')], path[path.index('.'):]
    out = []
    for name, stamp, msg in msgs:
        if name != topic:
            continue
        values, pos = [msg], 0
        while pos < len(rest):
            step = STEP.match(rest, pos)
            assert step, f'{path}: cannot read {rest[pos:]!r}'
            pos = step.end()
            field, index, key, wanted = step.groups()
            if field:
                values = [getattr(v, field) for v in values]
            elif index == ':':
                values = [item for v in values for item in v]
            elif index is not None:
                values = [v[int(index)] for v in values if len(v) > int(index)]
            else:
                values = [v for v in values if str(getattr(v, key)) == wanted]
        out.append((stamp, values))
    return out


def plotjuggler_series(msgs):
    """Return PlotJuggler's series of DiagnosticArrays: topic/hardware_id/name/key -> numbers."""
    series = {}
    for topic, stamp, msg in msgs:
        for status in getattr(msg, 'status', []):
            for kv in status.values:
                try:
                    value = float(kv.value)
                except ValueError:
                    continue   # PlotJuggler makes series only of what parses as a number
                key = f'{topic}/{status.hardware_id}/{status.name}/{kv.key}'
                series.setdefault(key, []).append((stamp, value))
    return series


def _task_states():
    """Roby's own view of task 4 (Demo::Supervisor): every state it went through."""
    states = ['pending'] + [c['to'] for c in EXPECTED['task_state_changes'] if c['task'] == 4]
    final = [t['state'] for t in EXPECTED['final_tasks'] if t['id'] == 4]
    return states, final[0]


def _dedup(items):
    return [x for i, x in enumerate(items) if i == 0 or items[i - 1] != x]


def _is_subsequence(part, whole):
    it = iter(whole)
    return all(x in it for x in part)


def test_foxglove_paths_of_the_readme_on_a_bag(bag):
    _, msgs = bag
    tasks, plan_codes, exceptions, utime = readme_paths('foxglove')
    states, final = _task_states()
    got = [v[0] for _, v in evaluate(tasks, msgs) if v]
    assert got and _is_subsequence(_dedup(got), states) and got[-1] == final
    by_stamp = {stamp: v[0] for stamp, v in evaluate(tasks, msgs) if v}
    names = {code: state for state, code in STATE_CODES.items()}
    codes = [(stamp, v[0]) for stamp, v in evaluate(plan_codes, msgs) if v]
    assert codes
    for stamp, code in codes:   # the plan view says the state of the last tasks message
        last = max(s for s in by_stamp if s <= stamp)
        assert names[int(code)] == by_stamp[last]
    classes = {c for _, v in evaluate(exceptions, msgs) for c in v}
    assert classes == {e['exception_class'] for e in EXPECTED['exceptions']} | {
        e['error']['_exception'] for e in EXPECTED['emit_failed']} | {
        e['reason']['_exception'] for e in EXPECTED['failed_to_start']}
    times = [float(v[0]) for _, v in evaluate(utime, msgs)]
    assert len(times) == EXPECTED['cycle_count'] and all(t >= 0 for t in times)


def test_plotjuggler_series_of_the_readme_on_a_bag(bag):
    _, msgs = bag
    series = plotjuggler_series(msgs)
    plan, tasks, utime, task_count = readme_paths('plotjuggler')
    states, final = _task_states()
    for name in (plan, tasks):
        values = [v for _, v in series[name]]
        assert _is_subsequence(_dedup([s for s in (
            {c: s for s, c in STATE_CODES.items()}[int(v)] for v in values)]), states)
    assert {c: s for s, c in STATE_CODES.items()}[int(series[tasks][-1][1])] == final
    assert len(series[utime]) == EXPECTED['cycle_count']
    counts = [int(v) for _, v in series[task_count]]
    assert len(counts) == EXPECTED['cycle_count'] and max(counts) > 0


def test_bag_metadata_names_the_distro_and_the_source_log(bag):
    meta, msgs = bag
    assert meta['ros_distro'] == 'jazzy'
    data = LOG.read_bytes()
    assert meta['custom_data'] == {'roby_log.0.name': 'failure.log',
                                   'roby_log.0.size': str(len(data)),
                                   'roby_log.0.sha256': hashlib.sha256(data).hexdigest()}
    assert meta['custom_data']['roby_log.0.sha256'] == EXPECTED['sha256']
    plan = [t for t in meta['topics_with_message_count']
            if t['topic_metadata']['name'] == '/roby/plan']
    [qos] = plan[0]['topic_metadata']['offered_qos_profiles']
    assert (qos['durability'], qos['history'], qos['depth']) == \
        ('transient_local', 'keep_last', 1)
    assert plan[0]['message_count'] == sum(1 for t, _, _ in msgs if t == '/roby/plan') > 0


def test_several_logs_are_named_in_order(tmp_path):
    logs = [DATA / 'basic' / 'basic.log', LOG]
    assert cli('convert', *logs, '-o', tmp_path / 'two').returncode == 0
    meta = yaml.safe_load((tmp_path / 'two' / 'metadata.yaml').read_text())
    data = meta['rosbag2_bagfile_information']['custom_data']
    assert [data[f'roby_log.{i}.name'] for i in range(2)] == ['basic.log', 'failure.log']
    assert data['roby_log.1.sha256'] == EXPECTED['sha256']
