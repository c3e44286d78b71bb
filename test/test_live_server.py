# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The log server client against real servers on 127.0.0.1 that lie or hang up."""

import struct
import time
import tracemalloc

import pytest

from conftest import DATA
from roby_log_bridge.live import ServerSource, Status
from roby_log_bridge.live.address import parse_address
from roby_log_bridge.interface import DEFAULT_PORT as INTERFACE_PORT
from roby_log_bridge.live.server import DEFAULT_PORT
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.logfile.reader import Cycle
from servertools import framed, LyingServer, send_log

BASIC = DATA / 'basic' / 'basic.log'


def run_client(server, until, timeout, backoff=(0.05, 0.4), host='127.0.0.1'):
    """Collect what a client yields until ``until(items)`` or the timeout."""
    source = ServerSource(host, server.port, backoff=backoff)
    items = []
    deadline = time.monotonic() + timeout
    for item in source.items(lambda: until(items) or time.monotonic() > deadline):
        items.append(item)
    server.close()
    return items


def errors(items):
    return [i.detail for i in items if isinstance(i, Status) and i.state == 'error']


def test_frames_that_are_not_marshal_are_bad_connections_then_the_log_comes():
    """A wrong Marshal version, then invalid Marshal: each a reported bad connection."""
    server = LyingServer([lambda c: c.sendall(framed(b'\x04\x09[\x00')),
                          lambda c: c.sendall(framed(b'\x04\x08\xff\xff\xff')),
                          lambda c: send_log(c, BASIC)])
    want = len(list(LogReader(BASIC).cycles()))
    items = run_client(server, lambda items: sum(isinstance(i, Cycle) for i in items) == want,
                       timeout=20)
    name = f'127.0.0.1:{server.port}'
    bad = errors(items)
    assert len(bad) == 2, items
    assert bad[0].startswith(f'{name} at byte 0 of the stream: chunk does not start with '
                             'Marshal 4.8 (bytes 0409)')
    assert bad[1].startswith(f'{name} at byte 0 of the stream: not a Roby log server: ')
    assert all('reconnecting in' in b for b in bad)
    assert [i.index for i in items if isinstance(i, Cycle)] == list(range(want))
    assert server.connections == 3


def test_a_huge_length_prefix_is_refused_at_once():
    """2^32-1 then data as fast as the server can send: the client never buffers it."""
    sent = []

    def flood(client):
        client.sendall(b'\xff\xff\xff\xff')
        block = b'\x00' * (1 << 20)
        for _ in range(1536):   # 1.5 GiB, unless the client hangs up first
            client.sendall(block)
            sent.append(len(block))

    server = LyingServer([flood])
    tracemalloc.start()
    items = run_client(server, lambda items: len(errors(items)) >= 3, timeout=20)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert errors(items)[0].startswith(
        f'127.0.0.1:{server.port} at byte 0 of the stream: chunk size prefix 4294967295 '
        'exceeds the')
    assert peak < 8 << 20, peak
    assert sum(sent) < 3 * 64 << 20, sum(sent)   # each connection cut off at once


def test_a_server_that_closes_at_once_gets_backoff():
    """Default backoff (0.2 s doubling to 5 s): a handful of connections in 3 s."""
    server = LyingServer([lambda c: None])
    items = run_client(server, lambda items: False, timeout=3.0, backoff=(0.2, 5.0))
    assert 3 <= server.connections <= 6, server.connections
    closed = [i.detail for i in items if isinstance(i, Status) and i.state == 'disconnected']
    assert closed[:3] == [f'127.0.0.1:{server.port}: the server closed the connection; '
                          f'reconnecting in {d} s' for d in ('0.2', '0.4', '0.8')]


@pytest.mark.parametrize('text, address', [
    ('roby-host', ('roby-host', DEFAULT_PORT)), ('roby-host:1', ('roby-host', 1)),
    ('10.0.0.2:65535', ('10.0.0.2', 65535)), ('::1', ('::1', DEFAULT_PORT)),
    ('[::1]', ('::1', DEFAULT_PORT)), ('[::1]:20201', ('::1', 20201)),
    ('fe80::1%eth0', ('fe80::1%eth0', DEFAULT_PORT)), ('[2001:db8::7]:80', ('2001:db8::7', 80))])
