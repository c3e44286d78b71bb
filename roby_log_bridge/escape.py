# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

r"""
Text from a log, made inert in each format the bridge writes: one function per format.

A log is the input of whoever wrote it: a name, a message or an argument may
hold markup, script, quotes, line breaks or characters a format forbids. Every
writer puts such text through the function of its format, never through an
escape of its own:

- :func:`markup_text`, :func:`markup_attribute`: HTML and XML 1.0 (SVG) text and
  quoted attribute values. The characters XML 1.0 forbids (C0 controls but
  tab, line feed and carriage return; lone surrogates; U+FFFE, U+FFFF) are
  replaced by U+FFFD (they cannot be escaped: ``&#0;`` is ill-formed too);
  what the rest is (HTML or XML) is the same in both.
- :func:`script_json`: JSON inside an HTML ``<script>`` element, where ``<``
  could open ``</script>`` or ``<!--`` (the parser's script-escape state),
  and U+2028/U+2029 end a line in older JavaScript: those and ``>``, ``&``
  and lone surrogates are written as ``\uXXXX`` escapes, which JSON reads back
  as the same characters.
- :func:`json_line`: a JSON Lines record: U+0085, U+2028 and U+2029 (line
  breaks to some readers, Python's ``str.splitlines`` among them) and lone
  surrogates are escaped, so a record is one line to every reader.
- :func:`one_line`: line-oriented text (error lines, ``nm``-style symbol
  lists): what is not printable is escaped as ``ascii()`` escapes it, so an
  entry is one line whatever it holds.
- :func:`c_string`: a NUL-terminated UTF-8 string (CTF event fields);
  :func:`tsdl_string`: the inside of a string literal of CTF metadata.

Each takes None as the empty text (a log may lack a name: a task model
without one) and any other value as its ``str()``.
"""

import json
import re
from typing import Any

# what XML 1.0 allows no document to hold, even escaped
_NOT_XML = re.compile('[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]')
# a carriage return too: a parser reads it as a line feed
_MARKUP = {'&': '&amp;', '<': '&lt;', '>': '&gt;', '\r': '&#13;'}
# in an attribute: the quotes, and the white space a parser would normalise
_ATTRIBUTE = {**_MARKUP, '"': '&quot;', "'": '&#39;', '\t': '&#9;', '\n': '&#10;'}
_MARKUP_RE = re.compile('[&<>\r]')
_ATTRIBUTE_RE = re.compile('[&<>"\'\t\n\r]')
# the characters of JSON text that a <script> element must not see as they are
_SCRIPT = re.compile('[<>&\u2028\u2029\ud800-\udfff]')
_LINE_BREAKS = re.compile('[\x85\u2028\u2029\ud800-\udfff]')


def _text(value: Any) -> str:
    """Return any value as text, None as the empty one."""
    return '' if value is None else str(value)


def xml_chars(value: Any) -> str:
    """Return the text with every character XML 1.0 forbids replaced by U+FFFD."""
    return _NOT_XML.sub('\ufffd', _text(value))


def markup_text(value: Any) -> str:
    """Return the text as the content of an HTML or XML (SVG) element."""
    return _MARKUP_RE.sub(lambda m: _MARKUP[m.group()], xml_chars(value))


def markup_attribute(value: Any) -> str:
    """Return the text as an HTML or XML attribute value, for either quote."""
    return _ATTRIBUTE_RE.sub(lambda m: _ATTRIBUTE[m.group()], xml_chars(value))


def _unicode_escapes(pattern: re.Pattern[str], text: str) -> str:
    r"""Write what pattern matches in JSON text as ``\uXXXX`` (only strings hold it)."""
    return pattern.sub(lambda m: f'\\u{ord(m.group()):04x}', text)


def script_json(value: Any) -> str:
    """Return the JSON of a value, to be put as it is inside a ``<script>`` element."""
    return _unicode_escapes(_SCRIPT, json.dumps(value, ensure_ascii=False,
                                                separators=(',', ':'), allow_nan=False))


def json_line(value: Any) -> str:
    """Return the JSON of a value as one JSON Lines record (without its line feed)."""
    return _unicode_escapes(_LINE_BREAKS, json.dumps(value, ensure_ascii=False))


def one_line(value: Any) -> str:
    """Return the text with what is not printable escaped as ``ascii()`` escapes it."""
    return ''.join(c if c.isprintable() else ascii(c)[1:-1] for c in _text(value))


def c_string(value: Any) -> bytes:
    """Return the text as a NUL-terminated UTF-8 string (a NUL within it becomes a space)."""
    return _text(value).encode('utf-8', 'replace').replace(b'\0', b' ') + b'\0'


def tsdl_string(value: Any) -> str:
    """Return the text as the inside of a CTF metadata (TSDL) string literal: one line."""
    return one_line(value).replace('\\', '\\\\').replace('"', '\\"')
