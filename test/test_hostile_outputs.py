# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
An attacker's text in real logs, through every output: none of it runs, every output still works.

Ruby writes the payloads of test/oracle/hostile.rb (script elements, event
handlers, ``javascript:`` URLs, comment and CDATA openers, quotes, backslashes,
U+2028, invalid UTF-8, control characters, NUL, U+FFFE, long strings) into
every String and shown Symbol of real logs: model names, argument names and
values, exception messages and modes, event symbols, thread and timepoint
group names. Every page and picture is opened in one headless chromium: no
payload ran, the page works; the SVG parses as XML; babeltrace2 reads the CTF
trace with the names intact and its ``.names`` is one line per group; the
JSON Lines and the CSV read back.
"""

import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest

from browser import Browser, chromium_path
from content import mutate, run
from roby_log_bridge.escape import (
    c_string, json_line, markup_attribute, markup_text, one_line, script_json, tsdl_string,
)
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.robylog.timeline import read_timeline
from roby_log_bridge.robylog.timeline.style import MODE_STYLE
from roby_log_bridge.robylog.timepoints import Analysis, read_timepoints
from roby_log_bridge.robylog.timepoints.ctf import trace_events

SCENARIOS = ('failure', 'arguments', 'actions', 'timepoints')
SVG = '{http://www.w3.org/2000/svg}'
# what XML 1.0 forbids in a document: an output shows U+FFFD in its place
NOT_XML = re.compile('[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff\ufffe\uffff]')
# nothing ran: no payload's global, the page's own title
PWNED = 'typeof window.__pwned === "undefined" && !document.title.includes("pwned")'
ROWS_JS = ('[...document.querySelectorAll("#labels .row")].map(e => [+e.dataset.id, '
           'e.dataset.model, e.textContent, e.title])')


def xml_text(text):
    return NOT_XML.sub('\ufffd', text)


@pytest.fixture(scope='module')
def logs(ruby, tmp_path_factory):
    """Write the hostile copies of real logs: scenario -> path."""
    base = tmp_path_factory.mktemp('hostile')
    return {name: mutate(ruby, name, base / f'{name}.log', 'hostile') for name in SCENARIOS}


@pytest.fixture(scope='module')
def outputs(logs, tmp_path_factory):
    """Write every output of every hostile log, each command clean (exit 0, no stderr)."""
    base = tmp_path_factory.mktemp('outputs')
    out = {}
    for name, log in logs.items():
        for suffix in ('html', 'svg'):
            path = out[name, suffix] = base / f'{name}.{suffix}'
            assert run('timeline', log, '-o', path)[::2] == (0, []), (name, suffix)
    tp = logs['timepoints']
    out['flamegraph'] = base / 'flame.html'
    out['ctf'] = base / 'trace'
    assert run('timepoints', tp, '--flamegraph', out['flamegraph'], '--ctf', out['ctf'])[::2] \
        == (0, [])
    return out


@pytest.fixture(scope='module')
def browser():
    """Start one chromium for every page and picture of the module."""
    if chromium_path() is None:
        pytest.fail('chromium is required: it is the browser of the page tests '
                    '(apt-get install chromium)')
    with Browser(1400, 900) as b:
        yield b


def test_the_logs_are_hostile(logs):
    """The payloads reached the models, arguments, messages, modes and group names."""
    timeline = read_timeline(logs['failure'])
    assert all('<script>' in row.model for row in timeline.tasks)
    assert any('"' in e.mode and '<' in e.mode for e in timeline.errors)
    assert all('</script>' in e.message for e in timeline.errors)
    assert any('\u2028' in row.arguments and '</script>' in row.arguments
               for row in read_timeline(logs['arguments']).tasks)
    names = {e[4] for e in trace_events(analysis(logs['timepoints']))}
    assert any('\n0000000000000099 T forged' in n for n in names)
    assert any('\x00' in n and '\ufffe' in n for n in names)


def analysis(log):
    a = Analysis()
    for tp in read_timepoints(LogReader(log)):
        a.feed(tp)
    return a.finish()


@pytest.mark.parametrize('name', SCENARIOS)
def test_svg_is_xml_holding_the_text(name, logs, outputs):
    """The picture parses as XML; names, modes and titles are the log's text, as text."""
    timeline = read_timeline(logs[name])
    root = ET.parse(outputs[name, 'svg']).getroot()
    rows = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'task']
    assert [g.get('data-model') for g in rows] == [xml_text(r.model) for r in timeline.tasks]
    for g, row in zip(rows, timeline.tasks):
        assert g.find(f'{SVG}title').text.startswith(xml_text(f'{row.model} #{row.id}'))
        assert xml_text(row.arguments) in g.find(f'{SVG}title').text
    marks = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'error']
    assert sorted(g.get('data-mode') for g in marks) == sorted(
        xml_text(e.mode) for e in timeline.errors)
    assert not list(root.iter(f'{SVG}script')) and not list(root.iter('script'))


