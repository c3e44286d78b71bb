# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``repair``: Roby's truncation of a partly written log, and corrupt cycles dropped."""

import json
import subprocess
import sys

import pytest

from conftest import corpus_log, DATA, ORACLE, OTHER_SCENARIOS, SCENARIOS
from mapped import cli
from roby_log_bridge.logfile import LogReader, read_index


def chunks(path):
    return [payload for _, _, payload in LogReader(path).chunks()]


def ruby_loads(ruby, path):
    """Return Ruby's Marshal.load of every cycle chunk of a log (canonical JSON lines)."""
    out = subprocess.run([ruby, str(ORACLE / 'canonical.rb'), str(path), '11'],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout.splitlines()[1:]   # after the options header


def damaged_copy(tmp_path, name, cut=0, corrupt=()):
    """Copy a corpus log, its chunks ``corrupt`` damaged, its last ``cut`` bytes removed."""
    src = corpus_log(name)
    data = bytearray(src.read_bytes())
    for index, pos, _ in LogReader(src).chunks():
        if index in corrupt:
            data[pos + 6:pos + 8] = b'\xff\xff'   # no Marshal type byte is 0xff
    log = tmp_path / f'{name.replace("/", "_")}.log'
    log.write_bytes(bytes(data[:len(data) - cut]))
    return log


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_a_partly_written_log_is_truncated_and_kept_as_broken(ruby, tmp_path, name):
    original = chunks(corpus_log(name))
    log = damaged_copy(tmp_path, name, cut=len(original[-1]) // 2)
    before = log.read_bytes()
    out = cli('repair', log)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / f'{log.name}.broken').read_bytes() == before
    kept = len(original) - 1
    assert chunks(log) == original[:kept]
    lines = out.stdout.splitlines()
    assert lines[0] == 'last chunk(s) in the file seem to have only been partially written.'
    assert lines[1] == (f'truncating at {log.stat().st_size} out of {len(before)} '
                        f'(removing {len(before) - log.stat().st_size} bytes)')
    assert lines[2].startswith('the repaired file ends at ')
    assert lines[3] == f"the original has been saved as '{log}.broken'"
    # the index is rebuilt and valid for the repaired log
    index = read_index(log.with_suffix('.idx'))
    assert index.valid_for(log) and len(index.entries) == kept
    assert json.loads(cli('info', log, '--json').stdout)['index'] == 'valid'
    # Ruby's own Marshal reads every kept chunk as it read them in the original
    assert ruby_loads(ruby, log) == ruby_loads(ruby, corpus_log(name))[:kept]


def test_nothing_to_repair_changes_nothing(tmp_path):
    log = damaged_copy(tmp_path, 'basic')
    out = cli('repair', log)
    assert out.returncode == 0 and 'nothing to repair' in out.stdout
    assert sorted(p.name for p in tmp_path.iterdir()) == [log.name]


def test_an_earlier_broken_copy_is_never_replaced(tmp_path):
    log = damaged_copy(tmp_path, 'basic', cut=10)
    before = log.read_bytes()
    (tmp_path / f'{log.name}.broken').write_bytes(b'an earlier original')
    out = cli('repair', log)
    assert out.returncode == 1 and out.stdout == ''
    assert out.stderr.count('\n') == 1 and 'never replaced' in out.stderr
    assert log.read_bytes() == before
    assert (tmp_path / f'{log.name}.broken').read_bytes() == b'an earlier original'


def test_corrupt_cycles_are_dropped_into_another_file(ruby, tmp_path):
    name = 'roby-testsuite/test_task__TC_Task_test_emergency_termination_fails'
    original = chunks(corpus_log(name))
    log = damaged_copy(tmp_path, name, cut=3, corrupt={1, 3})
    before = log.read_bytes()
    # without --skip-corrupt: one line naming the first corrupt cycle, nothing written
    out = cli('repair', log)
    assert out.returncode == 1 and out.stderr.count('\n') == 1
    assert 'cycle 1 cannot be decoded' in out.stderr and '--skip-corrupt' in out.stderr
    assert cli('repair', log, '--skip-corrupt').returncode == 2
    fixed = tmp_path / 'fixed.log'
    out = cli('repair', log, '--skip-corrupt', '-o', fixed)
    assert out.returncode == 0, out.stderr
    positions = [pos for _, pos, _ in LogReader(corpus_log(name)).chunks()]
    dropped = [line for line in out.stdout.splitlines() if line.startswith('dropping')]
    assert len(dropped) == 2
    assert f'at byte {positions[1] + 6}: cycle 1 ' in dropped[0]
    assert f'at byte {positions[3] + 6}: cycle 3 ' in dropped[1]
    kept = [c for i, c in enumerate(original[:-1]) if i not in (1, 3)]
    assert chunks(fixed) == kept
    assert log.read_bytes() == before   # the original is left as it is
    assert read_index(tmp_path / 'fixed.idx').valid_for(fixed)
    oracle = ruby_loads(ruby, corpus_log(name))
    assert ruby_loads(ruby, fixed) == [c for i, c in enumerate(oracle[:-1]) if i not in (1, 3)]


def test_repair_never_replaces_its_input_or_an_unknown_file(tmp_path):
    log = damaged_copy(tmp_path, 'basic', cut=10)
    before = log.read_bytes()
    other = tmp_path / 'notes.txt'
    other.write_text('precious')
    for out, extra in ((log, ['--overwrite']), (other, ['--overwrite']), (other, [])):
        result = cli('repair', log, '--skip-corrupt', '-o', out, *extra)
        assert result.returncode == 1 and result.stdout == '', result
        assert result.stderr.count('\n') == 1
    assert log.read_bytes() == before and other.read_text() == 'precious'
    # an earlier repaired log may be replaced
    first = cli('repair', log, '--skip-corrupt', '-o', tmp_path / 'r.log')
    again = cli('repair', log, '--skip-corrupt', '-o', tmp_path / 'r.log', '--overwrite')
    assert first.returncode == again.returncode == 0
    assert chunks(tmp_path / 'r.log') == chunks(DATA / 'basic' / 'basic.log')[:-1]


def _writer(log, script):
    """Start a Python process writing ``log`` (``script`` with ``log`` bound); wait for it."""
    proc = subprocess.Popen([sys.executable, '-c', f'import os, sys, time\nlog = {str(log)!r}\n'
                             + script], stdout=subprocess.PIPE, stdin=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline() == 'ready\n'
    return proc


@pytest.mark.parametrize('how', ['held open', 'growing'])
@pytest.mark.parametrize('args', [[], ['--skip-corrupt', '-o', 'out.log']])
def test_a_log_still_being_written_is_never_repaired(tmp_path, how, args):
    """
    A log its writer still appends to is refused in one line, left as it is.

    Before, it was truncated under the writer, which went on at its own
    offset: a hole of zeros (``truncating at 47469873 out of 41186530``).
    Held open for writing (as Roby holds its log), or appended to by a
    writer that reopens it each time (unseen in /proc: its size changes).
    """
    whole = corpus_log('failure').read_bytes()
    log = damaged_copy(tmp_path, 'failure', cut=len(whole) // 2)
    rest = whole[len(log.read_bytes()):]
    if how == 'held open':
        script = "io = open(log, 'ab')\nprint('ready', flush=True)\nsys.stdin.read()\n"
    else:
        script = (f'rest = {rest!r}\nprint("ready", flush=True)\n'
                  'for i in range(len(rest)):\n'
                  '    with open(log, "ab") as io:\n'
                  '        io.write(rest[i:i + 1])\n'
                  '    time.sleep(0.0005)\n')
    proc = _writer(log, script)
    try:
        before = log.stat().st_size
        out = cli('repair', log, *[tmp_path / a if a.endswith('.log') else a for a in args])
        assert out.returncode == 1, out.stdout
        assert len(out.stderr.splitlines()) == 1, out.stderr
        assert out.stderr.startswith(f'roby-log-bridge: error: {log}: '), out.stderr
        assert 'a log still being written is not repaired' in out.stderr
        assert f'process {proc.pid}' in out.stderr or how == 'growing', out.stderr
    finally:
        proc.kill()
        proc.wait()
    data = log.read_bytes()
    assert len(data) >= before and data == whole[:len(data)]   # never cut, no hole
    assert sorted(p.name for p in tmp_path.iterdir()) == [log.name]
