# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Index files: ours against Roby's, checked by Ruby's Marshal; validity; seeking."""

import os
import resource
import shutil
import struct
import subprocess
import sys

import pytest

from conftest import corpus_log
from roby_log_bridge.droby.canonical import to_canonical
from roby_log_bridge.errors import IndexFileError
from roby_log_bridge.logfile import (
    LogReader, build_index, index_path_for, read_index, write_index,
)
from strict import first_difference
from test_marshal_oracle import ruby_canonical


def test_rebuilt_index_has_the_entries_of_robys(any_scenario):
    ours = build_index(LogReader(any_scenario['log']))
    theirs = read_index(any_scenario['idx'])
    assert len(ours.entries) == len(theirs.entries) == any_scenario['expected']['index'][
        'cycle_count']
    assert first_difference(to_canonical(ours.entries), to_canonical(theirs.entries)) is None


def test_ruby_reads_our_index_as_robys(ruby, any_scenario, tmp_path):
    path = tmp_path / 'ours.idx'
    write_index(build_index(LogReader(any_scenario['log'])), path)
    ours = ruby_canonical(ruby, path, 16)
    theirs = ruby_canonical(ruby, any_scenario['idx'], 16)
    assert len(ours) == len(theirs)
    diffs = [first_difference(a, b) for a, b in zip(ours, theirs)]
    assert not any(diffs), next(d for d in diffs if d)


def test_validity_follows_size_and_mtime(any_scenario, tmp_path):
    exp = any_scenario['expected']['index']
    log = tmp_path / 'x.log'
    shutil.copyfile(any_scenario['log'], log)
    idx = read_index(any_scenario['idx'])
    assert (idx.file_size, [idx.mtime_sec, idx.mtime_nsec]) == (
        exp['file_size'], exp['file_mtime'])
    assert not idx.valid_for(log)  # a copy has a new mtime: stale, as Roby says
    os.utime(log, ns=(idx.mtime_sec * 10**9 + idx.mtime_nsec,) * 2)
    assert idx.valid_for(log)
    with open(log, 'ab') as io:
        io.write(b'\0')
    assert not idx.valid_for(log)


def test_written_index_is_valid_for_its_log(any_scenario, tmp_path):
    log = tmp_path / 'y.log'
    shutil.copyfile(any_scenario['log'], log)
    write_index(build_index(LogReader(log)), index_path_for(log))
    assert read_index(tmp_path / 'y.idx').valid_for(log)


def test_seek_by_cycle_and_time(any_scenario):
    idx = read_index(any_scenario['idx'])
    reader = LogReader(any_scenario['log'])
    per_cycle = any_scenario['expected']['per_cycle']
    k = len(per_cycle) // 2
    cycle = next(reader.cycles(start_pos=idx.positions()[k], start_index=k))
    assert (cycle.index, cycle.pos, len(cycle.messages)) == (
        k, per_cycle[k]['file_pos'], per_cycle[k]['message_count'])
    starts = [sec + usec / 1e6 for sec, usec in (p['info']['start'] for p in per_cycle)]
    for t in (starts[k], starts[k] + 2e-6, 0):   # the first cycle, in log order, from t on
        assert idx.cycle_at_time(t) == next(
            (i for i, start in enumerate(starts) if start >= t), len(starts))


# the header of an index of a 1000-byte log
HEADER = struct.pack('<QLL', 1000, 0, 0)


@pytest.mark.parametrize('data, message', [
    (b'short', 'shorter than its 16-byte header'),
    (HEADER + b'\x05\x00\x00\x00\x04\x08', 'ends inside an entry'),
    (HEADER + b'\x04\x00\x00\x00\x04\x08i\x06', 'index entry is not a cycle Hash'),
    (b'\0' * 16 + b'\x05\x00\x00\x00\x04\x08', 'more than its cycles can need'),
])
def test_bad_index_files(tmp_path, data, message):
    path = tmp_path / 'bad.idx'
    path.write_bytes(data)
    with pytest.raises(IndexFileError, match=message):
        read_index(path)
    with pytest.raises(IndexFileError, match='cannot read index'):
        read_index(tmp_path / 'missing.idx')


def test_an_entry_past_the_expansion_bound_is_refused(ruby, tmp_path):
    """An index entry is decoded with the chunks' bound: a link bomb in it is an error."""
    entry = subprocess.run(
        [ruby, '-e', 'v = [1]; 7.times { v = [v] * 10 }; print Marshal.dump(pos: 0, x: v)'],
        capture_output=True, check=True).stdout
    assert len(entry) < 200   # 10 million values once its links are expanded
    path = tmp_path / 'bomb.idx'
    path.write_bytes(HEADER + len(entry).to_bytes(4, 'little') + entry)
    with pytest.raises(IndexFileError, match='index entry cannot be decoded: the chunk expands '
                                             'to more than'):
        read_index(path)


@pytest.mark.parametrize('command', ['info', 'stats'])
def test_a_huge_stale_index_is_not_read(tmp_path, command):
    """A stale index costs one header, whatever its size (here 8 GiB, sparse)."""
    log = tmp_path / 'run.log'
    shutil.copyfile(corpus_log('basic'), log)
    with open(tmp_path / 'run.idx', 'wb') as io:
        io.truncate(8 << 30)

    def limit_memory():
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
    out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', command, str(log)],
                         capture_output=True, text=True, timeout=60, preexec_fn=limit_memory)
    assert (out.returncode, out.stderr) == (0, ''), out.stderr
    if command == 'info':
        assert 'stale' in out.stdout
