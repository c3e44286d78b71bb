# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled CDR (``_cdr.c``) is byte for byte the pure-Python one, on every corpus message."""

import pytest

from roby_log_bridge.mapping import messages as ros_types
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper
from roby_log_bridge.mapping.messages import DIAGNOSTIC_ARRAY, STRING

PURE = {STRING: ros_types.string_message_cdr, DIAGNOSTIC_ARRAY: ros_types.diagnostic_array_cdr}
COMPILED = {STRING: ros_types.STRING_MESSAGE_CDR, DIAGNOSTIC_ARRAY: ros_types.DIAGNOSTIC_ARRAY_CDR}


def test_the_compiled_cdr_is_built():
    assert ros_types.DIAGNOSTIC_ARRAY_CDR is not ros_types.diagnostic_array_cdr
    assert ros_types.STRING_MESSAGE_CDR is not ros_types.string_message_cdr


def test_compiled_cdr_is_the_pure_one_on_every_message(any_scenario):
    mapper = Mapper()
    seen = {STRING: 0, DIAGNOSTIC_ARRAY: 0}
    for cycle in LogReader(any_scenario['log']).cycles():
        for out in mapper.map_cycle(cycle):
            if out.type in seen:
                assert COMPILED[out.type](out.msg) == PURE[out.type](out.msg), out
                seen[out.type] += 1
    assert all(seen.values()), seen


def test_the_sinks_serializers_give_the_same_bytes(any_scenario):
    """
    Each topic's serializer, as the bag sink uses them, is the pure version.

    A DiagnosticArray's copies the statuses of the topic's previous message
    (the plan view's), which it then holds, and no other.
    """
    builder = ros_types.RosbagsBuilder()
    mapper = Mapper()
    serializers = {t.name: builder.serializer(t.type) for t in mapper.contract}
    copied = 0
    for cycle in LogReader(any_scenario['log']).cycles():
        for out in mapper.map_cycle(cycle):
            serialize = serializers[out.topic]
            if out.type == DIAGNOSTIC_ARRAY:
                known = serialize.keywords['bodies']
                copied += sum(1 for s in out.msg['status']
                              if known.get(id(s), (None,))[0] is s)
            assert serialize(out.msg) == PURE.get(out.type, builder.serialize)(out.msg), out
            if out.type == DIAGNOSTIC_ARRAY:
                assert [known[id(s)][0] for s in out.msg['status']] == out.msg['status']
    if not any_scenario['name'].startswith('roby-testsuite/'):   # (tests: a few cycles each)
        assert copied, 'no status of a plan view was copied'


def test_a_status_made_again_is_written_again():
    bodies = {}
    first = array()
    assert ros_types.DIAGNOSTIC_ARRAY_CDR(first, bodies) == ros_types.diagnostic_array_cdr(first)
    again = dict(first, status=[first['status'][0], status(name='changed')])
    assert ros_types.DIAGNOSTIC_ARRAY_CDR(again, bodies) == ros_types.diagnostic_array_cdr(again)
    assert len(bodies) == 2 and all(e[0] in again['status'] for e in bodies.values())
    assert ros_types.DIAGNOSTIC_ARRAY_CDR(again, bodies=bodies) \
        == ros_types.diagnostic_array_cdr(again)
    for bad in (([],), ({}, {}), (None, None, None)):
        with pytest.raises(TypeError):
            ros_types.DIAGNOSTIC_ARRAY_CDR(first, *bad)
    with pytest.raises(TypeError):
        ros_types.DIAGNOSTIC_ARRAY_CDR(first, other={})


def status(**change):
    return {'level': 2, 'name': 'n', 'message': 'm', 'hardware_id': 'h',
            'values': [{'key': 'k', 'value': 'v'}], **change}


def array(sec=1, nanosec=2, **change):
    return {'header': {'stamp': {'sec': sec, 'nanosec': nanosec}, 'frame_id': 'é'},
            'status': [status(**change), status(values=[])]}


@pytest.mark.parametrize('plain', [
    array(), array(sec=-2**31), array(sec=2**31 - 1, nanosec=2**32 - 1), array(level=255),
    array(name=''), array(message='\U0001F600' * 3), {'header': array()['header'], 'status': []},
], ids=str)
def test_edge_values_give_the_same_bytes(plain):
    assert ros_types.DIAGNOSTIC_ARRAY_CDR(plain) == ros_types.diagnostic_array_cdr(plain)


@pytest.mark.parametrize('plain, error', [
    (array(sec=2**31), OverflowError), (array(sec=-2**31 - 1), OverflowError),
    (array(nanosec=-1), OverflowError), (array(nanosec=2**32), OverflowError),
    (array(level=256), ValueError), (array(level=-1), ValueError),
    (array(name='\udc80'), UnicodeEncodeError), ({'status': []}, KeyError),
    (array(values=[{'key': 'k'}]), KeyError),
], ids=str)
def test_bad_values_fail_as_the_pure_version_does(plain, error):
    with pytest.raises(error):
        ros_types.diagnostic_array_cdr(plain)
    with pytest.raises(error):
        ros_types.DIAGNOSTIC_ARRAY_CDR(plain)


@pytest.mark.parametrize('text', ['', 'a', 'abc', 'abcd', 'é' * 1000, '\0'])
def test_strings_give_the_same_bytes(text):
    plain = {'data': text}
    assert ros_types.STRING_MESSAGE_CDR(plain) == ros_types.string_message_cdr(plain)
    for bad, error in (({'data': '\udc80'}, UnicodeEncodeError), ({}, KeyError)):
        with pytest.raises(error):
            ros_types.string_message_cdr(bad)
        with pytest.raises(error):
            ros_types.STRING_MESSAGE_CDR(bad)


def test_a_type_without_a_compiled_serializer_gives_bytes_that_read_back():
    """The typestore's path (nested messages, sequences of them) gives bytes, as the others."""
    builder = ros_types.RosbagsBuilder()
    plain = status(values=[{'key': 'k', 'value': 'v'}, {'key': 'é', 'value': ''}])
    msgtype = 'diagnostic_msgs/msg/DiagnosticStatus'
    data = builder.serializer(msgtype)(plain)
    assert type(data) is bytes
    back = builder.typestore.deserialize_cdr(data, msgtype)
    assert (back.level, back.name, back.message, back.hardware_id) == (2, 'n', 'm', 'h')
    assert [(kv.key, kv.value) for kv in back.values] == [('k', 'v'), ('é', '')]
