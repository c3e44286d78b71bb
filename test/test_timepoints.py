# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``timepoints`` on the corpus' timepoints log, which Roby's analysis cannot read."""

import collections
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from conftest import corpus_log, DATA, OTHER_SCENARIOS, SCENARIOS
from content import mutate
from mapped import cli, echo
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.robylog.rubyfmt import format_fixed
from roby_log_bridge.robylog.timepoints import Analysis, read_timepoints
from roby_log_bridge.robylog.timepoints.analysis import Group

LOG = corpus_log('timepoints')
NAMES = {'timepoint': 'point', 'timepoint_group_start': 'start',
         'timepoint_group_end': 'end'}


def log_messages():
    """Return the timepoint messages, from the reader: (kind, µs, thread, name)."""
    out = []
    for cycle in LogReader(LOG).cycles():
        for m in cycle.messages:
            if m.name in NAMES:
                out.append((NAMES[m.name], m.sec * 10 ** 6 + m.usec, m.args[0].id, m.args[2]))
    return out


def analysis(timepoints=None):
    a = Analysis()
    for tp in read_timepoints(LogReader(LOG)) if timepoints is None else timepoints:
        a.feed(tp)
    return a.finish()


def all_groups(a):
    return [(tid.id, g) for tid, root in a.roots.items() for g in root.groups()]


def timepoints(*args):
    return cli('timepoints', *args, env={**os.environ, 'TZ': 'UTC'})


def test_raw_is_roby_byte_for_byte():
    out = timepoints(LOG, '--raw')
    assert (out.returncode, out.stderr) == (0, '')
    assert out.stdout == (DATA / 'timepoints' / 'roby-log-timepoints-raw.txt').read_text()


def test_raw_writes_the_bytes_of_names_that_are_no_utf8(ruby, tmp_path):
    """As Roby's ``puts``: a binary timepoint name is its bytes, not U+FFFD."""
    first = next(i for i, m in enumerate(m for c in LogReader(LOG).cycles() for m in c.messages)
                 if m.name == 'timepoint')
    log = mutate(ruby, 'timepoints', tmp_path / 'bytes.log', 'set_arg', first, 2, 'bytes')
    out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'timepoints', str(log),
                          '--raw'], capture_output=True, env={**os.environ, 'TZ': 'UTC'})
    assert (out.returncode, out.stderr) == (0, b'')
    good = (DATA / 'timepoints' / 'roby-log-timepoints-raw.txt').read_bytes().splitlines()
    lines = out.stdout.splitlines()
    changed = [i for i, (a, b) in enumerate(zip(lines, good)) if a != b]
    assert len(lines) == len(good) and len(changed) == 1
    assert lines[changed[0]] == good[changed[0]].rsplit(b'/', 1)[0] + b'/A\xff\xfe\xc3'


def test_raw_to_a_full_or_closed_standard_output_is_one_line():
    """Bytes go through the same checked standard output as text."""
    with open('/dev/full', 'wb') as full:
        for how, said in [({'stdout': full}, 'No space left on device'),
                          ({'preexec_fn': lambda: os.close(1)}, 'it is closed')]:
            out = subprocess.run([sys.executable, '-m', 'roby_log_bridge', 'timepoints',
                                  str(LOG), '--raw'], stderr=subprocess.PIPE, text=True,
                                 timeout=60, **how)
            assert (out.returncode, out.stderr) == (
                1, f'roby-log-bridge: error: <stdout>: cannot write: {said}\n')


def test_roby_cannot_analyse_this_log_and_we_can():
    roby = (DATA / 'timepoints' / 'roby-log-timepoints-error.txt').read_text()
    assert roby.count('called #group_end on the root group (ArgumentError)') == 2
    first = log_messages()[0]
    assert first[0] == 'end'      # the log's first timepoint closes a group
    out = timepoints(LOG)
    assert (out.returncode, out.stderr) == (0, '')
    assert f'{first[3]}:end' in out.stdout


