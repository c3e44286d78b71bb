# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A client of Roby's log server (lib/roby/droby/logfile/server.rb, on DEFAULT_PORT).

The server sends size-prefixed chunks: ``Marshal.dump([:log_server_connection_init,
size])``, then the log file after its 11-byte prologue (the options chunk,
then the cycles; the file is cut in pieces of up to 512 KiB that ignore chunk
boundaries, so this client reassembles), then
``Marshal.dump(:log_server_connection_init_done)``, then new data as Roby
writes it. After a reconnection the server sends the whole log again: cycles
already yielded are recognized and skipped; a different log (Roby restarted)
is a NewLog. A frame is checked as soon as its size prefix arrives (see
``framing``), so a lying server costs at most ``MAX_CHUNK`` of memory.
"""

import hashlib
import io
import socket
import time
from typing import Callable, Generator, Iterator, Optional, TypedDict, Union

from .address import server_address
from ..errors import DecodeError
from ..logfile.reader import cycle_decoder
from ..ruby_marshal import loads
from .framing import check_frame, complete_chunks
from .items import Item, NewLog, Status

# the port Roby's log server listens on unless told otherwise (Roby's DEFAULT_PORT)
DEFAULT_PORT = 20200
INIT = 'log_server_connection_init'
INIT_DONE = 'log_server_connection_init_done'
# what one recv asks for; the rest of a frame that needs more is read into a buffer of its size
RECV_SIZE = 1 << 20


class _Session(TypedDict):
    """What one connection has seen: the server's init, the header, cycles, where."""

    live: bool      # the initial data was received: a healthy session
    init: bool
    header: bool
    index: int      # the number of the next cycle
    at: int         # the stream offset of the chunk being read


