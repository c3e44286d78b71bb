# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
RFC 6455 frames without the HTTP upgrade, as Roby's V2 interface speaks them.

Roby's ``Channel`` (lib/roby/interface/v2/channel.rb) writes one binary
frame per ``Marshal.dump`` straight onto the TCP stream, with the Ruby
``websocket`` gem's frame classes and no handshake. wsproto's frame layer
(``FrameProtocol``) is exactly that: RFC 6455 framing that owns no socket and
no handshake, with the RFC's checks (masking by the client only, minimal
7/16/64-bit lengths, reserved bits, control frames unfragmented and at most
125 bytes, fragments reassembled). It hands a frame's payload over as it
arrives, so the size bound here is checked before a lying length is waited
on: a hostile server costs at most ``max_message`` bytes.
"""

from dataclasses import dataclass
from typing import Optional

from wsproto.frame_protocol import FrameProtocol, Opcode, ParseFailed

from ..errors import InterfaceProtocolError

# Roby's Channel refuses to buffer more than 25 MiB for one client
# (max_write_buffer_size): no message it sends can be larger.
MAX_MESSAGE = 32 << 20


@dataclass(frozen=True)
class Received:
    """
    What a piece of the stream completed: messages, bytes to send back, a close.

    ``messages`` are ``(stream offset of the message's first frame, payload)``.
    """

    messages: list[tuple[int, bytes]]
    replies: list[bytes]
    closed: Optional[tuple[int, str]]


def _header_size(payload: int) -> int:
    """Return the size of an unmasked frame header for that payload length (RFC 6455 5.2)."""
    return 2 if payload < 126 else 4 if payload < 1 << 16 else 10


class ClientFramer:
    """
    The client side of one connection: frames out, messages in.

    ``feed(data)`` takes the bytes as they arrive and returns the messages
    completed by them, with the pong of each ping and the answer to a close;
    anything the RFC forbids, a text frame (Roby sends binary frames only) or
    a message over ``max_message`` raises InterfaceProtocolError, located at
    the stream offset of the frame that broke the rule.
    """

    def __init__(self, name: str, max_message: int = MAX_MESSAGE) -> None:
        self.name = name
        self.max_message = max_message
        self._protocol = FrameProtocol(client=True, extensions=[])
        self._parts: list[bytes] = []
        self._size = 0          # bytes of the message being read
        self._frame = 0         # bytes of the frame being read's payload
        self._at = 0            # stream offset of the frame being read
        self._start = 0         # stream offset of the message being read
        self._closed = False

    def encode(self, payload: bytes) -> bytes:
        """Return one masked binary frame holding payload."""
        return bytes(self._protocol.send_data(payload, fin=True))

    def feed(self, data: bytes) -> Received:
        """Take the next bytes of the stream; return what they complete."""
        messages: list[tuple[int, bytes]] = []
        replies: list[bytes] = []
        closed: Optional[tuple[int, str]] = None
        self._protocol.receive_bytes(data)
        try:
            for frame in self._protocol.received_frames():
                if frame.opcode is Opcode.CLOSE:
                    assert isinstance(frame.payload, tuple)   # (code, reason) for a close
                    closed = (int(frame.payload[0]), str(frame.payload[1]))
                    if not self._closed:
                        replies.append(bytes(self._protocol.close(closed[0])))
                    self._closed = True
                    break
                if frame.opcode is Opcode.TEXT:
                    raise self._error('a text frame (Roby sends binary frames only)')
                assert isinstance(frame.payload, bytes)   # binary, ping or pong
                if frame.opcode is Opcode.PING:
                    replies.append(bytes(self._protocol.pong(frame.payload)))
                elif frame.opcode is not Opcode.PONG:
                    self._add(frame.payload, frame.message_finished, messages)
                self._frame += len(frame.payload)
                if frame.frame_finished:
                    self._at += _header_size(self._frame) + self._frame
                    self._frame = 0
        except ParseFailed as exc:
            raise self._error(f'not a WebSocket frame as RFC 6455 has it: {exc}') from None
        return Received(messages, replies, closed)

    @property
    def holding(self) -> bool:
        """Return whether part of a frame or message was received and not its end."""
        return bool(self._parts) or self._frame > 0

    def _add(self, payload: bytes, finished: bool, messages: list[tuple[int, bytes]]) -> None:
        if not self._parts:
            self._start = self._at
        self._size += len(payload)
        if self._size > self.max_message:
            raise self._error(f'a message of more than {self.max_message} bytes')
        self._parts.append(payload)
        if finished:
            messages.append((self._start, b''.join(self._parts)))
            self._parts.clear()
            self._size = 0

    def _error(self, what: str) -> InterfaceProtocolError:
        return InterfaceProtocolError(f'{what}: is this Roby\'s V2 interface?', self.name,
                                      self._at)