def test_groups_match_the_messages():
    """Every group whose start and end are logged, paired here with a per-thread stack."""
    stacks, pairs, unmatched = collections.defaultdict(list), [], []
    for kind, t, thread, name in log_messages():
        if kind == 'start':
            stacks[thread].append((name, t))
        elif kind == 'end':
            if stacks[thread] and stacks[thread][-1][0] == name:
                _, start = stacks[thread].pop()
                pairs.append((thread, name, start, t))
            else:
                assert not stacks[thread]   # this log only has ends at the top
                unmatched.append((thread, name, t))
    still_open = [(thread, name, t) for thread, s in stacks.items() for name, t in s]
    assert len(unmatched) == 3 and len(still_open) == 1   # the last cycle never ends
    a = analysis()
    logged = [(tid, g.name, g.start_time, g.end_time) for tid, g in all_groups(a)
              if not g.opened_before_log and not g.closed_by_log_end]
    assert sorted(logged) == sorted(pairs)
    last = {}
    for kind, t, thread, name in log_messages():
        last[thread] = t
    assert [(tid, g.name, g.start_time, g.end_time) for tid, g in all_groups(a)
            if g.closed_by_log_end] == [(tid, n, t, last[tid]) for tid, n, t in still_open]
    before = [(tid, g) for tid, g in all_groups(a) if g.opened_before_log]
    assert sorted((tid, g.name, g.end_time) for tid, g in before) == sorted(unmatched)
    # each one starts at its thread's first timepoint and encloses what came before
    firsts = {}
    for kind, t, thread, name in log_messages():
        firsts.setdefault(thread, t)
    assert {g.start_time for tid, g in before} == {firsts[tid] for tid, g in before}
    assert [g.name for _, g in before] == ['cycle', 'process_events', 'roby run bootup']


def _point_durations():
    """Each timepoint's time since the previous thing in its group, from the messages."""
    last = collections.defaultdict(lambda: [None])   # per thread, a stack of group times
    out = []
    for kind, t, thread, name in log_messages():
        stack = last[thread]
        if kind == 'point':
            out.append((thread, name, (t - (t if stack[-1] is None else stack[-1])) / 1e6))
            stack[-1] = t
        elif kind == 'start':
            stack.append(t)
        else:
            if len(stack) > 1:
                stack.pop()
            stack[-1] = t
    return out


def test_point_durations_and_format():
    a = analysis()
    points = []

    def walk(group, tid):
        for item in group.items:
            if isinstance(item, Group):
                walk(item, tid)
            else:
                points.append((tid, item.name, item.duration))
    for tid, root in a.roots.items():
        walk(root, tid.id)
    expected = _point_durations()
    assert [p[:2] for p in points] == [p[:2] for p in expected]
    assert [p[2] for p in points] == pytest.approx([p[2] for p in expected], abs=1e-9)

    lines = timepoints(LOG).stdout.splitlines()
    messages = log_messages()
    base = min(t for _, t, _, _ in messages)

    def f(delta_usec):
        return format_fixed(delta_usec / 1e6, 3)
    starts, ends, point_lines = collections.Counter(), collections.Counter(), collections.Counter()
    for line in lines:
        first, _, rest = line.split(None, 2)
        if rest.endswith(':start'):
            starts[first, rest[:-len(':start')]] += 1
        elif rest.endswith(':end'):
            duration, name = rest.split(None, 1)
            ends[first, duration, name[:-len(':end')]] += 1
        else:
            point_lines[first, rest] += 1
    groups = [g for _, g in all_groups(a)] + list(a.roots.values())
    assert starts == collections.Counter((f(g.start_time - base), g.name) for g in groups)
    assert ends == collections.Counter(
        (f(g.end_time - base), f(g.end_time - g.start_time), g.name) for g in groups)
    assert point_lines == collections.Counter(
        (f(t - base), name) for kind, t, _, name in messages if kind == 'point')
    assert lines[0] == f'0.000 0.000       {next(iter(a.roots.values())).name}:start'


