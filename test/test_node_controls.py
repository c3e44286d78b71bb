# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The nodes' controls: ``--help``, exit status on signals, plain range errors, loops.

Run as users run them: the ``roby-log-bridge`` command line, and the node
executables as colcon installs them (setup.py's NODES entry points, called as
the console script calls them: ``sys.exit(main())`` with the process' argv).
"""

import ast
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from conftest import DATA

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
BASIC = DATA / 'basic' / 'basic.log'
SLOW = DATA / 'scheduler' / 'scheduler.log'


def entry_points():
    """Return {executable: (module, function)} of setup.py's NODES, as colcon installs them."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    [nodes] = [n.value for n in ast.walk(tree) if isinstance(n, ast.Assign)
               and any(getattr(t, 'id', None) == 'NODES' for t in n.targets)]
    points = {}
    for item in nodes.elts:
        text = ''.join(v.value if isinstance(v, ast.Constant) else 'roby_log_bridge'
                       for v in item.values)
        name, target = (s.strip() for s in text.split('='))
        points[name] = tuple(target.split(':'))
    return points


def executable(name, *args):
    """Start a node executable as its console script runs (``sys.exit(main())``)."""
    module, function = entry_points()[name]
    code = f'import sys; from {module} import {function}; sys.exit({function}())'
    return subprocess.Popen([sys.executable, '-c', code, *map(str, args)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def command(*args):
    """Start ``roby-log-bridge ARGS`` (``python -m roby_log_bridge``)."""
    return subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', *map(str, args)],
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize('node', ['replay', 'tail', 'interface'])
@pytest.mark.parametrize('args', [['--help'], ['-h'], ['--ros-args', '--help'],
                                  ['--ros-args', '-p', 'rate:=2.0', '--', '--help']])
def test_the_node_executables_answer_help(node, args):
    from roby_log_bridge.ros import interface, replay, tail
    table = {'replay': replay.PARAMETERS, 'tail': tail.PARAMETERS,
             'interface': interface.PARAMETERS}[node]
    proc = executable(node, *args)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and err == '', err
    assert out.startswith(f'usage: ros2 run roby_log_bridge {node} [--help]\n'), out
    lines = out.splitlines()
    for name, default, _ in table:   # every parameter, its type and default
        [line] = [line for line in lines if line.startswith(f'  {name} (')]
        shown = {True: 'true', False: 'false'}.get(default, None) if isinstance(
            default, bool) else repr(default) if isinstance(default, (int, float)) \
            else None
        assert shown is None or f'default {shown}' in line, line
    assert 'exit status: 0 ' in out


def test_help_piped_into_a_reader_that_stops_is_no_traceback():
    proc = subprocess.run(f'{sys.executable} -c "import sys; from roby_log_bridge.ros.tail '
                          'import main; sys.exit(main())" --help | head -1', shell=True,
                          capture_output=True, text=True, timeout=60)
    assert proc.stdout.startswith('usage: ros2 run roby_log_bridge tail') and \
        proc.stderr == '', proc.stderr


def wait_for_node(ros, name, timeout=30, poll=0.1):
    """Wait until a node named ``name`` is in the ROS graph (it has started)."""
    watcher = ros.create_node(f'watcher_{os.getpid()}')
    try:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if name in watcher.get_node_names():
                return True
            time.sleep(poll)
        return False
    finally:
        watcher.destroy_node()


# One rule: a signal stops cleanly, and the status is what the caller expects of
# what it ran: a shell command 130 (a script stops), a ROS node 0 (launch: "process
# has finished cleanly"), as rclcpp nodes and ros2 bag play do.
RUNS = {
    'roby-log-bridge replay': (lambda: command('replay', SLOW, '--rate', 0.05), 'roby_replay',
                               130),
    'roby-log-bridge tail': (lambda: command('tail', BASIC), 'roby_tail', 130),
    'replay executable': (lambda: executable('replay', '--ros-args', '-p', f'log_file:={SLOW}',
                                             '-p', 'rate:=0.05'), 'roby_replay', 0),
    'tail executable': (lambda: executable('tail', '--ros-args', '-p', f'path:={BASIC}'),
                        'roby_tail', 0),
}


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM], ids=['INT', 'TERM'])
@pytest.mark.parametrize('run', sorted(RUNS))
def test_the_exit_status_of_a_signal(ros, run, signum):
    start, name, status = RUNS[run]
    proc = start()
    try:
        assert wait_for_node(ros, name), proc.stderr.read() if proc.poll() is not None else ''
        time.sleep(0.3)
        assert proc.poll() is None
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == status, err
    assert 'Traceback' not in err, err


