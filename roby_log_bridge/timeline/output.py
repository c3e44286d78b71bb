# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Where a timeline may be written: the rule of ``output_path``, for pages and pictures."""

from ..output_path import plan_output, starting_with, write_file

# what an earlier timeline begins with: our page, or an SVG picture
TIMELINE = starting_with('timeline page or picture', b'<!DOCTYPE html', b'<svg', b'<?xml')


def check_output(path, overwrite=False, inputs=()):
    """Raise OutputError unless ``path`` may be written (before any work is done)."""
    plan_output(path, inputs, TIMELINE, overwrite)


def write_atomically(path, text, overwrite=False, inputs=()):
    """Write the text whole or not at all; only an earlier timeline is replaced."""
    write_file(path, text, TIMELINE, overwrite, inputs)
