# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The file follower on damaged logs: reported once, bounded, resynchronised on a new log."""

import os
import random
import struct
import time
import tracemalloc

from conftest import DATA
from logtools import write_live
from roby_log_bridge.live import LogFollower, NewLog, Status
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import Cycle

BASIC = DATA / 'basic' / 'basic.log'
EVENTS = DATA / 'events' / 'events.log'


def chunks_of(log):
    """Return the prologue + options bytes and the framed chunks of a real log."""
    reader = LogReader(log)
    data = log.read_bytes()
    return data[:reader.data_pos], [struct.pack('<I', len(p)) + p
                                    for _, _, p in reader.chunks()]


def rchar():
    """Bytes this process read through read(2) so far (Linux /proc/self/io)."""
    for line in open('/proc/self/io'):
        if line.startswith('rchar:'):
            return int(line.split()[1])
    raise AssertionError('no rchar in /proc/self/io')


def follow(path, until, on_look=None, timeout=10.0):
    """Run a follower until ``until(items)``; ``on_look(n)`` runs before each look."""
    follower = LogFollower(path, poll=0.01)
    items, looks = [], [0]
    deadline = time.monotonic() + timeout

    def stop():
        looks[0] += 1
        if on_look is not None:
            on_look(looks[0])
        return until(items) or time.monotonic() > deadline

    for item in follower.items(stop):
        items.append(item)
    return items


def cycles(items):
    return [(i.index, i.pos) for i in items if isinstance(i, Cycle)]


def states(items, state):
    return [i.detail for i in items if isinstance(i, Status) and i.state == state]


def test_a_lying_size_prefix_is_reported_once_and_costs_nothing_per_look(tmp_path):
    """0xFFFFFFFF then 8 MiB of valid cycles: one error, no re-reading, no buffering."""
    head, framed = chunks_of(BASIC)
    log = tmp_path / 'run-events.log'
    log.write_bytes(head + b''.join(framed))
    damage = log.stat().st_size
    with open(log, 'ab') as out:
        out.write(b'\xff\xff\xff\xff\x04\x08[')
    many = b''.join(framed) * (8 * 2**20 // len(b''.join(framed)) + 1)

    def grow(look):   # a Roby still writing after the damage: the file changes at each look
        if look > 5:
            with open(log, 'ab') as out:
                out.write(many[(look - 6) * len(many) // 40:(look - 5) * len(many) // 40])

    tracemalloc.start()
    read_before = rchar()
    items = follow(log, lambda items: False, on_look=grow, timeout=3.0)
    read = rchar() - read_before
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert log.stat().st_size > damage + 7 * 2**20
    assert cycles(items) == [(c.index, c.pos) for c in LogReader(BASIC).cycles()]
    damaged = states(items, 'damaged')
    assert len(damaged) == 1, items
    assert f'{log} at byte {damage}: cycle 14: chunk size prefix 4294967295' in damaged[0]
    assert read < 2 * 2**20, read          # the rest of the file is never read
    assert peak < 4 * 2**20, peak


def test_random_bytes_appended_are_reported_at_their_offset(tmp_path):
    head, framed = chunks_of(BASIC)
    log = tmp_path / 'run-events.log'
    good = head + b''.join(framed[:6])
    garbage = random.Random(14).randbytes(4096)
    log.write_bytes(good + garbage + b''.join(framed[6:]))
    items = follow(log, lambda items: bool(states(items, 'damaged')))
    assert [i for i, _ in cycles(items)] == list(range(6))
    assert f'{log} at byte {len(good)}: cycle 6: chunk ' in states(items, 'damaged')[0]


def test_a_damaged_header_is_reported(tmp_path):
    head, framed = chunks_of(BASIC)
    log = tmp_path / 'run-events.log'
    log.write_bytes(head[:11] + b'\xff\xff\xff\xff' + head[15:] + b''.join(framed))
    items = follow(log, lambda items: bool(states(items, 'damaged')))
    assert cycles(items) == []
    assert f'{log} at byte 11: chunk size prefix' in states(items, 'damaged')[0]


def test_a_truncation_after_damage_starts_the_new_log(tmp_path):
    """Roby restarted on the same file: the log after the truncation is followed."""
    head, framed = chunks_of(BASIC)
    log = tmp_path / 'run-events.log'
    log.write_bytes(head + b''.join(framed[:4]) + b'\xff' * 64)

    def restart(look):
        if look == 20:
            log.write_bytes(b'')
        elif look == 30:
            write_live(EVENTS, log, pace=0, append=True)

    items = follow(log, lambda items: len(cycles(items)) >= 4 + 10, on_look=restart)
    news = [i.reason for i in items if isinstance(i, NewLog)]
    assert news == ['first log', 'file truncated']
    assert len(states(items, 'damaged')) == 1
    after = cycles(items)[4:]
    assert after == [(c.index, c.pos) for c in LogReader(EVENTS).cycles()]


def test_a_rewrite_in_place_is_a_new_log(tmp_path):
    """The file rewritten over the damage without ever shrinking below it."""
    head, framed = chunks_of(BASIC)
    log = tmp_path / 'run-events.log'
    log.write_bytes(head + b''.join(framed[:4]) + b'\xff' * 64)
    other = EVENTS.read_bytes()
    assert len(other) > log.stat().st_size

    def rewrite(look):
        if look == 20:
            with open(log, 'r+b') as out:
                out.write(other)

    items = follow(log, lambda items: len(cycles(items)) >= 4 + 10, on_look=rewrite)
    assert [i.reason for i in items if isinstance(i, NewLog)] == ['first log',
                                                                  'file rewritten']
    assert cycles(items)[4:] == [(c.index, c.pos) for c in LogReader(EVENTS).cycles()]


def test_cutting_the_damage_away_resumes_where_it_was(tmp_path):
    head, framed = chunks_of(BASIC)
    log = tmp_path / 'run-events.log'
    good = head + b''.join(framed[:4])
    log.write_bytes(good + b'garbage!' * 8)

    def repair(look):
        if look == 20:
            os.truncate(log, len(good))
            with open(log, 'ab') as out:
                out.write(b''.join(framed[4:]))

    items = follow(log, lambda items: len(cycles(items)) >= len(framed), on_look=repair)
    assert cycles(items) == [(c.index, c.pos) for c in LogReader(BASIC).cycles()]
    assert len(states(items, 'damaged')) == 1
    assert states(items, 'following') == [f'{log}: the damage at byte {len(good)} is gone, '
                                          'following again']
    assert [i.reason for i in items if isinstance(i, NewLog)] == ['first log']


def test_a_large_append_is_read_chunk_by_chunk(tmp_path):
    """24 MiB of valid cycles at once: the first cycles come without reading the rest."""
    head, framed = chunks_of(BASIC)
    body = b''.join(framed)
    log = tmp_path / 'big-events.log'
    log.write_bytes(head + body * (24 * 2**20 // len(body)))
    tracemalloc.start()
    read_before = rchar()
    got = []
    items = LogFollower(log).items(lambda: False)
    for item in items:
        if isinstance(item, Cycle):
            got.append(item.index)
            if len(got) == 10:
                break
    items.close()
    read = rchar() - read_before
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert got == list(range(10))
    assert read < 2**20 and peak < 4 * 2**20, (read, peak)
