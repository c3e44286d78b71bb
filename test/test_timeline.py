# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""``roby-log-bridge timeline``: the plan over time, checked in a real browser."""

import json
import shutil
import xml.etree.ElementTree as ET

import pytest

from browser import Browser, chromium_path
from conftest import corpus_log, DATA, OTHER_SCENARIOS, SCENARIOS
from content import mutate
from mapped import cli, cli_process
from resolved import readers_own_default
from test_marshal_oracle import ruby_canonical
from roby_log_bridge.robylog.timeline import read_timeline, select
from roby_log_bridge.robylog.timeline.style import nice_step, STATE_STYLE
from roby_log_bridge.robylog.timeline.svg import render_svg

SVG = '{http://www.w3.org/2000/svg}'
ROWS_JS = ('[...document.querySelectorAll("#labels .row")].map(e => [+e.dataset.id, '
           'e.dataset.model, e.dataset.state, e.dataset.mission === "true", '
           'e.dataset.permanent === "true", e.title])')


def expected(name):
    return json.loads((DATA / name / 'expected.json').read_text())


def final_tasks(name):
    """Return {id: (model, state, mission_ever, permanent_ever)} of expected.json."""
    return {t['id']: (t['model'], t['state'], t['mission_ever'], t['permanent_ever'])
            for t in expected(name)['final_tasks']}


def error_count(exp):
    return len(exp['exceptions']) + len(exp['emit_failed']) + len(exp['failed_to_start'])


@pytest.fixture(scope='module')
def chromium():
    """Require Debian's chromium, which scripts/setup.sh installs."""
    if chromium_path() is None:
        pytest.fail('chromium is required: it is the browser of the timeline tests '
                    '(apt-get install chromium)')


@pytest.mark.parametrize('name', SCENARIOS + OTHER_SCENARIOS)
def test_every_corpus_log_renders(name, tmp_path):
    """One row per task with Roby's final state, as HTML and as SVG (a valid XML file)."""
    exp = expected(name)
    want = {i: (state, m, p) for i, (_, state, m, p) in final_tasks(name).items()}
    for suffix in ('html', 'svg'):
        out = tmp_path / f'plan.{suffix}'
        run = cli('timeline', corpus_log(name), '-o', out)
        assert run.returncode == 0, run.stderr
        assert run.stdout.startswith(f'{out}: {len(want)} tasks, ')
        assert f'{error_count(exp)} exceptions' in run.stdout
    assert '<script src' not in (tmp_path / 'plan.html').read_text()   # all inline
    groups = list(ET.parse(tmp_path / 'plan.svg').getroot().iter(f'{SVG}g'))
    got = {int(g.get('data-id')): (g.get('data-state'), g.get('data-mission') == 'true',
                                   g.get('data-permanent') == 'true')
           for g in groups if g.get('class') == 'task'}
    assert got == want
    assert len([g for g in groups if g.get('class') == 'error']) == error_count(exp)


@pytest.mark.parametrize('name', SCENARIOS)
def test_rows_models_events_and_exceptions(name):
    """Each row has its model, its emitted events in order, exceptions on their task."""
    exp = expected(name)
    timeline = read_timeline(corpus_log(name))
    assert {r.id: r.model for r in timeline.tasks} == {
        i: model for i, (model, *_) in final_tasks(name).items()}
    sec, usec = exp['messages'][0][0]['time']   # the origin: the first message
    fired = {}
    for f in exp['generator_fired']:
        if '_task_event' in f:
            t = (f['time'][0] - sec) + (f['time'][1] - usec) / 1e6
            fired.setdefault(f['task'], []).append((pytest.approx(t, abs=1e-6), f['symbol']))
    assert {r.id: r.events for r in timeline.tasks if r.events} == fired
    for row in timeline.tasks:   # the bar runs from the start event to the stop event
        times = dict((s, t) for t, s in reversed(row.events))
        assert row.start == times.get('start')
        if row.state in ('success', 'failed', 'finished'):
            assert row.stop == times['stop']
    assert sorted((e.mode, e.exception_class) for e in timeline.errors) == sorted(
        [(e['mode'], e['exception_class']) for e in exp['exceptions']]
        + [('emit_failed', e['error']['_exception']) for e in exp['emit_failed']]
        + [('failed_to_start', e['reason']['_exception']) for e in exp['failed_to_start']])
    points = [e['exception'].get('failure_point') for e in exp['exceptions']]
    placed = [e.task for e in timeline.errors if e.mode in ('fatal', 'nonfatal', 'handled')]
    for point, task in zip(points, placed):
        if point is not None:
            point = point.get('_emitted', point)   # an emitted event: its generator
            assert task == point.get('_task', point.get('task'))