@pytest.mark.parametrize('node', ['replay', 'tail'])
def test_a_signal_while_the_node_is_being_made_is_a_clean_stop(ros, node):
    # the node is in the graph before its constructor ends (its parameter service, its
    # publishers): SIGTERM then was a traceback from rclpy (context invalid), exit 1
    start, name, status = RUNS[f'{node} executable']
    for _ in range(3):
        proc = start()
        try:
            assert wait_for_node(ros, name, poll=0.001)
            proc.send_signal(signal.SIGTERM)
            _, err = proc.communicate(timeout=20)
        finally:
            proc.kill()
        assert proc.returncode == status and 'Traceback' not in err, err


BAD_OPTIONS = [
    (['--rate', '-1'], '--rate must be between 0 and 1000, got -1'),
    (['--rate', 'nan'], '--rate must be between 0 and 1000, got nan'),
    (['--rate', '1001'], '--rate must be between 0 and 1000, got 1001'),
    (['--rate', '5e-324'], '--rate 5e-324 is nearer to 0 than a ROS parameter can hold '
                           '(0, or at least 2.2250738585072014e-308)'),
    (['--start-offset', 'inf'], '--start-offset must be between 0 and 1000000000, got inf'),
    (['--delay', '-0.5'], '--delay must be between 0 and 1000000, got -0.5'),
    (['--playback-duration', '1e300'],
     '--playback-duration must be at most 2147483648 (negative: to the end), got 1e+300'),
    (['--playback-until', '1e300'],
     '--playback-until must be at most 2147483648 (negative: to the end), got 1e+300'),
    (['--playback-until', 'nan'],
     '--playback-until must be at most 2147483648 (negative: to the end), got nan'),
    (['--min-spacing', '2'], '--min-spacing must be between 0 and 1, got 2'),
    (['--clock', '0'], '--clock must be between 0.1 and 10000, got 0'),
    (['--wait-for-subscribers', '1001'],
     '--wait-for-subscribers must be an integer between 0 and 1000, got 1001'),
    (['--discovery-wait', 'nan'], '--discovery-wait must be between 0 and 60, got nan'),
    (['--discovery-wait', '-1'], '--discovery-wait must be between 0 and 60, got -1'),
]


@pytest.mark.parametrize('options, said', BAD_OPTIONS, ids=lambda v: ' '.join(v)
                         if isinstance(v, list) else '')
def test_an_option_out_of_range_is_one_plain_sentence(options, said):
    proc = command('replay', BASIC, *options)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and out == ''
    assert err == f'roby-log-bridge: error: replay: {said}\n'


def test_tail_options_out_of_range_too():
    proc = command('tail', BASIC, '--wait-for-subscribers', '-1')
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert err == ('roby-log-bridge: error: tail: --wait-for-subscribers must be an integer '
                   'between 0 and 1000, got -1\n')
    proc = command('tail', BASIC, '--discovery-wait', 'inf')
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 2
    assert err == ('roby-log-bridge: error: tail: --discovery-wait must be between 0 and 60, '
                   'got inf\n')


BAD_PARAMETERS = [
    ('replay', 'rate:=-1.0', 'parameter rate must be between 0 and 1000, got -1'),
    ('replay', 'rate:=5000', 'parameter rate must be between 0 and 1000, got 5000'),
    ('replay', 'rate:=fast', "parameter rate must be a number between 0 and 1000, got 'fast'"),
    ('replay', 'rate:=true', 'parameter rate must be a number between 0 and 1000, got True'),
    ('replay', 'playback_until:=.inf',
     'parameter playback_until must be at most 2147483648 (negative: to the end), got inf'),
    ('replay', 'playback_duration:=1.0e300', 'parameter playback_duration must be at most '
                                             '2147483648 (negative: to the end), got 1e+300'),
    ('replay', 'start_offset:=.nan',
     'parameter start_offset must be between 0 and 1000000000, got nan'),
    ('replay', 'clock_frequency:=0.0',
     'parameter clock_frequency must be between 0.1 and 10000, got 0'),
    ('tail', 'poll_period:=0.0', 'parameter poll_period must be between 0.001 and 10, got 0'),
    ('tail', 'wait_for_subscribers:=-3',
     'parameter wait_for_subscribers must be an integer between 0 and 1000, got -3'),
]


