# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The timeline's colours and legend, shared by the HTML page and the SVG picture."""

import math

# Terminal states (and the two non-terminal ones) -> fill colour, legend text.
STATE_STYLE = {
    'success': ('#4caf50', 'success'),
    'failed': ('#e53935', 'failed'),
    'finished': ('#5c8dd6', 'finished'),
    'failed_to_start': ('#8e24aa', 'failed to start'),
    'running': ('#ffb300', 'still running'),
    'pending': ('#bdbdbd', 'never started'),
}
# Exception modes -> mark colour, legend text.
MODE_STYLE = {
    'fatal': ('#b71c1c', 'fatal exception'),
    'nonfatal': ('#ff6f00', 'nonfatal exception'),
    'handled': ('#2e7d32', 'handled exception'),
    'free_event': ('#795548', 'free event exception'),
    'emit_failed': ('#6a1b9a', 'emission failed'),
    'failed_to_start': ('#6a1b9a', 'start failed'),
}
OTHER_MODE = ('#616161', 'other exception')   # a mode this module does not know
EVENT_COLOUR = '#212121'
LIFELINE_COLOUR = '#9e9e9e'


def nice_step(span: float, count: float) -> float:
    """Return a 1-2-5 tick step giving about ``count`` ticks over ``span`` seconds."""
    raw = span / max(count, 1)
    if not raw < math.inf:   # NaN or inf: no step would ever fit (it looped)
        raise ValueError(f'no tick step for a span of {span} s')
    step = 1e-6
    while True:
        for m in (1, 2, 5):
            if step * m >= raw:
                return step * m
        step *= 10
