# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The roby-log-bridge command line, run as users do (a subprocess)."""

import collections
import json
import os
import shutil
import subprocess
import sys

import pytest

from conftest import DATA
from mapped import cli, cli_process
from roby_log_bridge.logfile import read_index


def test_info_json_matches_expected(scenario):
    out = cli('info', scenario['log'], '--json')
    assert out.returncode == 0, out.stderr
    info = json.loads(out.stdout)
    exp = scenario['expected']
    assert info['cycles'] == exp['cycle_count']
    assert info['messages'] == exp['message_count']
    assert info['messages_by_name'] == exp['message_counts']
    assert info['tasks_seen'] == len(exp['final_tasks'])
    assert info['unknown_references'] == 0
    counts = [p['message_count'] for p in exp['per_cycle']]
    assert info['messages_per_cycle']['max'] == max(counts)
    assert info['plugins'] == [] and info['format_version'] == 5
    assert info['index'] == 'stale'   # a git checkout changes the mtime
    first = exp['messages'][0][0]['time']
    assert info['start'] == pytest.approx(first[0] + first[1] / 1e6)


def test_info_text_and_help(scenario):
    out = cli('info', scenario['log'])
    assert out.returncode == 0 and 'Cycles:' in out.stdout
    for sub in ('info', 'decode', 'rebuild-index'):
        assert cli(sub, '--help').returncode == 0


def test_decode_prints_every_message(scenario):
    out = cli('decode', scenario['log'])
    assert out.returncode == 0, out.stderr
    lines = [json.loads(line) for line in out.stdout.splitlines()]
    expected = [m for cycle in scenario['expected']['messages'] for m in cycle]
    assert [(m['cycle'], m['name'], m['time']) for m in lines] == [
        (m['cycle'], m['name'], m['time']) for m in expected]


def test_rebuild_index(scenario, tmp_path):
    log = tmp_path / 'run.log'
    shutil.copyfile(scenario['log'], log)
    out = cli('rebuild-index', log)
    assert out.returncode == 0, out.stderr
    idx = read_index(tmp_path / 'run.idx')
    assert idx.valid_for(log) and len(idx.entries) == scenario['expected']['cycle_count']


def test_bad_input_is_one_line_and_exit_1(tmp_path, scenario):
    notlog = tmp_path / 'x.log'
    notlog.write_text('hello')
    cut = tmp_path / 'cut.log'
    data = scenario['log'].read_bytes()
    cut.write_bytes(data[:len(data) - 10])
    for args, what in [(('info', notlog), 'no ROBYLOG magic'),
                       (('info', tmp_path / 'none.log'), 'cannot read log'),
                       (('decode', cut), 'file ends inside cycle')]:
        out = cli(*args)
        assert out.returncode == 1
        lines = out.stderr.strip().splitlines()
        assert len(lines) == 1, lines
        assert what in lines[0], lines
        # a file that cannot be opened has no byte position; every other error names one
        assert what == 'cannot read log' or 'at byte' in lines[0], lines
    # the complete cycles before the damage were still decoded
    out = cli('decode', cut)
    cycles = {json.loads(line)['cycle'] for line in out.stdout.splitlines()}
    assert cycles == set(range(scenario['expected']['cycle_count'] - 1))


def test_info_on_a_truncated_log_summarizes_what_convert_keeps(tmp_path, scenario):
    """The complete cycles' summary on stdout (text or JSON), then the error: exit 1."""
    exp = scenario['expected']
    last = exp['per_cycle'][-1]
    cut = tmp_path / 'cut.log'
    cut.write_bytes(scenario['log'].read_bytes()[:last['file_pos'] + 10])
    kept = exp['messages'][:-1]
    names = collections.Counter(m['name'] for cycle in kept for m in cycle)
    bag = cli('convert', cut, '-o', tmp_path / 'bag', '--no-progress')
    assert bag.returncode == 1
    said = bag.stderr.strip().split('; the bag holds')[0]
    for extra in ((), ('--json',)):
        out = cli('info', cut, *extra)
        assert out.returncode == 1 and out.stderr.strip().splitlines() == [
            f'{said}; the summary is of the {len(kept)} complete cycles before it']
        assert f'{cut} at byte {last["file_pos"]}: file ends inside cycle' in out.stderr
    info = json.loads(out.stdout)
    assert info['cycles'] == len(kept) == exp['cycle_count'] - 1
    assert info['messages'] == sum(names.values())
    assert info['messages_by_name'] == dict(sorted(names.items()))
    assert info['error'] == said.removeprefix('roby-log-bridge: error: ')
    end = kept[-1][-1]['time']
    assert info['end'] == pytest.approx(end[0] + end[1] / 1e6)
    text = cli('info', cut).stdout
    assert f'Cycles:         {len(kept)}\n' in text and 'Messages by name:' in text
    assert json.loads(cli('info', scenario['log'], '--json').stdout)['error'] is None


