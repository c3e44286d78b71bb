# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Where a timeline may be written: the rule of ``output_path``, for pages and pictures."""

from typing import Iterable

from ...errors import StrPath
from ...output_path import beginning_as, plan_output, write_file

# what an earlier timeline begins with: our page or our SVG picture, with its
# title (any HTML page or SVG picture of the user's begins as the format does)
TIMELINE = beginning_as('timeline page or picture', rb'(<!DOCTYPE html>\n<html lang="en">\n'
                        rb'<head>\n<meta charset="utf-8">\n|<svg xmlns="http://www\.w3\.org/'
                        rb'2000/svg" [^\n>]*>\n)<title>[^\n<]*: timeline</title>\n')


def check_output(path: StrPath, overwrite: bool = False, inputs: Iterable[StrPath] = ()) -> None:
    """Raise OutputError unless ``path`` may be written (before any work is done)."""
    plan_output(path, inputs, TIMELINE, overwrite)


def write_atomically(path: StrPath, text: str, overwrite: bool = False,
                     inputs: Iterable[StrPath] = ()) -> None:
    """Write the text whole or not at all; only an earlier timeline is replaced."""
    write_file(path, text, TIMELINE, overwrite, inputs)
