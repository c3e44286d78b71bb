# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Shared fixtures; keeps DDS on loopback for every process the tests start."""

import contextlib
import fcntl
import json
import os
import pathlib
import shutil
import tempfile

import pytest

# Hard rule: DDS traffic stays on 127.0.0.1, with a domain of this run's own.
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# (1-60: IDs up to 101 keep DDS ports below Linux's ephemeral range; bench/ uses 61-100)
os.environ.setdefault('ROS_DOMAIN_ID', str(1 + os.getpid() % 60))
# pytest-xdist's workers (gw0, gw1, ...) inherit the run's domain: each takes the
# next ones, so that a test counting subscribers or publishers sees only its own
WORKER = os.environ.get('PYTEST_XDIST_WORKER', '')
if WORKER.startswith('gw'):
    os.environ['ROS_DOMAIN_ID'] = str(
        1 + (int(os.environ['ROS_DOMAIN_ID']) - 1 + int(WORKER[2:])) % 60)

# The lock that lets a test marked quiet run alone: every test holds it shared,
# a quiet one exclusively. Named by the run's first process (xdist's controller),
# whose environment the workers inherit.
QUIET_LOCK = os.environ.setdefault(
    'ROBY_TEST_QUIET_LOCK', os.path.join(tempfile.gettempdir(),
                                         f'roby-log-bridge-tests-{os.getpid()}.lock'))

DATA = pathlib.Path(__file__).parent / 'data'
SCENARIOS = sorted(p.name for p in DATA.iterdir() if (p / 'expected.json').exists())
ORACLE = pathlib.Path(__file__).parent / 'oracle'
# Real logs of other Roby runs, each folder with its log, index and
# expected.json: an older Roby release, and Roby's own test suite.
OTHER_CORPORA = ('roby-old', 'roby-testsuite')
OTHER_SCENARIOS = sorted(f'{corpus}/{p.name}' for corpus in OTHER_CORPORA
                         for p in (DATA / corpus).iterdir() if (p / 'expected.json').exists())


def corpus_log(name):
    """Return the log of a scenario (``basic``, ``roby-old/basic-3700e654``, ...)."""
    expected = json.loads((DATA / name / 'expected.json').read_text())
    return DATA / name / expected['log_file']


def load_scenario(name):
    """Return a scenario of any corpus: its name, log and index paths and expected.json."""
    base = DATA / name
    expected = json.loads((base / 'expected.json').read_text())
    return {'name': name, 'log': base / expected['log_file'],
            'idx': base / expected['index_file'], 'expected': expected}


@pytest.fixture(params=SCENARIOS)
def scenario(request):
    """Give an application log: the corpus that every path is checked on."""
    return load_scenario(request.param)


@pytest.fixture(params=SCENARIOS + OTHER_SCENARIOS, ids=str)
def any_scenario(request):
    """Give a scenario of every corpus: held to its expected.json by the cheap checks."""
    return load_scenario(request.param)


@pytest.fixture(scope='session')
def ruby():
    """Path of Debian's ruby, the Marshal oracle (installed by .ci/run)."""
    path = shutil.which('ruby')
    if path is None:
        pytest.fail('ruby is required: it is the oracle of the Marshal tests '
                    '(apt-get install ruby)')
    return path


# This process' Fast DDS participant announces itself every 0.2 s (fastdds_tests.xml)
TEST_PROFILE = pathlib.Path(__file__).with_name('fastdds_tests.xml')


def own_profile():
    """Return whether the tests may use TEST_PROFILE: no profile, no other middleware chosen."""
    from roby_log_bridge.ros.fastdds import PROFILE_VARIABLES
    rmw = os.environ.get('RMW_IMPLEMENTATION', '')
    return (not rmw or rmw.startswith('rmw_fastrtps')) \
        and not any(os.environ.get(name) for name in PROFILE_VARIABLES)


@pytest.fixture(scope='session', autouse=True)
def ros():
    """
    Initialize rclpy once for the session (DDS on loopback, see above).

    For every test, before its own fixtures: a test that makes a rig or a
    Subscriptions first would otherwise initialize rclpy's default context
    itself (as they do for users), and this fixture, later in the same
    worker, fail (the order of the tests on a worker is xdist's). Where the
    ros extra is not installed, nothing.

    Without rclpy's signal handlers: a test that sends this process SIGINT
    (test_convert_failures) would otherwise shut the session's context down.

    With TEST_PROFILE for this process only (unless a profile or another
    middleware was chosen): a bridge started after the tests' subscribers
    learns of them at their next announcement, 0-3 s later by Fast DDS's
    default (measured: first message of a ``--wait-for-subscribers 1`` replay
    3.6-4.0 s after its start at load 4-5, 0.8-1.3 s with the profile). The
    bridges the tests start do not inherit it (Fast DDS reads the file when
    rmw makes the first participant, here, and keeps its profiles); the
    tests' own subscriber processes get it (rostools.subscriber_env).
    """
    try:
        import rclpy
    except ImportError:   # the core alone: the tests marked ros fail on their own
        yield None
        return
    from rclpy.signals import SignalHandlerOptions
    ours = own_profile()
    if ours:
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(TEST_PROFILE)
    try:
        rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
        rclpy.create_node(f'tests_{os.getpid()}').destroy_node()   # the participant
    finally:
        if ours:
            del os.environ['FASTRTPS_DEFAULT_PROFILES_FILE']
    yield rclpy
    rclpy.try_shutdown()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """
    Run a test marked ``quiet`` alone: no test of another xdist worker beside it.

    Those tests bound a rate or a delay from above; the others hold the lock
    shared. A quiet test waiting for it holds the turnstile, so that no new
    test starts meanwhile and it does not wait for ever. The lock covers the
    whole test, its fixtures too: a worker making its session's (rclpy, a
    Roby app) beside a quiet test would load the machine as much as a test.
    """
    exclusive = item.get_closest_marker('quiet') is not None
    with open(QUIET_LOCK, 'a') as lock, open(QUIET_LOCK + '.turnstile', 'a') as turnstile:
        fcntl.flock(turnstile, fcntl.LOCK_EX)
        fcntl.flock(lock, fcntl.LOCK_EX if exclusive else fcntl.LOCK_SH)
        fcntl.flock(turnstile, fcntl.LOCK_UN)
        yield
    # closing both files released the locks


def pytest_collection_modifyitems(config, items):
    """
    Run the quiet tests first, one after the other, before any other test.

    Each quiet test waits until every other worker's test has ended; spread
    over the run, the workers drained 18 times (50 s of a 7-min run idle).
    Together at the start, they wait for nothing but each other.
    """
    items.sort(key=lambda item: item.get_closest_marker('quiet') is None)


def pytest_unconfigure(config):
    """Remove the lock files once the run (not one of its workers) ends."""
    if not os.environ.get('PYTEST_XDIST_WORKER'):
        for path in (QUIET_LOCK, QUIET_LOCK + '.turnstile'):
            with contextlib.suppress(FileNotFoundError):
                os.remove(path)
