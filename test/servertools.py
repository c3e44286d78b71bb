# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Test servers on 127.0.0.1: Roby's log server protocol, and servers that lie."""

import socket
import struct
import threading
import time

from roby_log_bridge.ruby_marshal import dumps
from roby_log_bridge.ruby_marshal.types import Symbol


def framed(data):
    """Return data with its u32 LE size prefix."""
    return struct.pack('<I', len(data)) + data


def send_log(client, path, upto=None, piece=700):
    """
    Send what Roby's log server sends a new client, byte for byte.

    The log after its prologue, in pieces of ``piece`` bytes (Roby: 512 KiB)
    that cut chunks, between the connection init and init done messages.
    """
    data = path.read_bytes()[11:upto]
    client.sendall(framed(dumps([Symbol('log_server_connection_init'), len(data)])))
    for i in range(0, len(data), piece):
        client.sendall(data[i:i + piece])
        time.sleep(0.002)
    client.sendall(framed(dumps(Symbol('log_server_connection_init_done'))))


class RobyLogServer:
    """A test server speaking Roby's log server protocol, driven by the test."""

    def __init__(self, path, piece=700, host='127.0.0.1'):
        self.path = path
        self.piece = piece
        self.sock = socket.socket(socket.AF_INET6 if ':' in host else socket.AF_INET)
        self.sock.bind((host, 0))
        self.sock.listen()
        self.port = self.sock.getsockname()[1]
        self.clients = []

    def accept_and_send_initial(self, upto):
        client, _ = self.sock.accept()
        send_log(client, self.path, upto, self.piece)
        self.clients.append(client)
        return client

    def close(self):
        for c in self.clients:
            c.close()
        self.sock.close()


class LyingServer:
    """
    Accepts connections for at most ``duration`` seconds, then stops by itself.

    Connection n is handled by ``handlers[n]`` (the last one for all later
    ones), ``handler(client)``, then closed. ``connections`` counts them. A
    handler that keeps its client waiting calls ``hold(seconds)``, which
    ``close()`` ends at once (a sleep would hold up close()'s join).
    """

    def __init__(self, handlers, duration=10.0, host='127.0.0.1'):
        self.handlers = handlers
        self.connections = 0
        self.sock = socket.socket(socket.AF_INET6 if ':' in host else socket.AF_INET)
        self.sock.bind((host, 0))
        self.sock.listen(64)
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self._deadline = time.monotonic() + duration
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self):
        while time.monotonic() < self._deadline:
            try:
                client, _ = self.sock.accept()
            except socket.timeout:
                continue
            handler = self.handlers[min(self.connections, len(self.handlers) - 1)]
            self.connections += 1
            with client:
                try:
                    handler(client)
                except OSError:
                    pass   # the client hung up on a lie: what the test wants
        self.sock.close()

    def hold(self, seconds):
        """Keep the client waiting ``seconds``, or until close()."""
        self._closing.wait(seconds)

    def close(self):
        self._deadline = 0
        self._closing.set()
        self._thread.join(timeout=5)
