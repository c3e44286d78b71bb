# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge timepoints``: ``roby-log timepoints``, on every real log."""

import argparse
import os
import sys
from typing import Iterable, Iterator, Optional

from ..errors import one_line, OutputError, RobyLogError
from ..logfile import LogReader
from ..logfile.reader import Cycle
from ..output_path import beginning_as, plan_output, Target
from ..robylog.timepoints import Analysis, Timepoint
from ..robylog.timepoints.ctf import NAMES, TRACE, write_trace
from ..robylog.timepoints.flamegraph import render
from ..robylog.timepoints.raw import raw_lines
from ..robylog.timepoints.source import timepoints_of
from . import SUB_COMMANDS, Subparsers


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'timepoints', help=SUB_COMMANDS['timepoints'].help,
        description='Print the timepoints nested per thread and group with their '
                    'times and durations (as `roby-log timepoints`), or as they '
                    'appear (--raw), or write them as an HTML flame graph or a CTF '
                    'trace. See the README for groups opened before the log began.')
    p.add_argument('log', help='Roby event log file')
    p.add_argument('--raw', action='store_true',
                   help='print the timepoints as they appear, with their group path')
    p.add_argument('--flamegraph', metavar='HTML', help='write a flame graph page')
    p.add_argument('--ctf', metavar='DIR',
                   help='write a CTF trace in DIR (for Trace Compass, babeltrace2)')
    p.set_defaults(run=run)


class _Collect:
    """The log's cycles, stopping at a damaged one (kept for the exit status)."""

    def __init__(self, reader: LogReader) -> None:
        self.reader = reader
        self.error: Optional[RobyLogError] = None

    def __iter__(self) -> Iterator[Cycle]:
        try:
            yield from self.reader.cycles()
        except RobyLogError as exc:
            self.error = exc


# an earlier flame graph page (its title too: any HTML page begins as the format
# does), the only file --flamegraph replaces
FLAME_GRAPH = beginning_as('flame graph page', rb'<!DOCTYPE html>\n<html><head><meta '
                           rb'charset="utf-8"><title>Timepoints [^\n<]*</title><style>')


def _targets(log: str, flamegraph: Optional[str], ctf: Optional[str]) -> tuple[
        Optional[Target], Optional[tuple[Target, Target]]]:
    """
    Check the output paths before any work: earlier outputs are replaced, nothing else.

    Return the flame graph page's Target, and the CTF trace's with its names file's.
    """
    flame = trace = None
    if flamegraph is not None:
        flame = plan_output(flamegraph, [log], FLAME_GRAPH, overwrite=True)
    if ctf is not None:
        trace = (plan_output(ctf, [log], TRACE, overwrite=True),
                 plan_output(os.path.normpath(ctf) + '.names', [log], NAMES, overwrite=True))
    return flame, trace


class _Counted:
    """The timepoints, counted as they go by."""

    def __init__(self, timepoints: Iterable[Timepoint]) -> None:
        self.timepoints, self.count = timepoints, 0

    def __iter__(self) -> Iterator[Timepoint]:
        for tp in self.timepoints:
            self.count += 1
            yield tp


def run(args: argparse.Namespace) -> int:
    """
    Run one mode; a damaged log is processed up to its last complete cycle.

    A log without timepoints is said on stderr (stdout stays empty: there is
    nothing to list), exit 0.
    """
    log: str = args.log
    raw: bool = args.raw
    flamegraph: Optional[str] = args.flamegraph
    ctf: Optional[str] = args.ctf
    flame, trace = _targets(log, flamegraph, ctf)
    cycles = _Collect(LogReader(log))
    timepoints = _Counted(timepoints_of(cycles))
    if raw:
        out = sys.stdout.buffer   # Roby prints the names' bytes, whatever they are
        for line in raw_lines(timepoints):
            out.write(line + b'\n')
    else:
        analysis = Analysis()
        for tp in timepoints:
            analysis.feed(tp)
        analysis.finish()
        if trace is not None:
            trace_dir, names = trace
            with trace_dir.stage() as directory, names.stage() as names_path:
                try:
                    count: int = write_trace(analysis, str(directory), os.path.basename(log),
                                             str(names_path))
                except OutputError as exc:   # it names the staging directory: name ours
                    raise exc.located(ctf) from None
            print(f'{ctf}: {count} events')
        if flame is not None:
            page: str = render(analysis.flamegraph(), f'Timepoints of {os.path.basename(log)}')
            with flame.stage() as path, open(path, 'w', encoding='utf-8') as io:
                io.write(page)
        if not ctf and not flamegraph and timepoints.count:
            print(analysis.format())
    if cycles.error is not None:
        raise cycles.error
    if not timepoints.count:
        print(f'roby-log-bridge: warning: {one_line(log)}: no timepoints in this log '
              '(Roby logs them when run with --log-timepoints)', file=sys.stderr)
    return 0