def test_groups_open_at_the_end_are_closed_at_the_threads_last_time():
    """A log cut inside groups (as older Roby logs end): they end at the last timepoint."""
    tps = list(read_timepoints(LogReader(LOG)))
    cut = next(i for i in range(len(tps) // 2, len(tps))
               if tps[i].kind == 'start' and tps[i + 1].kind == 'start')
    a = analysis(tps[:cut + 3])
    last = {}
    for tp in tps[:cut + 3]:
        last[tp.thread_id.id] = tp.time
    open_groups = [(tid, g) for tid, g in all_groups(a) if g.closed_by_log_end]
    assert len(open_groups) >= 2
    for tid, g in open_groups:
        assert g.end_time == last[tid]
    assert a.format()   # still formats


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.frames, self.json, self.urls, self._in_json = [], None, [], False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.urls += [v for k, v in attrs.items() if k in ('src', 'href')]
        if tag == 'g' and attrs.get('class') == 'frame':
            self.frames.append(attrs)
        self._in_json = tag == 'script' and attrs.get('type') == 'application/json'

    def handle_data(self, data):
        if self._in_json:
            self.json = json.loads(data)
            self._in_json = False


def test_flamegraph_replaces_an_earlier_one_only(tmp_path):
    """An HTML page of the user's is never replaced: it begins as any page does."""
    page = tmp_path / 'notes.html'
    mine = '<!DOCTYPE html>\n<html><body>my notes</body></html>\n'
    page.write_text(mine)
    out = timepoints(LOG, '--flamegraph', page)
    assert out.returncode == 1 and out.stderr.splitlines() == [
        f'roby-log-bridge: error: {page}: not an earlier flame graph page (it does not '
        'begin as ours): refusing to replace it']
    assert page.read_text() == mine
    page.unlink()
    for _ in range(2):   # written, then an earlier one replaced
        out = timepoints(LOG, '--flamegraph', page)
        assert (out.returncode, out.stderr) == (0, '')
    assert sorted(os.listdir(tmp_path)) == ['notes.html']


def test_flamegraph_page_is_the_analysis(tmp_path):
    page = tmp_path / 'fg.html'
    out = timepoints(LOG, '--flamegraph', page)
    assert (out.returncode, out.stderr) == (0, '')
    parser = _Page()
    parser.feed(page.read_text())
    assert parser.urls == [] and '://' not in re.sub(r'<title>.*?</title>', '',
                                                     page.read_text())
    folded = analysis().flamegraph()
    assert parser.json == [[list(p), v] for p, v in folded]
    # each frame's width is the time of every stack under its path
    micro = collections.Counter()
    for path, value in folded:
        for n in range(1, len(path) + 1):
            micro[path[:n]] += round(value * 1e6)
    frames = {tuple(json.loads(f['data-path'])): int(f['data-w']) for f in parser.frames}
    assert frames == {p: v for p, v in micro.items() if v > 0}
    # a thread's frame spans its first to its last timepoint
    span = collections.defaultdict(list)
    for kind, t, thread, name in log_messages():
        span[f'#<DRobyID:{thread}>'].append(t)
    for thread, times in span.items():
        assert frames[(thread,)] == max(times) - min(times)


@pytest.mark.parametrize('make', ['a directory named metadata', 'a file named metadata'])
def test_ctf_replaces_an_earlier_trace_only(tmp_path, make):
    """A directory of the user's whose entries only have a trace's names is kept."""
    trace = tmp_path / 'trace'
    trace.mkdir()
    if make == 'a directory named metadata':
        (trace / 'metadata').mkdir()
        mine = trace / 'metadata' / 'notes.txt'
    else:
        mine = trace / 'metadata'
    mine.write_text('mine')
    out = timepoints(LOG, '--ctf', trace)
    assert out.returncode == 1 and len(out.stderr.splitlines()) == 1, out.stderr
    assert 'not an earlier CTF trace' in out.stderr and mine.read_text() == 'mine'
    shutil.rmtree(trace)
    for _ in range(2):   # written, then an earlier one replaced
        out = timepoints(LOG, '--ctf', trace)
        assert (out.returncode, out.stderr) == (0, '')
    assert sorted(os.listdir(trace)) == ['channel0_0', 'metadata']


def test_ctf_trace_read_by_babeltrace2(tmp_path):
    babeltrace = shutil.which('babeltrace2')
    if babeltrace is None:
        pytest.fail('babeltrace2 is required (apt-get install babeltrace2; scripts/setup.sh)')
    trace = tmp_path / 'trace'
    out = timepoints(LOG, '--ctf', trace)
    assert out.returncode == 0, out.stderr
    assert sorted(os.listdir(trace)) == ['channel0_0', 'metadata']
    read = subprocess.run([babeltrace, '--clock-seconds', str(trace)],
                          capture_output=True, text=True, timeout=60)
    assert read.returncode == 0, read.stderr
    events = []
    for line in read.stdout.splitlines():
        m = re.match(r'\[(\d+)\.(\d{9})\] \S+ \S+ (\S+): .*vtid = (\d+), '
                     r'procname = "([^"]*)" \}, \{ (?:addr = (\d+), )?name = "(.*)" \}$', line)
        assert m, line
        sec, nsec, name, vtid, proc, addr, what = m.groups()
        events.append((int(sec) * 10 ** 6 + int(nsec) // 1000, name, int(vtid), what, addr))
    messages = log_messages()
    points = [(t, thread, name) for kind, t, thread, name in messages if kind == 'point']
    assert sorted(points) == sorted((t, v, w) for t, n, v, w, _ in events
                                    if n == 'roby:timepoint')
    entries = [e for e in events if e[1].endswith('func_entry')]
    exits = [e for e in events if e[1].endswith('func_exit')]
    starts = sum(1 for m in messages if m[0] == 'start')
    assert len(entries) == len(exits) == starts + 3   # 3 groups opened before the log
    assert [e[0] for e in events] == sorted(e[0] for e in events)
    # entries and exits nest per thread, an address per name
    stacks = collections.defaultdict(list)
    for t, n, vtid, what, addr in events:
        if n.endswith('func_entry'):
            stacks[vtid].append((what, addr))
        elif n.endswith('func_exit'):
            assert stacks[vtid].pop() == (what, addr)
    names = (tmp_path / 'trace.names').read_text().splitlines()
    assert len(names) == len({e[3] for e in entries})


@pytest.mark.parametrize('name', SCENARIOS)
def test_every_corpus_log(name):
    """Only the timepoints log has timepoints; the others give Roby's empty line."""
    out = timepoints(corpus_log(name))
    assert out.returncode == 0, out.stderr
    raw = timepoints(corpus_log(name), '--raw')
    count = sum(1 for cycle in LogReader(corpus_log(name)).cycles()
                for m in cycle.messages if m.name in NAMES)
    assert (raw.returncode, len(raw.stdout.splitlines())) == (0, count)
    assert (count > 0) == (name == 'timepoints')
    if not count:   # Roby prints an empty line: we say why there is nothing, on stderr
        for mode in (out, raw):
            assert mode.stdout == ''
            assert mode.stderr == (f'roby-log-bridge: warning: {corpus_log(name)}: no '
                                   'timepoints in this log (Roby logs them when run with '
                                   '--log-timepoints)\n')
    else:
        assert out.stderr == raw.stderr == ''


def test_other_corpora_have_no_timepoints():
    for name in OTHER_SCENARIOS:
        tps = list(read_timepoints(LogReader(corpus_log(name))))
        assert (tps, analysis(tps).format(), analysis(tps).flamegraph()) == ([], '', [])


def test_damaged_log_and_usage(tmp_path):
    cut = tmp_path / 'cut.log'
    cut.write_bytes(LOG.read_bytes()[:-10])
    out = timepoints(cut, '--raw')
    assert out.returncode == 1 and len(out.stderr.splitlines()) == 1
    assert str(cut) in out.stderr and 'at byte' in out.stderr
    good = (DATA / 'timepoints' / 'roby-log-timepoints-raw.txt').read_text().splitlines()
    assert out.stdout.splitlines() == good[:len(out.stdout.splitlines())]
    assert len(out.stdout.splitlines()) > len(good) // 2
    assert timepoints().returncode == 2


def test_the_bridge_publishes_every_timepoint_on_roby_log():
    """Issue 17 §6: ROS users get the same timepoints, on /roby/log (no new topic)."""
    published = []
    for record in echo(LOG, '--topic', '/roby/log'):
        data = json.loads(record['msg']['data'])
        if data['name'] in NAMES:
            published.append((NAMES[data['name']], record['stamp_ns'] // 1000,
                              data['args'][0]['_thread'], data['args'][2]))
    assert published == log_messages()


def test_a_name_of_more_digits_than_python_writes(ruby, tmp_path):
    """
    A timepoint named by an Integer of 5001 digits: in hex, as canonical JSON writes it.

    Python writes no decimal text of it (ValueError: a traceback in every mode).
    """
    log = mutate(ruby, 'timepoints', tmp_path / 'huge.log', 'set_arg', '181', '2', 'huge')
    for args in [(), ('--raw',), ('--flamegraph', tmp_path / 'fg.html'),
                 ('--ctf', tmp_path / 'trace')]:
        out = timepoints(log, *args)
        assert (out.returncode, out.stderr) == (0, ''), (args, out.stderr)
    assert hex(10 ** 5000) in timepoints(log).stdout
    assert hex(10 ** 5000) in (tmp_path / 'trace.names').read_text()
