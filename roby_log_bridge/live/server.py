# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A client of Roby's log server (lib/roby/droby/logfile/server.rb, port 20200).

The server sends size-prefixed chunks: ``Marshal.dump([:log_server_connection_init,
size])``, then the log file after its 11-byte prologue (the options chunk,
then the cycles; the file is cut in pieces of up to 512 KiB that ignore chunk
boundaries, so this client reassembles), then
``Marshal.dump(:log_server_connection_init_done)``, then new data as Roby
writes it. After a reconnection the server sends the whole log again: cycles
already yielded are recognized and skipped; a different log (Roby restarted)
is a NewLog.
"""

import hashlib
import socket
import time

from ..errors import DecodeError
from ..logfile.reader import Cycle, cycle_decoder
from ..ruby_marshal import loads
from .framing import complete_chunks
from .items import NewLog, Status

INIT = 'log_server_connection_init'
INIT_DONE = 'log_server_connection_init_done'


class ServerSource:
    """Yields NewLog, Status and Cycle items from a Roby log server, reconnecting."""

    def __init__(self, host, port=20200, backoff=(0.2, 5.0), timeout=1.0):
        self.host = host
        self.port = port
        self.backoff = backoff
        self.timeout = timeout
        self.errors = []
        self._decode = cycle_decoder()
        self._log_key = None
        self._seen = 0

    def items(self, stop):
        """Yield items until ``stop()``; reconnect with exponential backoff."""
        delay = self.backoff[0]
        while not stop():
            try:
                sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
            except OSError as exc:
                yield Status('disconnected', f'{self.host}:{self.port}: {exc.strerror or exc}')
                end = time.monotonic() + delay
                while time.monotonic() < end and not stop():
                    time.sleep(0.05)
                delay = min(delay * 2, self.backoff[1])
                continue
            delay = self.backoff[0]
            yield Status('connected', f'{self.host}:{self.port}')
            try:
                yield from self._session(sock, stop)
            except OSError as exc:
                yield Status('disconnected', f'{self.host}:{self.port}: {exc}')
            finally:
                sock.close()

    def _session(self, sock, stop):
        sock.settimeout(0.1)
        buf = bytearray()
        state = {'init': False, 'header': False, 'index': 0, 'key': None}
        while not stop():
            try:
                data = sock.recv(1 << 20)
            except socket.timeout:
                continue
            if not data:
                yield Status('disconnected', 'the server closed the connection')
                return
            buf += data
            consumed = 0
            for consumed, payload in complete_chunks(buf):
                yield from self._chunk(payload, state)
            del buf[:consumed]

    def _chunk(self, payload, state):
        if not state['init']:
            value = loads(payload)
            if not (isinstance(value, list) and value and value[0] == INIT):
                raise OSError('not a Roby log server (no connection init)')
            state['init'] = True
            return
        if not state['header']:
            state['header'] = True   # the options chunk of the log
            return
        if payload[:2] == b'\x04\x08' and payload[2:3] == b':' \
                and payload.endswith(INIT_DONE.encode()):
            yield Status('live', 'initial data received')
            return
        index = state['index']
        state['index'] += 1
        if index == 0:
            key = hashlib.sha256(payload).hexdigest()
            if key != self._log_key:
                self._log_key, self._seen = key, 0
                yield NewLog(f'{self.host}:{self.port}', 'connected to a new log')
        if index < self._seen:
            return   # sent again after a reconnection
        try:
            cycle = Cycle(index, None, len(payload), self._decode(payload))
        except DecodeError as exc:
            self.errors.append(exc)
            yield Status('error', f'cycle {index} cannot be decoded: {exc.message}')
            self._seen = index + 1
            return
        self._seen = index + 1
        yield cycle
