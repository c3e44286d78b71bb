# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Launch files, parameter files and ``--ros-args``: the nodes as ROS users start them."""

import ast
import os
import pathlib
import subprocess
import sys
import time

import pytest
from rcl_interfaces.msg import ParameterType
import yaml

from conftest import DATA
from mapped import echo
from nodetools import node_main
from rostools import Collector

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOG = DATA / 'basic' / 'basic.log'


def node_parameters(node):
    """Return {name: (default, descriptor)} of a node module's PARAMETERS."""
    module = __import__(f'roby_log_bridge.ros.{node}', fromlist=['PARAMETERS'])
    return {name: (default, desc) for name, default, desc in module.PARAMETERS}


def literal(path, name):
    """Return the literal assigned to ``name`` in a Python file, read with ast (no launch)."""
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, ast.Assign) and [t.id for t in node.targets] == [name]:
            return ast.literal_eval(node.value)
    raise AssertionError(f'{path}: no {name}')


def launch_parameters(path):
    """Return the parameters a launch file declares: its own and the helper's COMMON ones."""
    own = literal(path, 'PARAMETERS')
    if path.name == 'interface.launch.py':   # not a log node: none of COMMON
        return own
    common = literal(ROOT / 'roby_log_bridge' / 'ros' / 'launch.py', 'COMMON')
    assert not set(own) & set(common)
    return {**own, **common}


@pytest.mark.parametrize('node', ['replay', 'tail', 'interface'])
def test_launch_file_declares_every_parameter_of_its_node(node):
    declared = launch_parameters(ROOT / 'launch' / f'{node}.launch.py')
    params = node_parameters(node)
    assert set(declared) == set(params) | {'use_sim_time'}
    for name, (kind, description) in declared.items():
        assert kind in ('string', 'yaml') and description, name
        if name in params:   # strings stay strings: a log named 2024 is no number
            is_string = params[name][1].type == ParameterType.PARAMETER_STRING
            assert (kind == 'string') == is_string, name
    # the launch file hands them to the shared helper, which names the node
    text = (ROOT / 'launch' / f'{node}.launch.py').read_text()
    common = ', common={}' if node == 'interface' else ''
    assert f"node_launch('{node}', 'roby_{node}', PARAMETERS{common})" in text


@pytest.mark.parametrize('node', ['replay', 'tail', 'interface'])
def test_config_file_holds_every_parameter_with_its_default(node):
    config = yaml.safe_load((ROOT / 'config' / f'{node}.yaml').read_text())
    assert list(config) == ['/**']
    assert config['/**']['ros__parameters'] == {
        name: default for name, (default, _) in node_parameters(node).items()}


def test_setup_installs_launch_and_config_files():
    text = (ROOT / 'setup.py').read_text()
    for name in ('launch/replay.launch.py', 'launch/tail.launch.py', 'config/replay.yaml',
                 'config/tail.yaml', 'launch/interface.launch.py', 'config/interface.yaml'):
        assert f"'{name}'" in text, name