def _text(value):
    """Return the text of a name in canonical JSON: a String (any encoding) or a Symbol."""
    return value if isinstance(value, str) else value.get('_str', value.get('_sym'))


def _model_id(ref):
    """Return the droby id of a dumped model or reference in canonical JSON (None: none)."""
    if ref is None:
        return None
    ivars = ref['ivars']
    if '@droby_id' in ivars:   # a RemoteDRobyID
        return ivars['@droby_id']['ivars']['@id']
    if '@id' in ivars:   # a DRobyID
        return ivars['@id']
    return next(rid['ivars']['@id'] for peer, rid in ivars['@remote_siblings']['_hash']
                if peer is None)


def ruby_task_models(ruby, log):
    """
    Return {model name: (event names, argument names)} of a log's task model dumps.

    Read by Ruby's Marshal (oracle/canonical.rb). Each dump names the
    arguments its model declares itself and every event: the arguments of
    its supermodels follow its own, as Roby's rebuilt model inherits them.
    """
    dumps = {}

    def walk(value):
        if isinstance(value, dict):
            if value.get('_object') == 'Roby::DRoby::V5::Models::TaskDumper::DRoby':
                dumps[_model_id(value)] = value['ivars']
            for item in value.values():
                walk(item)
        elif isinstance(value, list):
            for item in value:
                walk(item)

    for chunk in ruby_canonical(ruby, log, 11):
        walk(chunk)

    def arguments(ident):
        ivars = dumps.get(ident)
        if ivars is None:
            return []
        own = [_text(a[0]) for a in ivars['@arguments']]
        return own + [a for a in arguments(_model_id(ivars['@supermodel'])) if a not in own]

    models = {}
    for ident, ivars in dumps.items():
        found = ([_text(e[0]) for e in ivars['@events']], arguments(ident))
        assert models.setdefault(_text(ivars['@name']), found) == found
    return models


@pytest.mark.parametrize('name', SCENARIOS)
def test_rows_show_the_models_events_and_the_arguments_not_set(name, ruby):
    """
    A row's hover text: every event of its model, and the arguments it declares unset.

    Against the model dumps as Ruby reads them, and the arguments of Roby's
    rebuilt tasks (expected.json), less those the reader's own definition of
    a model adds.
    """
    models = ruby_task_models(ruby, corpus_log(name))
    final = {t['id']: t for t in expected(name)['final_tasks']}
    log = corpus_log(name).read_bytes()
    timeline = read_timeline(corpus_log(name))
    for row in timeline.tasks:
        events, declared = models[row.model]
        assert row.model_events == ', '.join(events)
        given = {k['_sym'] for k, v in final[row.id]['arguments']['_hash']
                 if not readers_own_default(k['_sym'], v, log)}
        unset = [f'{a}: (not set)' for a in declared if a not in given]
        assert row.arguments.count('(not set)') == len(unset), row
        assert row.arguments.endswith(', '.join(unset)), row
    svg = ET.fromstring(render_svg(timeline))
    titles = [g.find(f'{SVG}title').text for g in svg.iter(f'{SVG}g')
              if g.get('class') == 'task']
    assert [t.split('\n')[2] for t in titles] == \
        [f'events: {row.model_events}' for row in timeline.tasks]


