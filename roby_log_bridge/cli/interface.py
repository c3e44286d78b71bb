# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
``roby-log-bridge interface``: drive Roby through its remote interface V2, as ``roby shell`` does.

Exit status: 0 done, 1 Roby said no or the job did not succeed (one line
naming HOST:PORT and Roby's exception), 2 misuse (an unknown action or
argument, a value that cannot be sent) found before anything is sent: no
job is ever started half-way without the output saying so.
"""

import abc
import argparse
import json
import re
import sys
from typing import Callable, cast, Optional

from ..live.address import parse_address
from ..errors import InterfaceClosed, InterfaceError, InterfaceTimeout, JobFailed, one_line
from ..interface import (
    ActionArgument, DEFAULT_PORT, ExceptionReport, JobProgress, Notification, RobyInterface,
    to_json, VOID,
)
from . import SUB_COMMANDS, Subparsers, usage_error

_NAME = re.compile(r'[A-Za-z_][A-Za-z0-9_]*')


class _Misuse(Exception):
    """A usage error found before anything is sent (exit 2)."""


# the states `start --wait` ends at; failures raise JobFailed
_WAIT_ENDS = ('success', 'dropped', 'finished')
# the longest waits asked for (s): the node's timeout parameter's bound, and a year for
# --wait (larger ones overflow the socket's and the threads' timeouts)
MAX_CALL_TIMEOUT = 600.0
MAX_WAIT = 365 * 86400.0


def add_parser(subparsers: Subparsers) -> None:
    """Register the sub-command and its commands."""
    p = subparsers.add_parser(
        'interface', help=SUB_COMMANDS['interface'].help,
        description="List Roby's actions and jobs, start and kill jobs, watch their progress, "
                    "through Roby's remote interface V2 (roby run --v2 or "
                    '--interface-versions=2; 20203 by default). Exit 1 when Roby refuses '
                    'or the job does not succeed, 2 on misuse (nothing is sent then).')
    p.add_argument('--host', default='localhost', metavar='HOST[:PORT]',
                   help=f'where Roby runs (default localhost:{DEFAULT_PORT}; IPv6: '
                        '[ADDRESS]:PORT or ADDRESS)')
    p.add_argument('--call-timeout', type=float, default=10.0, metavar='S',
                   help='how long to wait for a connection or a reply (default 10 s, at most 600)')
    commands = p.add_subparsers(dest='interface_command', required=True, metavar='COMMAND')
    actions = commands.add_parser('actions', help='the actions, with their arguments and docs')
    actions.add_argument('--json', action='store_true', help='print them as JSON')
    start = commands.add_parser(
        'start', help='start a job; print its id',
        description='Start a job of ACTION with the arguments NAME=VALUE, each VALUE read as '
                    'JSON when it parses (duration=0.5 is a Float), else as a String; print '
                    'the job id. --wait follows the job to its end and prints its final state: '
                    'exit 0 when it succeeded, 1 when it failed, planning failed or was dropped.')
    start.add_argument('action')
    start.add_argument('arguments', nargs='*', default=[], metavar='NAME=VALUE')
    start.add_argument('--wait', action='store_true', help='follow the job to its end')
    start.add_argument('--timeout', type=float, default=None, metavar='S',
                       help='with --wait: give up after S seconds (exit 1; default: never)')
    start.add_argument('--json', action='store_true', help='print the outcome as JSON')
    kill = commands.add_parser('kill', help='kill a job (exit 1 if Roby has no such job)')
    kill.add_argument('job_id', metavar='JOB_ID')
    jobs = commands.add_parser('jobs', help='the jobs and their states')
    jobs.add_argument('--json', action='store_true', help='print them as JSON')
    watch = commands.add_parser(
        'watch', help='job progress, exceptions and notifications as they come, until Ctrl-C')
    watch.add_argument('--json', action='store_true', help='print JSON Lines')
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Connect, run the command, disconnect."""
    given: str = args.host
    call_timeout: float = args.call_timeout
    name: str = args.interface_command
    try:
        host, port = parse_address(given, DEFAULT_PORT)
    except ValueError as exc:
        return usage_error(f'interface: --host: {exc}')
    if not 0 < call_timeout <= MAX_CALL_TIMEOUT:
        return usage_error(f'interface: --call-timeout must be positive and at most '
                           f'{MAX_CALL_TIMEOUT:g} s, got {call_timeout:g}')
    try:
        roby = RobyInterface(host, port, timeout=call_timeout)   # not connected yet
        command = COMMANDS[name](args, roby)
        with roby:
            return command.run()
    except _Misuse as exc:
        return usage_error(f'interface {name}: {exc}')


