# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
MCAP through the Foxglove SDK: the same rosbag2 bag as rosbags' writer gives.

Checked on every corpus log by three readers we did not write (rosbags'
AnyReader, mcap + mcap-ros2-support, and the raw records of both bags side by
side), and for the sockets the process holds while it converts.
"""

import json
import os
import subprocess
import sys
import zlib

from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, Schema, SummaryOffset
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rosbags.highlevel import AnyReader
import yaml

from conftest import DATA
from mapped import cli
from roby_log_bridge.bag import foxglove
from roby_log_bridge.bag.convert import convert
from roby_log_bridge.mapping import Contract
from roby_log_bridge.mapping.messages import RosbagsBuilder
from test_convert import plain

ACTIONS = DATA / 'actions' / 'actions.log'
FAILURE = DATA / 'failure' / 'failure.log'
WRITER = 'ROBY_LOG_BRIDGE_MCAP_WRITER'

pytestmark = pytest.mark.skipif(not foxglove.AVAILABLE, reason='foxglove-sdk not installed')


def convert_with(writer, log, bag, monkeypatch, **options):
    monkeypatch.setenv(WRITER, writer)
    summary = convert([log], bag, **options)
    assert summary.error is None
    return summary


def mcap_file(bag):
    [path] = [p for p in bag.iterdir() if p.suffix == '.mcap']
    return path


def records(bag):
    """Return the MCAP file's header, summary and every message in file order, raw."""
    with open(mcap_file(bag), 'rb') as f:
        reader = make_reader(f, validate_crcs=True)
        header, summary = reader.get_header(), reader.get_summary()
        messages = [(c.topic, m.log_time, m.publish_time, m.data)
                    for _, c, m in reader.iter_messages(log_time_order=False)]
        metadata = [(m.name, m.metadata) for m in reader.iter_metadata()]
    return header, summary, messages, metadata


def decoded(bag):
    """Every message decoded by mcap-ros2-support from the file's own schemas."""
    with open(mcap_file(bag), 'rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(c.topic, s.name, m.log_time, plain(ros))
                for s, c, m, ros in reader.iter_decoded_messages(log_time_order=False)]


def any_reader(bag):
    """Every message as rosbags' AnyReader reads it: raw, and deserialized."""
    with AnyReader([bag]) as reader:
        return [(c.topic, c.msgtype, t, raw, plain(reader.deserialize(raw, c.msgtype)))
                for c, t, raw in reader.messages()]