@pytest.mark.parametrize('name', ['failure', 'actions'])
def test_page_in_chromium(name, tmp_path, chromium):
    """The page loads without a console error; its rows are the tasks with Roby's states."""
    page = tmp_path / 'plan.html'
    assert cli('timeline', corpus_log(name), '-o', page).returncode == 0
    want = final_tasks(name)
    with Browser(1400, 900) as browser:
        browser.load(page)
        assert browser.evaluate('document.body.dataset.ready') == 'true'
        rows = browser.evaluate(ROWS_JS)
        assert {r[0]: tuple(r[1:5]) for r in rows} == want
        assert len(rows) == len(want)
        args = {t['id']: [k['_sym'] for k, _ in t['arguments']['_hash']]
                for t in expected(name)['final_tasks']}
        events = {r.id: r.model_events for r in read_timeline(corpus_log(name)).tasks}
        for ident, model, *_, title in rows:   # model, arguments and events on hover
            assert title.startswith(f'{model} #{ident}')
            assert all(f'{a}: ' in title for a in args[ident]), title
            assert f'\nevents: {events[ident]}\n' in title and events[ident]
        # hovering the plot over the second row shows that task
        box = browser.evaluate('JSON.stringify(document.getElementById("plot")'
                               '.getBoundingClientRect())')
        box = json.loads(box)
        browser.call('Input.dispatchMouseEvent', {'type': 'mouseMoved', 'x': box['left'] + 2,
                                                  'y': box['top'] + 18 + 9}, session=True)
        tip = browser.evaluate('document.getElementById("tip").textContent')
        assert tip.startswith(f'{rows[1][1]} #{rows[1][0]}'), tip
        # each exception is marked on its task's row at its time (hover shows it)
        timeline = read_timeline(corpus_log(name))
        margin = (timeline.end - timeline.start) * 0.02
        t0, t1 = timeline.start - margin, timeline.end + margin
        row_of = {r[0]: i for i, r in enumerate(rows)}
        for e in timeline.errors:
            x = box['left'] + (e.time - t0) / (t1 - t0) * box['width']
            y = box['top'] + row_of[e.task] * 18 + 9
            browser.call('Input.dispatchMouseEvent', {'type': 'mouseMoved', 'x': x, 'y': y},
                         session=True)
            tip = browser.evaluate('document.getElementById("tip").textContent')
            assert tip.startswith(f'{e.mode}: {e.exception_class}\n'), (e, tip)
            assert f'at +{e.time:.6f} s' in tip
        # the filter by model keeps that model's rows only
        model = rows[0][1]
        browser.evaluate(f'(() => {{ const f = document.getElementById("filter"); '
                         f'f.value = {json.dumps(model)}; '
                         f'f.dispatchEvent(new Event("input")); }})()')
        browser.evaluate('new Promise(r => requestAnimationFrame(r))')
        shown = browser.evaluate(ROWS_JS)
        assert {r[0] for r in shown} == {i for i, t in want.items() if model in t[0]}
        assert browser.errors() == []


def test_rows_are_virtualised(tmp_path, chromium):
    """A window smaller than the plan holds the rows in view only; scrolling brings the rest."""
    page = tmp_path / 'plan.html'
    assert cli('timeline', corpus_log('actions'), '-o', page).returncode == 0
    order = [r.id for r in read_timeline(corpus_log('actions')).tasks]
    with Browser(1000, 260) as browser:
        browser.load(page)
        first = [r[0] for r in browser.evaluate(ROWS_JS)]
        assert 0 < len(first) < len(order) and first == order[:len(first)]
        browser.evaluate('document.getElementById("vscroll").scrollTop = 1e6')
        browser.evaluate('new Promise(r => requestAnimationFrame(() => '
                         'requestAnimationFrame(r)))')
        last = [r[0] for r in browser.evaluate(ROWS_JS)]
        assert last == order[-len(last):] and last != first
        assert browser.errors() == []


