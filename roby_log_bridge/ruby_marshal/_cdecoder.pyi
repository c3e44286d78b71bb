# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled Marshal decoder (_cdecoder.c): its types, for checkers."""

from typing import Any, Optional


class Decoder:
    """Decodes Marshal dumps with one registry, its Symbols cached across them."""

    def __init__(self, registry: object, helpers: object, max_depth: int,
                 slot_fields: dict[type, tuple[str, ...]],
                 slot_defaults: dict[type, tuple[Any, ...]],
                 expansion: Optional[tuple[int, int]] = None) -> None: ...

    def loads(self, data: bytes) -> Any: ...

    def loads_nested(self, data: bytes, base_depth: int) -> Any: ...


class MessageBuilder:
    """Builds the Messages of a decoded chunk (logfile.reader.messages_of)."""

    def __init__(self, message_type: type, decode_error: type[Exception],
                 max_sec: int) -> None: ...

    def __call__(self, value: object, last: list[int]) -> list[Any]: ...
