# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""Real logs with one cycle the bridge cannot map: a field re-dumped by Ruby with a wrong type."""

import json
import subprocess

from conftest import DATA, ORACLE
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper

BASIC = DATA / 'basic' / 'basic.log'
# basic.log's cycle 2: its generator_fired names a generator whose DRoby id is
# an Array (issue 14 section 3: "a DRoby id that is not an Integer").
BAD_CYCLE = 2


def retyped(ruby, dst, src=BASIC, cycle=BAD_CYCLE, message='generator_fired',
            path='0.@generator.@id', value='[1, 2]'):
    """Write src with one field retyped by Ruby (test/oracle/retype.rb); return its offset."""
    out = subprocess.run([ruby, str(ORACLE / 'retype.rb'), str(src), str(dst), str(cycle),
                          message, path, value], capture_output=True, text=True, check=True)
    return int(out.stdout)


def cycle_topic_without(log, skipped):
    """Return the /roby/cycle messages of a log as received, without those of one cycle."""
    mapper = Mapper()
    return [json.loads(json.dumps(m.to_json()))['msg']
            for cycle in LogReader(log).cycles() for m in mapper.map_cycle(cycle)
            if m.topic == '/roby/cycle' and cycle.index != skipped]