def test_the_foxglove_bag_is_the_rosbags_bag(any_scenario, tmp_path, monkeypatch):
    fox, ref = tmp_path / 'fox' / 'bag', tmp_path / 'ref' / 'bag'
    fox.parent.mkdir()
    ref.parent.mkdir()
    convert_with('foxglove', any_scenario['log'], fox, monkeypatch)
    convert_with('rosbags', any_scenario['log'], ref, monkeypatch)
    # metadata.yaml: written by rosbags' own code for both, so the same text
    assert (fox / 'metadata.yaml').read_text() == (ref / 'metadata.yaml').read_text()
    info = yaml.safe_load((fox / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    hashes = {t['topic_metadata']['name']: t['topic_metadata']['type_description_hash']
              for t in info['topics_with_message_count']}
    written = {t['topic_metadata']['name'] for t in info['topics_with_message_count']
               if t['message_count']}
    header, summary, messages, metadata = records(fox)
    ref_header, ref_summary, ref_messages, ref_metadata = records(ref)
    assert header.profile == ref_header.profile == 'ros2'
    assert header.library.startswith('foxglove-sdk') and ref_header.library.startswith('rosbags')
    # every message: same topic, stamps, payload, in the same order
    assert messages == ref_messages
    assert summary.statistics.message_count == len(messages) == info['message_count']
    assert metadata == ref_metadata   # the rosbag2 record: the same serialized_metadata
    # schemas: ros2msg, the full definitions of rosbags' typestore
    store = RosbagsBuilder().typestore
    schemas = {s.name: (s.encoding, s.data) for s in summary.schemas.values()}
    assert schemas == {s.name: (s.encoding, s.data) for s in ref_summary.schemas.values()}
    for name, (encoding, data) in schemas.items():
        assert encoding == 'ros2msg'
        assert data.decode() == store.generate_msgdef(name, ros_version=2)[0]
    # channels, with offered QoS and the type hash: every topic of the bag in
    # both files, a topic without messages too (the SDK writes a channel with
    # its first message: the sink adds the others)
    channels = {c.topic: c for c in summary.channels.values()}
    ref_channels = {c.topic: c for c in ref_summary.channels.values()}
    assert set(ref_channels) == set(hashes) == set(channels) >= written
    assert summary.statistics.channel_count == len(channels)
    assert summary.statistics.schema_count == len(summary.schemas)
    for topic, channel in channels.items():
        assert channel.message_encoding == 'cdr'
        assert summary.schemas[channel.schema_id].name == \
            ref_summary.schemas[ref_channels[topic].schema_id].name
        assert channel.metadata == {**ref_channels[topic].metadata,
                                    'topic_type_hash': hashes[topic]}
    # the other two readers: mcap-ros2-support decodes from the schemas, AnyReader
    # from metadata.yaml and the typestore
    assert decoded(fox) == decoded(ref)
    assert any_reader(fox) == any_reader(ref)


def file_records(bag):
    """Return every record of the bag's MCAP file in file order, CRCs checked."""
    with open(mcap_file(bag), 'rb') as f:
        return list(StreamReader(f, emit_chunks=True, validate_crcs=True).records)


def data_section(bag):
    """Return the schema names and channel topics of the data section, as a stream reader sees."""
    with open(mcap_file(bag), 'rb') as f:
        found = []
        for record in StreamReader(f, validate_crcs=True).records:
            if isinstance(record, DataEnd):
                break
            found.append(record)
    return ({r.name for r in found if isinstance(r, Schema)},
            {r.topic for r in found if isinstance(r, Channel)})


@pytest.mark.parametrize('writer,options', [
    ('foxglove', {}), ('foxglove', {'compress': False}), ('foxglove', {'preset': 'fastwrite'}),
    ('foxglove', {'preset': 'zstd_small'}), ('rosbags', {})])
def test_a_bag_of_no_complete_cycle_has_every_topic_and_its_schema(
        tmp_path, monkeypatch, writer, options):
    """rosbag2 writes every topic it created: AnyReader opens the bag, mcap lists them all."""
    data = FAILURE.read_bytes()
    first = json.loads((FAILURE.parent / 'expected.json').read_text())['per_cycle'][0]
    log = tmp_path / 'cut.log'
    log.write_bytes(data[:first['file_pos'] + 100])   # inside the first cycle
    bag = tmp_path / 'bag'
    monkeypatch.setenv(WRITER, writer)
    summary = convert([log], bag, **options)
    assert summary.error is not None and summary.cycles == 0 and summary.messages == 0
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    types = {t['topic_metadata']['name']: t['topic_metadata']['type']
             for t in info['topics_with_message_count']}
    assert set(types) == {t.name for t in Contract()}
    _, mcap_summary, messages, _ = records(bag)   # CRCs checked
    assert messages == [] and mcap_summary.statistics.message_count == 0
    channels = {c.topic: c for c in mcap_summary.channels.values()}
    assert mcap_summary.statistics.channel_count == len(channels)
    assert mcap_summary.statistics.schema_count == len(mcap_summary.schemas)
    store = RosbagsBuilder().typestore
    hashes = {t['topic_metadata']['name']: t['topic_metadata']['type_description_hash']
              for t in info['topics_with_message_count']}
    assert set(channels) == set(types)
    for topic, channel in channels.items():
        schema = mcap_summary.schemas[channel.schema_id]
        assert (schema.name, schema.encoding, schema.data.decode()) == (
            types[topic], 'ros2msg', store.generate_msgdef(types[topic], ros_version=2)[0])
        assert channel.message_encoding == 'cdr'
        assert 'offered_qos_profiles' in channel.metadata
        if writer == 'foxglove':
            assert channel.metadata['topic_type_hash'] == hashes[topic]
    # in the data section too, for a reader that streams the file
    assert data_section(bag) == (set(types.values()), set(types))
    # the summary offsets: each group where they say, the groups the whole summary
    found = file_records(bag)
    [footer] = [r for r in found if isinstance(r, Footer)]
    groups = [r for r in found if isinstance(r, SummaryOffset)]
    data = mcap_file(bag).read_bytes()
    assert groups and {data[g.group_start] for g in groups} == {g.group_opcode for g in groups}
    assert sum(g.group_length for g in groups) == \
        footer.summary_offset_start - footer.summary_start
    with AnyReader([bag]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == types
        assert list(reader.messages()) == []


def test_compressed_chunks_are_zstd(tmp_path, monkeypatch):
    fox, ref = tmp_path / 'fox' / 'bag', tmp_path / 'ref' / 'bag'
    fox.parent.mkdir()
    ref.parent.mkdir()
    convert_with('foxglove', ACTIONS, fox, monkeypatch, compress=True)
    convert_with('rosbags', ACTIONS, ref, monkeypatch, compress=True)
    assert (fox / 'metadata.yaml').read_text() == (ref / 'metadata.yaml').read_text()
    _, summary, messages, _ = records(fox)
    assert summary.chunk_indexes and \
        {c.compression for c in summary.chunk_indexes} == {'zstd'}
    assert messages == records(ref)[2]


@pytest.mark.parametrize('writer', ['foxglove', 'rosbags'])
def test_zstd_chunks_by_default_and_uncompressed_when_asked(tmp_path, monkeypatch, writer):
    """As rosbag2's MCAP storage: zstd chunks unless told otherwise; both writers alike."""
    convert_with(writer, ACTIONS, tmp_path / 'default', monkeypatch)
    convert_with(writer, ACTIONS, tmp_path / 'plain', monkeypatch, compress=False)
    compressed, plain_ = records(tmp_path / 'default'), records(tmp_path / 'plain')
    assert {c.compression for c in compressed[1].chunk_indexes} == {'zstd'}
    assert plain_[1].chunk_indexes and \
        {c.compression for c in plain_[1].chunk_indexes} == {''}
    assert compressed[2] == plain_[2]
    # metadata.yaml: chunk compression is the storage's own (rosbag2 writes '' there)
    for bag in ('default', 'plain'):
        info = yaml.safe_load((tmp_path / bag / 'metadata.yaml').read_text())[
            'rosbag2_bagfile_information']
        assert (info['compression_mode'], info['compression_format']) == ('', '')


@pytest.mark.parametrize('compress', [False, True])
def test_the_crcs_are_the_ones_rosbag2_writes(tmp_path, monkeypatch, compress):
    """The summary's CRC, not the chunks' nor the data section's (0: not computed)."""
    bag = tmp_path / 'bag'
    convert_with('foxglove', ACTIONS, bag, monkeypatch, compress=compress)
    data = mcap_file(bag).read_bytes()
    with open(mcap_file(bag), 'rb') as f:
        found = list(StreamReader(f, emit_chunks=True, validate_crcs=True).records)
    chunks = [r for r in found if isinstance(r, Chunk)]
    [end] = [r for r in found if isinstance(r, DataEnd)]
    [footer] = [r for r in found if isinstance(r, Footer)]
    assert chunks and {c.uncompressed_crc for c in chunks} == {0}
    assert end.data_section_crc == 0
    # the summary's: from its start to the footer's CRC field (then the magic)
    assert footer.summary_crc == zlib.crc32(data[footer.summary_start:-12]) != 0
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert len(records(bag)[2]) == info['message_count'] > 0


# converts in a process of its own (no other test's sockets), listing the
# sockets it holds before, after each cycle and after closing; then, to show
# the check sees one, starts the SDK's WebSocket server on the loopback
SOCKETS = '''
import json, os, sys
from roby_log_bridge.bag.convert import convert
from roby_log_bridge.mapping import Contract

def sockets():
    links = set()
    for fd in os.listdir('/proc/self/fd'):
        try:
            link = os.readlink(f'/proc/self/fd/{fd}')
        except OSError:
            continue
        if link.startswith('socket:'):
            links.add(link)
    return links

before = sockets()
seen = set()
convert([sys.argv[1]], sys.argv[2], progress=lambda _: seen.update(sockets()))
seen |= sockets()
import foxglove
server = foxglove.start_server(host='127.0.0.1', port=0, context=foxglove.Context())
with_server = sockets()
server.stop()
print(json.dumps({'opened': sorted(seen - before), 'server': sorted(with_server - before)}))
'''


def test_the_mcap_path_opens_no_socket(tmp_path):
    env = {**os.environ, WRITER: 'foxglove'}
    out = subprocess.run([sys.executable, '-c', SOCKETS, str(ACTIONS), str(tmp_path / 'bag')],
                         capture_output=True, text=True, env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert result['server'], 'the check did not see the server socket'
    assert result['opened'] == []
    assert records(tmp_path / 'bag')[0].library.startswith('foxglove-sdk')


# the CLI in a process where foxglove-sdk cannot be imported
WITHOUT_FOXGLOVE = '''
import sys
sys.modules["foxglove"] = None
from roby_log_bridge.cli import main
sys.exit(main(sys.argv[1:]))
'''


def test_without_foxglove_sdk_rosbags_writes_mcap(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != WRITER}
    out = subprocess.run([sys.executable, '-c', WITHOUT_FOXGLOVE, 'convert', str(ACTIONS),
                          '-o', str(tmp_path / 'bag')], capture_output=True, text=True,
                         env=env, timeout=120)
    assert out.returncode == 0, out.stderr
    assert records(tmp_path / 'bag')[0].library.startswith('rosbags')
    # asked for it, foxglove is a usage error there
    out = subprocess.run([sys.executable, '-c', WITHOUT_FOXGLOVE, 'convert', str(ACTIONS),
                          '-o', str(tmp_path / 'other')], capture_output=True, text=True,
                         env={**env, WRITER: 'foxglove'}, timeout=120)
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        'roby-log-bridge: error: ROBY_LOG_BRIDGE_MCAP_WRITER=foxglove: '
        'foxglove-sdk is not installed'], out.stderr
    assert not (tmp_path / 'other').exists()


def test_by_default_foxglove_writes_mcap_and_rosbags_sqlite3(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != WRITER}
    assert cli('convert', ACTIONS, '-o', tmp_path / 'bag', env=env).returncode == 0
    assert records(tmp_path / 'bag')[0].library.startswith('foxglove-sdk')
    out = cli('convert', ACTIONS, '-o', tmp_path / 'db', '--storage', 'sqlite3',
              env={**env, WRITER: 'foxglove'})
    assert out.returncode == 0, out.stderr
    assert [p.suffix for p in (tmp_path / 'db').iterdir() if p.name != 'metadata.yaml'] == \
        ['.db3']


@pytest.mark.parametrize('choice', ['rust', 'Foxglove', ' '])
def test_an_unknown_mcap_writer_is_a_usage_error(tmp_path, choice):
    out = cli('convert', ACTIONS, '-o', tmp_path / 'bag', env={**os.environ, WRITER: choice})
    assert out.returncode == 2 and out.stderr.strip().splitlines() == [
        f'roby-log-bridge: error: ROBY_LOG_BRIDGE_MCAP_WRITER={choice!r}: '
        'expected foxglove or rosbags'], out.stderr
    assert not (tmp_path / 'bag').exists()
