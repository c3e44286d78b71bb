# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
``roby-log-bridge interface ...`` against the recorded sessions replayed (Roby's real bytes).

Each command is run as a user runs it (a process of its own); the replay
checks that each call it sends is the recorded one, and answers what Roby
answered. ``calls`` name the recorded calls the command makes (see
interface_replay): 0 is the handshake.
"""

import json
import socket
import subprocess
import sys

import pytest

from interface_replay import Replay, Server

# the calls of session_normal / session_invalid, by index
NORMAL = {'jobs': 1, 'start succeeds': 6, 'start say': 10, 'start fails': 11,
          'start runs_forever': 12, 'kill 4': 14}
INVALID = {'start no_such_action': 2, 'start say': 3, 'kill 12345': 4}


def interface(port, *argv, timeout=30):
    return subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'interface', '--host',
                           f'127.0.0.1:{port}', *argv], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def replayed(session, call, *argv, at_end='close'):
    """Run the command against the session, making the handshake and that call."""
    calls = [0] if call is None else [0, call]
    with Replay(session, calls=calls, at_end=at_end) as server:
        out = interface(server.port, *argv)
    assert server.errors == []
    assert len(server.received) == len(calls), 'the command did not make its calls'
    return out, server.port


def error_line(out, port):
    lines = out.stderr.splitlines()
    assert lines and lines[-1].startswith(f'roby-log-bridge: error: 127.0.0.1:{port}')
    return lines[-1]


def test_actions():
    out, _ = replayed('normal', None, 'actions')
    assert out.returncode == 0 and out.stderr == ''
    assert out.stdout.splitlines() == [
        'succeeds: a task that emits success after a given duration',
        '    duration (optional, default 0.2): time in seconds before success',
        'fails: a task that emits failed right after it started',
        'runs_forever: a task that never ends; stop it with kill_job',
        'say: sends a notification with the given message, then succeeds',
        '    message (required): the text to send as notification',
        '    repeat (optional, default 1): how many notifications to send']


def test_actions_json():
    out, _ = replayed('normal', None, 'actions', '--json')
    assert out.returncode == 0
    actions = json.loads(out.stdout)
    assert [a['name'] for a in actions] == ['succeeds', 'fails', 'runs_forever', 'say']
    assert actions[3]['arguments'] == [
        {'name': 'message', 'required': True, 'default': None, 'example': 'hello',
         'doc': 'the text to send as notification'},
        {'name': 'repeat', 'required': False, 'default': 1, 'example': None,
         'doc': 'how many notifications to send'}]


def test_start_wait_success():
    out, _ = replayed('normal', NORMAL['start succeeds'], 'start', 'succeeds',
                      'duration=0.5', '--wait')
    assert (out.returncode, out.stdout, out.stderr) == (0, '1\nsuccess\n', '')


def test_start_wait_json_has_the_states_roby_sent():
    out, _ = replayed('normal', NORMAL['start say'], 'start', 'say',
                      'message="hello from the V2 client"', 'repeat=2', '--wait', '--json')
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == {
        'job_id': 2, 'state': 'success', 'exception': None,
        'states': ['monitored', 'planning_ready', 'planning', 'replaced', 'planning', 'ready',
                   'started', 'success']}


def test_a_value_that_is_no_json_is_a_string():
    """``message=hello from the V2 client`` (no quotes) is the same call: a String."""
    out, _ = replayed('normal', NORMAL['start say'], 'start', 'say',
                      'message=hello from the V2 client', 'repeat=2')
    assert (out.returncode, out.stdout) == (0, '2\n')


def test_start_wait_failure_exits_1_with_roby_s_exception():
    out, port = replayed('normal', NORMAL['start fails'], 'start', 'fails', '--wait')
    assert out.returncode == 1 and out.stdout == '3\nfailed\n'
    assert error_line(out, port).endswith(
        'job 3 (RiDemo::Actions::Demo.fails()) ended failed: Roby::MissionFailedError: '
        'mission failed: RiDemo::Tasks::FailsImmediately<id:110> finished (fatal)')
    assert len(out.stderr.splitlines()) == 1


def test_start_wait_failure_json():
    out, _ = replayed('normal', NORMAL['start fails'], 'start', 'fails', '--wait', '--json')
    assert out.returncode == 1
    result = json.loads(out.stdout)
    assert result['state'] == 'failed' and result['exception']['kind'] == 'fatal'
    assert result['exception']['class'] == 'Roby::MissionFailedError'
    assert result['exception']['failed_task'] == {
        'id': 110, 'model': 'RiDemo::Tasks::FailsImmediately', 'state': 'failed'}
    assert result['exception']['job_ids'] == [3]


def test_start_without_a_required_argument_says_so_then_reports_planning_failed():
    out, port = replayed('invalid', INVALID['start say'], 'start', 'say', '--wait')
    assert out.returncode == 1 and out.stdout == '6\nplanning_failed\n'
    lines = out.stderr.splitlines()
    assert lines[0] == ('roby-log-bridge: warning: say: required argument message not '
                        'given: Roby starts the job and fails it at planning')
    assert error_line(out, port).endswith('ended planning_failed: Roby::PlanningFailedError: '
                                          'failed to plan RiDemo::Tasks::Say<id:161> pending '
                                          '(fatal)')


def test_start_then_kill():
    out, _ = replayed('normal', NORMAL['start runs_forever'], 'start', 'runs_forever')
    assert (out.returncode, out.stdout, out.stderr) == (0, '4\n', '')
    out, _ = replayed('normal', NORMAL['kill 4'], 'kill', '4')
    assert (out.returncode, out.stdout, out.stderr) == (0, 'killed job 4\n', '')


def test_kill_of_no_such_job_exits_1():
    out, port = replayed('invalid', INVALID['kill 12345'], 'kill', '12345')
    assert out.returncode == 1 and out.stdout == ''
    assert error_line(out, port).endswith('Roby has no job 12345 (`roby-log-bridge interface '
                                          'jobs` lists them)')


def test_jobs():
    out, _ = replayed('normal', NORMAL['jobs'], 'jobs')
    assert (out.returncode, out.stdout) == (0, '')
    # the second jobs call of the session, while job 1 runs
    out, _ = replayed('normal', 7, 'jobs', '--json')
    assert out.returncode == 0
    assert json.loads(out.stdout) == [{'job_id': 1, 'state': 'started', 'action': 'succeeds',
                                       'arguments': {'duration': 0.5}, 'task_id': 44,
                                       'task_model': 'RiDemo::Tasks::TimedSuccess'}]
    out, _ = replayed('normal', 7, 'jobs')
    assert out.stdout == '1 started succeeds {"duration": 0.5} task 44 ' \
        'RiDemo::Tasks::TimedSuccess\n'


@pytest.mark.parametrize('argv, why, connects', [
    (['start', 'no_such_action'], "Roby has no action 'no_such_action' (its actions: "
                                  'succeeds, fails, runs_forever, say)', True),
    (['start', 'say', 'foo=1'], "say has no argument 'foo' (its arguments: message, repeat)",
     True),
    (['start', 'say', 'message'], "'message' is not NAME=VALUE", False),
    (['start', 'say', 'message=a', 'message=b'], 'message is given twice', False),
    (['start', 'say', '--wait', '--timeout', '0'],
     '--timeout must be positive and at most 3.1536e+07 s, got 0', False),
    (['start', 'say', '--wait', '--timeout', '1e300'],
     '--timeout must be positive and at most 3.1536e+07 s, got 1e+300', False),
    (['start', 'say', '--wait', '--timeout', 'nan'],
     '--timeout must be positive and at most 3.1536e+07 s, got nan', False),
    (['kill', 'four'], "'four' is not a job id (a number; `roby-log-bridge interface jobs` "
                       'lists them)', False),
])
def test_misuse_is_one_line_exit_2_and_starts_nothing(argv, why, connects):
    """Only the handshake (for the actions' names and arguments), or nothing, is sent."""
    with Replay('normal', calls=[0] if connects else [], at_end='close') as server:
        out = interface(server.port, *argv)
    assert server.errors == [] and len(server.received) == connects
    assert out.returncode == 2 and out.stdout == ''
    assert out.stderr == f'roby-log-bridge: error: interface {argv[0]}: {why}\n'


def test_start_without_an_action_names_only_the_action_as_missing():
    """The job's arguments are optional: argparse's usage error asks for the action alone."""
    with Replay('normal', calls=[], at_end='close') as server:
        out = interface(server.port, 'start')
    assert out.returncode == 2 and server.received == []
    assert out.stderr.splitlines()[-1].endswith('the following arguments are required: action')


@pytest.mark.parametrize('value', ['0', '-1', 'nan', 'inf', '1e300'])
def test_a_call_timeout_out_of_range_is_one_line_and_sends_nothing(value):
    """Past the socket's range it was an OverflowError traceback (1e300, inf)."""
    with Replay('normal', calls=[], at_end='close') as server:
        out = interface(server.port, '--call-timeout', value, 'jobs')
    assert out.returncode == 2 and server.received == []
    assert out.stderr == ('roby-log-bridge: error: interface: --call-timeout must be positive '
                          f'and at most 600 s, got {float(value):g}\n')


def test_a_value_that_is_not_utf8_is_refused():
    with Replay('normal', calls=[], at_end='close') as server:
        out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'interface', '--host',
                              f'127.0.0.1:{server.port}', 'start', 'say', b'message=\xff'],
                             capture_output=True, timeout=30)
    assert out.returncode == 2
    assert out.stderr == (b'roby-log-bridge: error: interface start: message: the value is '
                          b'neither JSON nor a valid UTF-8 string\n')


