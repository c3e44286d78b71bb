# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Build ROS message objects from the mapping's plain dicts.

One generic walk over the message definitions, for two targets: rosbags
typestore classes (bags) and rclpy message classes (nodes). Both get the same
plain data, so what a bag holds and what a node publishes cannot drift apart.
rclpy is imported only when the rclpy builder is used.
"""

import functools
import importlib
from typing import Any, Callable, Optional

from rosbags.interfaces import Nodetype
from rosbags.interfaces.typing import Fielddefs
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.store import Typestore

TYPESTORE = Stores.ROS2_JAZZY
STRING = 'std_msgs/msg/String'
DIAGNOSTIC_ARRAY = 'diagnostic_msgs/msg/DiagnosticArray'
_CDR_LE = b'\x00\x01\x00\x00'
_PAD = (b'', b'\0\0\0', b'\0\0', b'\0')


def string_message_cdr(plain: dict[str, Any]) -> bytes:
    """Return the CDR bytes of a std_msgs/String given as its plain dict, ``{'data': text}``."""
    return _CDR_LE + _cdr_string(plain['data'])


def _cdr_string(text: str) -> bytes:
    """Return a CDR string, unaligned: uint32 size with the NUL, UTF-8 bytes, NUL."""
    data = text.encode()
    return b''.join(((len(data) + 1).to_bytes(4, 'little'), data, b'\0'))


def _put_string(out: bytearray, text: str) -> None:
    """Append a CDR string, 4-aligned."""
    out += _PAD[len(out) % 4]
    out += _cdr_string(text)


def _put_uint32(out: bytearray, value: int) -> None:
    out += _PAD[len(out) % 4]
    out += value.to_bytes(4, 'little')


def diagnostic_array_cdr(plain: dict[str, Any],
                         bodies: Optional[dict[int, Any]] = None) -> bytes:
    """
    Return the CDR bytes of a diagnostic_msgs/DiagnosticArray (plain dicts).

    Only 4-byte alignment occurs in it (int32, uint32, strings), and the
    encapsulation header is 4 bytes, so alignment is by the buffer's length.
    ``bodies`` (a dict per topic) lets the compiled version copy the bytes of
    the statuses that the topic's previous message had (the same objects:
    the plan view sends most of them again each cycle); here every status is
    written.
    """
    out = bytearray(_CDR_LE)
    header = plain['header']
    out += header['stamp']['sec'].to_bytes(4, 'little', signed=True)
    out += header['stamp']['nanosec'].to_bytes(4, 'little')
    _put_string(out, header['frame_id'])
    statuses = plain['status']
    _put_uint32(out, len(statuses))
    for status in statuses:
        out.append(status['level'])
        _put_string(out, status['name'])
        _put_string(out, status['message'])
        _put_string(out, status['hardware_id'])
        values = status['values']
        _put_uint32(out, len(values))
        for kv in values:
            _put_string(out, kv['key'])
            _put_string(out, kv['value'])
    return bytes(out)


try:   # the compiled versions (``_cdr.c``), byte for byte the same (tested)
    from ._cdr import (
        diagnostic_array_cdr as DIAGNOSTIC_ARRAY_CDR, string_message_cdr as STRING_MESSAGE_CDR,
    )
except ImportError:   # not built: no compiler when the package was installed
    DIAGNOSTIC_ARRAY_CDR, STRING_MESSAGE_CDR = diagnostic_array_cdr, string_message_cdr


def jazzy_typestore() -> Typestore:
    """Return the rosbags typestore of ROS 2 Jazzy (never LATEST, which is Kilted)."""
    return get_typestore(TYPESTORE)


class RosbagsBuilder:
    """Plain dict -> rosbags message object, CDR bytes."""

    def __init__(self, typestore: Optional[Typestore] = None) -> None:
        self.typestore = typestore or jazzy_typestore()
        self._fields: dict[str, Fielddefs] = {}

    def build(self, msgtype: str, plain: dict[str, Any]) -> Any:
        """Return the typestore object of type msgtype holding plain."""
        fields = self._fields.get(msgtype)
        if fields is None:
            fields = self._fields[msgtype] = self.typestore.fielddefs[msgtype][1]
        kwargs = {}
        for name, desc in fields:   # desc[0], the node type, tells what desc[1] is
            value = plain[name]
            if desc[0] == Nodetype.NAME:
                value = self.build(desc[1], value)
            elif desc[0] == Nodetype.SEQUENCE or desc[0] == Nodetype.ARRAY:
                inner = desc[1][0]
                if inner[0] == Nodetype.NAME:
                    value = [self.build(inner[1], v) for v in value]
            kwargs[name] = value
        return self.typestore.types[msgtype](**kwargs)

    def serialize(self, msgtype: str, plain: dict[str, Any]) -> bytes:
        """Return the CDR serialization of plain as msgtype."""
        return self.serializer(msgtype)(plain)

    def serializer(self, msgtype: str) -> Callable[[dict[str, Any]], bytes]:
        """
        Return the function that serializes the plain dicts of one topic of msgtype.

        Most messages are Strings (the header and one CDR string) or
        DiagnosticArrays: compiled, byte for byte the typestore's (tested),
        and called without a Python frame. A topic's DiagnosticArrays reuse
        the bytes of the statuses its previous message had (see
        ``diagnostic_array_cdr``): a status is never changed once mapped.
        """
        if msgtype == STRING:
            return STRING_MESSAGE_CDR
        if msgtype == DIAGNOSTIC_ARRAY:
            return functools.partial(DIAGNOSTIC_ARRAY_CDR, bodies={})
        return functools.partial(self._serialize_any, msgtype)

    def _serialize_any(self, msgtype: str, plain: dict[str, Any]) -> bytes:
        # bytes, as the compiled serializers give (the typestore's is a memoryview)
        return bytes(self.typestore.serialize_cdr(self.build(msgtype, plain), msgtype))


class RclpyBuilder:
    """Plain dict -> rclpy message instance."""

    def __init__(self) -> None:
        self._classes: dict[str, type] = {}
        self._fields: dict[str, tuple[tuple[str, str], ...]] = {}

    def message_class(self, msgtype: str) -> type:
        """Return the rclpy class of ``pkg/msg/Name`` (or ``pkg/Name``)."""
        cls = self._classes.get(msgtype)
        if cls is None:
            parts = msgtype.split('/')
            package, name = parts[0], parts[-1]
            cls = getattr(importlib.import_module(f'{package}.msg'), name)
            self._classes[msgtype] = cls
            self._fields[msgtype] = tuple(cls.get_fields_and_field_types().items())
        return cls

    def build(self, msgtype: str, plain: dict[str, Any]) -> Any:
        """Return an rclpy message of type msgtype holding plain."""
        msg = self.message_class(msgtype)()
        for name, ftype in self._fields[msgtype]:
            value = plain[name]
            if ftype.startswith('sequence<'):
                inner = ftype[len('sequence<'):-1]
                if '/' in inner:
                    value = [self.build(inner, v) for v in value]
            elif '/' in ftype:
                value = self.build(ftype, value)
            elif ftype in ('octet', 'byte'):
                value = bytes([value])
            setattr(msg, name, value)
        return msg
