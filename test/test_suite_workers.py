# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The suite's own parallel run (setup.cfg: pytest-xdist workers, test/conftest.py).

A small suite of timed tests runs on two workers with this conftest's hooks:
each worker has a ROS domain of its own, and a test marked ``quiet`` runs
with no other test beside it, before the others.
"""

import json
import os
import pathlib
import subprocess
import sys

CONFTEST = pathlib.Path(__file__).with_name('conftest.py')

# loads the suite's conftest under another name, and takes its hooks and fixture
SMALL_CONFTEST = f'''
import importlib.util
spec = importlib.util.spec_from_file_location('suite_conftest', {str(CONFTEST)!r})
suite = importlib.util.module_from_spec(spec)
spec.loader.exec_module(suite)
pytest_runtest_protocol = suite.pytest_runtest_protocol
pytest_unconfigure = suite.pytest_unconfigure
pytest_collection_modifyitems = suite.pytest_collection_modifyitems


def pytest_configure(config):
    config.addinivalue_line('markers', 'quiet: runs alone')
'''

SMALL_TESTS = '''
import json, os, time
import pytest


def record(name, seconds):
    began = time.monotonic()
    time.sleep(seconds)
    with open(os.environ['RECORD'], 'a') as f:
        f.write(json.dumps([name, began, time.monotonic(), os.environ['ROS_DOMAIN_ID'],
                            os.environ.get('PYTEST_XDIST_WORKER')]) + '\\n')


@pytest.fixture(scope='module')
def made_slowly():
    record('fixture', 0.3)   # as a worker's rclpy or Roby app, made once


@pytest.mark.parametrize('n', range(6))
def test_plain(n, made_slowly):
    record(f'plain{n}', 0.4)


@pytest.mark.quiet
@pytest.mark.parametrize('n', range(2))
def test_quiet(n):
    record(f'quiet{n}', 0.6)
'''


def test_workers_have_a_domain_each_and_a_quiet_test_runs_alone(tmp_path):
    (tmp_path / 'conftest.py').write_text(SMALL_CONFTEST)
    (tmp_path / 'test_small.py').write_text(SMALL_TESTS)
    # the small run's own lock, in its own temporary folder
    env = dict(os.environ, ROS_DOMAIN_ID='60', RECORD=str(tmp_path / 'record'),
               TMPDIR=str(tmp_path))
    env.pop('ROBY_TEST_QUIET_LOCK', None)
    for name in [n for n in env if n.startswith('PYTEST_XDIST_')]:   # run from a worker
        env.pop(name)
    out = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                          '-n', '2', '--dist', 'loadgroup', '--no-loadscope-reorder',
                          '--basetemp', str(tmp_path / 'base'), 'test_small.py'],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
    assert '8 passed' in out.stdout, out.stdout
    runs = [json.loads(line) for line in (tmp_path / 'record').read_text().splitlines()]
    assert len([r for r in runs if r[0] != 'fixture']) == 8
    assert 1 <= len([r for r in runs if r[0] == 'fixture']) <= 2   # once per worker at most
    # gw0 keeps the run's domain, gw1 takes the next one (wrapping in 1-60)
    assert {(worker, domain) for _, _, _, domain, worker in runs} == {('gw0', '60'),
                                                                      ('gw1', '1')}
    quiet = [(began, ended) for name, began, ended, _, _ in runs if name.startswith('quiet')]
    for name, began, ended, _, _ in runs:
        for q_began, q_ended in quiet:
            if (began, ended) != (q_began, q_ended):
                assert ended <= q_began or began >= q_ended, (name, runs)
    # the quiet tests come first (defined last): no other test waited for them to end
    assert max(q_ended for _, q_ended in quiet) <= min(
        began for name, began, _, _, _ in runs if name.startswith('plain')), runs
    # the lock files are gone with the run
    assert not [p for p in os.listdir(tmp_path) if p.startswith('roby-log-bridge-tests-')]