def _wait(predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        found = predicate()
        if found:
            return found
        time.sleep(0.1)
    return None


def _call(node, name, srv, timeout=15.0):
    from test_replay import call
    return call(node, name, srv, timeout=timeout)


@pytest.fixture
def client(ros):
    c = Collector(f'launch_client_{os.getpid()}', topics=['/roby/events'])
    yield c
    c.close()


def _stop(*procs):
    errs = []
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(2)
        errs.append(proc.communicate(timeout=30)[1])
    return errs


@pytest.mark.ros
def test_two_replays_side_by_side_with_ros_args(client):
    """``roby-log-bridge replay LOG --ros-args -r __node:=...`` and ``ros2 run`` style."""
    from std_srvs.srv import Trigger
    cli = subprocess.Popen(
        [sys.executable, '-m', 'roby_log_bridge', 'replay', str(LOG), '--start-paused',
         '--ros-args', '-r', '__node:=replay_a', '-p', 'rate:=2.5'],
        stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    run = node_main('replay', '-r', '__node:=replay_b', '-r', '__ns:=/other',
                    '-p', f'log_file:={LOG}', '-p', 'start_paused:=true')
    try:
        names = _wait(lambda: {n for n in client.node.get_node_names_and_namespaces()
                               if n in (('replay_a', '/'), ('replay_b', '/other'))} == {
            ('replay_a', '/'), ('replay_b', '/other')}, 20)
        assert names, client.node.get_node_names_and_namespaces()
        assert _call(client.node, '/replay_a/get_rate', Trigger).message == '2.5'
        assert _call(client.node, '/other/replay_b/get_rate', Trigger).message == '1.0'
        assert _call(client.node, '/replay_a/is_paused', Trigger).success
        assert _call(client.node, '/other/replay_b/is_paused', Trigger).success
    finally:
        errs = _stop(cli, run)
    # a signal: 130 from the command line, 0 from the node executable (as ROS nodes)
    assert cli.returncode == 130 and run.returncode == 0, errs
    assert not any('Traceback' in e for e in errs)


PARAMS = '''
/my_replay:
  ros__parameters:
    rate: 3.0
    start_paused: true
    topic_prefix: /mine
'''


@pytest.mark.ros
@pytest.mark.parametrize('how', ['cli', 'node'])
def test_params_file_written_by_the_test(client, tmp_path, how):
    from std_srvs.srv import Trigger
    params = tmp_path / 'params.yaml'
    params.write_text(PARAMS)
    ros_args = ['--ros-args', '-r', '__node:=my_replay', '--params-file', str(params)]
    if how == 'cli':
        proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'replay', str(LOG),
                                 *ros_args], stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    else:
        proc = node_main('replay', *ros_args[1:], '-p', f'log_file:={LOG}')
    try:
        assert _call(client.node, '/my_replay/get_rate', Trigger).message == '3.0'
        assert _call(client.node, '/my_replay/is_paused', Trigger).success
        assert _wait(lambda: client.node.count_publishers('/mine/events') == 1, 10)
    finally:
        _stop(proc)
    assert proc.returncode == (130 if how == 'cli' else 0)


@pytest.mark.ros
def test_the_config_file_runs_the_replay_as_is(ros):
    """config/replay.yaml (what is installed), with only the log given: all is published."""
    expected = echo(LOG)
    c = Collector(f'config_{os.getpid()}')
    try:
        proc = node_main('replay', '--params-file', str(ROOT / 'config' / 'replay.yaml'),
                         '-p', f'log_file:={LOG}', '-p', 'rate:=0', '-p',
                         'wait_for_subscribers:=1')
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert c.wait_for(len(expected), timeout=20)
    finally:
        c.close()


@pytest.mark.ros
def test_the_command_line_with_a_copy_of_the_config_file(ros, tmp_path):
    """
    ``replay LOG --rate 0 --ros-args --params-file COPY``: the LOG and options win over the file.

    The copy sets ``log_file: ''`` and ``rate: 1.0``; its other values hold (its prefix).
    """
    config = tmp_path / 'mine.yaml'
    config.write_text((ROOT / 'config' / 'replay.yaml').read_text()
                      .replace('topic_prefix: /roby', 'topic_prefix: /mine'))
    assert 'topic_prefix: /mine' in config.read_text()
    expected = echo(LOG)
    c = Collector(f'copied_{os.getpid()}', prefix='/mine')
    try:
        proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'replay', str(LOG),
                                 '--rate', '0', '--wait-for-subscribers', '1',
                                 '--ros-args', '--params-file', str(config)],
                                stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        _, err = proc.communicate(timeout=60)
        assert proc.returncode == 0, err
        assert 'at rate 0,' in err, err
        assert c.wait_for(len(expected), timeout=20), len(c.received)
    finally:
        c.close()


def test_launch_files_run_the_nodes():
    """Where launch_ros is importable: ``replay.launch.py`` publishes the log under its name."""
    pytest.importorskip('launch_ros', reason='launch_ros is not installed here (not on PyPI): '
                        'the launch files are checked without it above')
    from launch import LaunchService
    from launch.actions import IncludeLaunchDescription
    from launch.launch_description_sources import PythonLaunchDescriptionSource
    expected = echo(LOG)
    c = Collector(f'launched_{os.getpid()}', prefix='/launched')
    try:
        ls = LaunchService()
        ls.include_launch_description(IncludeLaunchDescription(
            PythonLaunchDescriptionSource(str(ROOT / 'launch' / 'replay.launch.py')),
            launch_arguments={'log_file': str(LOG), 'rate': '0', 'node_name': 'launched',
                              'topic_prefix': '/launched',
                              'wait_for_subscribers': '1'}.items()))
        assert ls.run() == 0
        assert c.wait_for(len(expected), timeout=20)
    finally:
        c.close()


@pytest.mark.ros
def test_tail_takes_ros_args_too(client):
    proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'tail', str(LOG),
                             '--ros-args', '-r', '__node:=my_tail'], stdin=subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert _wait(lambda: ('my_tail', '/') in client.node.get_node_names_and_namespaces(),
                     20)
    finally:
        _stop(proc)
    assert proc.returncode == 130


def test_ros_args_are_for_the_nodes_only():
    out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'info', str(LOG),
                          '--ros-args', '-r', '__node:=x'], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 2
    assert out.stderr.splitlines()[-1] == \
        'roby-log-bridge: error: --ros-args: only replay and tail are ROS nodes'
