// Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.
//
// The timeline page: rows are virtualised (only the rows in view exist in the
// DOM and are drawn on the canvas), so a log of tens of thousands of tasks
// stays responsive. Time is in seconds after the log's first message.
'use strict';
(function () {
  const D = JSON.parse(document.getElementById('timeline-data').textContent);
  const ROW_H = 18, LABEL_W = 300, US = 1e-6;
  const root = document.documentElement;
  root.style.setProperty('--row-h', ROW_H + 'px');
  root.style.setProperty('--label-w', LABEL_W + 'px');
  const $ = (id) => document.getElementById(id);
  const T = D.tasks, N = T.id.length;
  const added = Float64Array.from(T.added, (v) => v * US);
  const sec = (a) => Float64Array.from(a, (v) => (v < 0 ? NaN : v * US));
  const started = sec(T.start), stopped = sec(T.stop), gone = sec(T.gone);
  const MISSION = 1, PERMANENT = 2, QUARANTINED = 16;
  const FAILED_W = 24;   // the block of a task that failed to start (svg.py's too)
  // events and errors of a row: [first, last) slices of arrays sorted by row
  const E = D.events, evT = Float64Array.from(E.t, (v) => v * US);
  const R = D.errors, erT = Float64Array.from(R.t, (v) => v * US);
  const slices = (rows) => {
    const first = new Int32Array(N + 1);
    for (const r of rows) if (r >= 0) first[r + 1]++;
    for (let i = 0; i < N; i++) first[i + 1] += first[i];
    return first;
  };
  const evFirst = slices(E.task), erFirst = slices(R.task);
  const onRows = [...R.task.keys()].filter((i) => R.task[i] >= 0);
  const erByRow = Int32Array.from(onRows).sort((a, b) => R.task[a] - R.task[b]);
  const planErrors = [...R.task.keys()].filter((i) => R.task[i] < 0);   // on no task
  const shownState = new Set(D.states);
  const shownMode = new Set(D.modes);
  const MARGIN = Math.max(D.end - D.start, 1e-3) * 0.02;
  const view = { t0: D.start - MARGIN, t1: D.end + MARGIN, top: 0 };
  let visible = new Int32Array(0);

  // -- filter -------------------------------------------------------------
  function modelMatcher(text) {
    const m = /^\/(.*)\/([imsu]*)$/.exec(text);
    if (m) {
      try { const re = new RegExp(m[1], m[2]); return (s) => re.test(s); }
      catch (e) { return () => false; }
    }
    const low = text.toLowerCase();
    return (s) => s.toLowerCase().includes(low);
  }
  function applyFilter() {
    const match = modelMatcher($('filter').value.trim());
    const modelOk = D.models.map(match);
    const keep = [];
    for (let i = 0; i < N; i++) {
      if (modelOk[T.model[i]] && shownState.has(D.states[T.state[i]])) keep.push(i);
    }
    visible = Int32Array.from(keep);
    alive = null;
    $('spacer').style.height = (visible.length * ROW_H) + 'px';
    $('count').textContent = `${visible.length} of ${N} tasks, ${E.t.length} events, ` +
      `${R.t.length} exceptions`;
    scrollTo($('vscroll').scrollTop);
  }

  // -- geometry -----------------------------------------------------------
  const plot = $('plot'), axis = $('axis'), overview = $('overview');
  const ctx = plot.getContext('2d'), actx = axis.getContext('2d');
  const octx = overview.getContext('2d');
  let W = 1, H = 1, AW = 1, AH = 1, OW = 1, OH = 1, alive = null;
  function fit(canvas, c) {
    const dpr = window.devicePixelRatio || 1, box = canvas.getBoundingClientRect();
    canvas.width = Math.max(1, Math.round(box.width * dpr));
    canvas.height = Math.max(1, Math.round(box.height * dpr));
    c.setTransform(dpr, 0, 0, dpr, 0, 0);
    return [box.width, box.height];
  }
  function resize() {
    [W, H] = fit(plot, ctx);
    [AW, AH] = fit(axis, actx);
    [OW, OH] = fit(overview, octx);
    alive = null;
    redraw();
  }
  const xOf = (t) => (t - view.t0) / (view.t1 - view.t0) * W;
  const tOf = (x) => view.t0 + x / W * (view.t1 - view.t0);

  // -- drawing ------------------------------------------------------------
  let pending = false;
  function redraw() {
    if (!pending) { pending = true; requestAnimationFrame(draw); }
  }
  function draw() {
    pending = false;
    axis.dataset.t0 = view.t0;   // the time span in view, for scripts and tests
    axis.dataset.t1 = view.t1;
    drawAxis();
    ctx.clearRect(0, 0, W, H);
    const first = Math.floor(view.top / ROW_H);
    const last = Math.min(visible.length, Math.ceil((view.top + H) / ROW_H));
    for (let i = first; i < last; i++) drawRow(visible[i], i * ROW_H - view.top, i);
    drawLabels(first, last);
    drawOverview(first, last);
  }
  // the whole log at a glance: tasks in the plan over time (of the rows kept by
  // the filter), fatal exceptions, the span in view and the life of the rows in view
  const WHOLE0 = D.start - MARGIN, WHOLE = D.end - D.start + 2 * MARGIN;
  const oxOf = (t) => (t - WHOLE0) / WHOLE * OW;
  const endOf = (r) => (isNaN(gone[r]) ? D.end : gone[r]);
  function drawOverview(first, last) {
    const n = Math.max(1, Math.ceil(OW));
    if (!alive) {
      const diff = new Float64Array(n + 1);
      for (const r of visible) {
        diff[Math.max(0, Math.floor(oxOf(added[r])))]++;
        diff[Math.min(n, Math.floor(oxOf(endOf(r))) + 1)]--;
      }
      alive = new Float64Array(n);
      let sum = 0;
      for (let x = 0; x < n; x++) { sum += diff[x]; alive[x] = sum; }
    }
    const peak = Math.max(1, ...alive);
    octx.clearRect(0, 0, OW, OH);
    octx.fillStyle = '#90a4ae';
    for (let x = 0; x < n; x++) {
      const h = alive[x] / peak * (OH - 6);
      octx.fillRect(x, OH - 5 - h, 1, h);
    }
    octx.fillStyle = D.modeColour.fatal;
    for (let e = 0; e < R.t.length; e++) {
      if (D.modes[R.mode[e]] === 'fatal' && shownMode.has('fatal')) {
        octx.fillRect(oxOf(erT[e]) - 0.5, 0, 1, 5);
      }
    }
    if (last > first) {
      let a = Infinity, b = -Infinity;
      for (let i = first; i < last; i++) {
        a = Math.min(a, added[visible[i]]);
        b = Math.max(b, endOf(visible[i]));
      }
      octx.fillStyle = '#1a237e';
      octx.fillRect(oxOf(a), OH - 4, Math.max(2, oxOf(b) - oxOf(a)), 4);
    }
    octx.strokeStyle = '#1565c0'; octx.fillStyle = '#1565c022'; octx.lineWidth = 1;
    const x0 = oxOf(view.t0), x1 = oxOf(view.t1);
    octx.fillRect(x0, 0, Math.max(1, x1 - x0), OH);
    octx.strokeRect(x0 + 0.5, 0.5, Math.max(1, x1 - x0 - 1), OH - 1);
    octx.font = '10px sans-serif';
    const label = `at most ${peak} tasks in the plan`;
    octx.fillStyle = '#fffc'; octx.fillRect(2, 1, octx.measureText(label).width + 4, 11);
    octx.fillStyle = '#333'; octx.fillText(label, 4, 10);
  }
  // go to a time: the time view centred on it, the first row added then on top
  function goTo(t) {
    const span = view.t1 - view.t0;
    view.t0 = t - span / 2; view.t1 = t + span / 2;
    let lo = 0, hi = visible.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (added[visible[mid]] < t) lo = mid + 1; else hi = mid;
    }
    scrollTo(lo * ROW_H);
  }
  // zoom to the life of the rows in view
  function fitRows() {
    const first = Math.floor(view.top / ROW_H);
    const last = Math.min(visible.length, Math.ceil((view.top + H) / ROW_H));
    if (last <= first) return;
    let a = Infinity, b = -Infinity;
    for (let i = first; i < last; i++) {
      a = Math.min(a, added[visible[i]]);
      b = Math.max(b, endOf(visible[i]));
    }
    const pad = Math.max(b - a, 1e-3) * 0.02;
    view.t0 = a - pad; view.t1 = b + pad;
    redraw();
  }
  function drawRow(r, y, i) {
    if (i % 2) { ctx.fillStyle = '#f5f5f5'; ctx.fillRect(0, y, W, ROW_H); }
    const mid = y + ROW_H / 2, end = isNaN(gone[r]) ? D.end : gone[r];
    const a = started[r], b = isNaN(stopped[r]) ? end : stopped[r];
    ctx.strokeStyle = D.lifeline;   // in the plan: from added to finalized
    ctx.lineWidth = 1;
    ctx.beginPath(); ctx.moveTo(xOf(added[r]), mid); ctx.lineTo(xOf(end), mid); ctx.stroke();
    const flags = T.flags[r], state = D.states[T.state[r]];
    if (!isNaN(a)) {
      const x0 = xOf(a), x1 = Math.max(xOf(b), x0 + 2);
      ctx.fillStyle = D.stateColour[state];
      ctx.fillRect(x0, y + 3, x1 - x0, ROW_H - 6);
      if (flags & (MISSION | PERMANENT)) {
        ctx.strokeStyle = flags & MISSION ? '#1a237e' : '#00838f';
        ctx.lineWidth = 2;
        ctx.setLineDash(flags & MISSION ? [] : [4, 2]);
        ctx.strokeRect(x0, y + 3, x1 - x0, ROW_H - 6);
        ctx.setLineDash([]);
      }
      if (isNaN(stopped[r])) {   // still running: an open end
        ctx.fillStyle = D.stateColour[state];
        ctx.beginPath(); ctx.moveTo(x1, y + 1); ctx.lineTo(x1 + 6, mid);
        ctx.lineTo(x1, y + ROW_H - 1); ctx.fill();
      }
    } else if (!isNaN(stopped[r])) {   // failed to start: the legend's block, up to where
      const x = xOf(stopped[r]);
      ctx.fillStyle = D.stateColour[state]; ctx.strokeStyle = '#0006'; ctx.lineWidth = 1;
      ctx.fillRect(x - FAILED_W, y + 3, FAILED_W, ROW_H - 6);
      ctx.strokeRect(x - FAILED_W + 0.5, y + 3.5, FAILED_W - 1, ROW_H - 7);
    }
    ctx.fillStyle = D.eventColour;
    for (let k = evFirst[r]; k < evFirst[r + 1]; k++) {
      const x = xOf(evT[k]);
      if (x >= -2 && x <= W + 2) ctx.fillRect(x - 0.75, y + 1, 1.5, ROW_H - 2);
    }
    for (let k = erFirst[r]; k < erFirst[r + 1]; k++) {
      const e = erByRow[k];
      if (shownMode.has(D.modes[R.mode[e]])) mark(ctx, xOf(erT[e]), mid, R.mode[e]);
    }
    if (flags & QUARANTINED) {
      ctx.fillStyle = '#000'; ctx.font = 'bold 10px sans-serif';
      ctx.fillText('Q', Math.min(W - 10, xOf(end) + 8), mid + 4);
    }
  }
  function mark(c, x, y, mode) {
    const name = D.modes[mode], s = 6;
    c.fillStyle = D.modeColour[name]; c.strokeStyle = '#000'; c.lineWidth = 1;
    c.beginPath();
    if (name === 'handled') { c.arc(x, y, s - 1, 0, 2 * Math.PI); }
    else if (name === 'nonfatal') { c.moveTo(x, y - s); c.lineTo(x + s, y + s - 1); c.lineTo(x - s, y + s - 1); }
    else { c.moveTo(x, y - s); c.lineTo(x + s, y); c.lineTo(x, y + s); c.lineTo(x - s, y); }
    c.closePath();
    if (name === 'emit_failed') { c.stroke(); } else { c.fill(); c.stroke(); }
  }
  const pad = (v, n) => String(v).padStart(n, '0');
  function clock(t, step) {
    const d = new Date((D.origin + t) * 1000);
    let s = `${pad(d.getUTCHours(), 2)}:${pad(d.getUTCMinutes(), 2)}:${pad(d.getUTCSeconds(), 2)}`;
    // ticks are log times, not round clock times: always to the ms at least
    const us = Math.round((((D.origin + t) % 1) + 1) % 1 * 1e6) % 1000000;
    return s + '.' + String(us).padStart(6, '0').slice(0, step >= 1e-3 ? 3 : 6);
  }
  function niceStep(span, count) {
    const raw = span / Math.max(count, 1);
    let step = 1e-6;
    for (;;) {
      for (const m of [1, 2, 5]) if (step * m >= raw) return step * m;
      step *= 10;
    }
  }
  function fmt(t, step) {
    const digits = step >= 1 ? 0 : Math.min(6, Math.ceil(-Math.log10(step) - 1e-9));
    return t.toFixed(digits);
  }
  function drawAxis() {
    actx.clearRect(0, 0, AW, AH);
    const step = niceStep(view.t1 - view.t0, AW / 110);
    actx.fillStyle = '#333'; actx.strokeStyle = '#999'; actx.font = '11px sans-serif';
    for (let k = Math.ceil(view.t0 / step); k * step <= view.t1; k++) {
      const t = k * step + 0, x = (t - view.t0) / (view.t1 - view.t0) * AW;
      actx.fillRect(x, AH - 6, 1, 6);
      const labels = [`+${fmt(t, step)} s`, clock(t, step)];
      // right of the tick, or left of it where the canvas would cut them
      const wide = Math.max(...labels.map((l) => actx.measureText(l).width));
      const left = x + 3 + wide > AW;
      actx.textAlign = left ? 'right' : 'left';
      actx.fillText(labels[0], left ? x - 3 : x + 3, 13);
      actx.fillText(labels[1], left ? x - 3 : x + 3, 26);
    }
    actx.textAlign = 'left';
    for (const e of planErrors) {
      if (shownMode.has(D.modes[R.mode[e]])) {
        mark(actx, (erT[e] - view.t0) / (view.t1 - view.t0) * AW, AH - 7, R.mode[e]);
      }
    }
    if (brush) {
      actx.fillStyle = '#1565c033';
      actx.fillRect(Math.min(brush.a, brush.b), 0, Math.abs(brush.b - brush.a), AH);
    }
  }
  // the label rows in view, as DOM elements (a pool, reused while scrolling)
  const labels = $('labels');
  function drawLabels(first, last) {
    while (labels.childElementCount > last - first) labels.lastChild.remove();
    while (labels.childElementCount < last - first) {
      labels.appendChild(document.createElement('div'));
    }
    let el = labels.firstElementChild;
    for (let i = first; i < last; i++, el = el.nextElementSibling) {
      const r = visible[i], flags = T.flags[r], model = D.models[T.model[r]];
      el.className = 'row' + (i % 2 ? ' odd' : '') + (flags & MISSION ? ' mission' : '') +
        (flags & PERMANENT ? ' permanent' : '');
      el.style.top = (i * ROW_H - view.top) + 'px';
      el.dataset.id = T.id[r];
      el.dataset.model = model;
      el.dataset.state = D.states[T.state[r]];
      el.dataset.mission = flags & MISSION ? 'true' : 'false';
      el.dataset.permanent = flags & PERMANENT ? 'true' : 'false';
      el.title = taskText(r);
      el.replaceChildren(...(flags & MISSION ? [element('b', 'M', 'm')] : []),
        ...(flags & PERMANENT ? [element('b', 'P', 'p')] : []),
        `${model} `, element('span', `#${T.id[r]}`, 'id'));
    }
  }
  // text from the log only ever becomes text (textContent), never markup
  function element(tag, text, className) {
    const e = document.createElement(tag);
    e.textContent = text;
    if (className) e.className = className;
    return e;
  }
  const when = (t) => (isNaN(t) ? '-' : `+${t.toFixed(6)} s (${clock(t, 1e-6)} UTC)`);
  function taskText(r) {
    const flags = T.flags[r], role = [];
    if (flags & MISSION) role.push('mission');
    if (flags & PERMANENT) role.push('permanent');
    if (flags & QUARANTINED) role.push('quarantined');
    return `${D.models[T.model[r]]} #${T.id[r]}` + (role.length ? ` (${role.join(', ')})` : '') +
      `\narguments: ${T.args[r] || '-'}\nevents: ${D.modelEvents[T.modelEvents[r]] || '-'}` +
      `\nstate: ${D.states[T.state[r]]}` +
      `\nadded ${when(added[r])}\nstarted ${when(started[r])}` +
      `\nstopped ${when(stopped[r])}\nfinalized ${when(gone[r])}`;
  }
  function errorText(e) {
    const inv = R.involved[e].length ? `\ninvolved tasks: ${R.involved[e].join(', ')}` : '';
    return `${D.modes[R.mode[e]]}: ${D.classes[R.cls[e]]}\n${R.msg[e]}\nat ${when(erT[e])}${inv}`;
  }

  // -- hover --------------------------------------------------------------
  const tip = $('tip');
  function hoverText(x, y) {
    const i = Math.floor((y + view.top) / ROW_H);
    if (i < 0 || i >= visible.length) return null;
    const r = visible[i];
    let best = null, dist = 6;
    for (let k = erFirst[r]; k < erFirst[r + 1]; k++) {
      const e = erByRow[k], d = Math.abs(xOf(erT[e]) - x);
      if (d <= dist && shownMode.has(D.modes[R.mode[e]])) { dist = d; best = errorText(e); }
    }
    if (best) return best;
    dist = 3;
    for (let k = evFirst[r]; k < evFirst[r + 1]; k++) {
      const d = Math.abs(xOf(evT[k]) - x);
      if (d <= dist) {
        dist = d;
        best = `${D.models[T.model[r]]} #${T.id[r]}: ${D.symbols[E.sym[k]]}\nat ${when(evT[k])}`;
      }
    }
    return best || taskText(r);
  }
  function showTip(text, ev) {
    if (!text) { tip.style.display = 'none'; return; }
    tip.textContent = text;
    tip.style.display = 'block';
    const w = tip.offsetWidth, h = tip.offsetHeight;
    tip.style.left = Math.min(ev.clientX + 14, window.innerWidth - w - 4) + 'px';
    tip.style.top = Math.min(ev.clientY + 14, window.innerHeight - h - 4) + 'px';
  }

  // -- zoom, pan, scroll --------------------------------------------------
  function zoom(factor, at) {
    const t = tOf(at === undefined ? W / 2 : at);
    const span = Math.max((view.t1 - view.t0) * factor, 1e-6);
    view.t0 = t - (t - view.t0) * span / (view.t1 - view.t0);
    view.t1 = view.t0 + span;
    redraw();
  }
  function pan(dx) {
    const dt = dx / W * (view.t1 - view.t0);
    view.t0 += dt; view.t1 += dt;
    redraw();
  }
  function reset() {
    view.t0 = D.start - MARGIN; view.t1 = D.end + MARGIN;
    redraw();
  }
  const vscroll = $('vscroll');
  function scrollTo(top) {
    view.top = Math.max(0, Math.min(top, visible.length * ROW_H - H));
    if (Math.abs(vscroll.scrollTop - view.top) > 1) vscroll.scrollTop = view.top;
    redraw();
  }
  vscroll.addEventListener('scroll', () => {
    view.top = vscroll.scrollTop;
    redraw();
  });
  function wheel(ev) {
    ev.preventDefault();
    if (ev.ctrlKey || ev.metaKey) {
      zoom(Math.exp(ev.deltaY * 0.002), ev.offsetX);
    } else if (ev.shiftKey || Math.abs(ev.deltaX) > Math.abs(ev.deltaY)) {
      pan(ev.shiftKey ? ev.deltaY : ev.deltaX);
    } else {
      scrollTo(view.top + ev.deltaY);
    }
  }
  plot.addEventListener('wheel', wheel, { passive: false });
  labels.addEventListener('wheel', wheel, { passive: false });
  axis.addEventListener('wheel', (ev) => {
    ev.preventDefault();
    zoom(Math.exp(ev.deltaY * 0.002), ev.offsetX);
  }, { passive: false });
  let drag = null, brush = null;
  plot.addEventListener('mousedown', (ev) => {
    drag = { x: ev.clientX, y: ev.clientY };
    plot.classList.add('drag');
  });
  axis.addEventListener('mousedown', (ev) => { brush = { a: ev.offsetX, b: ev.offsetX }; });
  let obrush = null;
  overview.addEventListener('mousedown', (ev) => { obrush = { a: ev.offsetX, b: ev.offsetX }; });
  window.addEventListener('mousemove', (ev) => {
    if (drag) {
      pan(drag.x - ev.clientX);
      scrollTo(view.top + drag.y - ev.clientY);
      drag = { x: ev.clientX, y: ev.clientY };
    } else if (brush) {
      brush.b = ev.clientX - axis.getBoundingClientRect().left;
      redraw();
    } else if (obrush) {
      obrush.b = ev.clientX - overview.getBoundingClientRect().left;
    }
  });
  window.addEventListener('mouseup', () => {
    if (brush && Math.abs(brush.b - brush.a) > 4) {
      const a = Math.min(brush.a, brush.b) / AW, b = Math.max(brush.a, brush.b) / AW;
      const span = view.t1 - view.t0;
      [view.t0, view.t1] = [view.t0 + a * span, view.t0 + b * span];
    }
    if (obrush) {
      const a = Math.min(obrush.a, obrush.b), b = Math.max(obrush.a, obrush.b);
      const tOfO = (x) => WHOLE0 + x / OW * WHOLE;
      if (b - a > 4) { view.t0 = tOfO(a); view.t1 = tOfO(b); } else { goTo(tOfO(a)); }
    }
    drag = brush = obrush = null;
    plot.classList.remove('drag');
    redraw();
  });
  plot.addEventListener('mousemove', (ev) => {
    if (!drag) showTip(hoverText(ev.offsetX, ev.offsetY), ev);
  });
  plot.addEventListener('mouseleave', () => showTip(null));
  plot.addEventListener('dblclick', reset);
  $('zoomin').onclick = () => zoom(0.5);
  $('zoomout').onclick = () => zoom(2);
  $('reset').onclick = reset;
  $('fit').onclick = fitRows;
  window.addEventListener('keydown', (ev) => {
    if (ev.target.tagName === 'INPUT') return;
    const keys = { '+': () => zoom(0.5), '=': () => zoom(0.5), '-': () => zoom(2), '0': reset, f: fitRows,
      ArrowLeft: () => pan(-W / 10), ArrowRight: () => pan(W / 10),
      PageDown: () => scrollTo(view.top + H), PageUp: () => scrollTo(view.top - H) };
    if (keys[ev.key]) { ev.preventDefault(); keys[ev.key](); }
  });
  $('filter').addEventListener('input', applyFilter);

  // -- header -------------------------------------------------------------
  $('title').textContent = D.name;
  document.title = `${D.name}: timeline`;
  $('corner').textContent = `log start ${new Date(D.origin * 1000).toISOString()}`;
  if (D.error) $('warn').textContent = `read up to the damage: ${D.error}`;
  const perModel = new Int32Array(D.models.length);
  for (const m of T.model) perModel[m]++;
  const list = $('models');
  for (const m of [...D.models.keys()].sort((a, b) => perModel[b] - perModel[a])) {
    const o = document.createElement('option');
    o.value = D.models[m];
    o.label = `${perModel[m]} tasks`;
    list.appendChild(o);
  }
  const SHAPES = {   // legend icons: the shapes drawn on the canvas
    state: (c) => ['rect', { x: 1, y: 2, width: 12, height: 8, fill: c, stroke: '#0006' }],
    fatal: (c) => ['path', { d: 'M7 0L13 6L7 12L1 6Z', fill: c, stroke: '#000' }],
    nonfatal: (c) => ['path', { d: 'M7 0L13 11H1Z', fill: c, stroke: '#000' }],
    handled: (c) => ['circle', { cx: 7, cy: 6, r: 5, fill: c, stroke: '#000' }],
    emit_failed: () => ['path', { d: 'M7 0L13 6L7 12L1 6Z', fill: 'none', stroke: '#000' }],
  };
  const shape = (m) => (SHAPES[m] || SHAPES.fatal);   // other modes: a filled diamond
  const SVG_NS = 'http://www.w3.org/2000/svg';
  function icon([tag, attributes]) {
    const svg = document.createElementNS(SVG_NS, 'svg'), e = document.createElementNS(SVG_NS, tag);
    svg.setAttribute('viewBox', '0 0 14 12');
    for (const [k, v] of Object.entries(attributes)) e.setAttribute(k, v);
    svg.appendChild(e);
    return svg;
  }
  function legendItem(key, text, shapeOf, set) {
    const s = document.createElement('span');
    s.append(icon(shapeOf), text);
    s.dataset.key = key;
    s.title = 'click to show or hide';
    s.onclick = () => {
      if (set.has(key)) set.delete(key); else set.add(key);
      s.classList.toggle('off', !set.has(key));
      applyFilter();
    };
    $('legend').appendChild(s);
  }
  for (const s of D.states) {
    legendItem(s, D.stateText[s], SHAPES.state(D.stateColour[s]), shownState);
  }
  for (const m of D.modes) legendItem(m, D.modeText[m], shape(m)(D.modeColour[m]), shownMode);
  const q = element('span', ' quarantined', 'flag');   // a mark, not a filter
  q.prepend(element('b', 'Q'));
  q.title = 'a quarantined task: Q after its row';
  $('legend').appendChild(q);

  window.addEventListener('resize', resize);
  resize();
  applyFilter();
  draw();
  document.body.dataset.tasks = N;
  document.body.dataset.ready = 'true';
})();