@pytest.mark.parametrize('command', ['info', 'decode', 'echo', 'stats', 'convert'])
def test_an_error_on_a_file_whose_name_holds_a_newline_is_one_line(tmp_path, command):
    cut = tmp_path / 'cut\nrun.log'
    data = (DATA / 'basic' / 'basic.log').read_bytes()
    cut.write_bytes(data[:1000])
    extra = ['-o', tmp_path / 'bag'] if command == 'convert' else []
    out = cli(command, cut, *extra)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 1 and len(lines) == 1, lines
    assert 'cut\\nrun.log at byte 30: file ends inside cycle 0' in lines[0], lines


def test_usage_errors_exit_2():
    assert cli().returncode == 2
    assert cli('info').returncode == 2
    assert cli('nope').returncode == 2


def usage_error(out, *words):
    """Assert a usage error: exit 2, the reason on stderr (never stdout), no traceback."""
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert out.stdout == '' and 'Traceback' not in out.stderr, out.stderr
    last = out.stderr.strip().splitlines()[-1]
    assert 'error:' in last and all(w in last for w in words), out.stderr


@pytest.mark.parametrize('command', [['info'], ['decode'], ['echo'], ['rebuild-index'],
                                     ['convert', '-o', 'bag'], ['replay']])
def test_a_fifo_or_a_directory_as_log_is_refused_at_once(tmp_path, command):
    fifo = tmp_path / 'live.log'
    os.mkfifo(fifo)
    for log, kind in [(fifo, 'a FIFO'), (tmp_path, 'a directory')]:
        out = cli_process(command[0], log, *command[1:], timeout=60, cwd=tmp_path)
        lines = out.stderr.strip().splitlines()
        assert out.returncode == 1 and len(lines) == 1, out.stderr
        assert f'{log}: not a regular file ({kind})' in lines[0]
    assert os.listdir(tmp_path) == ['live.log']


@pytest.mark.parametrize('command', [['info'], ['decode'], ['echo'], ['rebuild-index'],
                                     ['convert', '-o', 'bag']])
def test_a_full_standard_output_is_one_line(tmp_path, command):
    log = tmp_path / 'basic.log'
    shutil.copyfile(DATA / 'basic' / 'basic.log', log)
    with open('/dev/full', 'w') as full:
        out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', command[0], str(log),
                              *command[1:]], stdout=full, stderr=subprocess.PIPE,
                             text=True, cwd=tmp_path, timeout=60)
    lines = out.stderr.strip().splitlines()
    assert out.returncode == 1 and len(lines) == 1, out.stderr
    assert lines[0] == ('roby-log-bridge: error: <stdout>: cannot write: '
                        'No space left on device')


@pytest.mark.parametrize('command', [['info'], ['decode'], ['echo'], ['rebuild-index'],
                                     ['convert', '-o', 'bag']])
def test_a_closed_standard_output_is_one_line(tmp_path, command):
    """Started with ``>&-``: Python has no sys.stdout at all."""
    log = tmp_path / 'basic.log'
    shutil.copyfile(DATA / 'basic' / 'basic.log', log)
    out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', command[0], str(log),
                          *command[1:]], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, cwd=tmp_path, timeout=60,
                         preexec_fn=lambda: os.close(1))
    assert out.stderr.strip().splitlines() == [
        'roby-log-bridge: error: <stdout>: cannot write: it is closed']
    assert out.returncode == 1


