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
    """What a piece of the stream held: whole messages, bytes to send back, a close."""

    messages: list[bytes]
    replies: list[bytes]
    closed: Optional[tuple[int, str]]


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
        self._size = 0
        self._received = 0      # stream offset of the end of what was fed
        self._start = 0         # stream offset of the message being read
        self._closed = False

    def encode(self, payload: bytes) -> bytes:
        """Return one masked binary frame holding payload."""
        return bytes(self._protocol.send_data(payload, fin=True))

    def close_frame(self) -> bytes:
        """Return a close frame (normal closure), for a polite end."""
        return bytes(self._protocol.close(1000))

    def feed(self, data: bytes) -> Received:
        """Take the next bytes of the stream; return what they complete."""
        messages: list[bytes] = []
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
                if frame.opcode is Opcode.PING:
                    assert isinstance(frame.payload, bytes)
                    replies.append(bytes(self._protocol.pong(frame.payload)))
                    continue
                if frame.opcode is Opcode.PONG:
                    continue
                if frame.opcode is Opcode.TEXT:
                    raise self._error('a text frame (Roby sends binary frames only)')
                self._add(frame.payload, frame.frame_finished and frame.message_finished,
                          messages)
        except ParseFailed as exc:
            raise self._error(f'not a WebSocket frame as RFC 6455 has it: {exc}') from None
        self._received += len(data)
        return Received(messages, replies, closed)

    @property
    def holding(self) -> bool:
        """Return whether part of a message was received and not its end."""
        return bool(self._parts)

    def _add(self, payload: object, finished: bool, messages: list[bytes]) -> None:
        assert isinstance(payload, (bytes, bytearray))
        self._size += len(payload)
        if self._size > self.max_message:
            raise self._error(f'a message of more than {self.max_message} bytes')
        self._parts.append(bytes(payload))
        if finished:
            messages.append(b''.join(self._parts))
            self._parts.clear()
            self._size = 0

    def _error(self, what: str) -> InterfaceProtocolError:
        return InterfaceProtocolError(f'{what}: is this Roby\'s V2 interface?', self.name,
                                      self._received)
