# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge timeline``: the plan over time, as ``roby-log display`` shows it."""

import argparse
import os
import sys
from typing import Callable, Optional

from ..robylog.timeline import read_timeline, select, Timeline
from ..robylog.timeline.html import render_html
from ..robylog.timeline.output import check_output, write_atomically
from ..robylog.timeline.svg import render_svg
from . import SUB_COMMANDS, Subparsers
from .window import add_window, window_problem

RENDERERS: dict[str, Callable[[Timeline], str]] = {
    '.html': render_html, '.htm': render_html, '.svg': render_svg}


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command."""
    p = subparsers.add_parser(
        'timeline', help=SUB_COMMANDS['timeline'].help,
        description='Write the chronicle of the plan of a Roby log: one row per task, a bar '
                    'from its start to its stop coloured by its terminal state, its events '
                    'and the exceptions where they happened. OUT.html is an interactive page '
                    '(zoom, pan, filter by model) that needs no network; OUT.svg a static '
                    'picture. Damaged input: the timeline of every complete cycle, exit 1.')
    p.add_argument('log', metavar='LOG', help='Roby event log file')
    p.add_argument('-o', '--output', required=True, metavar='OUT',
                   help='output file: .html (or .htm) or .svg')
    add_window(p, 'show nothing')
    p.add_argument('--overwrite', action='store_true', help='replace an existing output')
    p.set_defaults(run=run, parser=p)


def run(args: argparse.Namespace) -> int:
    """Read the log, render, write; return the exit status."""
    log: str = args.log
    output: str = args.output
    start: Optional[float] = args.start
    end: Optional[float] = args.end
    overwrite: bool = args.overwrite
    parser: argparse.ArgumentParser = args.parser
    render = RENDERERS.get(os.path.splitext(output)[1].lower())
    if render is None:
        parser.error(f'{output}: the output must end in .html, .htm or .svg')
    problem = window_problem(start, end)
    if problem is not None:
        parser.error(problem)
    check_output(output, overwrite, [log])
    timeline: Timeline = read_timeline(log)
    shown: Timeline = select(timeline, start, end)
    write_atomically(output, render(shown), overwrite, [log])
    print(f'{output}: {len(shown.tasks)} tasks, '
          f'{sum(len(r.events) for r in shown.tasks)} events, {len(shown.errors)} '
          f'exceptions, {shown.end - shown.start:.3f} s of log '
          f'({os.path.getsize(output):,} bytes)')
    if timeline.error is not None:
        print(f'roby-log-bridge: error: {timeline.error}; the timeline shows the '
              f'{timeline.cycles} complete cycles before it', file=sys.stderr)
        return 1
    return 0
