# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The compiled canonical JSON encoder (_cjson.c): its types, for checkers."""

from typing import Any, Callable, Optional


class Encoder:
    """Encodes decoded values as canonical JSON text in one pass."""

    def __init__(self, symbol: type, distinct_key: type, hash_with_default: type,
                 ruby_set: type, object_classes: frozenset[type],
                 to_canonical: Callable[..., Any]) -> None: ...

    def encode(self, value: object, hook: Optional[Callable[[Any], Any]]) -> str: ...

    def encode_in(self, head: dict[str, Any], key: str, value: object,
                  hook: Optional[Callable[[Any], Any]]) -> str: ...

    def encode_with(self, head: dict[str, Any], key: str, value: object,
                    hook: Optional[Callable[[Any], Any]]) -> str: ...

    def encode_log(self, name: str, sec: int, usec: int, cycle: Any, cycle_index: Any,
                   args: object, hook: Optional[Callable[[Any], Any]]) -> str: ...

    def log_run(self, messages: list[Any], start: int, routes: dict[str, Any], cycle: int,
                cycle_index: Optional[int], log_name: str, log_type: str,
                out: list[Any]) -> tuple[int, Optional[Exception]]: ...

    def set_log_run(self, message_type: type, out_type: type, as_is: object,
                    content_errors: tuple[type[Exception], ...],
                    refused_log: Callable[..., str], hook: Callable[[Any], Any]) -> None: ...

    def set_refs(self, droby_id: type, remote_droby_id: type, objects: dict[Any, Any],
                 models: dict[Any, Any], kinds: dict[type, int], event_dump: type,
                 ruby_time: type) -> None: ...
