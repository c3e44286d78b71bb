# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Roby's V2 interface replayed from the recorded sessions, on 127.0.0.1, and servers that lie.

The sessions (test/data/roby-interface/session_*.jsonl, from
/work/shared/roby-interface) are byte transcripts of Roby's own client and a
real ``roby run``: every ``recv()`` of each direction. ``Replay`` answers a
client's calls with what Roby sent after the same recorded call, byte for
byte: the recorded reads themselves, as they were cut. Each call the client
sends must be the recorded call's Marshal bytes (the handshake's client id
aside, which names the client's own address), or the replay records the
difference and closes the connection.

``calls`` lists the recorded calls (by index) the client makes, in order;
the others are left out as if a ghost had made them: their replies are
dropped, what Roby pushed meanwhile is still sent, frame by frame. So a
command that makes only some of the calls (``start ... --wait``) sees the
job progress that came after the calls it does not make.
"""

import base64
import json
import pathlib
import socket
import threading
import time

from wsproto.frame_protocol import FrameProtocol, Opcode

from roby_log_bridge.ruby_marshal import loads

SESSIONS = pathlib.Path(__file__).parent / 'data' / 'roby-interface'


def records(session):
    """Return the transcript's records of connection 1 with data: (direction, bytes)."""
    path = SESSIONS / f'session_{session}.jsonl'
    out = []
    for line in path.read_text().splitlines():
        r = json.loads(line)
        if r.get('conn') == 1 and 'b64' in r:
            out.append((r['dir'], base64.b64decode(r['b64'])))
    return out


def split_frames(data):
    """Return the raw frames (header included) of a stream of complete unmasked frames."""
    frames, pos = [], 0
    while pos < len(data):
        size, head = data[pos + 1] & 0x7F, 2
        if size == 126:
            size, head = int.from_bytes(data[pos + 2:pos + 4], 'big'), 4
        elif size == 127:
            size, head = int.from_bytes(data[pos + 2:pos + 10], 'big'), 10
        frames.append(data[pos:pos + head + size])
        pos += head + size
    assert pos == len(data), 'a recorded read ends inside a frame'
    return frames


def frame_payload(frame):
    """Return the Marshal payload of one raw unmasked frame."""
    size = frame[1] & 0x7F
    return frame[{126: 4, 127: 10}.get(size, 2):]


def client_payloads(data):
    """Return the unmasked payloads of client frames (a whole stream)."""
    protocol = FrameProtocol(client=False, extensions=[])
    protocol.receive_bytes(data)
    return [bytes(f.payload) for f in protocol.received_frames()
            if f.opcode is Opcode.BINARY]


class Section:
    """One recorded call and what Roby sent after it, until the next call."""

    def __init__(self, call):
        self.call = call              # unmasked Marshal payload of the call
        self.reads = []               # the s2c recv() data, as recorded

    @property
    def frames(self):
        """Return the raw frames Roby sent in this section."""
        return [f for r in self.reads for f in split_frames(r)]


def sections(session):
    """Return the recorded calls, each with what followed it."""
    out = []
    for direction, data in records(session):
        if direction == 'c2s':
            out.extend(Section(p) for p in client_payloads(data))
        else:
            out[-1].reads.append(data)
    return out


def is_reply(frame):
    """Return whether a raw frame is a reply (``:reply``, ``:bad_call``) to a call."""
    value = loads(frame_payload(frame))
    return str(value[0]) in ('reply', 'bad_call', 'protocol_error')


def same_call(sent, recorded):
    """Return whether a call is the recorded one (a handshake's client id may differ)."""
    if sent == recorded:
        return True
    a, b = loads(sent), loads(recorded)
    return (str(a[1]) == str(b[1]) == 'handshake' and a[0] == b[0] == []
            and list(map(str, a[2][1])) == list(map(str, b[2][1])) and a[3] == b[3] == {})


