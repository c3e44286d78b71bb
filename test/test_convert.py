# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The converter, verified with readers we did not write: mcap + mcap-ros2, rosbags."""

import dataclasses
import fcntl
import gc
import io
import json
import os
import pty
import signal
import sqlite3
import struct
import subprocess
import sys
import termios
import threading
import time

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rosbags.rosbag2 import Reader
from rosbags.typesys import get_typestore, Stores
import yaml

from conftest import DATA
from mapped import cli, echo
from logtools import repeat_log
from roby_log_bridge.bag.convert import convert


def plain(msg):
    """Return a decoded ROS message (any reader) as the mapping's plain dicts."""
    if isinstance(msg, list):
        return [plain(m) for m in msg]
    if dataclasses.is_dataclass(msg):
        # fields only: ROS constants are UPPER_CASE, and rosbags adds __msgtype__
        names = [f.name for f in dataclasses.fields(msg)
                 if f.name != '__msgtype__' and not f.name.isupper()]
    else:
        names = getattr(type(msg), '__slots__', None)
    if names is None:
        return msg
    return {n: plain(getattr(msg, n)) for n in names}


def read_mcap(bag):
    [path] = [p for p in bag.iterdir() if p.suffix == '.mcap']
    with open(path, 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()], validate_crcs=True)
        msgs = [{'topic': c.topic, 'type': s.name, 'stamp_ns': m.log_time,
                 'msg': plain(ros)} for s, c, m, ros in reader.iter_decoded_messages(
                     log_time_order=False)]
        summary = reader.get_summary()
    return msgs, summary


def read_rosbags(bag):
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        return [{'topic': c.topic, 'type': c.msgtype, 'stamp_ns': t,
                 'msg': plain(store.deserialize_cdr(raw, c.msgtype))}
                for c, t, raw in reader.messages()]


def by_topic(msgs):
    out = {}
    for m in msgs:
        out.setdefault(m['topic'], []).append(m)
    return out


@pytest.mark.parametrize('storage', ['mcap', 'sqlite3'])
def test_bag_holds_exactly_what_echo_prints(scenario, tmp_path, storage):
    bag = tmp_path / 'bag'
    out = cli('convert', scenario['log'], '-o', bag, '--storage', storage)
    assert out.returncode == 0, out.stderr
    got = read_mcap(bag)[0] if storage == 'mcap' else read_rosbags(bag)
    assert by_topic(got) == by_topic(echo(scenario['log']))
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['version'] == 9
    assert meta['storage_identifier'] == storage
    assert meta['message_count'] == len(got)
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    topics = by_topic(got)
    assert counts == {k: len(topics.get(k, [])) for k in counts}
    assert set(counts) == {'/roby/events', '/roby/tasks', '/roby/exceptions',
                           '/roby/cycle', '/roby/log', '/roby/plan'}
    qos = meta['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles']
    assert qos[0]['reliability'] == 'reliable' and qos[0]['depth'] == 1000
    assert 'Topic information: Topic: /roby/events' in out.stdout
    assert f"Messages:          {len(got)}" in out.stdout


def test_compression(tmp_path):
    """MCAP: zstd chunks by default (``--compress`` kept: the same); sqlite3: when asked."""
    log = DATA / 'events' / 'events.log'
    for name, options in (('default', []), ('z', ['--compress'])):
        bag = tmp_path / name
        assert cli('convert', log, '-o', bag, *options).returncode == 0
        msgs, summary = read_mcap(bag)
        assert {c.compression for c in summary.chunk_indexes} == {'zstd'}
        assert by_topic(msgs) == by_topic(echo(log))
    bag = tmp_path / 'zs'
    assert cli('convert', log, '-o', bag, '--compress', '--storage', 'sqlite3').returncode == 0
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert (meta['compression_mode'], meta['compression_format']) == ('message', 'zstd')
    assert by_topic(read_rosbags(bag)) == by_topic(echo(log))