def test_start_end_window(tmp_path):
    """--start/--end: the tasks alive in the window, the events and exceptions within it."""
    log = corpus_log('failure')
    full = read_timeline(log)
    out = tmp_path / 'part.svg'
    run = cli('timeline', log, '-o', out, '--start', '0.2', '--end', '0.4')
    assert run.returncode == 0, run.stderr
    alive = {r.id for r in full.tasks if r.added <= 0.4
             and (r.finalized if r.finalized is not None else full.end) >= 0.2}
    assert 0 < len(alive) < len(full.tasks)
    root = ET.parse(out).getroot()
    rows = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'task']
    assert {int(g.get('data-id')) for g in rows} == alive
    part = select(full, 0.2, 0.4)
    assert (part.start, part.end) == (0.2, 0.4)
    assert all(0.2 <= t <= 0.4 for r in part.tasks for t, _ in r.events)
    assert [e.time for e in part.errors] == [e.time for e in full.errors if 0.2 <= e.time <= 0.4]
    assert len(part.errors) < len(full.errors)
    marks = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'error']
    assert len(marks) == len(part.errors)
    html = tmp_path / 'part.html'
    assert cli('timeline', log, '-o', html, '--start', '0.45').returncode == 0
    text = html.read_text()
    data = json.loads(text[text.index('>', text.index('id="timeline-data"')) + 1:
                           text.index('</script>', text.index('id="timeline-data"'))])
    assert data['start'] == 0.45 and data['end'] == full.end
    late = {r.id for r in full.tasks if (r.finalized or full.end) >= 0.45}
    assert set(data['tasks']['id']) == late == {42, 116}


def test_svg_is_the_whole_plan():
    """The SVG has the legend, a time axis and one titled row per task."""
    timeline = read_timeline(corpus_log('failure'))
    root = ET.fromstring(render_svg(timeline))
    rows = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'task']
    assert [int(g.get('data-id')) for g in rows] == [r.id for r in timeline.tasks]
    for g, row in zip(rows, timeline.tasks):
        assert g.find(f'{SVG}title').text.startswith(f'{row.model} #{row.id}')
        assert (g.find(f".//{SVG}rect[@class='bar']") is not None) == (row.start is not None)
    axis = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'axis']
    assert len(axis) == 1 and '+0.0 s' in ''.join(axis[0].itertext())


def one_line_error(run, path):
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and 'Traceback' not in run.stderr, \
        run.stderr
    return lines[0]


def test_bad_input_is_one_line_and_exit_1(tmp_path):
    notlog = tmp_path / 'x.log'
    notlog.write_text('hello')
    run = cli('timeline', notlog, '-o', tmp_path / 'x.html')
    assert run.returncode == 1 and 'at byte 0' in one_line_error(run, notlog)
    assert not (tmp_path / 'x.html').exists()
    missing = tmp_path / 'missing.log'
    run = cli('timeline', missing, '-o', tmp_path / 'y.html')
    assert run.returncode == 1
    one_line_error(run, missing)
    # a log cut inside a cycle: the timeline of the cycles before, and exit 1
    log = corpus_log('failure')
    exp = expected('failure')
    cut = tmp_path / 'cut.log'
    cycle = exp['per_cycle'][5]
    cut.write_bytes(log.read_bytes()[:cycle['file_pos'] + 10])
    run = cli('timeline', cut, '-o', tmp_path / 'cut.svg')
    assert run.returncode == 1
    assert 'file ends inside cycle 5' in one_line_error(run, cut)
    rows = [g for g in ET.parse(tmp_path / 'cut.svg').getroot().iter(f'{SVG}g')
            if g.get('class') == 'task']
    seen = {t['id'] for t in exp['final_tasks'] if t['first_cycle'] < 5}
    assert {int(g.get('data-id')) for g in rows} == seen
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        'cut.log', 'cut.svg', 'x.log']   # no temporary file left


