# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
How a bag is compressed, as rosbag2 does it: zstd MCAP chunks by default, its storage presets.

Read back with mcap (its records and CRCs) and rosbags; each option from the
command line, as users give it.
"""

import os

from backports import zstd
from mcap.records import Chunk, Footer, Message
import pytest
import yaml

from conftest import DATA
from logtools import repeat_log
from mapped import cli
from roby_log_bridge.bag.mcap_options import FASTEST_LEVEL
from test_convert import read_rosbags
from test_convert_foxglove import file_records, mcap_file, records, WRITER

ACTIONS = DATA / 'actions' / 'actions.log'


def convert_cli(log, bag, *options, writer='foxglove'):
    out = cli('convert', log, '-o', bag, *options, env={**os.environ, WRITER: writer})
    assert out.returncode == 0, out.stderr
    return records(bag)   # CRCs checked


def metadata(bag):
    return yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']


@pytest.fixture(scope='module')
def bigger(tmp_path_factory):
    """Return a log of the real cycles of actions.log, 30 times over: 6 MiB of messages."""
    return repeat_log(ACTIONS, tmp_path_factory.mktemp('log') / 'x30.log', 30)


def test_each_choice_holds_the_same_messages(tmp_path):
    bags = {name: convert_cli(ACTIONS, tmp_path / name, *options) for name, options in [
        ('default', []), ('compress', ['--compress']), ('no-compress', ['--no-compress']),
        ('fastwrite', ['--storage-preset-profile', 'fastwrite']),
        ('zstd_fast', ['--storage-preset-profile', 'zstd_fast']),
        ('zstd_small', ['--storage-preset-profile', 'zstd_small'])]}
    messages = bags['default'][2]
    assert messages and all(bag[2] == messages for bag in bags.values())
    for name, (_, summary, _, _) in bags.items():
        compression = {c.compression for c in summary.chunk_indexes}
        assert compression == {'fastwrite': set(), 'no-compress': {''}}.get(name, {'zstd'})
        assert set(metadata(tmp_path / name)['compression_mode']) == set()   # ''


def test_fastwrite_writes_no_chunk_and_no_summary_crc(tmp_path):
    """rosbag2's fastwrite: noChunking, noSummaryCRC."""
    bag = tmp_path / 'bag'
    _, summary, messages, _ = convert_cli(ACTIONS, bag, '--storage-preset-profile', 'fastwrite')
    found = file_records(bag)
    assert not [r for r in found if isinstance(r, Chunk)] and not summary.chunk_indexes
    assert len([r for r in found if isinstance(r, Message)]) == len(messages) > 0
    [footer] = [r for r in found if isinstance(r, Footer)]
    assert footer.summary_crc == 0
    assert len(read_rosbags(bag)) == len(messages)


def test_zstd_small_has_4_mib_chunks_and_the_smallest_bag(tmp_path, bigger):
    sizes, chunks = {}, {}
    for name, options in [('default', []), ('zstd_small', ['--storage-preset-profile',
                                                           'zstd_small']),
                          ('no-compress', ['--no-compress'])]:
        summary = convert_cli(bigger, tmp_path / name, *options)[1]
        sizes[name] = mcap_file(tmp_path / name).stat().st_size
        chunks[name] = [c.uncompressed_size for c in summary.chunk_indexes]
    assert sizes['zstd_small'] < sizes['default'] < sizes['no-compress'] / 5
    # the SDK closes a chunk once past its size: by one message at most (a few kB here)
    assert 1 << 20 < max(chunks['default']) < (1 << 20) + (64 << 10)
    assert 4 << 20 < max(chunks['zstd_small']) < (4 << 20) + (64 << 10)


def test_rosbags_writer_compresses_at_the_same_level(tmp_path):
    """The fallback's chunks are zstd at the SDK's level: the same bytes zstd gives at it."""
    bag = tmp_path / 'bag'
    convert_cli(ACTIONS, bag, writer='rosbags')
    chunks = [r for r in file_records(bag) if isinstance(r, Chunk)]
    assert chunks and {c.compression for c in chunks} == {'zstd'}
    for chunk in chunks:
        raw = zstd.decompress(chunk.data)
        assert zstd.compress(raw, level=FASTEST_LEVEL) == chunk.data
    assert zstd.compress(raw, level=3) != chunk.data   # the level shows in the bytes


def test_sqlite3_stays_uncompressed_unless_asked(tmp_path):
    out = cli('convert', ACTIONS, '-o', tmp_path / 'db', '--storage', 'sqlite3')
    assert out.returncode == 0, out.stderr
    info = metadata(tmp_path / 'db')
    assert (info['compression_mode'], info['compression_format']) == ('', '')
    out = cli('convert', ACTIONS, '-o', tmp_path / 'zdb', '--storage', 'sqlite3', '--compress')
    assert out.returncode == 0, out.stderr
    info = metadata(tmp_path / 'zdb')
    assert (info['compression_mode'], info['compression_format']) == ('message', 'zstd')
    assert read_rosbags(tmp_path / 'zdb') == read_rosbags(tmp_path / 'db')


@pytest.mark.parametrize('options,error', [
    (['--storage', 'sqlite3', '--storage-preset-profile', 'zstd_fast'],
     '--storage-preset-profile zstd_fast: for --storage mcap only'),
    (['--no-compress', '--storage-preset-profile', 'zstd_small'],
     '--no-compress contradicts the storage preset profile zstd_small'),
    (['--compress', '--storage-preset-profile', 'fastwrite'],
     '--compress contradicts the storage preset profile fastwrite'),
])
def test_contradicting_options_are_a_usage_error(tmp_path, options, error):
    out = cli('convert', ACTIONS, '-o', tmp_path / 'bag', *options)
    assert out.returncode == 2 and out.stderr.splitlines() == [f'roby-log-bridge: error: {error}']
    assert not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('options', [['--compress', '--no-compress'],
                                     ['--storage-preset-profile', 'small']])
def test_argparse_refuses_the_others(tmp_path, options):
    out = cli('convert', ACTIONS, '-o', tmp_path / 'bag', *options)
    assert out.returncode == 2 and 'Traceback' not in out.stderr
    assert out.stderr.splitlines()[-1].startswith('roby-log-bridge convert: error: ')
    assert not (tmp_path / 'bag').exists()