def test_topic_selection_and_time_window(tmp_path):
    log = DATA / 'basic' / 'basic.log'
    bag = tmp_path / 'sel'
    assert cli('convert', log, '-o', bag, '--topics', '/roby/events', '/roby/tasks'
               ).returncode == 0
    assert set(by_topic(read_mcap(bag)[0])) == {'/roby/events', '/roby/tasks'}
    bag = tmp_path / 'ex'
    assert cli('convert', log, '-o', bag, '--exclude-topics', '/roby/log').returncode == 0
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert {t['topic_metadata']['name'] for t in meta['topics_with_message_count']} == {
        '/roby/events', '/roby/tasks', '/roby/exceptions', '/roby/cycle', '/roby/plan'}
    all_msgs = echo(log)
    t0 = all_msgs[0]['stamp_ns']
    bag = tmp_path / 'win'
    assert cli('convert', log, '-o', bag, '--start', '0.5', '--end', '1.0').returncode == 0
    want = [m for m in all_msgs if 0.5 <= (m['stamp_ns'] - t0) / 1e9 <= 1.0]
    assert 0 < len(want) < len(all_msgs)
    assert by_topic(read_mcap(bag)[0]) == by_topic(want)


def test_several_logs_make_one_bag(tmp_path):
    logs = [DATA / 'basic' / 'basic.log', DATA / 'failure' / 'failure.log']
    bag = tmp_path / 'two'
    assert cli('convert', *logs, '-o', bag).returncode == 0
    got = by_topic(read_mcap(bag)[0])
    want = by_topic(echo(logs[0]) + echo(logs[1]))
    assert got == want


def test_existing_output_is_kept_without_overwrite(tmp_path):
    log = DATA / 'basic' / 'basic.log'
    bag = tmp_path / 'bag'
    assert cli('convert', log, '-o', bag).returncode == 0
    before = sorted(p.name for p in bag.iterdir())
    out = cli('convert', DATA / 'events' / 'events.log', '-o', bag)
    assert out.returncode == 1 and 'exists' in out.stderr
    assert sorted(p.name for p in bag.iterdir()) == before
    assert by_topic(read_mcap(bag)[0]) == by_topic(echo(log))
    out = cli('convert', DATA / 'events' / 'events.log', '-o', bag, '--overwrite')
    assert out.returncode == 0
    assert by_topic(read_mcap(bag)[0]) == by_topic(echo(DATA / 'events' / 'events.log'))
    assert [p.name for p in tmp_path.iterdir()] == ['bag']   # no temporary left


def test_unwritable_output_fails_before_any_work(tmp_path):
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    for target in (blocker / 'bag', tmp_path / 'missing' / 'bag'):
        out = cli('convert', DATA / 'basic' / 'basic.log', '-o', target)
        assert out.returncode == 1
        assert len(out.stderr.strip().splitlines()) == 1
        assert str(target.parent) in out.stderr
    bad = tmp_path / 'bad.log'
    bad.write_text('not a log')
    out = cli('convert', bad, '-o', tmp_path / 'never')
    assert out.returncode == 1 and 'ROBYLOG' in out.stderr
    assert not (tmp_path / 'never').exists()


def test_truncated_input_gives_a_bag_of_the_complete_cycles(tmp_path):
    data = (DATA / 'failure' / 'failure.log').read_bytes()
    exp = json.loads((DATA / 'failure' / 'expected.json').read_text())['per_cycle']
    cut = exp[6]['file_pos'] + 100
    log = tmp_path / 'cut.log'
    log.write_bytes(data[:cut])
    bag = tmp_path / 'bag'
    out = cli('convert', log, '-o', bag)
    assert out.returncode == 1
    assert f"at byte {exp[6]['file_pos']}" in out.stderr
    got = read_mcap(bag)[0]
    cycles = [m for m in got if m['topic'] == '/roby/cycle']
    assert len(cycles) == 6
    whole = tmp_path / 'whole.log'
    whole.write_bytes(data[:exp[6]['file_pos']])
    assert by_topic(got) == by_topic(echo(whole))