def test_outputs_are_never_destroyed(tmp_path):
    log = tmp_path / 'run.log'
    shutil.copyfile(corpus_log('failure'), log)
    out = tmp_path / 'plan.html'
    out.write_text('mine')
    run = cli('timeline', log, '-o', out)
    assert run.returncode == 1 and 'use --overwrite' in one_line_error(run, out)
    # --overwrite replaces an earlier timeline only, never a file of the user's
    run = cli('timeline', log, '-o', out, '--overwrite')
    assert run.returncode == 1 and 'not an earlier timeline' in one_line_error(run, out)
    assert out.read_text() == 'mine'
    # nor a page or picture that begins as any does
    for name, mine in [('notes.html', '<!DOCTYPE html>\n<html lang="en">\n<head>\n'
                                      '<meta charset="utf-8">\n<title>notes</title>\n'),
                       ('logo.svg', '<svg xmlns="http://www.w3.org/2000/svg">\n<title>logo'
                                    '</title>\n</svg>\n'),
                       ('logo2.svg', '<?xml version="1.0"?>\n<svg/>\n')]:
        (tmp_path / name).write_text(mine)
        run = cli('timeline', log, '-o', tmp_path / name, '--overwrite')
        assert run.returncode == 1
        assert 'not an earlier timeline' in one_line_error(run, tmp_path / name)
        assert (tmp_path / name).read_text() == mine
        (tmp_path / name).unlink()
    out.unlink()
    assert cli('timeline', log, '-o', out).returncode == 0
    assert cli('timeline', log, '-o', out, '--overwrite', '--end', '1').returncode == 0
    assert out.read_text().startswith('<!DOCTYPE html>')
    before = log.read_bytes()
    same = tmp_path / 'run.svg'
    same.symlink_to(log)
    run = cli('timeline', log, '-o', same, '--overwrite')
    assert run.returncode == 1 and 'is the input log' in one_line_error(run, same)
    assert log.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ['plan.html', 'run.log', 'run.svg']


@pytest.mark.parametrize('argv', [
    ['-o', 'plan.txt'], ['-o', 'plan.html', '--start', '2', '--end', '1'],
    ['-o', 'plan.html', '--start', 'x'], []])
def test_usage_errors_exit_2(argv, tmp_path):
    run = cli('timeline', corpus_log('basic'), *argv, cwd=tmp_path)
    assert run.returncode == 2 and 'usage:' in run.stderr
    assert list(tmp_path.iterdir()) == []


def test_zoom_pan_and_legend_in_chromium(tmp_path, chromium):
    """Ctrl+wheel zooms at the pointer, a drag pans, double click resets; legend hides."""
    page = tmp_path / 'plan.html'
    assert cli('timeline', corpus_log('failure'), '-o', page).returncode == 0
    span = 'new Promise(r => requestAnimationFrame(() => r([+axis.dataset.t0, ' \
           '+axis.dataset.t1])))'
    span = span.replace('axis', 'document.getElementById("axis")')
    with Browser(1400, 600) as browser:
        browser.load(page)
        t0, t1 = browser.evaluate(span)
        box = json.loads(browser.evaluate('JSON.stringify(document.getElementById("plot")'
                                          '.getBoundingClientRect())'))
        x, y = box['left'] + box['width'] / 4, box['top'] + 20

        def mouse(kind, x, y, **extra):
            browser.call('Input.dispatchMouseEvent', dict(type=kind, x=x, y=y, **extra),
                         session=True)

        at = t0 + (t1 - t0) / 4
        mouse('mouseWheel', x, y, deltaX=0, deltaY=-500, modifiers=2)   # ctrl+wheel
        z0, z1 = browser.evaluate(span)
        assert z1 - z0 < (t1 - t0) / 2
        pixel = (t1 - t0) / box['width']
        assert z0 + (z1 - z0) / 4 == pytest.approx(at, abs=pixel)   # stays under the pointer
        mouse('mousePressed', x, y, button='left', clickCount=1)
        mouse('mouseMoved', x - 100, y, button='left')
        mouse('mouseReleased', x - 100, y, button='left', clickCount=1)
        p0, p1 = browser.evaluate(span)
        assert p1 - p0 == pytest.approx(z1 - z0)
        assert p0 - z0 == pytest.approx(100 / box['width'] * (z1 - z0), rel=0.02)
        mouse('mousePressed', x, y, button='left', clickCount=2)
        browser.call('Input.dispatchMouseEvent', {'type': 'mouseReleased', 'x': x, 'y': y,
                                                  'button': 'left', 'clickCount': 2},
                     session=True)
        assert browser.evaluate(span) == pytest.approx([t0, t1])
        # the legend hides a state; a /regexp/ filters models
        browser.evaluate('document.querySelector(\'#legend span[data-key="failed"]\').click()')
        browser.evaluate('new Promise(r => requestAnimationFrame(r))')
        states = {r[2] for r in browser.evaluate(ROWS_JS)}
        assert 'failed' not in states and states
        browser.evaluate('(() => { const f = document.getElementById("filter"); '
                         'f.value = "/^Demo::(Motor|Watch)/"; '
                         'f.dispatchEvent(new Event("input")); })()')
        browser.evaluate('new Promise(r => requestAnimationFrame(r))')
        want = {i for i, (model, state, *_) in final_tasks('failure').items()
                if model in ('Demo::Motor', 'Demo::Watchdog') and state != 'failed'}
        assert {r[0] for r in browser.evaluate(ROWS_JS)} == want
        assert browser.errors() == []


