# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A flame graph of the timepoint analysis as one self-contained HTML page.

The page needs nothing else (no network, no library): the frames are SVG
rectangles laid out here, a few lines of inline script zoom on a clicked
frame. Widths are in microseconds (Roby's renderer rounds to milliseconds,
which hides most of a cycle). The folded stacks the page was drawn from are
embedded as JSON (``<script type="application/json" id="folded-stacks">``).
"""

import json
from typing import Sequence

from .analysis import Stack
from ...escape import markup_attribute, markup_text, script_json

_ROW = 18
_WIDTH = 1200

_STYLE = """
body { font: 12px sans-serif; margin: 8px; }
svg text { pointer-events: none; font-size: 11px; }
rect { stroke: #fff; stroke-width: 0.5; cursor: pointer; }
rect:hover { stroke: #000; }
#details { min-height: 1.5em; font-family: monospace; }
"""

# Zoom: a click on a frame stretches it to the full width; frames outside its
# span are hidden; a click on the background resets.
_SCRIPT = """
(function () {
  var svg = document.getElementById('flamegraph');
  var width = %(width)d;
  var frames = Array.prototype.slice.call(svg.querySelectorAll('g.frame'));
  var details = document.getElementById('details');
  function label(name, w) {
    var n = Math.floor((w - 6) / 6.5);
    return n < 3 ? '' : name.length <= n ? name : name.slice(0, n - 1) + '\u2026';
  }
  function layout(x0, w0, depth0) {
    frames.forEach(function (g) {
      var x = +g.dataset.x, w = +g.dataset.w, depth = +g.dataset.depth;
      var visible = x >= x0 && x + w <= x0 + w0 && depth >= depth0;
      g.style.display = visible ? '' : 'none';
      if (!visible) return;
      var sx = (x - x0) / w0 * width, sw = w / w0 * width;
      var rect = g.querySelector('rect'), text = g.querySelector('text');
      rect.setAttribute('x', sx.toFixed(2));
      rect.setAttribute('width', Math.max(sw, 0.1).toFixed(2));
      text.setAttribute('x', (sx + 3).toFixed(2));
      text.textContent = label(g.dataset.name, sw);
    });
  }
  frames.forEach(function (g) {
    g.addEventListener('click', function (ev) {
      ev.stopPropagation();
      layout(+g.dataset.x, +g.dataset.w, +g.dataset.depth);
    });
    g.addEventListener('mouseover', function () {
      details.textContent = g.querySelector('title').textContent;
    });
  });
  svg.addEventListener('click', function () { layout(0, %(total)d, 0); });
})();
"""


class Frame:
    """A node of the flame graph: its own time and its children, in µs."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.self_us = 0
        self.children: dict[str, Frame] = {}

    @property
    def total_us(self) -> int:
        """Own time plus the children's."""
        return self.self_us + sum(c.total_us for c in self.children.values())


def frame_tree(folded: Sequence[tuple[Stack, float]]) -> Frame:
    """Build the frame tree of ``[(path, seconds)]`` (Analysis.flamegraph)."""
    top = Frame('')
    for path, value in folded:
        node = top
        for name in path:
            node = node.children.setdefault(name, Frame(name))
        node.self_us += max(round(value * 1e6), 0)
    return top


def _color(name: str) -> str:
    h = sum(ord(c) * (i + 1) for i, c in enumerate(name)) % 60
    return f'hsl({h + 5},85%,{60 + h % 15}%)'


def _label(name: str, width: float) -> str:
    """Cut a frame's name to what fits (the same rule as the page's script)."""
    n = int((width - 6) // 6.5)
    if n < 3:
        return ''
    return name if len(name) <= n else name[:n - 1] + '\u2026'


# a frame where it is drawn: the frame, its x (µs), its depth and its path
_Placed = tuple[Frame, int, int, Stack]


def _frames(node: Frame, x: int, depth: int, path: Stack, out: list[_Placed]) -> None:
    for child in node.children.values():
        total = child.total_us
        if total > 0:
            out.append((child, x, depth, path + (child.name,)))
            _frames(child, x, depth + 1, path + (child.name,), out)
        x += total


def render(folded: Sequence[tuple[Stack, float]], title: str = 'Timepoints flame graph') -> str:
    """Return the HTML page of ``[(path, seconds)]``."""
    top = frame_tree(folded)
    total = max(top.total_us, 1)
    frames: list[_Placed] = []
    _frames(top, 0, 0, (), frames)
    depth = max((d for _, _, d, _ in frames), default=0) + 1
    height = depth * _ROW
    parts = []
    for frame, x, d, path in frames:
        t = frame.total_us
        sx, sw = x / total * _WIDTH, t / total * _WIDTH
        y = height - (d + 1) * _ROW
        tip = (f'{" / ".join(path)}: {t} µs ({t / total * 100:.2f}%), '
               f'{frame.self_us} µs in itself')
        label = _label(frame.name, sw)
        parts.append(
            f'<g class="frame" data-x="{x}" data-w="{t}" data-depth="{d}" '
            f'data-self="{frame.self_us}" data-name="{markup_attribute(frame.name)}" '
            f'data-path="{markup_attribute(json.dumps(path))}">'
            f'<title>{markup_text(tip)}</title>'
            f'<rect x="{sx:.2f}" y="{y}" width="{max(sw, 0.1):.2f}" height="{_ROW - 1}" '
            f'fill="{_color(frame.name)}"/>'
            f'<text x="{sx + 3:.2f}" y="{y + _ROW - 5}">{markup_text(label)}</text></g>')
    data = script_json([[list(p), v] for p, v in folded])
    return (
        '<!DOCTYPE html>\n<html><head><meta charset="utf-8">'
        f'<title>{markup_text(title)}</title><style>{_STYLE}</style></head><body>\n'
        f'<h1>{markup_text(title)}</h1><p>Total {total} µs. Click a frame to zoom on it, '
        'the background to zoom out.</p><div id="details"></div>\n'
        f'<svg id="flamegraph" width="{_WIDTH}" '
        f'height="{height}" viewBox="0 0 {_WIDTH} {height}">\n'
        + '\n'.join(parts) +
        '\n</svg>\n'
        f'<script type="application/json" id="folded-stacks">{data}</script>\n'
        f'<script>{_SCRIPT % {"width": _WIDTH, "total": total}}</script>\n'
        '</body></html>\n')
