# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
ROS 2 rules for fully qualified topic names, without rclpy.

The same checks, in the same order, as ``rmw_validate_full_topic_name``: a
bag or a node must never get a name that ROS 2 refuses.
"""

import string
from typing import Optional

# RMW_TOPIC_MAX_NAME_LENGTH: 255 characters, less 8 for the DDS prefixes ("rt/" ...)
MAX_LENGTH = 255 - 8
_ALLOWED = frozenset(string.ascii_letters + string.digits + '_/')


def topic_name_problem(name: str) -> Optional[str]:
    """Return why ``name`` is not a valid fully qualified ROS 2 topic name, or None."""
    if not name:
        return 'is empty'
    if name[0] != '/':
        return 'must start with /'
    if name[-1] == '/':
        return 'must not end with /'
    bad = next((i for i, c in enumerate(name) if c not in _ALLOWED), None)
    if bad is not None:
        return (f'has {name[bad]!r} at {bad}: only ASCII letters, digits, _ and / '
                'are allowed')
    if '//' in name:
        return f"repeats / at {name.index('//') + 1}"
    for i, c in enumerate(name[:-1]):
        if c == '/' and name[i + 1].isdigit():
            return f'has a name token starting with a digit at {i + 1}'
    if len(name) > MAX_LENGTH:
        return f'is longer than {MAX_LENGTH} characters'
    return None