def test_a_window_keeps_the_tasks_in_the_plan_at_its_edges():
    timeline = read_timeline(DATA / 'basic' / 'basic.log')
    done = [row for row in timeline.tasks if row.finalized is not None]
    assert done
    for row in done:   # finalized exactly when the window starts: still in the plan then
        kept = select(timeline, start=row.finalized)
        assert row.id in {r.id for r in kept.tasks}
        later = select(timeline, start=row.finalized + 1e-6)
        assert row.id not in {r.id for r in later.tasks}
    for row in timeline.tasks:   # added exactly when it ends
        assert row.id in {r.id for r in select(timeline, end=row.added).tasks}


def test_legend_axis_filter_and_failed_start_in_chromium(tmp_path, chromium):
    """Q is in both legends, no axis label is cut, the placeholder shows, failed starts show."""
    timeline = read_timeline(corpus_log('failure'))
    failed = [i for i, r in enumerate(timeline.tasks) if r.state == 'failed_to_start']
    quarantined = [r.id for r in timeline.tasks if r.quarantined]
    assert failed and quarantined   # the log has both
    colour = STATE_STYLE['failed_to_start'][0]
    page, picture = tmp_path / 'plan.html', tmp_path / 'plan.svg'
    for out in (page, picture):
        assert cli('timeline', corpus_log('failure'), '-o', out).returncode == 0
    with Browser(1400, 600) as browser:
        browser.load(page)
        legend = browser.evaluate('[...document.querySelectorAll("#legend span")]'
                                  '.map(s => s.textContent)')
        assert 'Q quarantined' in legend
        # the placeholder's text fits the box it is shown in (typed in, it does not scroll)
        inner, box = browser.evaluate('''(() => {
            const f = document.getElementById("filter");
            f.value = f.placeholder;
            const size = [f.scrollWidth, f.clientWidth];
            f.value = "";
            return size;
        })()''')
        assert inner <= box, (inner, box)
        assert browser.errors() == []   # before the pixels are read (chromium warns of that)
        # the labels of the last tick are drawn inside the axis: its right edge is blank
        edge, ticks = browser.evaluate('''(() => {
            const a = document.getElementById("axis"), d = a.getContext("2d")
                .getImageData(a.width - 3, 0, 3, a.height - 8).data;
            const b = a.getContext("2d").getImageData(0, 0, a.width, a.height - 8).data;
            return [d.filter((v, i) => i % 4 === 3 && v > 0).length,
                    b.filter((v, i) => i % 4 === 3 && v > 0).length];
        })()''')
        assert edge == 0 and ticks > 0
        # the row of the task that failed to start holds a block of the state's colour:
        # columns of it at least 8 pixels high (a cross or a mark's outline has none)
        rgb = [int(colour[k:k + 2], 16) for k in (1, 3, 5)]
        for i in failed:
            columns = browser.evaluate(f'''(() => {{
                const p = document.getElementById("plot"), w = p.width;
                const d = p.getContext("2d").getImageData(0, {i * 18}, w, 18).data;
                const high = new Int32Array(w);
                for (let k = 0; k < d.length; k += 4)
                    if (d[k] === {rgb[0]} && d[k + 1] === {rgb[1]} && d[k + 2] === {rgb[2]}) {{
                        high[(k / 4) % w]++;
                    }}
                return high.filter((n) => n >= 8).length;
            }})()''')
            assert columns >= 8, columns
        # the picture: the same, every text inside it
        browser.load(picture)
        width = browser.evaluate('document.documentElement.width.baseVal.value')
        right = browser.evaluate('Math.max(...[...document.querySelectorAll("text")].map('
                                 't => { const b = t.getBBox(); return b.x + b.width; }))')
        assert 0 < right <= width
        assert browser.evaluate('[...document.querySelectorAll("text")].some('
                                't => t.textContent === "quarantined")')
    root = ET.parse(picture).getroot()
    rows = [g for g in root.iter(f'{SVG}g') if g.get('class') == 'task']
    marked = [int(g.get('data-id')) for g in rows
              if g.find(f".//{SVG}text[@class='quarantined']") is not None]
    assert marked == quarantined
    blocks = [i for i, g in enumerate(rows)
              if g.find(f".//{SVG}rect[@class='failed-start'][@fill='{colour}']") is not None]
    assert blocks == failed


