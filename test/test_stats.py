# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``stats`` against what Roby's ``roby-log stats`` printed for the corpus."""

import datetime
import json
import os
import pathlib
import re
import shutil
import struct
import subprocess
import sys
import tempfile

import pytest

from conftest import corpus_log, DATA, OTHER_SCENARIOS
from content import MUTATE, mutate
from mapped import cli
from roby_log_bridge.logfile import LogReader, read_index, write_index
from roby_log_bridge.logfile.index import build_index
from roby_log_bridge.ruby_marshal.types import Symbol

# Logs for which Roby's own output is in the folder (roby-log-stats.txt: the
# stdout of `roby-log stats LOG --save CSV`, merged with Roby's stderr, whose
# only line is its "rebuilding index file" warning; roby-log-stats.csv: CSV).
WITH_ROBY_OUTPUT = sorted(p.parent.name for p in DATA.glob('*/roby-log-stats.txt'))
ROBY_WARNING = 'Roby[WARN]: rebuilding index file for '


def roby_output(name):
    """Return Roby's stdout (without its stderr chatter) and its CSV file."""
    text = (DATA / name / 'roby-log-stats.txt').read_text()
    lines = text.splitlines(keepends=True)
    assert lines[0].startswith(ROBY_WARNING)   # stderr, not the report
    return ''.join(lines[1:]), (DATA / name / 'roby-log-stats.csv').read_text()


def stats(*args, tz='UTC'):
    # The corpus was written with TZ=UTC: its CSV hours equal the to_hms
    # hours modulo 24 (test_corpus_timezone_is_utc); Roby prints local time.
    return cli('stats', *args, env={**os.environ, 'TZ': tz})


def test_corpus_has_roby_output():
    assert len(WITH_ROBY_OUTPUT) == 7


def test_corpus_timezone_is_utc():
    for name in WITH_ROBY_OUTPUT:
        text, csv = roby_output(name)
        hours_since_epoch = int(text.split(' between ')[1].split(':')[0])
        assert int(csv[:2]) == hours_since_epoch % 24


@pytest.mark.parametrize('name', WITH_ROBY_OUTPUT)
def test_stats_is_roby_byte_for_byte(name, tmp_path):
    text, csv = roby_output(name)
    out = stats(corpus_log(name))
    assert (out.returncode, out.stderr) == (0, '')
    assert out.stdout == text + csv
    saved = tmp_path / 'out.csv'
    out = stats(corpus_log(name), '--save', saved)
    assert (out.returncode, out.stderr) == (0, '')
    assert out.stdout == text    # the header line stays on stdout, as with Roby
    assert saved.read_text() == csv


def test_stats_prints_local_time():
    """The CSV times are local (Roby's strftime on a local Time); to_hms is not."""
    text, csv = roby_output('basic')
    out = stats(corpus_log('basic'), tz='Asia/Kolkata')
    assert out.returncode == 0
    header_and_summary, rows = out.stdout[:len(text)], out.stdout[len(text):]
    assert header_and_summary == text
    shift = datetime.timedelta(hours=5, minutes=30)
    for ours, roby in zip(rows.splitlines(), csv.splitlines(), strict=True):
        utc = datetime.datetime.strptime(roby[:12], '%H:%M:%S.%f')
        assert ours[:12] == (utc + shift).strftime('%H:%M:%S.%f')[:12]
        assert ours[12:] == roby[12:]


