# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Servers that lie to RobyInterface: each ends in one line naming HOST:PORT, bounded.

The frames are the recorded handshake reply (Roby's real bytes) or made
with wsproto's server side; Marshal payloads are Ruby's own dumps where
Roby's shape matters (``ruby`` is the oracle), our encoder's elsewhere.
"""

import socket
import struct
import subprocess
import time

import pytest
from wsproto.frame_protocol import FrameProtocol, Opcode

from interface_replay import read_message, Server, sections
from roby_log_bridge.errors import (
    InterfaceClosed, InterfaceProtocolError, InterfaceTimeout, InterfaceUnreachable,
)
from roby_log_bridge.interface import RobyInterface
from roby_log_bridge.ruby_marshal import dumps
from roby_log_bridge.ruby_marshal.types import RubyStruct, Symbol

HANDSHAKE = b''.join(sections('normal')[0].reads)   # Roby's reply, as it was sent


def frame(payload, opcode=Opcode.BINARY, fin=True):
    """Return one unmasked server frame."""
    protocol = FrameProtocol(client=False, extensions=[])
    if opcode is Opcode.BINARY:
        return bytes(protocol.send_data(payload, fin))
    return bytes(protocol._serialize_frame(opcode, payload, fin))


def ruby_dump(expr):
    """Return Ruby's Marshal.dump of a Ruby expression (Struct classes made as Roby's)."""
    script = ('module Roby; module Interface; module V2; module Protocol; '
              'Error = Struct.new(:class_name, :message, :backtrace); '
              'Task = Struct.new(:id, :model); '
              'end; end; end; end; Foo = Struct.new(:a); '
              f'STDOUT.write Marshal.dump({expr})')
    return subprocess.run(['ruby', '-e', script], capture_output=True, check=True).stdout


def handshaken(then):
    """Return a handler: answer the handshake as Roby did, then ``then(conn, protocol)``."""
    def handle(conn):
        protocol = FrameProtocol(client=False, extensions=[])
        assert read_message(conn, protocol) is not None
        conn.sendall(HANDSHAKE)
        then(conn, protocol)
    return handle


def hold(conn, protocol):
    """Keep the connection open, answering nothing, until the client closes it."""
    while read_message(conn, protocol) is not None:
        pass


def one_line(error, port):
    text = str(error)
    assert text.startswith(f'127.0.0.1:{port}') and '\n' not in text
    return text


def test_connection_refused_says_to_start_roby_with_v2():
    sock = socket.socket()
    sock.bind(('127.0.0.1', 0))
    port = sock.getsockname()[1]
    sock.close()
    with pytest.raises(InterfaceUnreachable) as refused:
        RobyInterface('127.0.0.1', port, timeout=2).connect()
    assert 'roby run --v2' in one_line(refused.value, port)


def test_a_server_that_never_answers_times_out():
    with Server(lambda conn: hold(conn, FrameProtocol(client=False, extensions=[]))) as server:
        start = time.monotonic()
        with pytest.raises(InterfaceTimeout) as timeout:
            RobyInterface('127.0.0.1', server.port, timeout=0.5).connect()
        assert time.monotonic() - start < 3
    assert 'no reply to handshake within 0.5 s' in one_line(timeout.value, server.port)


def test_a_late_reply_is_dropped_not_given_to_the_next_call():
    def late(conn, protocol):
        read_message(conn, protocol)                        # jobs: answered too late
        time.sleep(1.0)
        conn.sendall(frame(dumps([Symbol('reply'), 'late'])))
        read_message(conn, protocol)                        # log_dir
        conn.sendall(frame(dumps([Symbol('reply'), 'in time'])))
        hold(conn, protocol)
    with Server(handshaken(late)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=0.5) as roby:
            with pytest.raises(InterfaceTimeout):
                roby.jobs()
            roby.timeout = 5
            assert roby.call([], 'log_dir') == 'in time'


def test_a_v1_interface_is_told_apart():
    """Roby's V1 server runs ``handshake(*args)`` on our call: ``[[id, cmds], {}]`` gives {}."""
    def v1(conn):
        protocol = FrameProtocol(client=False, extensions=[])
        read_message(conn, protocol)
        conn.sendall(frame(ruby_dump('[:reply, {}]')))
        hold(conn, protocol)
    with Server(v1) as server:
        with pytest.raises(InterfaceProtocolError) as wrong:
            RobyInterface('127.0.0.1', server.port, timeout=2).connect()
    text = one_line(wrong.value, server.port)
    assert 'the handshake reply has no actions' in text and '--v2' in text


def test_roby_s_log_server_is_no_interface():
    """The log server (port 20200) sends size-prefixed Marshal: no RFC 6455 frame."""
    def log_server(conn):
        data = dumps([Symbol('log_server_connection_init'), 100])
        conn.sendall(struct.pack('<I', len(data)) + data)
        hold(conn, FrameProtocol(client=False, extensions=[]))
    with Server(log_server) as server:
        with pytest.raises(InterfaceProtocolError) as wrong:
            RobyInterface('127.0.0.1', server.port, timeout=2).connect()
    text = one_line(wrong.value, server.port)
    assert 'not a WebSocket frame' in text and "is this Roby's V2 interface?" in text


@pytest.mark.parametrize('header', [
    bytes([0x82, 127]) + struct.pack('>Q', 1 << 40),     # 1 TiB announced
    bytes([0x82, 127]) + struct.pack('>Q', (32 << 20) + 1),
])
def test_an_oversized_length_is_refused_at_once(header):
    def huge(conn, protocol):
        conn.sendall(header + b'\x04\x08' + b'x' * 70000)
        hold(conn, protocol)
    with Server(handshaken(huge)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5, max_message=1 << 16) as roby:
            start = time.monotonic()
            with pytest.raises(InterfaceProtocolError) as big:
                roby.jobs()
            assert time.monotonic() - start < 3
    text = one_line(big.value, server.port)
    assert f'at byte {len(HANDSHAKE)}: a message of more than {1 << 16} bytes' in text