@pytest.mark.parametrize('mutation, label', [
    (['anonymous_models'], '(anonymous model)'),
    (['set_ivar', 'TaskDumper::DRoby', '@model', 'nil'], '(no model)')])
def test_tasks_of_no_model_name(ruby, tmp_path, chromium, mutation, label):
    """
    A task model without a name (or a task dumped without a model) has a row.

    Its name was None: the SVG writer raised AttributeError, the page threw in
    chromium and never became ready. The row shows a name no Ruby constant has.
    """
    log = mutate(ruby, 'failure', tmp_path / 'anonymous.log', *mutation)
    svg, page = tmp_path / 'plan.svg', tmp_path / 'plan.html'
    for out in (svg, page):
        run = cli_process('timeline', log, '-o', out, timeout=60)
        assert run.returncode == 0 and 'Traceback' not in run.stderr, run.stderr
    models = [g.get('data-model') for g in ET.parse(svg).getroot().iter(f'{SVG}g')
              if g.get('class') == 'task']
    assert label in models
    with Browser(1400, 900) as browser:
        browser.load(page)
        assert browser.evaluate('document.body.dataset.ready') == 'true'
        assert label in [r[1] for r in browser.evaluate(ROWS_JS)]
        assert browser.errors() == []


@pytest.mark.parametrize('window', [['--start', '1e308'], ['--start', '1e18', '--end', '1e308'],
                                    ['--end', '1e308']])
def test_a_window_past_the_end_shows_the_end(tmp_path, chromium, window):
    """Past the log, a window shows its end (--start 1e308 raised OverflowError)."""
    log = corpus_log('failure')
    full = read_timeline(log)
    svg, page = tmp_path / 'plan.svg', tmp_path / 'plan.html'
    for out in (svg, page):
        run = cli_process('timeline', log, '-o', out, *window, timeout=60)
        assert (run.returncode, run.stderr) == (0, ''), run.stderr
    rows = [g for g in ET.parse(svg).getroot().iter(f'{SVG}g') if g.get('class') == 'task']
    shown = select(full, *[float(window[window.index(o) + 1]) if o in window else None
                           for o in ('--start', '--end')])
    assert len(rows) == len(shown.tasks) and shown.end == full.end
    with Browser(1400, 900) as browser:
        browser.load(page)
        assert browser.evaluate('document.body.dataset.ready') == 'true'
        assert browser.errors() == []


@pytest.mark.parametrize('span', [float('nan'), float('inf')])
def test_a_tick_step_for_no_finite_span_is_refused_not_looped_for(span):
    with pytest.raises(ValueError, match='no tick step for a span of'):
        nice_step(span, 5)
    assert nice_step(10.0, 5) == 2.0