def _write(line: str) -> None:
    print(line, flush=True)


def _json(value: object) -> str:
    return json.dumps(value, ensure_ascii=False)


class _Command(abc.ABC):
    """A command: made (its options read and checked) before anything is sent to Roby."""

    def __init__(self, roby: RobyInterface) -> None:
        self.roby = roby

    @abc.abstractmethod
    def run(self) -> int:
        """Run on the interface once connected; return the exit status."""


class _Actions(_Command):
    def __init__(self, args: argparse.Namespace, roby: RobyInterface) -> None:
        super().__init__(roby)
        self.json: bool = args.json

    def run(self) -> int:
        actions = self.roby.actions()
        if self.json:
            _write(_json([{'name': a.name, 'doc': to_json(a.doc), 'advanced': a.advanced,
                           'arguments': [{'name': g.name, 'required': g.required,
                                          'default': to_json(g.default),
                                          'example': to_json(g.example),
                                          'doc': to_json(g.doc)} for g in a.arguments]}
                          for a in actions]))
            return 0
        for action in actions:
            _write(f'{action.name}: {action.doc}' if action.doc else action.name)
            for arg in action.arguments:
                _write(f'    {arg.name} ({_argument_kind(arg)}): {arg.doc}')
        return 0


def _argument_kind(arg: ActionArgument) -> str:
    if arg.required:
        return 'required'
    if arg.default is None or arg.default is VOID:
        return 'optional'
    return f'optional, default {_json(to_json(arg.default))}'


class _Start(_Command):
    def __init__(self, args: argparse.Namespace, roby: RobyInterface) -> None:
        super().__init__(roby)
        self.action: str = args.action
        self.wait: bool = args.wait
        self.timeout: Optional[float] = args.timeout
        self.json: bool = args.json
        texts: list[str] = args.arguments
        if self.timeout is not None and not 0 < self.timeout <= MAX_WAIT:
            raise _Misuse(f'--timeout must be positive and at most {MAX_WAIT:g} s, '
                          f'got {self.timeout:g}')
        self.arguments: dict[str, object] = {}
        for text in texts:
            name, sep, value = text.partition('=')
            if not sep or not _NAME.fullmatch(name):
                raise _Misuse(f'{text!r} is not NAME=VALUE')
            if name in self.arguments:
                raise _Misuse(f'{name} is given twice')
            try:
                value.encode('utf-8')
            except UnicodeEncodeError:
                raise _Misuse(f'{name}: the value is neither JSON nor a valid UTF-8 string')
            try:
                self.arguments[name] = json.loads(value)
            except ValueError:
                self.arguments[name] = value

    def run(self) -> int:
        roby, arguments = self.roby, self.arguments
        action = roby.action(self.action)
        if action is None:
            names = ', '.join(a.name for a in roby.actions()) or 'none'
            raise _Misuse(f'Roby has no action {self.action!r} (its actions: {names})')
        declared = {a.name for a in action.arguments}
        unknown = sorted(set(arguments) - declared)
        if unknown:
            raise _Misuse(f'{action.name} has no argument {unknown[0]!r} '
                          f'(its arguments: {", ".join(sorted(declared)) or "none"})')
        missing = [a.name for a in action.arguments if a.required and a.name not in arguments]
        if missing:
            print(f'roby-log-bridge: warning: {action.name}: required argument '
                  f'{", ".join(missing)} not given: Roby starts the job and fails it at '
                  'planning', file=sys.stderr)
        try:
            job_id = roby.start_job(self.action, **arguments)   # as typed: a UTF-8 String
        except InterfaceTimeout as exc:
            raise InterfaceTimeout(f'{exc.message}: the job may have been started (see '
                                   '`roby-log-bridge interface jobs`)', exc.path) from None
        if not self.wait:
            _write(_json({'job_id': job_id}) if self.json else str(job_id))
            return 0
        if not self.json:
            _write(str(job_id))
        failure: Optional[JobFailed]
        try:
            state = roby.wait_for_job(job_id, _WAIT_ENDS, self.timeout or float('inf'))
            failure = None
        except JobFailed as exc:
            state, failure = exc.state, exc
        except (InterfaceClosed, InterfaceTimeout) as exc:
            raise type(exc)(f'job {job_id} was started, then: {exc.message}', exc.path) \
                from None
        if self.json:
            report = failure.exception if failure is not None else None
            _write(_json({'job_id': job_id, 'state': state,
                          'states': _until(roby.job_states(job_id), state),
                          'exception': _exception(report)
                          if isinstance(report, ExceptionReport) else None}))
        else:
            _write(state)
        if failure is not None:
            raise failure
        if state != 'success':
            raise JobFailed(f'job {job_id} was {state} before it succeeded', roby.name, None,
                            job_id, state)
        return 0


