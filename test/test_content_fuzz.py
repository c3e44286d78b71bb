# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Seeded semantic mutations of real logs (test/oracle/mutate.rb --random).

Each mutated log goes through ``info``, ``echo``, ``convert`` and
``rebuild-index`` in this process: each ends with exit 0 or 1, prints only
one-line errors or warning lines, raises nothing (no traceback), within a
time and memory bound, and a bag it leaves in place opens with rosbags and
the mcap reader. The tail node's follower and mapper (without rclpy) read it
too: they raise nothing, and yield exactly the cycles the log reader gives
before any damage.

The ``roby-log`` surfaces go through the same rules on mutations of their
own (``test_seeded_mutations_through_the_surfaces``): ``stats`` (text and
JSON), ``timeline`` (HTML and SVG), ``timepoints`` (analysis, raw, flame
graph, CTF), ``repair --skip-corrupt -o`` and ``current``; and what they
write is read by its own reader: pages by chromium (ready, no console
error), the SVG by an XML parser, the JSON by json, the CTF trace by
babeltrace2, the repaired log by the log reader (every kept cycle).
"""

import json
import os
import resource
import shutil
import subprocess
import time
import xml.etree.ElementTree as ET

import pytest

from browser import Browser, chromium_path
from content import mutate_random, run, split_stderr
from roby_log_bridge.errors import RobyLogError
from roby_log_bridge.live import LogFollower, Status
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import Cycle
from roby_log_bridge.mapping import Mapper
from test_content import assert_bag_opens

# scenario: (cases, seed); a few hundred cases in all
PLAN = {'basic': (90, 11), 'failure': (80, 12), 'events': (70, 13),
        'roby-old/failure-3700e654': (40, 14)}
SECONDS_PER_COMMAND = 10.0
PEAK_RSS_MIB = 1024


@pytest.mark.slow
@pytest.mark.parametrize('scenario', sorted(PLAN))
def test_seeded_mutations_end_cleanly(ruby, scenario, tmp_path):
    count, seed = PLAN[scenario]
    cases = mutate_random(ruby, scenario, tmp_path, count, seed)
    assert len(cases) == count
    outcomes = {0: 0, 1: 0}
    for log, mutation in cases:
        bag = tmp_path / f'{log.stem}.bag'
        for args in (('info', log), ('echo', log), ('convert', log, '-o', bag, '--no-progress'),
                     ('rebuild-index', log, '-o', tmp_path / f'{log.stem}.idx')):
            began = time.monotonic()
            code, _, err = run(*args)
            elapsed = time.monotonic() - began
            assert code in (0, 1), (mutation, args, err)
            warnings, errors = split_stderr(err)
            assert len(errors) == (code == 1), (mutation, args, err)
            assert elapsed < SECONDS_PER_COMMAND, (mutation, args, elapsed)
            outcomes[code] += 1
        if bag.exists():
            assert_bag_opens(bag)
        followed, reported = follow(log)
        assert followed == complete_cycles(log), (mutation, reported)
        assert not (tmp_path / f'{log.stem}.idx.tmp').exists()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    assert peak < PEAK_RSS_MIB, peak
    assert outcomes[0] and outcomes[1]   # the mutations reach both outcomes


def complete_cycles(log):
    """Return the indexes of the cycles the log reader gives (corrupt ones skipped)."""
    indexes = []
    try:
        for cycle in LogReader(log, skip_corrupt=True).cycles():
            indexes.append(cycle.index)
    except RobyLogError:
        pass   # damage that ends the log (a bad header, a truncation, a lying size prefix)
    return indexes


def follow(log, idle=0.1):
    """Follow a finished log as the tail node does: (cycle indexes mapped, statuses)."""
    follower = LogFollower(log, poll=0.01)
    mapper = Mapper(source=str(log))
    indexes, statuses = [], []
    last = [time.monotonic()]

    def stop():
        return time.monotonic() - last[0] > idle

    began = time.monotonic()
    for item in follower.items(stop):
        last[0] = time.monotonic()
        if isinstance(item, Cycle):
            mapper.map_cycle(item)
            mapper.take_warnings()
            indexes.append(item.index)
        elif isinstance(item, Status):
            statuses.append(item)
        assert time.monotonic() - began < SECONDS_PER_COMMAND
    return indexes, statuses


# the surfaces: fewer cases (each is 12 commands, 2 pages in chromium), on the
# timepoints log too (the only corpus log with timepoints)
SURFACE_PLAN = {'timepoints': (24, 21), 'failure': (20, 22), 'basic': (14, 25),
                'events': (12, 24)}


@pytest.fixture(scope='module')
def browser():
    """One headless chromium for every page of the module (Debian's, from setup.sh)."""
    if chromium_path() is None:
        pytest.fail('chromium is required (apt-get install chromium)')
    with Browser(1200, 700) as b:
        yield b


@pytest.fixture(scope='module')
def babeltrace():
    path = shutil.which('babeltrace2')
    if path is None:
        pytest.fail('babeltrace2 is required (apt-get install babeltrace2; scripts/setup.sh)')
    return path


def surface_commands(log, out):
    """Return [(args, check)] of every surface for one mutated log; outputs under ``out``."""
    logdir = out / 'logs'
    logdir.mkdir()
    shutil.copyfile(log, logdir / '20261224-0000-events.log')
    return [
        (('stats', log), None),
        (('stats', log, '--json'), lambda stdout: json.loads(stdout)),
        (('timeline', log, '-o', out / 'plan.html'), None),
        (('timeline', log, '-o', out / 'plan.svg'), None),
        (('timepoints', log), None),
        (('timepoints', log, '--raw'), None),
        (('timepoints', log, '--flamegraph', out / 'flame.html'), None),
        (('timepoints', log, '--ctf', out / 'trace'), None),
        (('repair', log, '--skip-corrupt', '-o', out / 'repaired.log'), None),
        (('current', out / 'logs'), None),
    ]


def assert_page_works(browser, page, ready):
    """Open a page in chromium: no error (the timeline's also becomes ready)."""
    browser.events.clear()
    browser.load(page)
    if ready:
        assert browser.evaluate('document.body.dataset.ready') == 'true', page
    assert browser.errors() == [], page


@pytest.mark.slow
@pytest.mark.parametrize('scenario', sorted(SURFACE_PLAN))
def test_seeded_mutations_through_the_surfaces(ruby, scenario, tmp_path, browser, babeltrace):
    count, seed = SURFACE_PLAN[scenario]
    cases = mutate_random(ruby, scenario, tmp_path, count, seed, 'surfaces')
    assert len(cases) == count
    outcomes = {0: 0, 1: 0}
    for log, mutation in cases:
        out = tmp_path / log.stem
        out.mkdir()
        for args, check in surface_commands(log, out):
            began = time.monotonic()
            code, stdout, err = run(*args)
            elapsed = time.monotonic() - began
            assert code in (0, 1), (mutation, args, err)
            warnings, errors = split_stderr(err)
            assert len(errors) == (code == 1), (mutation, args, err)
            assert elapsed < SECONDS_PER_COMMAND, (mutation, args, elapsed)
            if check is not None and code == 0:
                check(stdout)
            outcomes[code] += 1
        assert str(out / 'logs' / '20261224-0000-events.log') in run('current', out / 'logs')[1]
        assert_page_works(browser, out / 'plan.html', True)   # written, even when damaged
        if scenario == 'timepoints':   # the others have none: an empty graph
            assert_page_works(browser, out / 'flame.html', False)
        if (out / 'plan.svg').exists():
            ET.parse(out / 'plan.svg')
        if (out / 'trace').exists():
            read = subprocess.run([babeltrace, str(out / 'trace')], capture_output=True,
                                  text=True, timeout=60)
            assert read.returncode == 0, (mutation, read.stderr)
        if (out / 'repaired.log').exists():   # every kept cycle, and nothing else
            kept = [c.index for c in LogReader(out / 'repaired.log').cycles()]
            assert len(kept) == len(complete_cycles(log)), mutation
        assert not [p for p in os.listdir(out) if p.endswith('.partial')], mutation
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    assert peak < PEAK_RSS_MIB, peak
    assert outcomes[0] and outcomes[1]
