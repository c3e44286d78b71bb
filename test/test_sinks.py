# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The three ends of the data flow (bag, publisher, in-process rig) as one Sink.

The same cycles of a real log go into each; what comes out is read by tools
we did not write (rosbags for the bag, a real rclpy subscriber for the
publisher) and compared with what the rig sink recorded.
"""

import collections
import json
import threading
import time

import pytest
from rosbags.highlevel import AnyReader
import yaml

from conftest import DATA, load_scenario
from mapped import mapped, per_topic
from test_convert import read_rosbags
from roby_log_bridge.bag import BagSink
from roby_log_bridge.errors import RobyLogError
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Contract, Mapper, OutMessage
from roby_log_bridge.playback.player import LogClock, Player
from roby_log_bridge.testing import record_log, RigSink, Subscriptions

LOG = DATA / 'failure' / 'failure.log'


def cycles_of(log):
    """Return each cycle's OutMessages of a log."""
    mapper = Mapper()
    return [mapper.map_cycle(cycle) for cycle in LogReader(log).cycles()]


@pytest.fixture
def publisher(ros):
    """Give (node's ContractPublishers, a subscriber of every contract topic), matched."""
    from roby_log_bridge.ros.common import ContractPublishers
    node = ros.create_node('sink_test_publisher')
    subs = Subscriptions('sink_test_subscriber')
    publishers = ContractPublishers(node, Contract())
    deadline = time.monotonic() + 15
    while not publishers.ready(node, 'events', 1) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert publishers.ready(node, 'events', 1)
    yield publishers, subs
    subs.close()
    node.destroy_node()


def test_the_same_cycles_give_the_same_messages_in_every_sink(tmp_path, publisher):
    from roby_log_bridge.ros.publish import PublisherSink
    cycles = cycles_of(LOG)
    count = sum(map(len, cycles))
    assert count > 100 and len({m.topic for c in cycles for m in c}) >= 5
    publishers, subs = publisher
    with BagSink(tmp_path / 'bag', Contract()) as bag, RigSink() as rig, \
            PublisherSink(publishers) as pub:   # closed: every message acknowledged
        for cycle in cycles:
            for sink in (bag, rig, pub):
                sink.write(cycle)
    assert pub.published == count
    assert subs.wait_for(count, timeout=30)
    in_bag = per_topic((m['topic'], m['msg']) for m in read_rosbags(tmp_path / 'bag'))
    received = per_topic((t, m) for t, m, _ in subs.received)
    recorded = per_topic((t, m) for t, m, _ in rig.received)
    assert recorded == per_topic((m.topic, m.msg) for m in mapped(LOG))
    assert in_bag == recorded
    assert received == recorded


def test_a_message_the_publisher_cannot_build_costs_no_other(publisher):
    from roby_log_bridge.ros.publish import PublisherSink
    publishers, subs = publisher
    cycle = cycles_of(LOG)[1]
    assert len(cycle) >= 3
    broken = OutMessage(cycle[0].topic, cycle[0].type, cycle[0].stamp_ns, {'no': 'field'})
    sink = PublisherSink(publishers)
    with pytest.raises(KeyError):
        sink.write([cycle[0], broken, *cycle[1:]])
    assert sink.published == len(cycle)
    assert subs.wait_for(len(cycle), timeout=15)
    assert per_topic((t, m) for t, m, _ in subs.received) == \
        per_topic((m.topic, m.msg) for m in cycle)


def test_messages_built_ahead_are_the_ones_published(publisher):
    """The Player's ahead(): built before they are due, published as built, failures kept."""
    from roby_log_bridge.ros.publish import PublisherSink
    from roby_log_bridge.mapping.sink import BuildsAhead
    publishers, subs = publisher
    cycle = cycles_of(LOG)[1]
    broken = OutMessage(cycle[0].topic, cycle[0].type, cycle[0].stamp_ns, {'no': 'field'})
    sink = PublisherSink(publishers)
    assert isinstance(sink, BuildsAhead)
    outs = [cycle[0], broken, *cycle[1:]]
    sink.ahead(outs)
    built = {id(o): entry[1] for o, entry in zip(outs, sink._built.values())}
    sent = []
    publish = publishers.publish
    publishers.publish = lambda item, *more: (sent.append(item), publish(item, *more))
    try:
        failures = 0
        for out in outs:   # one at a time, as the Player writes them when due
            try:
                sink.write((out,))
            except KeyError:
                failures += 1
    finally:
        publishers.publish = publish
    assert failures == 1 and sink.published == len(cycle)
    assert sent == [built[id(o)] for o in outs if o is not broken]
    assert not sink._built   # nothing kept once written
    assert subs.wait_for(len(cycle), timeout=15)


