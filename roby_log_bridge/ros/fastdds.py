# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
Prompt acknowledgements under Fast DDS, ROS 2 Jazzy's default middleware.

A reliable reader acknowledges what it got only when the writer sends a
heartbeat, and a Fast DDS writer sends one every 3 s (its default period)
after the last samples went out: the replay's end-of-log wait until every
subscriber acknowledged everything took 2.5-3.0 s with one subscriber
(measured), 0.07-0.08 s with a 0.1 s period. The nodes' executables point
Fast DDS at ``fastdds.xml`` (that period for their writers, every other
setting Fast DDS's and rmw's own) unless the user chose a profile file or
another middleware.
"""

import os
import pathlib
from typing import MutableMapping

PROFILE = pathlib.Path(__file__).with_name('fastdds.xml')
# the variables Fast DDS reads its profile file from (Jazzy's 2.14 and later releases)
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def prompt_acknowledgements(environ: MutableMapping[str, str] = os.environ) -> bool:
    """Point Fast DDS at PROFILE unless a profile or another middleware is set; say if it did."""
    rmw = environ.get('RMW_IMPLEMENTATION', '')
    if (rmw and not rmw.startswith('rmw_fastrtps')) \
            or any(environ.get(name) for name in PROFILE_VARIABLES) or not PROFILE.is_file():
        return False
    environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(PROFILE)
    return True
