# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The package as ROS users get it: colcon workspaces, package.xml, the pytest plugin."""

import ast
import os
import pathlib
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest
from rosbags.highlevel import AnyReader

from conftest import DATA
from mapped import echo
from rostools import Collector

ROOT = pathlib.Path(__file__).resolve().parents[1]
# What an import needs, as package.xml names it (rosdep keys). A module
# missing here fails the test: add it here and to package.xml.
ROSDEP_KEYS = {
    'rosbags': 'python3-rosbags-pip', 'tqdm': 'python3-tqdm', 'rclpy': 'rclpy',
    'ruamel': 'python3-ruamel.yaml',
    'std_msgs': 'std_msgs', 'diagnostic_msgs': 'diagnostic_msgs',
    'rosgraph_msgs': 'rosgraph_msgs', 'std_srvs': 'std_srvs',
    'rcl_interfaces': 'rcl_interfaces', 'builtin_interfaces': 'builtin_interfaces',
    'pytest': 'python3-pytest', 'yaml': 'python3-yaml', 'mcap': 'python3-mcap-pip',
    'mcap_ros2': 'python3-mcap-ros2-support-pip', 'ament_flake8': 'ament_flake8',
    'ament_pep257': 'ament_pep257', 'ament_index_python': 'ament_index_python',
    'launch': 'launch', 'launch_ros': 'launch_ros', 'mypy': 'python3-mypy',
    'jsonschema': 'python3-jsonschema', 'foxglove': 'python3-foxglove-sdk-pip',
    'wsproto': 'python3-wsproto', 'backports': 'python3-backports-zstd-pip',
}
# in the standard library of later Pythons than this one (compression.zstd: 3.14)
LATER_STDLIB = {'compression'}
# the tests' own modules, imported from test/ by name
TEST_MODULES = {p.stem for p in (ROOT / 'test').glob('*.py')}


def third_party_imports(base):
    """Return the top-level modules imported in base (stdlib and our own left out)."""
    found = set()
    for path in pathlib.Path(base).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names = [node.module]
            else:
                continue
            found |= {n.split('.')[0] for n in names}
    return {m for m in found - sys.stdlib_module_names - LATER_STDLIB - TEST_MODULES
            if m != 'roby_log_bridge'}


def declared(*tags):
    root = ET.parse(ROOT / 'package.xml').getroot()
    return {e.text for tag in tags for e in root.iter(tag)}


def test_package_xml_declares_every_import():
    runtime = third_party_imports(ROOT / 'roby_log_bridge')
    # message packages are imported by name from the contract's types
    contract = (ROOT / 'msg_defs' / 'topics.json').read_text()
    runtime |= {pkg for pkg in ROSDEP_KEYS if f'"{pkg}/' in contract}
    assert {'rosbags', 'rclpy', 'std_msgs', 'diagnostic_msgs'} <= runtime
    unknown = (runtime | third_party_imports(ROOT / 'test')) - set(ROSDEP_KEYS)
    assert not unknown, f'imports without a rosdep key in ROSDEP_KEYS: {sorted(unknown)}'
    # pytest_plugin imports pytest: it is only ever loaded by pytest itself
    runtime.discard('pytest')
    missing = {ROSDEP_KEYS[m] for m in runtime} - declared('exec_depend', 'depend')
    assert not missing, f'package.xml lacks exec_depend {sorted(missing)}'
    tests = {ROSDEP_KEYS[m] for m in third_party_imports(ROOT / 'test')}
    missing = tests - declared('exec_depend', 'depend', 'test_depend')
    assert not missing, f'package.xml lacks test_depend {sorted(missing)}'


UNRELATED_TEST = '''
def test_unrelated():
    assert 1 + 1 == 2
'''
# pytest with every plugin of the environment loaded (ours among them), in
# a process where rosbags cannot be imported (None in sys.modules: import fails)
PYTEST_WITHOUT_ROSBAGS = '''
import sys
sys.modules["rosbags"] = None
import pytest
code = pytest.main(sys.argv[1:])
heavy = sorted(m for m in ("rclpy", "rosbags", "roby_log_bridge.testing") if sys.modules.get(m))
print("imported:", heavy)
sys.exit(code)
'''


