# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

r"""
How a Ruby String becomes text in a name or a message: one rule for every encoding.

Model names, event symbols and exception messages are shown as text, so
their Ruby encoding cannot be kept as it is in the canonical JSON form of
values: a String is its characters, read in its own encoding (UTF-8,
US-ASCII, ISO-8859-1, ...; a binary ASCII-8BIT String is read as UTF-8, as
Roby's names are), and each byte that is not part of a valid character is
written ``\xNN`` (upper-case hex, as Ruby's ``String#inspect``; the rule is
``ruby_marshal/text.py``'s, which Symbols are decoded by). In Ruby:
``str.dup.force_encoding(ASCII-8BIT ? 'UTF-8' : str.encoding).scrub { |b|
b.bytes.map { |c| format('\x%02X', c) }.join }.encode('UTF-8')``.
"""

from typing import Optional

from ..ruby_marshal.text import text_of
from ..ruby_marshal.types import EncodedBytes


def ruby_text(value: object) -> Optional[str]:
    """Return the text of a Ruby String or Symbol (the rule above), None for anything else."""
    if isinstance(value, str):          # UTF-8 String, Symbol, or text in its encoding
        return str(value)
    if type(value) is bytes:            # ASCII-8BIT
        return text_of(value)
    if type(value) is EncodedBytes:     # not valid in its encoding, or one Python lacks
        return text_of(bytes(value), value.encoding)
    return None
