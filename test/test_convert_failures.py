# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A bag under its name is complete: output failures, exceptions and signals.

exit 0: every message; exit 1 for bad input: every complete cycle before the
damage; an output failure: nothing at all; exit 130: a valid bag or nothing.
"""

import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import corpus_log, DATA
from logtools import repeat_log
from mapped import cli
from roby_log_bridge.bag.convert import convert
from roby_log_bridge.errors import OutputError
from roby_log_bridge.ruby_marshal import compiled
from test_convert import read_mcap, read_rosbags

ACTIONS = DATA / 'actions' / 'actions.log'


def mount_tmpfs(path, options):
    """Mount a tmpfs (root only, as in CI); skip with the reason elsewhere."""
    path.mkdir()
    out = subprocess.run(['mount', '-t', 'tmpfs', '-o', options, 'tmpfs', str(path)],
                         capture_output=True, text=True)
    if out.returncode != 0:
        pytest.skip(f'cannot mount a tmpfs ({options}): {out.stderr.strip()}')
    return path


def unmount(path):
    """Unmount, lazily if a file is still open there (never leave a mount behind)."""
    if subprocess.run(['umount', str(path)]).returncode != 0:
        subprocess.run(['umount', '-l', str(path)], check=True)


@pytest.fixture
def tmpfs(tmp_path):
    """Give a function mounting a new tmpfs with the given options (all unmounted after)."""
    mounts = []

    def mount(options):
        mounts.append(mount_tmpfs(tmp_path / f'fs{len(mounts)}', options))
        return mounts[-1]
    try:
        yield mount
    finally:
        for path in mounts:
            unmount(path)


@pytest.fixture
def small_disk(tmpfs):
    """Give a 128 KiB file system, to fill."""
    return tmpfs('size=128k')


@pytest.fixture
def tiny_disk(tmpfs):
    """Give a file system of one 4 KiB page, smaller than any output of a real log."""
    return tmpfs('size=4k')


@pytest.mark.parametrize('command, option, name', [
    ('stats', '--save', 'x.csv'), ('timepoints', '--flamegraph', 'x.html'),
    ('timepoints', '--ctf', 'trace'), ('timeline', '-o', 'x.html')])
def test_every_writer_leaves_nothing_on_a_full_disk(tmp_path, tiny_disk, command,
                                                    option, name):
    # logs whose outputs are larger than the disk (a CSV of 26 kB, pages of 15 to 90 kB)
    log = corpus_log('timepoints') if command == 'timepoints' \
        else repeat_log(ACTIONS, tmp_path / 'big.log', 20)
    out = cli(command, log, option, tiny_disk / name)
    assert out.returncode == 1 and 'Traceback' not in out.stderr, out.stderr
    assert out.stderr.strip().splitlines()[-1].startswith(
        f'roby-log-bridge: error: {tiny_disk / name}: ')   # the output, not its staging
    assert 'No space left on device' in out.stderr
    assert os.listdir(tiny_disk) == []


def one_line_error(out, *words):
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 1 and 'Traceback' not in out.stderr, out.stderr
    assert len(lines) == 1 and all(w in lines[0] for w in words), lines


@pytest.mark.parametrize('options', [[], ['--no-compress'],
                                     ['--storage-preset-profile', 'fastwrite'],
                                     ['--storage', 'sqlite3'],
                                     ['--storage', 'sqlite3', '--compress']],
                         ids=['mcap-zstd', 'mcap', 'mcap-fastwrite', 'sqlite3', 'sqlite3-zstd'])
@pytest.mark.parametrize('writer', ['foxglove', 'rosbags'])
def test_a_full_disk_leaves_nothing(tmp_path, small_disk, options, writer):
    log = repeat_log(ACTIONS, tmp_path / 'big.log', 20)   # bags of 0.3 to 4 MiB
    out = cli('convert', log, '-o', small_disk / 'bag', *options,
              env={**os.environ, 'ROBY_LOG_BRIDGE_MCAP_WRITER': writer})
    one_line_error(out, str(small_disk / 'bag'), 'No space left on device'
                   if 'sqlite3' not in options else 'disk is full')
    assert os.listdir(small_disk) == []
    st = os.statvfs(small_disk)
    assert st.f_bfree == st.f_blocks   # the space is given back


def test_a_full_disk_leaves_no_half_index(tmp_path, small_disk):
    log = repeat_log(ACTIONS, tmp_path / 'big.log', 20)
    out = cli('rebuild-index', log, '-o', small_disk / 'big.idx')
    one_line_error(out, str(small_disk / 'big.idx'), 'No space left on device')
    assert os.listdir(small_disk) == []


def test_a_read_only_file_system(tmpfs):
    mount = tmpfs('ro,size=16k')
    one_line_error(cli('convert', ACTIONS, '-o', mount / 'bag'), 'cannot write here',
                   'Read-only file system')
    one_line_error(cli('rebuild-index', ACTIONS, '-o', mount / 'x.idx'), 'cannot write here')


def test_an_exception_leaves_no_bag(tmp_path):
    """What ends a conversion other than bad input or a stop request: no bag at all."""
    def boom(_):
        raise RuntimeError('a bug')
    with pytest.raises(RuntimeError):
        convert([ACTIONS], tmp_path / 'bag', progress=boom)
    # Python's own SIGINT handler for the test: rclpy's, if another test
    # initialized it in this process, would shut down its context instead
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            convert([ACTIONS], tmp_path / 'bag', progress=lambda _: os.kill(
                os.getpid(), signal.SIGINT))
    finally:
        signal.signal(signal.SIGINT, previous)
    assert os.listdir(tmp_path) == []
    # and an earlier bag that --overwrite would have replaced is still there
    convert([DATA / 'basic' / 'basic.log'], tmp_path / 'bag')
    before = read_mcap(tmp_path / 'bag')[0]
    with pytest.raises(RuntimeError):
        convert([ACTIONS], tmp_path / 'bag', overwrite=True, progress=boom)
    assert read_mcap(tmp_path / 'bag')[0] == before
    assert os.listdir(tmp_path) == ['bag']


def test_output_errors_are_output_errors(tmp_path, small_disk):
    """In the library too: an OutputError naming the bag, and nothing left."""
    with pytest.raises(OutputError, match='No space left on device') as err:
        convert([repeat_log(ACTIONS, tmp_path / 'big.log', 20)], small_disk / 'bag')
    assert err.value.path == small_disk / 'bag'
    assert os.listdir(small_disk) == []


def handles_sigterm(pid):
    """Whether a process catches SIGTERM: our main() has started (Python does not)."""
    with open(f'/proc/{pid}/status') as f:
        caught = next(int(line.split()[1], 16) for line in f if line.startswith('SigCgt:'))
    return bool(caught & (1 << (signal.SIGTERM - 1)))


def loading(pid):
    """Whether a process has the compiled decoder mapped: it is importing our modules."""
    with open(f'/proc/{pid}/maps') as f:
        return '_cdecoder' in f.read()


def default_signals():
    """
    In the child before exec: the default disposition of the signals the test sends.

    Whoever started the suite may have left them ignored (``nohup``: SIGHUP; a
    shell's ``&``: SIGINT), and an ignored signal is inherited by exec.
    """
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(signum, signal.SIG_DFL)


def start_convert(log, bag):
    return subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'convert', str(log),
                             '-o', str(bag)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=default_signals)


def check_bag_or_nothing(bag, tmp_path):
    assert not [p for p in os.listdir(tmp_path) if p.endswith('.partial')]
    if bag.exists():
        msgs, summary = read_mcap(bag)
        assert summary.statistics.message_count == len(msgs)
        assert len(read_rosbags(bag)) == len(msgs)


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_signal_at_any_moment(tmp_path, signum):
    assert compiled.AVAILABLE, 'the compiled decoder marks the loading moment: build it'
    log = repeat_log(ACTIONS, tmp_path / 'big.log', 200)
    # immediately after the start: Python's own start-up is still running and the
    # signal has its default effect (the process dies by it: no output either)
    bag = tmp_path / 'at0'
    proc = start_convert(log, bag)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode in (130, -signum) and 'Traceback' not in stderr, stderr
    check_bag_or_nothing(bag, tmp_path)
    # while its modules load (the compiled decoder is mapped, rosbags is to come),
    # as soon as main() runs, then at later moments, up to the middle of converting
    for moment, delay in [(loading, 0.0)] + [(handles_sigterm, d)
                                             for d in (0.0, 0.05, 0.15, 0.3, 0.6)]:
        bag = tmp_path / f'{moment.__name__}{delay}'
        proc = start_convert(log, bag)
        deadline = time.monotonic() + 30
        while not moment(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.0005)
        time.sleep(delay)
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=60)
        lines = stderr.strip().splitlines()
        assert proc.returncode == 130, stderr
        assert len(lines) == 1 and 'interrupted' in lines[0], lines
        check_bag_or_nothing(bag, tmp_path)
        if bag.exists():
            assert 'the bag holds the' in lines[0] and 'Messages:' in stdout


@pytest.mark.parametrize('signum', [signal.SIGHUP, signal.SIGINT])
def test_a_signal_the_caller_ignores_stays_ignored(tmp_path, signum):
    # nohup ignores SIGHUP (a conversion outlives its terminal), a shell's & SIGINT:
    # a conversion started so is not stopped by it (it was: exit 130 under nohup)
    log = repeat_log(ACTIONS, tmp_path / 'big.log', 40)
    bag = tmp_path / 'bag'

    def ignored():
        default_signals()
        signal.signal(signum, signal.SIG_IGN)
    proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'convert', str(log),
                             '-o', str(bag)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, preexec_fn=ignored)
    deadline = time.monotonic() + 30
    while not handles_sigterm(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.0005)
    for _ in range(3):
        time.sleep(0.1)
        proc.send_signal(signum)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert 'interrupted' not in stderr and 'Messages:' in stdout
    whole, _ = read_mcap(bag)
    assert len(whole) == sum(convert([log], tmp_path / 'again').counts.values())