def _until(states: list[str], state: str) -> list[str]:
    """Return the states up to the first ``state`` (those after it came in the same read)."""
    return states[:states.index(state) + 1] if state in states else states


def _exception(report: ExceptionReport) -> dict[str, object]:
    error = report.error
    task = report.failed_task
    return {'kind': report.kind,
            'class': error.class_name if error is not None else None,
            'message': error.message if error is not None else to_json(report.exception),
            'failed_task': None if task is None else {'id': task.id, 'model': task.model,
                                                      'state': str(task.state)},
            'job_ids': list(report.job_ids)}


class _Kill(_Command):
    def __init__(self, args: argparse.Namespace, roby: RobyInterface) -> None:
        super().__init__(roby)
        given: str = args.job_id
        if not re.fullmatch('[0-9]+', given):
            raise _Misuse(f'{given!r} is not a job id (a number; '
                          '`roby-log-bridge interface jobs` lists them)')
        self.job_id = int(given)

    def run(self) -> int:
        if not self.roby.kill_job(self.job_id):
            raise InterfaceError(f'Roby has no job {self.job_id} (`roby-log-bridge interface '
                                 'jobs` lists them)', self.roby.name)
        _write(f'killed job {self.job_id}')
        return 0


class _Jobs(_Command):
    def __init__(self, args: argparse.Namespace, roby: RobyInterface) -> None:
        super().__init__(roby)
        self.json: bool = args.json

    def run(self) -> int:
        jobs = self.roby.jobs()
        rows = [{'job_id': job.job_id, 'state': job.state, 'action': job.action,
                 'arguments': to_json(job.arguments),
                 'task_id': getattr(job.placeholder, 'id', None),
                 'task_model': getattr(job.placeholder, 'model', None)}
                for job in jobs.values()]
        if self.json:
            _write(_json(rows))
            return 0
        for row in rows:
            _write(f"{row['job_id']} {row['state']} {row['action']} "
                   f"{_json(row['arguments'])} task {row['task_id']} {row['task_model']}")
        return 0


class _Watch(_Command):
    def __init__(self, args: argparse.Namespace, roby: RobyInterface) -> None:
        super().__init__(roby)
        self.json: bool = args.json
        # listen before the handshake: Roby pushes right after it
        self.messages = roby.messages([JobProgress, ExceptionReport, Notification])

    def run(self) -> int:
        row: dict[str, object]
        with self.messages as messages:
            for message in messages:
                if isinstance(message, JobProgress):
                    row = {'type': 'job_progress', 'kind': message.kind,
                           'job_id': message.job_id, 'job_name': message.job_name}
                    text = f'job {message.job_id} {message.kind} {message.job_name or ""}'
                elif isinstance(message, ExceptionReport):
                    row = dict(type='exception', **_exception(message))
                    jobs = ' '.join(map(str, message.job_ids)) or '-'
                    text = f'exception (jobs {jobs}) {message.summary()}'
                else:   # messages() gives only the kinds asked for
                    note = cast(Notification, message)
                    row = {'type': 'notification', 'source': to_json(note.source),
                           'level': to_json(note.level), 'message': to_json(note.message)}
                    text = f'notification {note.source} {note.level} {note.message}'
                _write(_json(row) if self.json else one_line(text.rstrip()))
        return 0


COMMANDS: dict[str, Callable[[argparse.Namespace, RobyInterface], _Command]] = {
    'actions': _Actions, 'start': _Start, 'kill': _Kill, 'jobs': _Jobs, 'watch': _Watch}