def test_a_closed_pipe_ends_quietly():
    proc = subprocess.Popen([sys.executable, '-m', 'roby_log_bridge', 'decode',
                             DATA / 'actions' / 'actions.log'], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.read(100)
    proc.stdout.close()   # as `| head -c 100` does
    assert proc.wait(timeout=60) == 0
    assert proc.stderr.read() == b''


@pytest.mark.parametrize('choice', ['rust', 'C', ' '])
def test_an_unknown_decoder_choice_is_a_usage_error(choice):
    env = {**os.environ, 'ROBY_LOG_BRIDGE_DECODER': choice}
    out = cli('info', DATA / 'basic' / 'basic.log', env=env)
    usage_error(out, 'ROBY_LOG_BRIDGE_DECODER', 'expected c or python')


@pytest.mark.parametrize('command', [['convert', '-o', 'bag'], ['echo'], ['replay'],
                                     ['tail']])
@pytest.mark.parametrize('prefix', ['//bad prefix', 'roby', '/2roby', '/ro-by', '/é'])
def test_a_prefix_that_is_no_ros_name_is_a_usage_error(tmp_path, command, prefix):
    out = cli_process(command[0], DATA / 'basic' / 'basic.log', *command[1:], '--prefix',
                      prefix, timeout=60, cwd=tmp_path)
    usage_error(out, repr(prefix))
    assert os.listdir(tmp_path) == []


NAMES = ['/roby/events', '/', '/a_b/c9', '//x', '/x/', 'x', '', '/9x', '/x/9y', '/x y',
         '/x-y', '/~x', '/{x}', '/é', '/x' * 123, '/x' * 124, '/_x', '/x__y', '/X/Y']


@pytest.mark.ros
def test_topic_rules_are_ros_2s():
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name
    from roby_log_bridge.mapping.topic_names import topic_name_problem
    for name in NAMES:
        try:
            validate_full_topic_name(name)
            ros_ok = True
        except InvalidTopicNameException:
            ros_ok = False
        assert (topic_name_problem(name) is None) == ros_ok, name


@pytest.mark.parametrize('window', [['--start', 'nan'], ['--end', 'NaN'], ['--start', 'inf'],
                                    ['--end', '-1'], ['--start', 'x'], ['--end', '-inf'],
                                    ['--start', '2', '--end', '1']])
@pytest.mark.parametrize('command, output', [('convert', 'bag'), ('timeline', 'out.svg'),
                                             ('timeline', 'out.html')])
def test_a_time_window_that_selects_nothing_sensible_is_a_usage_error(
        tmp_path, window, command, output):
    """Every command with a window checks it by one rule (the SVG's tick step hung on nan)."""
    out = cli_process(command, DATA / 'basic' / 'basic.log', '-o', tmp_path / output,
                      *window, timeout=60)
    usage_error(out, window[0] if window[0] != '--start' or len(window) == 2 else '--end')
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize('args, words', [
    ([], 'give a PATH or --server'), (['--server', 'host:port'], 'HOST[:PORT]'),
    (['x.log', '--topics', '/nope'], 'unknown topics')])
def test_tail_usage_errors_go_to_stderr(args, words):
    usage_error(cli_process('tail', *args, timeout=60), words)


@pytest.mark.parametrize('server', ['h:99999', 'h:0', 'h:-1', '[::1', '::1]', '[::1]:',
                                    '[::1]:70000', 'a:b:c', 'h\n:5'])
def test_tail_refuses_a_bad_server_address_in_one_line(server):
    out = cli_process('tail', '--server', server, timeout=60)
    usage_error(out, '--server', repr(server), 'HOST[:PORT]')
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr


def test_tail_refuses_a_path_and_a_server(tmp_path):
    out = cli_process('tail', tmp_path / 'run.log', '--server', 'localhost', timeout=60)
    usage_error(out, 'not both', repr(str(tmp_path / 'run.log')), "'localhost'")
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr


LOADED = ('import json, sys; from roby_log_bridge.cli import main; code = main(sys.argv[1:]); '
          'print(json.dumps([code, sorted(m for m in sys.modules if m.startswith(("rosbags", '
          '"wsproto", "roby_log_bridge.bag", "roby_log_bridge.interface", '
          '"roby_log_bridge.mapping", "roby_log_bridge.robylog")))]))')


@pytest.mark.parametrize('args, status, needs', [
    (['info', DATA / 'basic' / 'basic.log'], 0, []),
    (['rebuild-index', DATA / 'basic' / 'basic.log', '-o', 'INDEX'], 0, []),
    (['stats', DATA / 'basic' / 'basic.log'], 0, ['roby_log_bridge.robylog.stats']),
    (['interface', '--host', '127.0.0.1:1', 'jobs'], 1,   # refused: nothing listens there
     ['roby_log_bridge.interface.client', 'wsproto']),
])
def test_a_command_loads_what_it_runs_on_only(tmp_path, args, status, needs):
    # every command once loaded every sub-command's modules (the bag writers, rosbags,
    # the interface client): 0.5 s of CPU at each start, 0.2 s now for info
    args = [tmp_path / 'basic.idx' if a == 'INDEX' else a for a in args]
    out = subprocess.run([sys.executable, '-c', LOADED, *map(str, args)],
                         capture_output=True, text=True, timeout=60)
    code, loaded = json.loads(out.stdout.splitlines()[-1])
    assert code == status, out.stderr
    assert set(needs) <= set(loaded)
    assert not [m for m in loaded if m.startswith(('rosbags', 'roby_log_bridge.bag'))], loaded
    if 'wsproto' not in needs:
        assert not [m for m in loaded if m.startswith(('wsproto', 'roby_log_bridge.inter'))]


@pytest.mark.ros
def test_the_nodes_load_no_bag_layer():
    """The nodes select topics on the contract (mapping/): the bag writers cost 0.13 s a start."""
    code = ('import json, sys; import roby_log_bridge.ros.replay, roby_log_bridge.ros.tail; '
            'print(json.dumps(sorted(sys.modules)))')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=60)
    loaded = json.loads(out.stdout)
    assert 'roby_log_bridge.mapping.contract' in loaded
    assert not [m for m in loaded if m.startswith(('rosbags.rosbag2', 'roby_log_bridge.bag'))]


def test_the_top_level_help_lists_every_command_with_its_own_help_line():
    from roby_log_bridge.cli import build_parser, SUB_COMMANDS
    full = subprocess.run([sys.executable, '-m', 'roby_log_bridge', '--help'],
                          capture_output=True, text=True, timeout=60).stdout
    for name, command in SUB_COMMANDS.items():
        assert f'\n    {name}' in full and command.help in ' '.join(full.split())
        parser = build_parser(only=name)   # the one loaded defines the same line
        sub = next(a for a in parser._actions if a.dest == 'command')
        assert [c.help for c in sub._choices_actions if c.dest == name] == [command.help]