def test_pages_and_pictures_in_chromium(logs, outputs, browser):
    """No payload runs; each timeline page gets ready with the log's text as text."""
    for name in SCENARIOS:
        timeline = read_timeline(logs[name])
        browser.load(outputs[name, 'html'])
        assert browser.evaluate(PWNED), name
        assert browser.evaluate('document.body.dataset.ready') == 'true', name
        rows = browser.evaluate(ROWS_JS)
        models = {r.id: r.model for r in timeline.tasks}
        assert rows and all(model == models[i] and model in text and title.startswith(model)
                            for i, model, text, title in rows), name
        legend = browser.evaluate('[...document.querySelectorAll("#legend span")]'
                                  '.map(s => s.textContent)')
        assert {e.mode for e in timeline.errors} - set(MODE_STYLE) <= set(legend), name
        browser.load(outputs[name, 'svg'])
        assert browser.evaluate(PWNED), name
        assert browser.evaluate('document.documentElement.namespaceURI') == \
            'http://www.w3.org/2000/svg', name   # not chromium's XML error page
        assert browser.evaluate('document.querySelectorAll("g.task").length') == \
            len(timeline.tasks)
        assert browser.evaluate('document.querySelectorAll("parsererror").length') == 0
    assert browser.errors() == []


def test_flame_graph_in_chromium(logs, outputs, browser):
    """No payload runs; the embedded JSON parses whole, a click on a frame zooms on it."""
    browser.load(outputs['flamegraph'])
    assert browser.evaluate(PWNED)
    folded = analysis(logs['timepoints']).flamegraph()
    data = browser.evaluate('JSON.parse(document.getElementById("folded-stacks").textContent)')
    assert data == [[list(p), v] for p, v in folded]
    frames = browser.evaluate('[...document.querySelectorAll("g.frame")].map(g => '
                              'JSON.parse(g.dataset.path))')
    assert {tuple(p) for p in frames} >= {tuple(p) for p, v in folded if v > 0}
    # the deepest frame of the first thread: zoomed to the whole width, others hidden
    zoom = browser.evaluate('''(() => {
        const frames = [...document.querySelectorAll("g.frame")];
        const g = frames.reduce((a, b) => (+b.dataset.depth > +a.dataset.depth ? b : a));
        g.dispatchEvent(new MouseEvent("click", {bubbles: true}));
        return [g.dataset.name, +g.querySelector("rect").getAttribute("width"),
                frames.filter(f => f.style.display === "none").length, frames.length];
    })()''')
    name, width, hidden, count = zoom
    assert any(name == xml_text(p[-1]) for p, _ in folded)
    assert width == 1200 and 0 < hidden < count
    assert browser.errors() == []