@pytest.mark.parametrize('node, parameter, said', BAD_PARAMETERS)
def test_a_parameter_out_of_range_is_one_plain_sentence(node, parameter, said):
    source = f'log_file:={BASIC}' if node == 'replay' else f'path:={BASIC}'
    proc = executable(node, '--ros-args', '-p', source, '-p', parameter)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 2 and out == ''
    assert err == f"{'ReplayNode' if node == 'replay' else 'TailNode'}: error: {said}\n"


def test_a_tiny_rate_plays_on_instead_of_failing(ros):
    """1e-300: in range; log time then hardly moves (before: time_t overflow, exit 1)."""
    # playing at once (no subscriber will come) and --quiet: any line is an error said
    proc = command('replay', BASIC, '--rate', '1e-300', '--discovery-wait', 0, '--quiet')
    try:
        assert wait_for_node(ros, 'roby_replay')
        time.sleep(1.0)
        assert proc.poll() is None
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=20)
    finally:
        proc.kill()
    assert proc.returncode == 130 and err == '', err


@pytest.mark.parametrize('options, said', [
    (['--start-offset', '1e8'], 'nothing to play: no message in the window (start offset '
                                '1e+08 s)'),
    (['--playback-until', '1000'], 'nothing to play: no message in the window (until '
                                   '1000.000000)'),
    (['--playback-duration', '0'], 'not looped: the window (duration 0 s) holds one instant '
                                   'of log time (1797214254.626661)'),
])
@pytest.mark.parametrize('loop', [['--loop'], []], ids=['loop', 'once'])
def test_an_empty_window_is_said_once_and_ends(options, said, loop):
    """As convert's empty window: a warning, exit 0; --loop over nothing does not spin."""
    proc = command('replay', BASIC, '--rate', 1, '--discovery-wait', 0, *options, *loop)
    try:
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    warnings = [line for line in err.splitlines() if '[WARN]' in line or 'ERROR' in line]
    if said.startswith('not looped') and not loop:
        assert warnings == [], err   # played once, as asked
    else:
        [line] = warnings   # said once, beside the start line and the summary
        assert line.endswith(f'{BASIC}: {said}'), err


@pytest.mark.quiet
def test_tail_stops_at_once_while_a_server_floods_it():
    """A server sending the log's cycles over and over, as fast as it can (before: 5.5 s)."""
    from roby_log_bridge.ruby_marshal import dumps
    from roby_log_bridge.ruby_marshal.types import Symbol
    from servertools import framed, LyingServer
    data = BASIC.read_bytes()[11:]
    chunks, pos = [], 0
    while pos + 4 <= len(data):
        end = pos + 4 + int.from_bytes(data[pos:pos + 4], 'little')
        chunks.append(data[pos:end])
        pos = end
    again = b''.join(chunks[2:]) * 50

    def flood(client):
        client.sendall(framed(dumps([Symbol('log_server_connection_init'), 0])))
        client.sendall(chunks[0] + chunks[1])
        client.sendall(framed(dumps(Symbol('log_server_connection_init_done'))))
        end = time.monotonic() + 60
        while time.monotonic() < end:
            client.sendall(again)

    server = LyingServer([flood], duration=60)
    # connected at once (no subscriber will come), not after the discovery bound
    proc = command('tail', '--server', f'127.0.0.1:{server.port}', '--discovery-wait', 0)
    try:
        deadline = time.monotonic() + 30
        while not server.connections and time.monotonic() < deadline:
            time.sleep(0.02)
        assert server.connections == 1
        time.sleep(1)   # flooded meanwhile
        assert proc.poll() is None
        start = time.monotonic()
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        took = time.monotonic() - start
    finally:
        proc.kill()
        server.close()
    assert proc.returncode == 130 and 'Traceback' not in err, err
    assert took < 1.5, took
