# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Valid Marshal with unexpected content (issue 14, sections 3 and 4).

Real corpus logs whose chunks Ruby loaded, changed and dumped again
(test/oracle/mutate.rb), through the real commands: a message the plan model
or the mapping cannot apply is one warning line and is still published,
unresolved, on /roby/log (exit 0; --strict: exit 1); a chunk whose links
expand past the bound is a corrupt cycle.
"""

import json
import os
import subprocess
import sys

import pytest

from conftest import corpus_log, OTHER_SCENARIOS, SCENARIOS
from content import echo_lines, mutate, run, split_stderr
from mapped import cli, cli_process
from roby_log_bridge.droby import REGISTRY
from roby_log_bridge.errors import MessageWarning
from roby_log_bridge.logfile import LogReader, read_index
from roby_log_bridge.logfile.reader import MAX_SEC
from roby_log_bridge.ruby_marshal import DEFAULT_MAX_DEPTH, make_loads
from roby_log_bridge.ruby_marshal.expansion import walk
from test_convert import read_mcap, read_rosbags

BIG = 10**400
HUGE = 10**5000   # more digits than Python writes as text
# name: (scenario, mutation, what the warning says (None: no warning needed))
WARNED = {
    'plan_tasks_int': ('basic', ('set_ivar', 'PlanDumper::DRoby', '@tasks', 'int'),
                       '@tasks is an Integer, not an Array while serving merged_plan('),
    'plan_missions_int': ('basic', ('set_ivar', 'PlanDumper::DRoby', '@mission_tasks', 'int'),
                          '@mission_tasks is an Integer, not an Array'),
    'plan_class_id': ('roby-old/failure-3700e654', ('plan_class_id',),
                      '@plan_class is a DRobyID, not a model while serving merged_plan('),
    'provided_models_int': ('basic', ('set_ivar', 'Models::TaskDumper::DRoby',
                                      '@provided_models', 'int'),
                            '@provided_models is an Integer, not an Array'),
    'task_model_int': ('basic', ('set_ivar', 'V5::TaskDumper::DRoby', '@model', 'int'),
                       "a task's @model is an Integer, not a model"),
    'vertices_int': ('failure', ('set_ivar', 'BidirectionalGraphDumper::DRoby', '@vertices',
                                 'int'),
                     "the trace's @vertices is an Integer, not an Array while serving "
                     'exception_notification('),
    'original_exceptions_int': ('failure', ('set_ivar', 'LocalizedErrorDumper::DRoby',
                                            '@original_exceptions', 'int'),
                                "'int' object is not iterable while serving "
                                'generator_emit_failed(#<RemoteDRobyID>, '),
    'generator_int': ('basic', ('set_ivar', 'EventDumper::DRoby', '@generator', 'int'),
                      '@generator is an Integer, not an event generator while serving '
                      'generator_fired(#<EventDumper::DRoby>)'),
    'propagation_id_module': ('basic', ('set_ivar', 'EventDumper::DRoby', '@propagation_id',
                                        'module'),
                              '@propagation_id is a Module, not an Integer'),
    'droby_id_array': ('basic', ('droby_id_array',), 'is an Array, not an Integer'),
    'plugins_int': ('basic', ('plugins', 'int'),
                    "at byte 15: the header's plugins is an Integer, not an Array"),
    'sec_2_31': ('basic', ('time', 5, 2**31, 0), 'the log time [2147483648, 0] is out of range'),
    'sec_2_64': ('basic', ('time', 5, 2**64, 0), 'the log time [18446744073709551616, 0]'),
    'sec_10_400': ('basic', ('time', 5, BIG, 0), 'the log time [a 1329-bit Integer, 0]'),
    'sec_10_5000': ('basic', ('time', 5, hex(HUGE), 0), 'the log time [a 16610-bit Integer, 0]'),
    'sec_negative': ('basic', ('time', 5, -1, 0), 'the log time [-1, 0] is out of range'),
    'usec_10_18': ('basic', ('time', 5, 0, 10**18), 'is out of range (0 <= sec <= 2147483647'),
    # the first values outside the bounds, and the last inside (no warning)
    'usec_10_6': ('basic', ('time', 5, 0, 10**6), 'the log time [0, 1000000] is out of range'),
    'sec_max_usec_max': ('basic', ('time', 5, 2**31 - 1, 10**6 - 1), None),
    'task_extra_ivar': ('basic', ('extra_ivar', 'V5::TaskDumper::DRoby'), None),
    'generator_extra_ivar': ('basic', ('extra_ivar', 'TaskEventGeneratorDumper::DRoby'), None),
    'time_offset_object': ('basic', ('time_offset_object',), None),
    'cycle_start_module': ('basic', ('cycle_start', 'module'), None),
    'unknown_name': ('basic', ('rename', 3, 'no_such_message'), None),
    'huge_integer_argument': ('basic', ('arg_value', 'register_executable_plan', 'huge'), None),
    'huge_integer_ivar': ('basic', ('set_ivar', 'EventDumper::DRoby', '@propagation_id', 'huge'),
                          '@propagation_id is a 16610-bit Integer, not a 64-bit one'),
    'duplicated_cycle': ('basic', ('duplicate_cycle', 2), None),
    'swapped_cycles': ('events', ('swap_cycles', 0, 3), None),
}
# name: (scenario, mutation, what the error says)
CORRUPT = {
    'bomb_10_8': ('basic', ('bomb_only', 8), 'expands to more than'),
    'bomb_10_10': ('basic', ('bomb_only', 10), 'expands to more than'),
    'bomb_in_a_later_cycle': ('events', ('bomb', 'generator_fired', 10), 'expands to more than'),
    'self_arguments': ('basic', ('self_arguments',), 'nests deeper than 200 levels'),
    'cycle_not_array': ('basic', ('cycle_not_array', 2), 'not a flat array'),
    'cycle_odd_length': ('basic', ('cycle_odd_length', 2), 'not a flat array'),
}
HEADER_BOMB = ('basic', ('plugins', 'bomb'))


@pytest.fixture(scope='module')
def logs(ruby, tmp_path_factory):
    """Build each mutated log once: name -> path."""
    base = tmp_path_factory.mktemp('content')
    made = {}

    def get(name):
        if name not in made:
            scenario, mutation = (WARNED.get(name) or CORRUPT[name])[:2]
            made[name] = mutate(ruby, scenario, base / f'{name}.log', *mutation)
        return made[name]
    return get


def assert_bag_opens(bag):
    """Open the bag with rosbags and with the mcap reader; return its messages."""
    got = read_mcap(bag)[0]
    assert len(read_rosbags(bag)) == len(got)
    return got


@pytest.mark.parametrize('name', sorted(WARNED))
def test_unexpected_content_is_a_warning_and_still_published(name, logs, tmp_path):
    log = logs(name)
    said = WARNED[name][2]
    code, out, err = run('echo', log)
    warnings, errors = split_stderr(err)
    assert code == 0 and not errors
    if said is not None:
        assert any(said in w for w in warnings), warnings
    for w in warnings:   # file, chunk offset, cycle, message index
        assert w.startswith(f'roby-log-bridge: warning: {log} at byte ')
        assert ': cycle ' in w and ', message ' in w or "header's plugins" in w
    published = echo_lines(out)
    unresolved = [p for p in (json.loads(m['msg']['data']) for m in published
                              if m['topic'] == '/roby/log') if 'warning' in p]
    # nothing dropped: a message that could not be applied is on /roby/log, unresolved
    for p in unresolved:
        assert any(w.endswith(p['warning']) for w in warnings) and isinstance(p['args'], list)
    if said is not None and not any(t in said for t in ('log time', 'range', 'plugins')):
        assert unresolved
    for m in published:   # the time rule: every stamp fits both clocks
        assert 0 <= m['stamp_ns'] < (MAX_SEC + 1) * 10**9
    # the same for the other commands, and the bag left in place is complete
    code, _, err = run('convert', log, '-o', tmp_path / 'bag', '--no-progress')
    assert code == 0 and split_stderr(err)[0] == warnings
    assert len(assert_bag_opens(tmp_path / 'bag')) == len(published)
    code, out, err = run('info', log, '--json')
    assert code == 0 and len(split_stderr(err)[0]) == json.loads(out)['warnings']
    code, out, err = run('rebuild-index', log, '-o', tmp_path / 'x.idx')
    assert code == 0 and not split_stderr(err)[1]
    assert len(read_index(tmp_path / 'x.idx').entries) == len(list(LogReader(log).chunks()))
    assert not (tmp_path / 'x.idx.tmp').exists()
    code, out, err = run('decode', log)
    assert code == 0 and not split_stderr(err)[1]


@pytest.mark.parametrize('name', sorted(n for n in WARNED if WARNED[n][2] is not None))
def test_strict_makes_the_first_warning_an_error(name, logs, tmp_path):
    log = logs(name)
    for args in (('echo', log), ('info', log), ('convert', log, '-o', tmp_path / 'bag')):
        plain = args[:2] + (('-o', tmp_path / 'w') if args[2:] else ())
        warnings = split_stderr(run(*plain)[2])[0]
        if not warnings:   # info applies the plan model only, not the mapping
            assert args[0] == 'info'
            continue
        first = warnings[0].removeprefix('roby-log-bridge: warning: ')
        code, _, err = run(*args, '--strict')
        assert code == 1 and len(err) == 1, (args, err)
        assert err[0].startswith(f'roby-log-bridge: error: {first}')
    # the bag holds the complete cycles before the one warned about
    cycle = int(first.split(': cycle ')[1].split(',')[0]) if ': cycle ' in first else 0
    if cycle:
        assert (tmp_path / 'bag').is_dir()
        assert_bag_opens(tmp_path / 'bag')


def test_the_time_rule_stamps_with_the_time_before(logs):
    log = logs('sec_10_400')
    published = echo_lines(run('echo', log)[1])
    messages = [m for c in LogReader(log).cycles() for m in c.messages]
    assert messages[5].raw_time == (BIG, 0)
    assert (messages[5].sec, messages[5].usec) == (messages[4].sec, messages[4].usec)
    assert [m['stamp_ns'] for m in published] == sorted(m['stamp_ns'] for m in published)
    # decode prints what the log holds
    decoded = [json.loads(line) for line in run('decode', log)[1].splitlines()]
    assert decoded[5]['time'] == [BIG, 0]
    decoded = [json.loads(line) for line in run('decode', logs('sec_10_5000'))[1].splitlines()]
    assert decoded[5]['time'] == [{'_int_hex': hex(HUGE)}, 0]


def test_a_time_offset_object_decodes(logs):
    code, out, err = run('decode', logs('time_offset_object'))
    assert code == 0 and not err
    [end] = [m for m in map(json.loads, out.splitlines()) if m['name'] == 'cycle_end'
             and len(m['args']) == 2]
    assert end['args'][1]['utc_offset'] == {'_object': 'Object', 'ivars': {}}


def test_rebuild_index_of_a_cycle_start_that_is_no_time(logs, tmp_path):
    idx = tmp_path / 'x.idx'
    code, out, err = run('rebuild-index', logs('cycle_start_module'), '-o', idx)
    [warning], _ = split_stderr(err)
    assert code == 0 and 'the cycle_end start is a Module, not [sec, usec]' in warning
    index = read_index(idx)
    assert all(isinstance(e['start'], list) for e in index.entries)
    code, _, err = run('rebuild-index', logs('cycle_start_module'), '-o', idx, '--strict')
    assert code == 1 and len(err) == 1 and not (tmp_path / 'x.idx.tmp').exists()


def test_unknown_names_go_to_the_log_topic(logs):
    published = echo_lines(run('echo', logs('unknown_name'))[1])
    names = [json.loads(m['msg']['data'])['name'] for m in published if m['topic'] == '/roby/log']
    assert 'no_such_message' in names


@pytest.mark.parametrize('name', sorted(CORRUPT))
def test_corrupt_cycles_end_cleanly_after_the_good_ones(name, logs, tmp_path):
    log = logs(name)
    said = CORRUPT[name][2]
    cycles = len(list(LogReader(log).chunks()))
    for args in (('info', log), ('decode', log), ('echo', log), ('rebuild-index', log),
                 ('convert', log, '-o', tmp_path / 'bag')):
        code, _, err = run(*args)
        assert code == 1 and len(err) == 1 and said in err[0], (args, err)
        assert f'{log} at byte ' in err[0] and 'cannot be decoded' in err[0]
    bad = int(err[0].split('cycle ')[1].split(' ')[0])
    assert f'the bag holds the {bad} complete cycles before it' in err[0]
    assert_bag_opens(tmp_path / 'bag')
    code, out, err = run('decode', log, '--skip-corrupt')
    assert code == 1 and len(err) == 1 and err[0].startswith('roby-log-bridge: skipped: ')
    assert {json.loads(line)['cycle'] for line in out.splitlines()} == \
        set(range(cycles)) - {bad}


def test_a_link_bomb_in_the_header_is_refused_before_any_output(ruby, tmp_path):
    log = mutate(ruby, *HEADER_BOMB[:1], tmp_path / 'x.log', *HEADER_BOMB[1])
    for args in (('info', log), ('decode', log), ('echo', log), ('rebuild-index', log),
                 ('convert', log, '-o', tmp_path / 'bag')):
        code, out, err = run(*args)
        assert code == 1 and not out and len(err) == 1, (args, err)
        assert err[0].startswith(f'roby-log-bridge: error: {log} at byte 15: ')
        assert 'expands to more than' in err[0]
    assert not (tmp_path / 'bag').exists()


@pytest.mark.parametrize('name', ['bomb_10_8', 'bomb_10_10'])
def test_link_bombs_are_refused_in_bounded_time_and_memory(name, logs, tmp_path):
    log = logs(name)
    assert log.stat().st_size < 411
    limit = 'import resource; resource.setrlimit(resource.RLIMIT_AS, (2**30, 2**30))'
    for args in (('decode', log), ('echo', log), ('convert', log, '-o', tmp_path / 'b')):
        done = subprocess.run(
            [sys.executable, '-c', f'{limit}; import sys; from roby_log_bridge.cli import main;'
             f' sys.exit(main(sys.argv[1:]))', *map(str, args)],
            capture_output=True, text=True, timeout=30, env=dict(os.environ))
        assert done.returncode == 1, done.stderr
        assert len(done.stderr.splitlines()) == 1 and 'expands to more than' in done.stderr


def test_a_shared_value_within_the_bound_is_published(ruby, tmp_path):
    log = mutate(ruby, 'basic', tmp_path / 'x.log', 'bomb', 'register_executable_plan', 5)
    code, out, err = run('echo', log)
    assert code == 0 and not err
    [plan] = [p for p in (json.loads(m['msg']['data']) for m in echo_lines(out)
                          if m['topic'] == '/roby/log') if p['name'] == 'register_executable_plan']
    value, leaves = plan['args'][1], 1
    while isinstance(value, list):   # 10 x 10 x ... : 10^5 ones, links expanded
        leaves *= len(value)
        value = value[0]
    assert (leaves, value) == (10**5, 1)


def test_the_real_entry_point_prints_one_warning_line(logs):
    out = cli_process('echo', logs('generator_int'))   # all a process prints on stderr
    assert out.returncode == 0 and 'Traceback' not in out.stderr
    [line] = out.stderr.splitlines()
    assert line.startswith('roby-log-bridge: warning: ') and 'generator_fired' in line


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_real_chunks_are_far_within_the_expansion_bound(name):
    reader = LogReader(corpus_log(name))
    decode = make_loads(REGISTRY)
    for _, _, payload in reader.chunks():
        # at most 0.5 values per byte (+ 1000): an eighth of the bound's 4 per byte
        walk(decode(payload), len(payload) // 2 + 1000, DEFAULT_MAX_DEPTH)
    assert len(list(reader.cycles())) == len(list(reader.chunks()))


def test_a_warning_quoting_the_log_stays_one_line():
    warning = MessageWarning("unexpected 'a\nb\x1b' while serving x(a\nb)", 'f.log', 30, 2, 5,
                             'x')
    assert str(warning) == ("f.log at byte 30: cycle 2, message 5: unexpected 'a\\nb\\x1b' "
                            'while serving x(a\\nb)')


def test_the_last_log_time_in_range_is_kept_as_logged(logs):
    code, out, err = run('echo', logs('sec_max_usec_max'))
    assert code == 0 and split_stderr(err) == ([], [])
    stamps = {m['stamp_ns'] for m in echo_lines(out)}
    assert (2**31 - 1) * 10**9 + (10**6 - 1) * 1000 in stamps


BINARY_NAME = 'A\\xFF\\xFE\\xC3'   # the text rule of names: what is no UTF-8 is \xNN


@pytest.mark.parametrize('decoder', ['c', 'python'])
def test_argument_names_that_are_binary_symbols_follow_the_text_rule(ruby, tmp_path, decoder):
    r"""A binary Symbol is read as UTF-8, its other bytes \xNN: never Latin-1 (``AÿþÃ``)."""
    log = mutate(ruby, 'basic', tmp_path / 'names.log', 'set_ivar', 'TaskDumper::DRoby',
                 '@arguments', 'binary_name')
    env = {**os.environ, 'ROBY_LOG_BRIDGE_DECODER': decoder}
    out = cli('echo', log, '--topic', '/roby/tasks', env=env)
    assert (out.returncode, out.stderr) == (0, '')
    first = json.loads(out.stdout.splitlines()[0])['msg']['status'][0]['values']
    names = [v['key'] for v in first if v['key'].startswith('argument.')]
    assert names == [f'argument.{BINARY_NAME}', 'argument.été']
    # the canonical form of the Symbol, and the timeline's hover text, say the same
    decoded = cli('decode', log, env=env).stdout
    assert json.dumps({'_sym': BINARY_NAME}) in decoded and 'Aÿþ' not in decoded
    out = cli('timeline', log, '-o', tmp_path / 't.svg', env=env)
    assert out.returncode == 0, out.stderr
    assert f'arguments: {BINARY_NAME}: 1, été: 2' in (tmp_path / 't.svg').read_text()