def test_stats_reads_a_valid_index_and_writes_nothing(tmp_path):
    """Roby uses the index when it is valid; a stale one is rebuilt in memory only."""
    log = tmp_path / 'run.log'
    shutil.copyfile(corpus_log('basic'), log)
    shutil.copyfile(corpus_log('basic').with_suffix('.idx'), tmp_path / 'run.idx')
    before = sorted(os.listdir(tmp_path)), (tmp_path / 'run.idx').read_bytes()
    text, csv = roby_output('basic')
    assert stats(log).stdout == text + csv       # stale index: rebuilt in memory
    assert (sorted(os.listdir(tmp_path)), (tmp_path / 'run.idx').read_bytes()) == before
    # a valid index is what is reported, as Roby does (here: its first 3 cycles)
    index = build_index(LogReader(log))
    index.entries = index.entries[:3]
    write_index(index, tmp_path / 'run.idx')
    assert read_index(tmp_path / 'run.idx').valid_for(log)
    out = stats(log)
    assert out.stdout.startswith('3 cycles between ')
    assert out.stdout.splitlines()[4:] == csv.splitlines()[:3]


@pytest.mark.parametrize('field, value', [
    ('start', 5), ('start', [1, 2, 3]), ('start', 'x'), ('start', [2 ** 70, 10 ** 20]),
    ('start', [float('nan'), 0]), ('end', 'abc'), ('gc', 'zz'), ('gc_total_time', 'x'),
    ('actual_start', 1e300), ('utime', float('inf')), ('end', 2 ** 1000), ('end', 1e308),
    ('end', -1e308), ('utime', 1e308), ('stime', 10 ** 400), ('log_queue_size', 2 ** 70)],
    ids=lambda v: repr(v)[:12])
def test_stats_on_an_index_whose_entries_lie(tmp_path, field, value):
    """A figure of the wrong type or out of range is a one-line error, not a traceback."""
    log = tmp_path / 'run.log'
    shutil.copyfile(corpus_log('basic'), log)
    index = build_index(LogReader(log))
    index.entries[1][Symbol(field)] = value
    write_index(index, tmp_path / 'run.idx')
    assert read_index(tmp_path / 'run.idx').valid_for(log)
    for args in [(), ('--json',)]:
        out = stats(log, *args)
        assert out.returncode == 1 and len(out.stderr.splitlines()) == 1, out.stderr
        assert out.stderr.startswith(f'roby-log-bridge: error: {log} at byte '
                                     f'{index.entries[1]["pos"]}: cycle 1 has '), out.stderr
        assert f' {field} in its cycle_end timing information' in out.stderr, out.stderr


def test_text_and_json_name_the_first_bad_cycle_at_one_offset(ruby, tmp_path):
    """
    Cycle 3's gc (read for its CSV line) and cycle 7's utime (read for the summary) lie.

    Both reports are of the three cycles before the first bad one, and name it.
    """
    first = mutate(ruby, 'basic', tmp_path / 'gc.log', 'cycle_info_at', 3, 'gc', 'string')
    log = tmp_path / 'run.log'
    subprocess.run([ruby, str(MUTATE), str(first), str(log), 'cycle_info_at', '7', 'utime',
                    'string'], check=True, capture_output=True, timeout=120)
    pos = [pos for _, pos, _ in LogReader(log).chunks()][3]
    said = (f'roby-log-bridge: error: {log} at byte {pos}: cycle 3 has a String as gc in its '
            'cycle_end timing information')
    text, csv = roby_output('basic')
    save = tmp_path / 'lines.csv'
    for args in [(), ('--json',), ('--save', save)]:
        out = stats(log, *args)
        assert (out.returncode, out.stderr.splitlines()) == (1, [said]), args
    report = json.loads(stats(log, '--json').stdout)
    assert report['cycles'] == len(report['per_cycle']) == 3
    lines = stats(log).stdout.splitlines()
    assert lines[0].startswith('3 cycles between ') and lines[4:] == csv.splitlines()[:3]
    assert save.read_text().splitlines() == csv.splitlines()[:3]