def babeltrace_text(text):
    r"""Undo babeltrace2's escapes of a string field (C's, and \e)."""
    simple = {'n': '\n', 't': '\t', 'r': '\r', 'b': '\b', 'v': '\v', 'f': '\f', 'e': '\x1b',
              'a': '\a', '\\': '\\', '"': '"', "'": "'"}
    return re.sub(r'\\(x[0-9a-fA-F]{2}|.)', lambda m: chr(int(m.group(1)[1:], 16))
                  if m.group(1)[0] == 'x' and len(m.group(1)) == 3 else simple[m.group(1)],
                  text)


def test_ctf_names_intact_and_one_line_per_group(logs, outputs):
    babeltrace = shutil.which('babeltrace2')
    if babeltrace is None:
        pytest.fail('babeltrace2 is required (apt-get install babeltrace2; scripts/setup.sh)')
    read = subprocess.run([babeltrace, str(outputs['ctf'])], capture_output=True, text=True,
                          timeout=60)
    assert read.returncode == 0, read.stderr
    got = [babeltrace_text(re.search(r'\bname = "(.*)" \}$', line).group(1))
           for line in read.stdout.split('\n')[:-1]]
    events = trace_events(analysis(logs['timepoints']))
    assert got == [e[4].replace('\0', ' ') for e in events]   # a C string holds no NUL
    groups = {e[4] for e in events if e[1] != 0}
    lines = (outputs['ctf'].parent / 'trace.names').read_text(encoding='utf-8').split('\n')
    assert lines.pop() == '' and len(lines) == len(groups)
    assert all(re.fullmatch(r'[0-9a-f]{16} T \S.*', line) and line.isprintable()
               for line in lines)
    assert not any('forged' in line.split(' T ', 1)[0] for line in lines)


@pytest.mark.parametrize('command', ['echo', 'decode'])
def test_json_lines_are_one_object_a_line(command, logs):
    """Whatever a log holds, each message is one line (under any reader's line breaks)."""
    for name, log in logs.items():
        code, out, err = run(command, log)
        assert (code, err) == (0, []), name
        lines = out.splitlines()
        assert len(lines) == out.count('\n')
        assert all(isinstance(json.loads(line), dict) for line in lines)
    assert '<script>' in out and '\\u2028' in out


def test_stats_csv_and_json(logs, tmp_path):
    for name, log in logs.items():
        csv = tmp_path / f'{name}.csv'
        code, out, err = run('stats', log, '--save', csv)
        assert (code, err) == (0, []), name
        rows = csv.read_text().split('\n')
        assert rows.pop() == ''
        assert all(re.fullmatch(r'\d\d:\d\d:\d\d\.\d{3} [-0-9.,]+', r) for r in rows)
        code, out, err = run('stats', log, '--json')
        assert (code, err) == (0, []) and json.loads(out)['cycles'] == len(rows)


def test_ctf_metadata_names_any_log(logs, tmp_path):
    """A log's file name is one TSDL string literal (no raw line break, as CTF 1.8 says)."""
    log = tmp_path / 'my "run"\\\n\u00e9.log'
    shutil.copyfile(logs['timepoints'], log)
    assert run('timepoints', log, '--ctf', tmp_path / 'trace')[::2] == (0, [])
    metadata = (tmp_path / 'trace' / 'metadata').read_text(encoding='utf-8')
    assert re.search(r'\n\troby_log = "my \\"run\\"\\\\\\\\n\u00e9\.log";\n', metadata)
    read = subprocess.run([shutil.which('babeltrace2'), str(tmp_path / 'trace')],
                          capture_output=True, timeout=60)
    assert read.returncode == 0, read.stderr


@pytest.mark.parametrize('escape', [markup_text, markup_attribute, one_line, tsdl_string])
def test_a_missing_name_is_empty_text(escape):
    """A log may lack a name (a task model without one): None is the empty text."""
    assert escape(None) == ''
    assert (script_json(None), json_line(None), c_string(None)) == ('null', 'null', b'\0')
