# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""What the README tells users of the command line, checked against the commands."""

import argparse
import os
import pathlib
import re
import subprocess
import sys

from roby_log_bridge.cli import build_parser

ROOT = pathlib.Path(__file__).parent.parent
README = (ROOT / 'README.md').read_text()
OPTION = re.compile(r'(?<![\w-])(--?[A-Za-z][\w-]*)')


def section(title):
    """Return the text of a README section, from its ``## `` title up to the next one."""
    start = README.index(f'\n## {title}\n')
    end = README.find('\n## ', start + 1)
    return README[start:end if end >= 0 else None]


def command_table():
    """Return {command: its row's synopsis} of the Command line section's table."""
    rows = {}
    for line in section('Command line').splitlines():
        cells = re.split(r'(?<!\\)\|', line)
        if len(cells) < 3 or not cells[1].strip().startswith('`'):
            continue
        synopsis = cells[1].strip().strip('`')
        rows[synopsis.split()[0]] = synopsis
    return rows


def sub_commands(parser=None):
    """Return {command: its argument parser} of the CLI, or of one command ({} if it has none)."""
    return next((a.choices for a in (parser or build_parser())._actions
                 if isinstance(a, argparse._SubParsersAction)), {})


def listed_options(parser):
    """Return the option strings of each option a parser's --help lists, its sub-commands' too."""
    options = []
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction):
            for sub in a.choices.values():
                options += [o for o in listed_options(sub) if o not in options]
        elif (a.option_strings and a.help is not argparse.SUPPRESS
              and not isinstance(a, argparse._HelpAction)):
            options.append(a.option_strings)
    return options


def test_the_command_table_lists_every_option_of_every_command():
    """Whatever options are added: each one --help lists is in its command's row."""
    table, parsers = command_table(), sub_commands()
    assert sorted(table) == sorted(parsers)
    for command, synopsis in table.items():
        options = listed_options(parsers[command])
        given = set(OPTION.findall(synopsis))
        missing = [strings[-1] for strings in options if not given.intersection(strings)]
        assert not missing, f'{command}: the README table lacks {missing}'
        known = {s for strings in options for s in strings}
        if parsers[command].get_default('takes_ros_args'):   # only the nodes take them
            known.add('--ros-args')
        assert given <= known, f'{command}: the README table names {given - known}'
        # what the table is checked against is what a user reads
        shown = ''.join(
            subprocess.run([sys.executable, '-m', 'roby_log_bridge', *words, '--help'],
                           capture_output=True, text=True, check=True).stdout
            for words in [[command]] + [[command, sub] for sub in sub_commands(parsers[command])])
        assert all(strings[-1] in shown for strings in options), command


def example(after):
    """Return the commands (``$ ...``) and the output of the first example block after a text."""
    start = README.index('```\n', README.index(after)) + 4
    lines = README[start:README.index('\n```', start)].splitlines()
    return ([line[2:] for line in lines if line.startswith('$ ')],
            [line for line in lines if not line.startswith('$ ')])


def test_the_repair_example_is_reproducible_as_written(tmp_path):
    """From the repository's root (test/data/ is there), as the README's commands are run."""
    commands, output = example('**`repair LOG`**')
    (tmp_path / 'test').symlink_to(ROOT / 'test')
    env = {**os.environ, 'TZ': 'UTC',
           'PATH': f'{pathlib.Path(sys.executable).parent}{os.pathsep}{os.environ["PATH"]}'}
    out = subprocess.run(['bash', '-euc', '\n'.join(commands)], cwd=tmp_path, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         timeout=120)
    assert (out.returncode, out.stdout.splitlines()) == (0, output)
    assert sorted(os.listdir(tmp_path)) == ['failure.idx', 'failure.log', 'failure.log.broken',
                                            'test']