class ServerSource:
    """
    Yields NewLog, Status and Cycle items from a Roby log server, reconnecting.

    A refused or closed connection, and anything the server sends that breaks
    the protocol (a frame that is not Marshal, a size prefix past
    ``MAX_CHUNK``), end the connection with one Status naming HOST:PORT, then
    the client waits before reconnecting: ``backoff[0]`` seconds, doubled
    after each failure up to ``backoff[1]``, back to the minimum only after a
    session that delivered the log and ended without a protocol error.
    """

    def __init__(self, host: str, port: int = DEFAULT_PORT,
                 backoff: tuple[float, float] = (0.2, 5.0), timeout: float = 1.0) -> None:
        self.host = host
        self.port = port
        self.backoff = backoff
        self.timeout = timeout
        self._decode = cycle_decoder()
        self._log_key: Union[str, None] = None
        self._seen = 0

    @property
    def name(self) -> str:
        """Return HOST:PORT ([IPV6]:PORT)."""
        return server_address(self.host, self.port)

    def items(self, stop: Callable[[], bool]) -> Iterator[Item]:
        """Yield items until ``stop()``; reconnect with exponential backoff."""
        delay = self.backoff[0]
        while not stop():
            state = _Session(live=False, init=False, header=False, index=0, at=0)
            try:
                sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
            except OSError as exc:
                status = Status('disconnected', f'{self.name}: {exc.strerror or exc}')
            else:
                yield Status('connected', self.name)
                ended = yield from self._connected(sock, stop, state)
                if ended is None:
                    return   # stopped: the connection did not fail
                status = ended
            healthy = state['live'] and status.state != 'error'
            delay = self.backoff[0] if healthy else delay
            yield Status(status.state, f'{status.detail}; reconnecting in {delay:.1f} s')
            end = time.monotonic() + delay
            while time.monotonic() < end and not stop():
                time.sleep(0.05)
            delay = min(delay * 2, self.backoff[1])

    def _connected(self, sock: socket.socket, stop: Callable[[], bool],
                   state: '_Session') -> Generator[Item, None, Optional[Status]]:
        """Run one session; return the Status that ended it, None on ``stop()``."""
        try:
            closed = yield from self._session(sock, stop, state)
        except DecodeError as exc:   # what Roby's log server never sends
            return Status('error', f'{self.name} at byte {state["at"]} of the '
                                   f'stream: {exc.message}')
        except OSError as exc:
            return Status('disconnected', f'{self.name}: {exc.strerror or exc}')
        finally:
            sock.close()
        if not closed:
            return None
        return Status('disconnected', f'{self.name}: the server closed the connection')

    def _session(self, sock: socket.socket, stop: Callable[[], bool],
                 state: '_Session') -> Generator[Item, None, bool]:
        """Yield what the server sends; return True if it closed, False on ``stop()``."""
        sock.settimeout(0.1)
        buf = bytearray()
        received = 0   # stream offset of buf[0]
        while not stop():
            try:
                data = sock.recv(RECV_SIZE)
            except socket.timeout:
                continue
            if not data:
                return True
            buf += data
            consumed = 0
            try:
                for consumed, payload in complete_chunks(buf):
                    state['at'] = received + consumed - len(payload) - 4
                    yield from self._chunk(payload, state)
                    if stop():
                        return False
            except DecodeError as exc:
                if exc.offset is not None:   # a frame refused by complete_chunks
                    state['at'] = received + exc.offset
                raise
            del buf[:consumed]
            received += consumed
            if len(buf) >= 4 and 4 + (length := check_frame(buf[:6])) - len(buf) > RECV_SIZE:
                frame = self._rest_of_frame(sock, stop, buf, length)
                if frame is None:
                    return not stop()
                state['at'] = received
                yield from self._chunk(frame, state)
                buf = bytearray()
                received += 4 + length
        return False

    @staticmethod
    def _rest_of_frame(sock: socket.socket, stop: Callable[[], bool], head: bytearray,
                       length: int) -> Optional[bytes]:
        """
        Receive the rest of a large frame straight into a buffer of its size.

        So a frame costs its size once, whatever its bound: growing a buffer
        and slicing the payload out of it held it three times (127 MiB: +390
        MB). The BytesIO hands its buffer over as the payload without a copy.
        Returns None if the server closed the connection first or on ``stop()``.
        """
        frame = io.BytesIO(bytes(length))
        with frame.getbuffer() as view:
            filled = len(head) - 4
            view[:filled] = head[4:]
            while filled < length:
                if stop():
                    return None
                try:
                    got = sock.recv_into(view[filled:], min(length - filled, RECV_SIZE))
                except socket.timeout:
                    continue
                if not got:
                    return None
                filled += got
        return frame.getvalue()

    def _chunk(self, payload: bytes, state: '_Session') -> Iterator[Item]:
        if not state['init']:
            try:
                value = loads(payload)
            except DecodeError as exc:
                raise DecodeError(f'not a Roby log server: {exc.message}') from None
            if not (isinstance(value, list) and value and value[0] == INIT):
                raise DecodeError('not a Roby log server (no connection init)')
            state['init'] = True
            return
        if not state['header']:
            state['header'] = True   # the options chunk of the log
            return
        if payload[:2] == b'\x04\x08' and payload[2:3] == b':' \
                and payload.endswith(INIT_DONE.encode()):
            state['live'] = True
            yield Status('live', 'initial data received')
            return
        index = state['index']
        state['index'] += 1
        if index == 0:
            key = hashlib.sha256(payload).hexdigest()
            if key != self._log_key:
                self._log_key, self._seen = key, 0
                yield NewLog(self.name, 'connected to a new log')
        if index < self._seen:
            return   # sent again after a reconnection
        self._seen = index + 1
        try:
            cycle = self._decode(index, None, payload)
        except DecodeError as exc:
            yield Status('error', f'{self.name} at byte {state["at"]} of the stream: '
                                  f'cycle {index} cannot be decoded: {exc.message}')
            return
        yield cycle