def test_server_addresses(text, address):
    assert parse_address(text, DEFAULT_PORT) == address
    # the interface's default port for the same forms
    assert parse_address(text, INTERFACE_PORT) == \
        (address[0], INTERFACE_PORT if address[1] == DEFAULT_PORT else address[1])


@pytest.mark.parametrize('text, why', [
    ('h:99999', 'the port must be a number in 1..65535'), ('h:0', 'in 1..65535'),
    ('h:-1', 'in 1..65535'), ('h:', 'in 1..65535'), ('h:٣', 'in 1..65535'),
    ('[::1]:99999', 'in 1..65535'), ('[::1]:', 'in 1..65535'), ('[::1', ''), ('::1]', ''),
    ('[::1]]', ''), ('[roby-host]:5', "'roby-host' is no IPv6 address"), ('a:b:c', 'no IPv6'),
    ('', ''), (':5', ''), ('h :5', ''), ('h\n', '')])
def test_bad_server_addresses_name_the_value(text, why):
    with pytest.raises(ValueError) as err:
        parse_address(text, DEFAULT_PORT)
    assert str(err.value).startswith(f'{text!r} is not HOST[:PORT], [IPV6][:PORT] or IPV6')
    assert why in str(err.value) and '\n' not in str(err.value)


def test_an_ipv6_server():
    server = LyingServer([lambda c: send_log(c, BASIC)], host='::1')
    want = len(list(LogReader(BASIC).cycles()))
    host, port = parse_address(f'[::1]:{server.port}', DEFAULT_PORT)
    assert port == server.port
    items = run_client(server, lambda items: sum(isinstance(i, Cycle) for i in items) == want,
                       timeout=20, host=host)
    assert [i.index for i in items if isinstance(i, Cycle)] == list(range(want))
    assert Status('connected', f'[::1]:{server.port}') in items


def test_a_stopped_client_reports_no_disconnection():
    """Stopping is no closed connection: nothing to log while a node shuts down."""
    server = LyingServer([lambda c: (send_log(c, BASIC), server.hold(2))])
    items = run_client(server, lambda items: Status('live', 'initial data received') in items,
                       timeout=20)
    assert items[-1] == Status('live', 'initial data received'), items[-3:]


def test_a_large_frame_fed_slowly_costs_its_size_once():
    """127 MiB announced, then sent 1 MiB at a time: held once (before: three times)."""
    size = 127 << 20

    def slow(client):
        client.sendall(struct.pack('<I', size) + b'\x04\x08')
        block, sent = b'\x00' * (1 << 20), 2
        while sent < size:
            client.sendall(block[:size - sent])
            sent += min(len(block), size - sent)
            time.sleep(0.002)
        server.hold(2)

    server = LyingServer([slow], duration=60)
    tracemalloc.start()
    items = run_client(server, lambda items: len(errors(items)) >= 1, timeout=60)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    assert errors(items)[0].startswith(f'127.0.0.1:{server.port} at byte 0 of the stream: '
                                       'not a Roby log server: '), items
    assert peak < size + (16 << 20), peak


@pytest.mark.quiet
def test_a_stop_during_a_large_frame_ends_the_client_at_once():
    """A frame that never completes: stop() is seen between two reads."""
    def stall(client):
        client.sendall(struct.pack('<I', 100 << 20) + b'\x04\x08' + b'\x00' * (4 << 20))
        server.hold(10)

    server = LyingServer([stall], duration=20)
    source = ServerSource('127.0.0.1', server.port)
    stop_at = time.monotonic() + 1.5
    items = list(source.items(lambda: time.monotonic() > stop_at))
    late = time.monotonic() - stop_at
    server.close()
    assert items == [Status('connected', f'127.0.0.1:{server.port}')]
    assert late < 0.5, late
