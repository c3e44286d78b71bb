# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``current`` on Roby log directory layouts made here, with real logs in them."""

import os
import shutil
import subprocess
import sys

from conftest import corpus_log
from mapped import cli


def roby_log_dir(base, name, logs, age=0):
    """Make a log directory as Roby does: ``logs/<time tag>/<robot>-events.log``."""
    directory = base / name
    directory.mkdir(parents=True)
    for i, log in enumerate(logs):
        path = directory / log
        shutil.copyfile(corpus_log('basic'), path)
        stamp = 1_700_000_000 + age + i * 10
        os.utime(path, (stamp, stamp))
    return directory


def test_current_symlink_and_newest_log(tmp_path):
    logs = tmp_path / 'logs'
    roby_log_dir(logs, '20260101-1200', ['default-events.log'])
    new = roby_log_dir(logs, '20260615-0210', ['old-events.log', 'default-events.log'], 100)
    (new / 'default-events.idx').write_bytes(b'')   # not a log
    (new / 'notes.txt').write_text('x')
    os.symlink('20260615-0210', logs / 'current')
    out = cli('current', logs)
    assert (out.returncode, out.stderr) == (0, '')
    assert out.stdout == f'{new.resolve() / "default-events.log"}\n'
    # what it prints is a log the other commands read (the scripting use)
    info = cli('info', out.stdout.strip(), '--json')
    assert info.returncode == 0
    dir_out = cli('current', logs, '--dir')
    assert dir_out.stdout == f'{new.resolve()}\n'


def test_current_default_dir_and_log_dir_itself(tmp_path):
    logs = tmp_path / 'logs'
    only = roby_log_dir(logs, 'current', ['robot-events.log'])   # a real dir, no symlink
    out = cli('current', cwd=tmp_path)
    assert (out.returncode, out.stdout) == (0, f'{only.resolve() / "robot-events.log"}\n')
    # given the log directory itself
    out = cli('current', only)
    assert out.stdout == f'{only.resolve() / "robot-events.log"}\n'
    # a newer log started in it is the current one
    later = only / 'second-events.log'
    shutil.copyfile(corpus_log('basic'), later)
    assert cli('current', logs).stdout == f'{later.resolve()}\n'


def test_no_current_log(tmp_path):
    empty = tmp_path / 'logs'
    empty.mkdir()
    out = cli('current', empty)
    assert out.returncode == 1 and len(out.stderr.splitlines()) == 1
    assert 'no *-events.log' in out.stderr and str(empty) in out.stderr
    out = cli('current', tmp_path / 'missing')
    assert out.returncode == 1 and 'not a directory' in out.stderr
    dangling = tmp_path / 'dangling'
    dangling.mkdir()
    os.symlink('gone', dangling / 'current')
    out = cli('current', dangling)
    assert out.returncode == 1 and len(out.stderr.splitlines()) == 1
    assert 'dangling' in out.stderr


def test_a_path_holding_a_newline_is_refused(tmp_path):
    """For ``$(roby-log-bridge current)``: one line that is the path, or none and exit 1."""
    odd = roby_log_dir(tmp_path / 'logs', 'run\nof today', ['robot-events.log'])
    for extra, path in (((), odd / 'robot-events.log'), (('--dir',), odd)):
        out = cli('current', odd, *extra)
        assert (out.returncode, out.stdout) == (1, '')
        assert out.stderr == (f'roby-log-bridge: error: {str(path).replace(chr(10), "[nl]")}'
                              ': the path holds a newline: a script cannot read it back '
                              'from the output; rename it\n').replace('[nl]', '\\n')


def test_a_path_of_bytes_that_are_no_utf8_is_printed_as_it_is(tmp_path):
    raw = os.fsencode(tmp_path) + b'/logs/\xff\xfe run'
    os.makedirs(raw)
    shutil.copyfile(corpus_log('basic'), raw + b'/robot-events.log')
    out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'current', raw],
                         capture_output=True, timeout=60,
                         env={**os.environ, 'PYTHONIOENCODING': 'utf-8'})   # strict
    assert (out.returncode, out.stdout, out.stderr) == (0, raw + b'/robot-events.log\n', b'')
