# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

r"""
How a Ruby String becomes text in a name or a message: one rule for every encoding.

Model names, event symbols and exception messages are shown as text, so
their Ruby encoding cannot be kept as it is in the canonical JSON form of
values: a String is its characters, read in its own encoding (UTF-8,
US-ASCII, ISO-8859-1, ...; a binary ASCII-8BIT String is read as UTF-8, as
Roby's names are), and each byte that is not part of a valid character is
written ``\xNN`` (upper-case hex, as Ruby's ``String#inspect``). In Ruby:
``str.dup.force_encoding(ASCII-8BIT ? 'UTF-8' : str.encoding).scrub { |b|
b.bytes.map { |c| format('\x%02X', c) }.join }.encode('UTF-8')``.
"""

import codecs

from ..ruby_marshal.types import EncodedBytes


def ruby_text(value):
    """Return the text of a Ruby String or Symbol (the rule above), None for anything else."""
    if isinstance(value, str):          # UTF-8 String, Symbol, or text in its encoding
        return str(value)
    if type(value) is bytes:            # ASCII-8BIT
        return _scrubbed(value, 'utf-8')
    if type(value) is EncodedBytes:     # not valid in its encoding, or one Python lacks
        try:
            codec = codecs.lookup(value.encoding).name
        except LookupError:
            codec = 'utf-8'
        return _scrubbed(bytes(value), codec)
    return None


def _scrubbed(raw, codec):
    r"""Decode raw bytes, writing every byte of an invalid sequence as ``\xNN`` (hex)."""
    parts = []
    while raw:
        try:
            parts.append(raw.decode(codec))
            break
        except UnicodeDecodeError as exc:
            parts.append(raw[:exc.start].decode(codec))
            parts.append(''.join(f'\\x{b:02X}' for b in raw[exc.start:exc.end]))
            raw = raw[exc.end:]
    return ''.join(parts)
