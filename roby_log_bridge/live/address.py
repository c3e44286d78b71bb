# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
``HOST[:PORT]`` as users give a server: Roby's log server (``tail --server``), its interface.

One reading for every command and node that connects somewhere, each with
its own default port.
"""

import ipaddress
import re

_ADDRESS = re.compile(r'\[(?P<v6>[^\[\]]*)\](?::(?P<v6port>[^:]*))?|(?P<host>[^:\[\]]+)'
                      r'(?::(?P<port>[^:]*))?')
_FORMS = 'HOST[:PORT], [IPV6][:PORT] or IPV6'


def parse_address(text: str, default_port: int) -> tuple[str, int]:
    """
    Return (host, port) of ``HOST[:PORT]``, ``[IPV6][:PORT]`` or a bare IPv6 address.

    The port defaults to ``default_port``; a bare IPv6 address has none (its
    colons would make one ambiguous). ValueError names the value and why.
    """
    if text.count(':') > 1 and not text.startswith('['):
        _ipv6(text, text)
        return text, default_port
    match = _ADDRESS.fullmatch(text)
    if match is None or any(c.isspace() for c in text):
        raise ValueError(f'{text!r} is not {_FORMS}')
    if match['v6'] is not None:
        host, port = _ipv6(match['v6'], text), match['v6port']
    else:
        host, port = match['host'], match['port']
    return host, default_port if port is None else _port(port, text)


def _ipv6(host: str, text: str) -> str:
    try:
        ipaddress.IPv6Address(host)
    except ValueError:
        raise ValueError(f'{text!r} is not {_FORMS}: {host!r} is no IPv6 address') from None
    return host


def _port(port: str, text: str) -> int:
    if not re.fullmatch('[0-9]{1,5}', port) or not 0 < int(port) < 65536:
        raise ValueError(f'{text!r} is not {_FORMS}: the port must be a number in 1..65535')
    return int(port)


def server_address(host: str, port: int) -> str:
    """Return ``HOST:PORT``, ``[IPV6]:PORT`` for an IPv6 host: what parse_address reads."""
    return f'[{host}]:{port}' if ':' in host else f'{host}:{port}'