@pytest.mark.parametrize('payload, why', [
    (b'\x04\x08[\x07:\x0areply', 'no Marshal data'),            # truncated
    (b'garbage!', 'no Marshal data'),
    (b'\x04\x08i\x06', 'not [tag, payload]'),                   # a bare 1
    (dumps([Symbol('job_progress'), ['started']]), 'job_progress is not [kind, job id'),
    (dumps([Symbol('exception'), [Symbol('fatal'), None]]), 'exception is not [kind,'),
])
def test_garbage_in_a_frame_ends_in_one_line(payload, why):
    def garbage(conn, protocol):
        conn.sendall(frame(payload))
        hold(conn, protocol)
    with Server(handshaken(garbage)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            with pytest.raises(InterfaceProtocolError) as bad:
                roby.jobs()
    text = one_line(bad.value, server.port)
    assert why in text and f' at byte {len(HANDSHAKE)}: ' in text   # the frame after Roby's


def test_unknown_structs_are_passed_on_generic():
    """A Struct of another name, or a Protocol struct of other members (another Roby): as is."""
    dump = ruby_dump('[:reply, [Foo.new(1), Roby::Interface::V2::Protocol::Task.new(6, "M")]]')

    def reply(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(frame(dump))
        hold(conn, protocol)
    with Server(handshaken(reply)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            foo, task = roby.call([], 'jobs')
    assert isinstance(foo, RubyStruct) and foo.class_name == 'Foo' and foo.members == {'a': 1}
    assert isinstance(task, RubyStruct) and task.members == {'id': 6, 'model': 'M'}


def test_fragments_pings_and_a_close_are_handled_as_the_rfc_says():
    payload = dumps([Symbol('reply'), {}])

    def fragmented(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(frame(b'are you there', Opcode.PING))
        conn.sendall(frame(payload[:5], fin=False) +
                     frame(payload[5:9], Opcode.CONTINUATION, fin=False) +
                     frame(b'', Opcode.PING) +              # between fragments: allowed
                     frame(payload[9:], Opcode.CONTINUATION))
        pongs = []
        for f in protocol.received_frames():
            pongs.append(f)
        while len(pongs) < 2:
            protocol.receive_bytes(conn.recv(100))
            pongs += [f for f in protocol.received_frames()]
        assert [(f.opcode, f.payload) for f in pongs] == [(Opcode.PONG, b'are you there'),
                                                          (Opcode.PONG, b'')]
        conn.sendall(bytes(protocol.close(1001, 'going away')))
        hold(conn, protocol)
    with Server(handshaken(fragmented)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            assert roby.jobs() == {}
            with pytest.raises(InterfaceClosed) as closed:
                roby.wait_for_job(1)
        assert server.errors == []
    text = one_line(closed.value, server.port)
    assert 'Roby closed the interface (code 1001, going away)' in text


@pytest.mark.parametrize('cut', [1, 3, 40])
def test_a_server_that_closes_mid_frame(cut):
    reply = frame(dumps([Symbol('reply'), 'x' * 300]))

    def closes(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(reply[:cut])
        conn.close()
    with Server(handshaken(closes)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            with pytest.raises(InterfaceClosed) as closed:
                roby.jobs()
    text = one_line(closed.value, server.port)
    assert 'Roby closed the connection' in text and 'did it quit?' in text


def test_a_text_frame_or_a_masked_one_is_refused():
    def text(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(bytes(FrameProtocol(client=False, extensions=[]).send_data('hello')))
        hold(conn, protocol)
    with Server(handshaken(text)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            with pytest.raises(InterfaceProtocolError) as bad:
                roby.jobs()
    assert 'a text frame' in one_line(bad.value, server.port)

    def masked(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(bytes(FrameProtocol(client=True, extensions=[]).send_data(b'\x04\x080')))
        hold(conn, protocol)
    with Server(handshaken(masked)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            with pytest.raises(InterfaceProtocolError) as bad:
                roby.jobs()
    assert 'masked frame' in one_line(bad.value, server.port)


def test_a_callback_that_raises_ends_the_connection_told():
    def progress(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(frame(dumps([Symbol('job_progress'), [Symbol('started'), 1, None]])) +
                     frame(dumps([Symbol('reply'), {}])))
        hold(conn, protocol)
    with Server(handshaken(progress)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=5) as roby:
            roby.on_job_progress(lambda message: 1 / 0)
            with pytest.raises(InterfaceClosed) as closed:
                roby.jobs()
    assert 'a message callback raised ZeroDivisionError' in one_line(closed.value, server.port)


def test_a_link_bomb_is_refused_bounded():
    """A few KiB of Marshal whose links expand to 10^8 values: refused as the log reader does."""
    bomb = ruby_dump('(a = [0] * 1000; b = [a] * 1000; [:reply, [b] * 100])')
    assert len(bomb) < 10_000

    def send(conn, protocol):
        read_message(conn, protocol)
        conn.sendall(frame(bomb))
        hold(conn, protocol)
    with Server(handshaken(send)) as server:
        with RobyInterface('127.0.0.1', server.port, timeout=10) as roby:
            start = time.monotonic()
            with pytest.raises(InterfaceProtocolError) as bad:
                roby.jobs()
            assert time.monotonic() - start < 5
    assert 'no Marshal data Roby would send' in one_line(bad.value, server.port)