def test_watch_prints_what_roby_pushes_until_roby_quits():
    out, port = replayed('normal', None, 'watch', '--json')
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert out.returncode == 1 and 'Roby closed the connection' in error_line(out, port)
    kinds = [(r['type'], r.get('kind'), r.get('job_id')) for r in rows]
    assert kinds.count(('job_progress', 'finalized', 4)) == 2
    assert ('exception', 'fatal', None) in [(t, k, None) for t, k, _ in kinds]
    notes = [r for r in rows if r['type'] == 'notification']
    assert notes == [{'type': 'notification', 'source': 'RiDemo', 'level': 'INFO',
                      'message': 'say: hello from the V2 client'}] * 2
    out, _ = replayed('normal', None, 'watch')
    lines = out.stdout.splitlines()
    assert 'job 3 failed RiDemo::Actions::Demo.fails()' in lines
    assert ('exception (jobs 3) Roby::MissionFailedError: mission failed: '
            'RiDemo::Tasks::FailsImmediately<id:110> finished (fatal)') in lines


def test_connection_refused_and_bad_hosts():
    sock = socket.socket()
    sock.bind(('127.0.0.1', 0))
    port = sock.getsockname()[1]
    sock.close()
    out = interface(port, 'jobs')
    assert out.returncode == 1 and len(out.stderr.splitlines()) == 1
    assert '(roby run --v2, or --interface-versions=2)?' in error_line(out, port)
    out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'interface', '--host',
                          'h:99999', 'jobs'], capture_output=True, text=True, timeout=30)
    assert out.returncode == 2
    assert out.stderr.startswith("roby-log-bridge: error: interface: --host: 'h:99999' is not")


def test_a_silent_server_times_out_in_one_line():
    with Server(lambda conn: conn.recv(1 << 16) and conn.recv(1 << 16)) as server:
        out = interface(server.port, '--call-timeout', '0.5', 'jobs')
    assert out.returncode == 1
    assert error_line(out, server.port).endswith('no reply to handshake within 0.5 s')


@pytest.mark.parametrize('at_end, why', [
    ('hold', 'job 4 was started, then: job 4 did not reach dropped or finished or success '
             'within 1.0 s (seen: monitored planning_ready planning replaced planning ready '
             'started)'),
    ('quit', 'job 4 was started, then: Roby closed the connection (did it quit?)'),
])
def test_a_job_lost_while_waited_for_is_named(at_end, why):
    out, port = replayed('normal', NORMAL['start runs_forever'], 'start', 'runs_forever',
                         '--wait', '--timeout', '1', at_end=at_end)
    assert out.returncode == 1 and out.stdout == '4\n'
    assert error_line(out, port).endswith(why)