class Server:
    """A server on 127.0.0.1 (port 0) that runs ``handle(conn)`` for each connection."""

    def __init__(self, handle, connections=1):
        self.handle = handle
        self.sock = socket.socket()
        self.sock.bind(('127.0.0.1', 0))
        self.sock.listen()
        self.port = self.sock.getsockname()[1]
        self.errors = []
        self.conns = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._serve, args=(connections,), daemon=True)
        self._thread.start()

    def _accept(self):
        self.sock.settimeout(0.05)
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except socket.timeout:
                continue
            conn.settimeout(None)
            return conn
        raise OSError('stopped')

    def _serve(self, connections):
        try:
            for _ in range(connections):
                conn = self._accept()
                self.conns.append(conn)
                try:
                    self.handle(conn)
                except OSError:
                    pass   # the client went away
                except Exception as exc:   # what the test asserts on
                    self.errors.append(f'{type(exc).__name__}: {exc}')
                    conn.close()
        except OSError:
            pass   # closed by the test

    def close(self):
        """Stop listening and close every connection."""
        self._stop.set()
        self.sock.close()
        for conn in self.conns:
            conn.close()
        self._thread.join(timeout=5)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def read_message(conn, protocol):
    """Return the next client message's payload (None when the client closed)."""
    while True:
        for frame in protocol.received_frames():
            if frame.opcode is Opcode.CLOSE:
                return None
            if frame.opcode is Opcode.BINARY:
                return bytes(frame.payload)
        data = conn.recv(1 << 16)
        if not data:
            return None
        protocol.receive_bytes(data)


class Replay(Server):
    """
    The recorded session played back to one client, checked call by call.

    ``calls``: the recorded calls the client makes (indices, in order; all
    by default). ``mismatches`` lists the calls that differed. ``at_end``:
    ``'wait'`` keeps the connection open until the client closes it,
    ``'close'`` closes it once all is sent, ``'quit'`` right after the last
    call's answer (Roby quitting then), ``'hold'`` keeps it open, silent,
    after that answer (a job that never ends). ``piece``: send
    in pieces of that many bytes, each on its own (0: as recorded);
    ``pause``: seconds between two recorded reads (Roby's cycles apart).
    """

    def __init__(self, session='normal', calls=None, at_end='wait', connections=1, piece=0,
                 pause=0.0):
        self.sections = sections(session)
        self.piece = piece
        self.pause = pause
        self.calls = list(range(len(self.sections))) if calls is None else list(calls)
        self.at_end = at_end
        self.received = []
        super().__init__(self._replay, connections)

    def _send(self, conn, data):
        if not self.piece:
            conn.sendall(data)
            return
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        for i in range(0, len(data), self.piece):
            conn.sendall(data[i:i + self.piece])
            time.sleep(0.0001)

    def _ghosts(self, conn, start, end):
        """Send what Roby pushed after the calls start..end-1 that the client does not make."""
        for ghost in self.sections[start:end]:
            self._send(conn, b''.join(f for f in ghost.frames if not is_reply(f)))

    def _replay(self, conn):
        protocol = FrameProtocol(client=False, extensions=[])
        cursor = 0
        for n, index in enumerate(self.calls):
            sent = read_message(conn, protocol)
            if sent is None:
                return
            self.received.append(sent)
            expected = self.sections[index]
            if not same_call(sent, expected.call):
                raise AssertionError(f'call {index}: sent {loads(sent)!r}, recorded '
                                     f'{loads(expected.call)!r}')
            self._ghosts(conn, cursor, index)
            for data in expected.reads:
                self._send(conn, data)
                time.sleep(self.pause)
            # the ghost makes its calls right away, up to the client's next one
            cursor = self.calls[n + 1] if n + 1 < len(self.calls) else \
                index + 1 if self.at_end in ('quit', 'hold') else len(self.sections)
            self._ghosts(conn, index + 1, cursor)
        if self.at_end in ('close', 'quit'):
            conn.close()
            return
        while read_message(conn, protocol) is not None:
            pass
