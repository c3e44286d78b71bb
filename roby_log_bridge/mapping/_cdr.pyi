# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled CDR of std_msgs/String and DiagnosticArray (_cdr.c): its types, for checkers."""

from typing import Any, Optional


def string_message_cdr(plain: dict[str, Any]) -> bytes: ...


def diagnostic_array_cdr(plain: dict[str, Any],
                         bodies: Optional[dict[int, Any]] = None) -> bytes: ...
