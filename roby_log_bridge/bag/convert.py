# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Roby logs -> one ROS 2 bag, through the same mapping as ``echo`` and the nodes.

Several logs go into one bag, in the order given, each through a plan model
of its own (droby ids belong to one Roby run). Damaged input still gives a
valid bag of every complete cycle before the damage; so does a stop request,
unless it would replace an earlier bag: that one is kept, as it was, and the
partial bag dropped (an interrupted run never destroys a complete output).
Anything else that ends the conversion (the output failing, an exception, a
KeyboardInterrupt) leaves no bag at all: a bag under its name is complete.
"""

from dataclasses import dataclass, field
import pathlib
import time
from typing import Callable, Optional, Sequence

from . import BagSink
from ..errors import ContentWarning, OutputError, RobyLogError, StrPath
from ..logfile import LogReader
from ..mapping import Contract, Mapper, OutMessage
from ..mapping.sink import Sink


@dataclass
class Summary:
    """What a conversion wrote."""

    path: pathlib.Path
    storage: str
    cycles: int = 0
    roby_messages: int = 0
    counts: dict[str, int] = field(default_factory=dict)   # messages per topic
    types: dict[str, str] = field(default_factory=dict)    # ROS type per topic
    first_ns: Optional[int] = None   # None: no message written
    last_ns: Optional[int] = None
    seconds: float = 0.0
    interrupted: bool = False
    kept_earlier: bool = False   # interrupted: the earlier bag was kept, nothing written
    error: Optional[RobyLogError] = None   # the bad input that ended it early
    warnings: int = 0
    windowed_out: int = 0   # messages mapped but outside the start/end window

    @property
    def messages(self) -> int:
        """Return the number of ROS messages written."""
        return sum(self.counts.values())


@dataclass
class _Window:
    """The ``start``/``end`` selection, in seconds from the first message."""

    start: Optional[float] = None
    end: Optional[float] = None
    origin: Optional[int] = None   # the stamp of the first message, once read

    def select(self, messages: list[OutMessage]) -> list[OutMessage]:
        """Return the OutMessages within the window."""
        if self.start is None and self.end is None:
            return messages
        start, end = self.start, self.end
        origin = self.origin or 0   # set by the cycle of the first message
        return [m for m in messages
                if (start is None or (m.stamp_ns - origin) / 1e9 >= start)
                and (end is None or (m.stamp_ns - origin) / 1e9 <= end)]


def convert(logs: Sequence[StrPath], out: StrPath, *, storage: str = 'mcap',
            compress: Optional[bool] = None, preset: Optional[str] = None,
            contract: Optional[Contract] = None,
            start: Optional[float] = None, end: Optional[float] = None,
            overwrite: bool = False, progress: Optional[Callable[[int], None]] = None,
            should_stop: Optional[Callable[[], bool]] = None, strict: bool = False,
            on_warning: Optional[Callable[[ContentWarning], None]] = None) -> Summary:
    """
    Convert logs into the bag ``out``; return a Summary.

    ``start``/``end`` select messages by seconds from the first log's first
    message. ``progress(nbytes)`` is called after each cycle; ``should_stop()``
    is polled between cycles. Bad input stops the conversion after the last
    good cycle: the bag is closed and the error returned in the Summary. The
    output path follows ``output_path`` (``overwrite``: replace an earlier
    bag; never one of ``logs``); an output failure raises OutputError.
    ``compress`` and ``preset`` (an MCAP storage preset profile): as
    ``BagSink`` takes them (None: MCAP in zstd chunks, sqlite3 uncompressed).
    ``on_warning(ContentWarning)`` gets what could not be applied (still
    written, unresolved); with ``strict`` the first one is an error instead.
    """
    contract = contract or Contract()
    readers = [LogReader(log) for log in logs]   # bad headers fail before any output
    report = _Report(strict, on_warning)
    for reader in readers:
        report(reader.warnings)
    sink = BagSink(out, contract, storage=storage, compress=compress, preset=preset,
                   overwrite=overwrite, inputs=logs)
    summary = Summary(sink.path, storage, types={t.name: t.type for t in contract})
    window = _Window(start, end)
    began = time.perf_counter()
    try:
        for reader in readers:
            _convert_log(reader, Mapper(contract, source=reader.path), sink, summary,
                         window, progress, should_stop, report)
            if summary.interrupted:
                break
    except RobyLogError as exc:
        if isinstance(exc, OutputError):
            sink.abort()
            raise
        summary.error = exc   # bad input: the cycles before it make the bag
    except BaseException:
        sink.abort()
        raise
    summary.counts = sink.counts
    summary.first_ns, summary.last_ns = sink.first_ns, sink.last_ns
    summary.kept_earlier = summary.interrupted and sink.target.replaces
    if summary.kept_earlier:
        sink.abort()
    else:
        sink.close()
    summary.warnings = report.count
    summary.seconds = time.perf_counter() - began
    return summary


@dataclass
class _Report:
    """Hands warnings on, or raises the first one when strict."""

    strict: bool
    on_warning: Optional[Callable[[ContentWarning], None]]
    count: int = 0

    def __call__(self, warnings: Sequence[ContentWarning]) -> None:
        if warnings and self.strict:
            raise warnings[0]
        self.count += len(warnings)
        if self.on_warning is not None:
            for warning in warnings:
                self.on_warning(warning)


def _convert_log(reader: LogReader, mapper: Mapper, sink: Sink, summary: Summary,
                 window: _Window, progress: Optional[Callable[[int], None]],
                 should_stop: Optional[Callable[[], bool]], report: _Report) -> None:
    """Write the cycles of one log; set ``summary.interrupted`` on a stop request."""
    for cycle in reader.cycles():
        mapped = mapper.map_cycle(cycle)
        report(mapper.take_warnings())
        if window.origin is None and cycle.messages:
            window.origin = cycle.messages[0].stamp_ns
        summary.cycles += 1
        summary.roby_messages += len(cycle.messages)
        kept = window.select(mapped)
        summary.windowed_out += len(mapped) - len(kept)
        if kept:
            sink.write(kept)
        if progress is not None:
            progress(4 + cycle.size)
        if should_stop is not None and should_stop():
            summary.interrupted = True
            return