def test_a_publisher_sink_stops_at_a_failure_when_the_node_is_going_away(publisher):
    from roby_log_bridge.ros.publish import PublisherSink
    publishers, _ = publisher
    cycle = cycles_of(LOG)[1]
    broken = OutMessage(cycle[0].topic, cycle[0].type, cycle[0].stamp_ns, {'no': 'field'})
    sink = PublisherSink(publishers, keep_going=lambda: False)
    with pytest.raises(KeyError):
        sink.write([broken, *cycle])
    assert sink.published == 0


def test_the_rig_sink_answers_what_the_log_holds():
    """The questions of RobyRig, in-process, held to Roby's own reading of the log."""
    expected = load_scenario('failure')['expected']
    rig = record_log(LOG)
    first = expected['exceptions'][0]
    got = rig.wait_for_exception(first['exception_class'], mode=first['mode'])
    assert got['exception_class'] == first['exception_class'] and got['mode'] == first['mode']
    final = expected['final_tasks'][0]
    state = rig.wait_for_task_state(final['model'], state=final['state'],
                                    task_id=final['id'])
    assert (state['model'], state['state'], state['id']) == \
        (final['model'], final['state'], str(final['id']))
    model, name = next(iter(expected['fired_by_event'])).split('/')
    event = rig.wait_for_event(task=model, event=name)
    assert (event['task'], event['event']) == (model, name)
    fired = collections.Counter(f"{e['task']}/{e['event']}" for e in rig.events())
    assert fired == collections.Counter(expected['fired_by_event'])
    handled = [e for e in expected['exceptions'] if e['mode'] == first['mode']]
    with pytest.raises(AssertionError, match=f'^{len(handled)} Roby exception'):
        rig.expect_no_exception(mode=first['mode'])


def test_a_closed_rig_sink_fails_a_question_at_once_and_says_why():
    rig = record_log(DATA / 'basic' / 'basic.log')
    began = time.monotonic()
    with pytest.raises(AssertionError, match='^no event Nope::Task/success in what was recorded'):
        rig.wait_for_event(task='Nope::Task', event='success', timeout=30)
    assert time.monotonic() - began < 1


def test_a_rig_sink_fed_by_a_player_waits_as_the_log_plays():
    """At rate 1 from another thread, as the replay node plays it: a wait ends on arrival."""
    log = DATA / 'scheduler' / 'scheduler.log'
    every = mapped(log)
    last = [m for m in every if m.topic == '/roby/events'][-1]
    due = (last.stamp_ns - every[0].stamp_ns) / 1e9
    assert due > 1.0
    payload = json.loads(last.msg['data'])
    rig = RigSink()
    player = Player(log, Contract(), LogClock(rate=1.0), rig)
    worker = threading.Thread(target=player.run)
    began = time.monotonic()
    worker.start()
    try:
        got = rig.wait_for_event(task=payload['task'], event=payload['event'], timeout=30,
                                 where=lambda e: e == payload)
        waited = time.monotonic() - began
    finally:
        player.stop()
        worker.join(10)
        rig.close()
    assert got == payload
    assert due - 0.2 < waited < due + 2


def test_record_log_raises_the_damage_of_a_log(tmp_path):
    data = (DATA / 'basic' / 'basic.log').read_bytes()
    cut = tmp_path / 'cut.log'
    cut.write_bytes(data[:-10])
    with pytest.raises(RobyLogError, match=r'cut\.log.*file ends inside cycle'):
        record_log(cut)


def test_a_bag_sink_takes_any_iterable_of_a_cycle(tmp_path):
    """A generator is read once: every message written and counted."""
    cycles = cycles_of(LOG)
    with BagSink(tmp_path / 'bag', Contract()) as bag:
        for cycle in cycles:
            bag.write(m for m in cycle)
    assert sum(bag.counts.values()) == sum(map(len, cycles))
    assert len(read_rosbags(tmp_path / 'bag')) == sum(map(len, cycles))


@pytest.mark.parametrize('storage, writer', [('mcap', 'foxglove'), ('mcap', 'rosbags'),
                                             ('sqlite3', 'rosbags')])