def test_pytest_plugin_costs_nothing_and_needs_no_rosbags(tmp_path):
    (tmp_path / 'test_other.py').write_text(UNRELATED_TEST)
    out = subprocess.run([sys.executable, '-c', PYTEST_WITHOUT_ROSBAGS, '-q',
                          '-p', 'no:cacheprovider', str(tmp_path / 'test_other.py')],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert '1 passed' in out.stdout
    assert 'imported: []' in out.stdout
    # and the plugin was loaded: its fixture is offered
    out = subprocess.run([sys.executable, '-m', 'pytest', '--fixtures', '-p', 'no:cacheprovider',
                          str(tmp_path / 'test_other.py')], capture_output=True, text=True,
                         cwd=tmp_path, timeout=120)
    assert 'roby_rig' in out.stdout


def _workspace(tmp_path, *options):
    """Build the package in a fresh colcon workspace; return its install prefix."""
    ws = tmp_path / 'ws'
    shutil.copytree(ROOT, ws / 'src' / 'roby_log_bridge', symlinks=True,
                    ignore=shutil.ignore_patterns('.venv', '.git', 'build', 'install', 'log',
                                                  'data', 'out', '__pycache__', '*.egg-info',
                                                  '*.so', '.pytest_cache'))
    colcon = pathlib.Path(sys.executable).parent / 'colcon'
    out = subprocess.run([str(colcon), 'build', '--packages-select', 'roby_log_bridge',
                          *options], cwd=ws, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    return ws


def _without_venv(env):
    """Return the environment with this venv's bin/ off PATH (a plain shell)."""
    venv_bin = str(pathlib.Path(sys.executable).parent)
    path = [p for p in env['PATH'].split(os.pathsep) if p != venv_bin]
    env = dict(env, PATH=os.pathsep.join(path))
    env.pop('VIRTUAL_ENV', None)
    return env


def _sourced(ws, env):
    """Return the environment after ``. install/setup.sh`` of the workspace."""
    out = subprocess.run(['sh', '-c', f'. {ws}/install/setup.sh && env -0'], env=env,
                         capture_output=True, check=True).stdout
    return dict(item.split('=', 1) for item in out.decode().split('\0') if '=' in item)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.parametrize('options', [(), ('--symlink-install',)], ids=['install', 'symlink'])
def test_colcon_workspace_runs_every_executable(ros, tmp_path, options):
    ws = _workspace(tmp_path, *options)
    # colcon compiled the C decoder with the system's compiler, as ROS users get it
    assert list(ws.rglob('_cdecoder*.so'))
    env = _sourced(ws, _without_venv(os.environ))
    where = ('import roby_log_bridge, ament_index_python.packages as a; '
             "print(roby_log_bridge.__file__); print(a.get_package_prefix('roby_log_bridge'))")
    package, prefix = subprocess.run([sys.executable, '-c', where], env=env, cwd=tmp_path,
                                     capture_output=True, text=True,
                                     check=True).stdout.split()
    # the workspace's package runs, not the one of this venv
    assert package.startswith(str(ws))
    # with the Fast DDS profile its nodes point the middleware at (ros/fastdds.py)
    assert (pathlib.Path(package).parent / 'ros' / 'fastdds.xml').is_file()
    libdir = pathlib.Path(prefix) / 'lib' / 'roby_log_bridge'
    assert sorted(p.name for p in libdir.iterdir()) == [
        'convert', 'interface', 'replay', 'roby-log-bridge', 'tail']
    for exe in ('replay', 'tail', 'interface'):   # the node executables answer --help (exit 0)
        for args in (['--help'], ['--ros-args', '--help']):
            run = subprocess.run([str(libdir / exe), *args], env=env, capture_output=True,
                                 text=True, timeout=120, cwd=tmp_path)
            assert run.returncode == 0 and run.stderr == '', (exe, args, run.stderr)
            assert run.stdout.startswith(f'usage: ros2 run roby_log_bridge {exe} [--help]')
    share = pathlib.Path(prefix) / 'share' / 'roby_log_bridge'
    for name in ('launch/replay.launch.py', 'launch/tail.launch.py', 'config/replay.yaml',
                 'config/tail.yaml', 'launch/interface.launch.py', 'config/interface.yaml'):
        assert (share / name).read_text() == (ROOT / name).read_text(), name
    log = DATA / 'basic' / 'basic.log'
    expected = echo(log)

    # the CLI is on PATH once the workspace is sourced
    assert shutil.which('roby-log-bridge', path=env['PATH']) == \
        f'{ws}/install/roby_log_bridge/bin/roby-log-bridge'
    run = subprocess.run(['roby-log-bridge', 'info', str(log)], env=env,
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    assert 'Format version: 5' in run.stdout

    bag = tmp_path / 'bag'
    run = subprocess.run([str(libdir / 'convert'), str(log), '-o', str(bag)], env=env,
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    with AnyReader([bag]) as reader:
        assert reader.message_count == len(expected)

    # the installed parameter files, as --params-file, with the source given
    for exe, params in (('replay', ['--params-file', str(share / 'config' / 'replay.yaml'),
                                    '-p', f'log_file:={log}', '-p', 'rate:=0.0']),
                        ('tail', ['--params-file', str(share / 'config' / 'tail.yaml'),
                                  '-p', f'path:={log}'])):
        collector = Collector(f'packaging_{exe}_{os.getpid()}')
        proc = subprocess.Popen([str(libdir / exe), '--ros-args', *params,
                                 '-p', 'wait_for_subscribers:=1'], env=env, cwd=tmp_path,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert collector.wait_for(len(expected), timeout=60), exe
        finally:
            # replay ends at the end of the log (a SIGINT could come in its shutdown)
            if proc.poll() is None and (exe == 'tail' or sys.exc_info()[0] is not None):
                proc.send_signal(2)
            _, err = proc.communicate(timeout=30)
            collector.close()
        assert proc.returncode == 0, err
        assert 'Traceback' not in err

    # the interface node, on Roby's recorded session, with its installed parameter file
    from interface_replay import Replay
    from test_interface_node import finalized, subscriber
    collector = subscriber('packaging_interface')
    with Replay('normal', calls=[0, 1]) as server:
        proc = subprocess.Popen([str(libdir / 'interface'), '--ros-args', '--params-file',
                                 str(share / 'config' / 'interface.yaml'), '-p',
                                 'host:=127.0.0.1', '-p', f'port:={server.port}', '-p',
                                 'wait_for_subscribers:=1'], env=env, cwd=tmp_path,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert sorted(finalized(collector, [1, 2, 3, 4])) == [1, 2, 3, 4]
        finally:
            proc.send_signal(2)
            _, err = proc.communicate(timeout=30)
            collector.close()
    assert proc.returncode == 0, err