def test_stats_json():
    text, csv = roby_output('failure')
    out = stats(corpus_log('failure'), '--json')
    assert out.returncode == 0
    report = json.loads(out.stdout)
    assert report['cycles'] == len(csv.splitlines()) == len(report['per_cycle'])
    assert f"{report['log_events']} log events" in text
    assert f"(min: {report['events_per_cycle']['min']}, " \
           f"max: {report['events_per_cycle']['max']})" in text
    assert f"{round(report['real_time'], 2):.2f}s real" in text
    rows = [line.split(' ')[1].split(',') for line in csv.splitlines()]
    assert [r['live_object_count'] for r in report['per_cycle']] == [int(r[11]) for r in rows]
    assert [r['cycle_index'] for r in report['per_cycle']] == [int(r[0]) for r in rows]


@pytest.mark.parametrize('name', OTHER_SCENARIOS)
def test_stats_on_other_corpora(name):
    expected = json.loads((DATA / name / 'expected.json').read_text())
    out = stats(corpus_log(name))
    assert (out.returncode, out.stderr) == (0, '')
    lines = out.stdout.splitlines()
    assert lines[0].startswith(f"{expected['cycle_count']} cycles between ")
    assert len(lines) == 4 + expected['cycle_count']


def test_damaged_log_reports_its_complete_cycles(tmp_path):
    text, csv = roby_output('basic')
    cut = tmp_path / 'cut.log'
    data = corpus_log('basic').read_bytes()
    cut.write_bytes(data[:-10])
    out = stats(cut)
    assert out.returncode == 1
    err = out.stderr.strip().splitlines()
    assert len(err) == 1 and str(cut) in err[0] and 'at byte' in err[0]
    lines = out.stdout.splitlines()
    assert lines[0].startswith('13 cycles between ')
    assert lines[4:] == csv.splitlines()[:13]


def test_bad_input_and_usage(tmp_path):
    notlog = tmp_path / 'x.log'
    notlog.write_text('hello')
    out = stats(notlog)
    assert out.returncode == 1 and len(out.stderr.splitlines()) == 1
    assert str(notlog) in out.stderr and 'at byte 0' in out.stderr
    out = stats(corpus_log('basic'), '--save', tmp_path / 'no' / 'such' / 'dir.csv')
    assert out.returncode == 1 and 'cannot write the CSV' in out.stderr
    assert len(out.stderr.splitlines()) == 1
    assert stats().returncode == 2


def test_empty_log_and_missing_timings(tmp_path):
    """A log without cycles, as Roby; a cycle without its timings is an error at its offset."""
    log = tmp_path / 'run.log'
    reader = LogReader(corpus_log('basic'))
    log.write_bytes(corpus_log('basic').read_bytes()[:reader.data_pos])
    out = stats(log)
    assert (out.returncode, out.stdout, out.stderr) == (0, 'empty log file\n', '')
    shutil.copyfile(corpus_log('basic'), log)
    index = build_index(LogReader(log))
    del index.entries[3][next(k for k in index.entries[3] if k == 'gc')]
    write_index(index, tmp_path / 'run.idx')
    out = stats(log)
    assert out.returncode == 1
    assert out.stderr.splitlines() == [
        f'roby-log-bridge: error: {log} at byte {index.entries[3]["pos"]}: cycle 3 has no '
        'gc in its cycle_end timing information']
    _, csv = roby_output('basic')
    assert out.stdout.splitlines()[4:] == csv.splitlines()[:3]


@pytest.mark.parametrize('field, value, cycle', [
    ('end', 'bignum', 13), ('end', 'max_float', 13), ('end', 'min_float', 13),
    ('utime', 'max_float', 0), ('utime', 'min_float', 0), ('utime', 'huge', 0),
    ('cycle_index', 'huge', None)])
def test_stats_on_absurd_timings_logged(ruby, tmp_path, field, value, cycle):
    """
    Valid Marshal with figures no Roby run logs (in every cycle_end): one line, exit 1.

    Roby would print 2**1000 s or 1e308 s in full, then fail on Infinity
    (its CPU-use ratio has no '%i'): such a report is refused, as an
    out-of-range actual_start is. ``--json`` fails in the same way.
    """
    log = mutate(ruby, 'basic', tmp_path / 'absurd.log', 'cycle_info', field, value)
    for args in [(), ('--json',)]:
        out = stats(log, *args)
        assert out.returncode == 1 and len(out.stderr.splitlines()) == 1, out.stderr
        who = 'a cycle' if cycle is None else 'cycle '
        assert out.stderr.startswith(f'roby-log-bridge: error: {log} at byte '), out.stderr
        assert f'{who}' in out.stderr and f' has an out-of-range {field} in its cycle_end ' \
            'timing information' in out.stderr, out.stderr


