# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""No command destroys a user's file: what convert and rebuild-index may replace."""

import hashlib
import os
import shutil
import signal
import subprocess
import sqlite3

import pytest

from conftest import DATA
from mapped import cli, echo
from roby_log_bridge.errors import OutputError
from roby_log_bridge.logfile import LogReader, build_index, read_index
from roby_log_bridge.logfile.index import plan_index_output, write_index
from test_convert import by_topic, interrupted_convert, read_mcap, read_rosbags

BASIC = DATA / 'basic' / 'basic.log'
EVENTS = DATA / 'events' / 'events.log'


def snapshot(root):
    """Return every path under root with its content digest (links as their target)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = os.path.join(dirpath, name)
            rel = os.path.relpath(path, root)
            if os.path.islink(path):
                out[rel] = 'link:' + os.readlink(path)
            elif os.path.isfile(path):
                out[rel] = hashlib.sha256(open(path, 'rb').read()).hexdigest()
            else:
                out[rel] = 'dir'
    return out


def refused(out, *words):
    """Assert a refusal: exit 1, one line on stderr with the words, no summary."""
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 1, out.stderr
    assert len(lines) == 1 and 'Traceback' not in out.stderr, lines
    for word in words:
        assert word in lines[0], lines
    assert out.stdout == ''


def earlier_bag(tmp_path, name='old', *extra):
    bag = tmp_path / name
    assert cli('convert', BASIC, '-o', bag, *extra).returncode == 0
    return bag


def test_convert_never_replaces_its_input(tmp_path):
    log = tmp_path / 'x.log'
    shutil.copyfile(BASIC, log)
    os.symlink(log, tmp_path / 'alias')
    os.link(log, tmp_path / 'hard.log')
    before = snapshot(tmp_path)
    for out in ('x.log', 'alias', 'hard.log'):
        refused(cli('convert', log, '-o', tmp_path / out, '--overwrite'), 'is the input')
    # the log given through a link, the output by its real name
    refused(cli('convert', tmp_path / 'alias', '-o', log, '--overwrite'), 'is the input')
    assert snapshot(tmp_path) == before


def test_convert_never_replaces_a_directory_holding_an_input(tmp_path):
    d = tmp_path / 'd'
    (d / 'sub').mkdir(parents=True)
    shutil.copyfile(BASIC, d / 'sub' / 'in.log')
    (d / 'notes.txt').write_text('mine')
    os.symlink(d, tmp_path / 'dlink')
    before = snapshot(tmp_path)
    for log, out in [(d / 'sub' / 'in.log', d), (d / 'sub' / 'in.log', d / 'sub'),
                     (tmp_path / 'dlink' / 'sub' / 'in.log', d),
                     (d / 'sub' / 'in.log', tmp_path / 'dlink')]:
        refused(cli('convert', EVENTS, log, '-o', out, '--overwrite'), 'holds the input')
    refused(cli('convert', 'in.log', '-o', '.', '--overwrite', cwd=d / 'sub'),
            'holds the input')
    assert snapshot(tmp_path) == before


def test_overwrite_replaces_only_an_earlier_bag(tmp_path):
    bag = earlier_bag(tmp_path)
    (bag / 'notes.txt').write_text('mine')
    plain = tmp_path / 'plain'
    plain.mkdir()
    (plain / 'data.csv').write_text('1,2')
    (tmp_path / 'empty').mkdir()
    (tmp_path / 'file.txt').write_text('mine')
    db = sqlite3.connect(tmp_path / 'app.db3')
    db.execute('CREATE TABLE accounts (id INTEGER)')
    db.commit()
    db.close()
    fake = tmp_path / 'fake'
    fake.mkdir()
    (fake / 'metadata.yaml').write_text('just: text\n')
    before = snapshot(tmp_path)
    for out, why in [(bag, "not the bag's: notes.txt"), (plain, 'without metadata.yaml'),
                     (tmp_path / 'empty', 'without metadata.yaml'),
                     (tmp_path / 'file.txt', 'not a mcap bag file'),
                     (fake, "not a rosbag2 bag's")]:
        refused(cli('convert', EVENTS, '-o', out, '--overwrite'), 'not an earlier bag', why)
    refused(cli('convert', EVENTS, '-o', tmp_path / 'app.db3', '--overwrite',
                '--storage', 'sqlite3'), 'not a rosbag2 bag')
    for out in (bag, tmp_path / 'file.txt'):   # without --overwrite: never
        refused(cli('convert', EVENTS, '-o', out), 'output exists', '--overwrite')
    refused(cli('convert', EVENTS, '-o', '.', cwd=plain), 'output exists')
    refused(cli('convert', EVENTS, '-o', '.', '--overwrite', cwd=plain),
            'without metadata.yaml')
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize('old_storage', ['mcap', 'sqlite3'])
def test_overwrite_replaces_an_earlier_bag_directory_or_file(tmp_path, old_storage):
    bag = earlier_bag(tmp_path, 'old', '--storage', old_storage)
    out = cli('convert', EVENTS, '-o', bag, '--overwrite')
    assert out.returncode == 0, out.stderr
    assert by_topic(read_mcap(bag)[0]) == by_topic(echo(EVENTS))
    # a bag's single storage file, of the storage being written
    other = earlier_bag(tmp_path, 'other', '--storage', old_storage)
    [storage_file] = [p for p in other.iterdir() if p.name != 'metadata.yaml']
    single = tmp_path / storage_file.name
    shutil.move(storage_file, single)
    shutil.rmtree(other)
    out = cli('convert', EVENTS, '-o', single, '--overwrite', '--storage', old_storage)
    assert out.returncode == 0, out.stderr
    got = read_mcap(single)[0] if old_storage == 'mcap' else read_rosbags(single)
    assert by_topic(got) == by_topic(echo(EVENTS))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(['old', single.name])


def test_symbolic_links_as_output(tmp_path):
    bag = earlier_bag(tmp_path, 'bags')
    os.symlink('bags', tmp_path / 'latest')
    out = cli('convert', EVENTS, '-o', tmp_path / 'latest', '--overwrite')
    assert out.returncode == 0, out.stderr
    assert os.readlink(tmp_path / 'latest') == 'bags'   # the link still names the bag
    assert by_topic(read_mcap(bag)[0]) == by_topic(echo(EVENTS))
    os.symlink('nowhere', tmp_path / 'dangling')
    for extra in ((), ('--overwrite',)):
        refused(cli('convert', EVENTS, '-o', tmp_path / 'dangling', *extra),
                'dangling symbolic link')
    assert os.readlink(tmp_path / 'dangling') == 'nowhere'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bags', 'dangling', 'latest']


def test_rebuild_index_replaces_only_an_index(tmp_path):
    log = tmp_path / 'run.log'
    shutil.copyfile(BASIC, log)
    idx = tmp_path / 'run.idx'
    idx.write_bytes(b'\0' * 16)   # an empty (stale) index: rebuilt in place
    out = cli('rebuild-index', log)
    assert out.returncode == 0, out.stderr
    assert read_index(idx).valid_for(log) and read_index(idx).entries
    (tmp_path / 'notes.idx').write_text('not an index, but mine')
    (tmp_path / 'dir.idx').mkdir()
    os.symlink(log, tmp_path / 'alias.idx')
    before = snapshot(tmp_path)
    for target, why in [(log, 'is the input'), (tmp_path / 'alias.idx', 'is the input'),
                        (tmp_path / 'notes.idx', 'not a Roby index'),
                        (tmp_path / 'dir.idx', 'not a regular file')]:
        refused(cli('rebuild-index', log, '-o', target), why)
    assert snapshot(tmp_path) == before
    # the refusal comes before the log is read: a bad log is not even looked at
    with pytest.raises(OutputError, match='is the input'):
        plan_index_output(log, [log])


def test_an_output_that_appears_while_writing_is_not_replaced(tmp_path):
    """The rule is checked again when the output is moved into place."""
    target = tmp_path / 'run.idx'
    index = build_index(LogReader(BASIC))
    staging = plan_index_output(target).stage()
    target.mkdir()
    (target / 'mine').write_text('x')
    staging.path.write_bytes(b'\0' * 16)
    with pytest.raises(OutputError, match='appeared while writing'):
        staging.commit()
    assert sorted(p.name for p in tmp_path.iterdir()) == ['run.idx']
    assert (target / 'mine').read_text() == 'x'
    shutil.rmtree(target)
    write_index(index, target)
    assert len(read_index(target).entries) == len(index.entries)
    assert sorted(p.name for p in tmp_path.iterdir()) == ['run.idx']


@pytest.mark.parametrize('command, option', [
    ('stats', '--save'), ('timepoints', '--flamegraph'), ('timepoints', '--ctf'),
    ('timeline', '-o')])
def test_every_writing_command_follows_the_rule(tmp_path, command, option):
    log = tmp_path / 'run.log'
    shutil.copyfile(DATA / 'actions' / 'actions.log', log)
    name = 'out.html' if command == 'timeline' else 'out'
    overwrite = ['--overwrite'] if command == 'timeline' else []
    first = cli(command, log, option, tmp_path / name)
    assert first.returncode == 0, first.stderr
    earlier = snapshot(tmp_path)
    again = cli(command, log, option, tmp_path / name, *overwrite)   # an earlier output
    assert again.returncode == 0 and again.stdout == first.stdout, again.stderr
    assert set(snapshot(tmp_path)) == set(earlier)
    (tmp_path / 'notes.html').write_text('mine')
    (tmp_path / 'mine.html').mkdir()
    (tmp_path / 'mine.html' / 'data.csv').write_text('1,2')
    os.symlink(log, tmp_path / 'alias.html')
    before = snapshot(tmp_path)
    targets = [tmp_path / n for n in ('alias.html', 'notes.html', 'mine.html')]
    if command != 'timeline':   # (whose output must end in .html or .svg)
        targets += [log, tmp_path]
    for target in targets:
        refused(cli(command, log, option, target, *overwrite), 'refusing to replace it')
    if option == '--ctf':   # the symbol list beside the trace is not replaced either
        (tmp_path / 'trace.names').write_text('mine')
        refused(cli(command, log, option, tmp_path / 'trace'), 'not an earlier symbol list')
        (tmp_path / 'trace.names').unlink()
    assert snapshot(tmp_path) == before


def test_a_later_run_removes_the_staging_a_killed_one_left(tmp_path):
    """
    SIGKILL leaves a staging directory (tens of MB); the next run of that output removes it.

    Only a staging of that output whose process is gone: that of a running
    writer, of another output, or a directory merely named alike stays.
    """
    bag = tmp_path / 'bag'
    proc, _, _ = interrupted_convert(tmp_path, bag, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    stale = list(tmp_path.glob('.bag.*.partial'))
    assert len(stale) == 1 and stale[0].name.startswith(f'.bag.{proc.pid}.'), stale
    assert any(stale[0].iterdir())
    writer = subprocess.Popen(['sleep', '60'])   # a running writer, not the convert
    keep = [tmp_path / f'.bag.{writer.pid}.abcd1234.partial',        # a running writer's
            tmp_path / f'.other.{proc.pid}.abcd1234.partial',        # another output's
            tmp_path / f'.bag.{proc.pid}.mine.partial',              # not a staging's name
            tmp_path / '.bag.abcd1234.partial']                      # an older run's: whose?
    for path in keep:
        path.mkdir()
    try:
        out = cli('convert', DATA / 'basic' / 'basic.log', '-o', bag, '--no-progress')
    finally:
        writer.kill()
        writer.wait()
    assert out.returncode == 0, out.stderr
    assert not stale[0].exists()
    assert all(path.is_dir() for path in keep)
    assert sorted(tmp_path.glob('.*.partial')) == sorted(keep)
