# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge convert``: Roby logs -> a ROS 2 bag (MCAP or sqlite3)."""

import argparse
import os
import pathlib
import signal
import sys
from types import FrameType
from typing import Callable, Optional, Sequence, TextIO

from ..bag import STORAGES
from ..bag.mcap_options import mcap_options, PRESETS
from ..bag.writers import mcap_writer
from ..bag.convert import convert, Summary
from ..errors import one_line
from ..mapping import select_topics
from . import SUB_COMMANDS, Subparsers, usage_error
from .report import add_strict, warner, when
from .signals import stop_signals
from .window import add_window, window_problem


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'convert', help=SUB_COMMANDS['convert'].help,
        description='Convert Roby event logs into one ROS 2 bag (rosbag2 version 9) '
                    'holding exactly the messages `echo` prints. Several LOGs are '
                    'merged into ONE bag, in the order given (each rebuilt with a plan '
                    'of its own). Damaged input: a valid bag of every complete cycle, '
                    'exit 1. SIGINT/SIGTERM: a valid bag of what was converted, exit 130 '
                    '(with --overwrite: the earlier bag kept, nothing written). '
                    'An output that fails (a full disk, ...): no bag at all, exit 1.')
    p.add_argument('logs', nargs='+', metavar='LOG', help='Roby event log file(s)')
    p.add_argument('-o', '--output', required=True, metavar='OUT', help='bag directory')
    p.add_argument('--storage', choices=sorted(STORAGES), default='mcap',
                   help='storage plugin (default: mcap, as in Jazzy)')
    compression = p.add_mutually_exclusive_group()
    compression.add_argument('--compress', dest='compress', action='store_const', const=True,
                             help='zstd compression: MCAP chunks (the default), sqlite3 '
                                  'messages (rosbag2: --compression-mode message)')
    compression.add_argument('--no-compress', dest='compress', action='store_const',
                             const=False, help='MCAP: uncompressed chunks')
    p.add_argument('--storage-preset-profile', choices=list(PRESETS),
                   help="MCAP only, as ros2 bag record's: fastwrite (no chunks, no "
                        'compression), zstd_fast (zstd level 1: the default), zstd_small '
                        '(zstd level 22, 4 MiB chunks: slow)')
    p.add_argument('--topics', nargs='+', metavar='T', help='only these topics')
    p.add_argument('--exclude-topics', nargs='+', metavar='T', help='not these topics')
    p.add_argument('--prefix', default=None, help='topic prefix (default /roby)')
    add_window(p, 'skip messages')
    p.add_argument('--overwrite', action='store_true',
                   help='replace an earlier bag (never a log, nor a directory holding '
                        'anything but a bag)')
    p.add_argument('--no-progress', action='store_true', help='no progress bar')
    add_strict(p)
    p.set_defaults(run=run)


class _StopRequest:
    """SIGINT/SIGTERM/SIGHUP -> finish the current cycle, close the bag, exit 130."""

    def __init__(self) -> None:
        self.signum: Optional[int] = None

    def __call__(self, signum: int, frame: Optional[FrameType]) -> None:
        self.signum = signum

    def requested(self) -> bool:
        return self.signum is not None


def _progress_bar(logs: Sequence[str], enabled: bool) -> tuple[
        Optional[Callable[[], None]], Optional[Callable[[int], None]]]:
    """Return ``close()`` and ``update(nbytes)`` of a bar over the logs' bytes, or Nones."""
    if not enabled:
        return None, None
    try:
        from tqdm import tqdm  # type: ignore[import-untyped]  # - it ships no annotations
    except ImportError:   # a nicety: without tqdm, no bar
        return None, None
    total = sum(os.path.getsize(p) for p in logs if os.path.isfile(p))
    bar = tqdm(total=total, unit='B', unit_scale=True, desc='converting', file=sys.stderr)
    return bar.close, bar.update


def _when(ns: Optional[int]) -> str:
    return '-' if ns is None else f'{when(ns / 1e9)} ({ns / 1e9:.6f})'


