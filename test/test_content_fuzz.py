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
"""

import resource
import time

import pytest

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