def test_a_bag_sink_counts_and_spans_what_it_wrote(tmp_path, monkeypatch, storage, writer):
    """Every writer's metadata.yaml: the sink's counts and stamps, the last cycle first."""
    monkeypatch.setenv('ROBY_LOG_BRIDGE_MCAP_WRITER', writer)
    cycles = cycles_of(LOG)[::-1]   # the earliest stamp comes last
    with BagSink(tmp_path / 'bag', Contract(), storage=storage) as bag:
        for cycle in cycles:
            bag.write(cycle)
    stamps = [m.stamp_ns for cycle in cycles for m in cycle]
    assert (bag.first_ns, bag.last_ns) == (min(stamps), max(stamps)) != (stamps[0], stamps[-1])
    counts = collections.Counter(m.topic for cycle in cycles for m in cycle)
    assert bag.counts == {t.name: counts[t.name] for t in Contract()}
    info = yaml.safe_load((tmp_path / 'bag' / 'metadata.yaml').read_text())[
        'rosbag2_bagfile_information']
    assert {t['topic_metadata']['name']: t['message_count']
            for t in info['topics_with_message_count']} == bag.counts
    assert info['message_count'] == len(read_rosbags(tmp_path / 'bag')) == len(stamps)
    assert info['starting_time']['nanoseconds_since_epoch'] == min(stamps)
    assert info['duration']['nanoseconds'] == max(stamps) - min(stamps)


@pytest.mark.parametrize('storage, writer, compress', [
    ('mcap', 'foxglove', None), ('mcap', 'rosbags', None), ('sqlite3', 'rosbags', None),
    ('sqlite3', 'rosbags', True)])
def test_the_sink_alone_counts_and_stamps(tmp_path, monkeypatch, storage, writer, compress):
    """No writer counts or stamps again what the sink logs: rosbags' Writer totals stay unset."""
    monkeypatch.setenv('ROBY_LOG_BRIDGE_MCAP_WRITER', writer)
    cycles = cycles_of(LOG)
    with BagSink(tmp_path / 'bag', Contract(), storage=storage, compress=compress) as bag:
        for cycle in cycles:
            bag.write(cycle)
        untouched = type(bag.writer)(tmp_path / 'other', storage_plugin=bag.writer.storage_plugin)
        assert set(bag.writer.counts.values()) == {0}
        assert (bag.writer.min_timestamp, bag.writer.max_timestamp) == \
            (untouched.min_timestamp, untouched.max_timestamp)
    assert sum(bag.counts.values()) == sum(map(len, cycles)) == len(read_rosbags(tmp_path / 'bag'))


def test_a_message_that_cannot_be_serialized_leaves_nothing(tmp_path):
    """The messages before it are counted, the bag is dropped."""
    cycle = max(cycles_of(LOG), key=len)
    bad = OutMessage('/roby/log', 'std_msgs/msg/String', cycle[0].stamp_ns, {'text': 'x'})
    bag = BagSink(tmp_path / 'bag', Contract())
    with pytest.raises(KeyError, match='data'):
        bag.write(cycle[:2] + [bad] + cycle[2:])
    assert sum(bag.counts.values()) == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize('storage, writer', [('mcap', 'foxglove'), ('mcap', 'rosbags'),
                                             ('sqlite3', 'rosbags')])
def test_a_bag_sink_that_wrote_nothing_is_a_bag_of_every_topic(
        tmp_path, monkeypatch, storage, writer):
    """As rosbag2: every topic created is in the file, with its type; rosbags opens it."""
    monkeypatch.setenv('ROBY_LOG_BRIDGE_MCAP_WRITER', writer)
    with BagSink(tmp_path / 'bag', Contract(), storage=storage) as bag:
        pass
    assert bag.counts == {t.name: 0 for t in Contract()}
    with AnyReader([tmp_path / 'bag']) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == \
            {t.name: t.type for t in Contract()}
        assert list(reader.messages()) == []


def test_a_preset_of_mcap_for_sqlite3_is_refused_before_any_output(tmp_path):
    with pytest.raises(ValueError, match='zstd_small: for MCAP bags only'):
        BagSink(tmp_path / 'bag', Contract(), storage='sqlite3', preset='zstd_small')
    with pytest.raises(ValueError, match="unknown MCAP storage preset profile 'small'"):
        BagSink(tmp_path / 'bag', Contract(), preset='small')
    assert list(tmp_path.iterdir()) == []