def _bag_size(path: pathlib.Path) -> int:
    return sum(f.stat().st_size for f in path.rglob('*') if f.is_file())


def print_summary(s: Summary, out: TextIO) -> None:
    """Print a summary in the style of ``ros2 bag info``, plus the throughput."""
    duration = (s.last_ns - s.first_ns) / 1e9 \
        if s.first_ns is not None and s.last_ns is not None else 0.0
    print(f"Files:             {', '.join(sorted(p.name for p in s.path.iterdir()))}", file=out)
    print(f'Bag size:          {_bag_size(s.path) / 2**20:.2f} MiB', file=out)
    print(f'Storage id:        {s.storage}', file=out)
    print(f'Duration:          {duration:.6f}s', file=out)
    print(f'Start:             {_when(s.first_ns)}', file=out)
    print(f'End:               {_when(s.last_ns)}', file=out)
    print(f'Messages:          {s.messages}', file=out)
    for i, (topic, count) in enumerate(s.counts.items()):
        head = 'Topic information: ' if i == 0 else ' ' * 19
        print(f'{head}Topic: {topic} | Type: {s.types[topic]} | Count: {count} | '
              'Serialization Format: cdr', file=out)
    rate = s.roby_messages / s.seconds if s.seconds else 0.0
    print(f'Converted {s.cycles} cycles ({s.roby_messages} Roby messages) in '
          f'{s.seconds:.2f} s: {rate:,.0f} Roby messages/s', file=out)


def run(args: argparse.Namespace) -> int:
    """Convert, with a progress bar on a terminal; return the exit status."""
    logs: list[str] = args.logs
    output: str = args.output
    storage: str = args.storage
    compress: Optional[bool] = args.compress
    preset: Optional[str] = args.storage_preset_profile
    topics: Optional[list[str]] = args.topics
    exclude: Optional[list[str]] = args.exclude_topics
    prefix: Optional[str] = args.prefix
    start: Optional[float] = args.start
    end: Optional[float] = args.end
    overwrite: bool = args.overwrite
    no_progress: bool = args.no_progress
    strict: bool = args.strict
    problem = window_problem(start, end)
    if problem is not None:
        return usage_error(problem)
    if preset is not None and storage != 'mcap':
        return usage_error(f'--storage-preset-profile {preset}: for --storage mcap only')
    try:
        contract = select_topics(prefix, topics, exclude)
        mcap_options(compress, preset)
        mcap_writer()
    except ValueError as exc:
        return usage_error(str(exc))
    stop = _StopRequest()
    previous = {sig: signal.signal(sig, stop) for sig in stop_signals()}
    close, progress = _progress_bar(logs, sys.stderr.isatty() and not no_progress)
    try:
        summary = convert(logs, output, storage=storage,
                          compress=compress, preset=preset, contract=contract,
                          start=start, end=end, overwrite=overwrite,
                          progress=progress,
                          should_stop=stop.requested, strict=strict,
                          on_warning=warner(False))
    finally:
        if close is not None:
            close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if summary.kept_earlier:
        print(f'roby-log-bridge: interrupted by signal {stop.signum}: the earlier bag '
              f'{one_line(output)} was kept as it was; nothing was written',
              file=sys.stderr)
        return 130
    print_summary(summary, sys.stdout)
    if summary.interrupted:
        print(f'roby-log-bridge: interrupted by signal {stop.signum}: the bag holds the '
              f'{summary.cycles} cycles converted so far', file=sys.stderr)
        return 130
    if summary.error is not None:
        print(f'roby-log-bridge: error: {summary.error}; the bag holds the '
              f'{summary.cycles} complete cycles before it', file=sys.stderr)
        return 1
    if summary.messages == 0 and summary.windowed_out:
        print(f'roby-log-bridge: warning: {_window(start, end)} selects none of the '
              f'{summary.windowed_out} messages: the bag holds no message', file=sys.stderr)
    return 0


def _window(start: Optional[float], end: Optional[float]) -> str:
    given = [f'--{name} {value:g}' for name, value in (('start', start), ('end', end))
             if value is not None]
    return ' '.join(given)