def interrupted_convert(tmp_path, bag, signum, *options):
    """Convert tmp_path/big.log (about 12 s), signalled 1 s after the bag was opened."""
    log = repeat_log(DATA / 'actions' / 'actions.log', tmp_path / 'big.log', 600)
    proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'convert', str(log),
                             '-o', str(bag), *options], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while not list(tmp_path.glob(f'.{bag.name}.*.partial')) and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)
    proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=60)
    return proc, stdout, stderr


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_leaves_a_valid_bag(tmp_path, signum):
    bag = tmp_path / 'bag'
    proc, stdout, stderr = interrupted_convert(tmp_path, bag, signum)
    assert proc.returncode == 130, stderr
    assert 'interrupted' in stderr
    msgs, summary = read_mcap(bag)
    cycles = sum(1 for m in msgs if m['topic'] == '/roby/cycle')
    assert 0 < cycles < 600 * 18
    assert summary.statistics.message_count == len(msgs)
    assert len(read_rosbags(bag)) == len(msgs)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_keeps_the_earlier_bag_that_overwrite_would_replace(tmp_path, signum):
    """Interrupted, the new bag is incomplete: the complete earlier one stays as it was."""
    bag = tmp_path / 'bag'
    assert cli('convert', DATA / 'basic' / 'basic.log', '-o', bag).returncode == 0
    before = read_mcap(bag)[0]
    files = sorted((p.name, p.read_bytes()) for p in bag.iterdir())
    proc, stdout, stderr = interrupted_convert(tmp_path, bag, signum, '--overwrite')
    assert proc.returncode == 130, stderr
    assert stderr.splitlines() == [f'roby-log-bridge: interrupted by signal {signum}: the '
                                   f'earlier bag {bag} was kept as it was; nothing was written']
    assert stdout == ''
    assert sorted((p.name, p.read_bytes()) for p in bag.iterdir()) == files
    assert read_mcap(bag)[0] == before
    assert sorted(os.listdir(tmp_path)) == ['bag', 'big.log']


@pytest.mark.parametrize('window', [['--start', '1e18'], ['--start', '1000'],
                                    ['--start', '500', '--end', '600']])
def test_a_window_past_the_end_gives_an_empty_bag_and_a_warning(tmp_path, window):
    """As ``ros2 bag convert``: a bag with no message is valid (exit 0), but say so."""
    bag = tmp_path / 'bag'
    out = cli('convert', DATA / 'basic' / 'basic.log', '-o', bag, *window)
    assert out.returncode == 0, out.stderr
    given = ' '.join(f'{w} {float(v):g}' for w, v in zip(window[::2], window[1::2]))
    total = len(echo(DATA / 'basic' / 'basic.log'))
    assert out.stderr.splitlines() == [f'roby-log-bridge: warning: {given} selects none of '
                                       f'the {total} messages: the bag holds no message']
    msgs, summary = read_mcap(bag)
    assert msgs == [] and summary.statistics.message_count == 0
    assert read_rosbags(bag) == []
    assert 'Messages:          0' in out.stdout


def test_a_window_that_selects_messages_gives_no_warning(tmp_path):
    out = cli('convert', DATA / 'basic' / 'basic.log', '-o', tmp_path / 'bag',
              '--start', '1', '--end', '2')
    assert out.returncode == 0 and out.stderr == '', out.stderr
    assert 0 < len(read_mcap(tmp_path / 'bag')[0]) < len(echo(DATA / 'basic' / 'basic.log'))


# the CLI in a process where tqdm cannot be imported (None in sys.modules)
WITHOUT_TQDM = ('import sys; sys.modules["tqdm"] = None; '
                'from roby_log_bridge.cli import main; sys.exit(main(sys.argv[1:]))')


