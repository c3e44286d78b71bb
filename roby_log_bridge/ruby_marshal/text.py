# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

r"""
The text of Ruby String or Symbol bytes: one rule for names, whatever their encoding.

The bytes are read in their encoding (ASCII-8BIT, binary, read as UTF-8, as
Roby's names are; an encoding Python lacks, as UTF-8 too), and each byte
that is not part of a valid character is written ``\xNN`` (upper-case hex, as
Ruby's ``String#inspect``). A Symbol is decoded by it (a Symbol is a name),
and ``plan/text.py`` shows every name and message by it.
"""

import codecs
from typing import Optional


def text_of(raw: bytes, encoding: Optional[str] = None) -> str:
    """Return the text of bytes in a Ruby encoding (None: ASCII-8BIT) by the rule above."""
    codec = 'utf-8'
    if encoding is not None and encoding != 'ASCII-8BIT':
        try:
            codec = codecs.lookup(encoding).name
        except LookupError:
            pass   # an encoding Python does not know: read as UTF-8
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