def _lying_index(log, idx, entries):
    """Write ``idx``: the header of ``log`` (its size and mtime) and these entries."""
    index = build_index(LogReader(log))
    index.entries = entries(index.entries)
    write_index(index, idx)
    size, sec, nsec = struct.unpack('<QLL', idx.read_bytes()[:16])
    assert (size, sec * 10 ** 9 + nsec) == (os.path.getsize(log), os.stat(log).st_mtime_ns)


def _limited(limit, *args):
    """
    Run ``stats ARGS`` with an address space limit; return (result, its peak RSS MiB).

    The peak is the high-water mark of the child's own memory (VmHWM, read by
    it at its end): its ru_maxrss (os.wait4) also counts the pages of this
    process it held between fork and exec, as large as the test process has
    grown, and RUSAGE_CHILDREN's is the largest of every child so far.
    """
    code = ('import resource, sys; resource.setrlimit(resource.RLIMIT_AS, (%d, %d))\n'
            'from roby_log_bridge.cli import main\n'
            'try:\n    status = main(sys.argv[2:])\n'
            'finally:\n    open(sys.argv[1], "w").write(open("/proc/self/status").read())\n'
            'sys.exit(status)' % (limit, limit))
    with tempfile.TemporaryDirectory() as tmp:
        status = pathlib.Path(tmp) / 'status'
        result = subprocess.run([sys.executable, '-c', code, status, 'stats', *map(str, args)],
                                capture_output=True, text=True, timeout=120,
                                env={**os.environ, 'TZ': 'UTC'})
        peak_kib = re.search(r'^VmHWM:\s+(\d+) kB$', status.read_text(), re.M)[1]
    return result, int(peak_kib) / 1024


def test_stats_on_an_index_of_more_entries_than_its_log_holds(tmp_path):
    """
    300,000 entries for a 14-cycle log (its size and mtime right): the log is read.

    An index is a hint: one larger than its log can need is not that log's
    (it cost 2.1 GB, a MemoryError under 2 GiB); an entry out of log order
    neither. A warning says so, the report is Roby's.
    """
    text, csv = roby_output('basic')
    log = tmp_path / 'run.log'
    shutil.copyfile(corpus_log('basic'), log)
    _lying_index(log, tmp_path / 'run.idx', lambda entries: entries)
    with open(tmp_path / 'run.idx', 'r+b') as io:   # 150,000 entries in the same header
        io.seek(16)
        io.write(io.read() * (150_000 // 14))
    out, peak = _limited(2 ** 30, log)
    assert out.returncode == 0, out.stderr
    assert out.stdout == text + csv
    assert out.stderr.splitlines() == [
        f'roby-log-bridge: warning: {tmp_path / "run.idx"} at byte 0: '
        f'{os.path.getsize(tmp_path / "run.idx")} bytes of index for a log of '
        f'{os.path.getsize(log)} bytes: more than its cycles can need: the log was read instead']
    assert peak < 512, peak
    for lie in (lambda entries: entries[:3] + entries[2:],            # a cycle twice
                lambda entries: entries[:2] + [{**entries[2], Symbol('pos'): 2 ** 1000}]):
        _lying_index(log, tmp_path / 'run.idx', lie)
        out = stats(log)
        assert (out.returncode, out.stdout) == (0, text + csv), out.stderr
        assert len(out.stderr.splitlines()) == 1 and 'index entry whose pos is not a ' \
            "cycle offset after the previous one's" in out.stderr, out.stderr