def _convert_on_a_terminal(log, out, *python):
    """Run convert with stderr on a pseudo-terminal; return (exit status, what it showed)."""
    master, slave = pty.openpty()
    # a terminal has a size (a fresh pty is 0x0, where tqdm draws nothing)
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack('HHHH', 24, 80, 0, 0))
    proc = subprocess.Popen([sys.executable, *python, 'convert', str(log), '-o', str(out)],
                            stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    proc.communicate(timeout=60)
    seen = b''
    try:
        while chunk := os.read(master, 4096):
            seen += chunk
    except OSError:
        pass
    os.close(master)
    return proc.returncode, seen


def test_progress_bar_only_on_a_terminal(tmp_path):
    log = DATA / 'basic' / 'basic.log'
    out = cli('convert', log, '-o', tmp_path / 'quiet')
    assert out.stderr == ''
    status, seen = _convert_on_a_terminal(log, tmp_path / 'tty', '-m', 'roby_log_bridge')
    assert status == 0
    assert b'converting' in seen and b'100%' in seen
    # without tqdm: no bar, and nothing else changes
    status, seen = _convert_on_a_terminal(log, tmp_path / 'plain', '-c', WITHOUT_TQDM)
    assert status == 0 and seen == b''
    assert read_mcap(tmp_path / 'plain')[0] == read_mcap(tmp_path / 'tty')[0]


def test_string_fast_path_is_byte_for_byte_the_typestores(scenario):
    """std_msgs/String is written without the typestore: the bytes must be its bytes."""
    from roby_log_bridge.mapping.messages import RosbagsBuilder, STRING
    builder = RosbagsBuilder()
    store = builder.typestore
    texts = ['', 'a', 'ab', 'abc', 'abcd', 'é€𝄞', 'nul\0inside']
    texts += [m['msg']['data'] for m in echo(scenario['log']) if m['type'] == STRING]
    assert len(texts) > 20
    for text in texts:
        expected = store.serialize_cdr(store.types[STRING](data=text), STRING)
        assert builder.serialize(STRING, {'data': text}) == bytes(expected)


def test_diagnostic_array_fast_path_is_byte_for_byte_the_typestores(scenario):
    from roby_log_bridge.mapping.messages import DIAGNOSTIC_ARRAY, RosbagsBuilder
    builder = RosbagsBuilder()
    store = builder.typestore
    header = {'stamp': {'sec': -5, 'nanosec': 7}, 'frame_id': 'é'}
    status = {'level': 2, 'name': 'n', 'message': 'abc', 'hardware_id': '', 'values': []}
    arrays = [{'header': header, 'status': []}, {'header': header, 'status': [status] * 3}]
    arrays += [m['msg'] for m in echo(scenario['log']) if m['type'] == DIAGNOSTIC_ARRAY]
    assert len(arrays) > 3
    for plain in arrays:
        expected = store.serialize_cdr(builder.build(DIAGNOSTIC_ARRAY, plain), DIAGNOSTIC_ARRAY)
        assert builder.serialize(DIAGNOSTIC_ARRAY, plain) == bytes(expected)


def test_convert_leaves_the_collector_of_a_library_user_alone(tmp_path):
    # convert() from a worker thread, as an application embedding it would
    from roby_log_bridge.bag.convert import convert
    before = gc.get_threshold()
    seen, results = [], []
    worker = threading.Thread(target=lambda: results.append(convert(
        [DATA / 'basic' / 'basic.log'], tmp_path / 'embedded',
        progress=lambda _: seen.append(gc.get_threshold()))))
    worker.start()
    worker.join(60)
    assert results and results[0].cycles == len(seen) > 0 and results[0].messages > 0
    assert set(seen) == {before} and gc.get_threshold() == before


class _ThresholdsSeen(io.StringIO):
    """A standard output that records the collector's thresholds at each write."""

    def __init__(self):
        super().__init__()
        self.thresholds = set()

    def write(self, text):
        self.thresholds.add(gc.get_threshold())
        return super().write(text)


def test_the_cli_paces_the_collector_while_it_converts_and_restores_it(tmp_path, monkeypatch):
    from roby_log_bridge.cli import main
    from roby_log_bridge.gc_pacing import STREAMING_THRESHOLD
    before = gc.get_threshold()
    out = _ThresholdsSeen()
    monkeypatch.setattr(sys, 'stdout', out)
    assert main(['convert', str(DATA / 'basic' / 'basic.log'), '-o', str(tmp_path / 'paced')]) == 0
    assert 'Converted' in out.getvalue()
    assert out.thresholds == {(max(STREAMING_THRESHOLD, before[0]), *before[1:])}
    assert gc.get_threshold() == before


def test_bag_sink_as_a_context_manager_keeps_a_whole_bag_or_nothing(tmp_path):
    from roby_log_bridge.bag import BagSink
    from roby_log_bridge.logfile import LogReader
    from roby_log_bridge.mapping import Contract, Mapper
    mapper = Mapper()
    messages = [m for c in LogReader(DATA / 'basic' / 'basic.log').cycles()
                for m in mapper.map_cycle(c)]
    with BagSink(tmp_path / 'kept', Contract()) as sink:
        sink.write(messages)
    with Reader(tmp_path / 'kept') as bag:
        assert bag.message_count == len(messages) > 0
    with pytest.raises(ValueError, match='the application failed'):
        with BagSink(tmp_path / 'dropped', Contract()) as sink:
            sink.write(messages)
            raise ValueError('the application failed')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['kept']


@pytest.mark.parametrize('storage, writer', [('mcap', 'foxglove'), ('mcap', 'rosbags'),
                                             ('sqlite3', 'rosbags')])
def test_the_copy_of_the_metadata_in_the_bag_file_names_jazzy(
        tmp_path, monkeypatch, storage, writer):
    """The in-file copy says jazzy as metadata.yaml does (rosbags writes its own name)."""
    from roby_log_bridge.bag import foxglove
    if writer == 'foxglove' and not foxglove.AVAILABLE:
        pytest.skip('foxglove-sdk not installed')
    monkeypatch.setenv('ROBY_LOG_BRIDGE_MCAP_WRITER', writer)
    bag = tmp_path / 'bag'
    assert convert([DATA / 'basic' / 'basic.log'], bag, storage=storage).error is None
    if storage == 'mcap':
        with open(next(bag.glob('*.mcap')), 'rb') as f:
            [record] = [m.metadata for m in make_reader(f).iter_metadata()
                        if m.name == 'rosbag2']
        in_file = record['serialized_metadata']
    else:
        with sqlite3.connect(next(bag.glob('*.db3'))) as db:
            [(in_file,)] = db.execute('SELECT metadata FROM metadata').fetchall()
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['ros_distro'] == 'jazzy'
    assert yaml.safe_load(in_file) == info


def test_a_start_at_a_message_keeps_that_message(tmp_path):
    """``start`` selects from that second on: a message exactly at it is kept."""
    every = echo(DATA / 'actions' / 'actions.log')
    stamps = sorted({m['stamp_ns'] for m in every})
    start = (stamps[len(stamps) // 2] - every[0]['stamp_ns']) / 1e9
    summary = convert([DATA / 'actions' / 'actions.log'], tmp_path / 'bag', start=start)
    got = read_rosbags(tmp_path / 'bag')
    assert summary.first_ns == min(m['stamp_ns'] for m in got) == stamps[len(stamps) // 2]


def test_the_summary_spans_the_earliest_and_latest_stamp_when_the_clock_went_back(
        ruby, tmp_path):
    """actions.log with its last message (a cycle_end) logged 10 s before the first one."""
    from content import mutate
    from roby_log_bridge.logfile import LogReader
    cycles = list(LogReader(DATA / 'actions' / 'actions.log').cycles())
    last = sum(len(c.messages) for c in cycles) - 1
    log = mutate(ruby, 'actions', tmp_path / 'back.log', 'time', last,
                 cycles[0].messages[0].sec - 10, 0)
    stamps = [m['stamp_ns'] for m in echo(log)]
    assert min(stamps) == (cycles[0].messages[0].sec - 10) * 10**9 < stamps[0]
    summary = convert([log], tmp_path / 'bag')
    assert (summary.first_ns, summary.last_ns) == (min(stamps), max(stamps))


def test_progress_counts_every_byte_of_the_cycles(tmp_path):
    from roby_log_bridge.logfile import LogReader
    log = DATA / 'actions' / 'actions.log'
    seen = []
    convert([log], tmp_path / 'bag', progress=seen.append)
    assert sum(seen) == log.stat().st_size - LogReader(log).data_pos
