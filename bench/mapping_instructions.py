# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

r"""
Benchmark in instructions: decode, plan model + mapping, CDR, over a log's first cycles.

Wall time on this shared machine moves by a third from minute to minute;
instruction counts do not. Run once per mode under callgrind; a mode's
count minus the previous mode's is its cost, and the difference between
two cycle counts (e.g. 200 and 400) leaves out what is paid once (imports,
the typestore):

    for n in 200 400; do for mode in decode map cdr; do
      PYTHONHASHSEED=0 valgrind --tool=callgrind --trace-children=yes \
        --callgrind-out-file=/dev/null python bench/mapping_instructions.py $n $mode
    done; done

Each run prints its number of Roby messages. ``cdr`` serializes every
OutMessage as the bag sink does (one serializer per topic).
Usage: python bench/mapping_instructions.py CYCLES decode|map|cdr [LOG or LOG.xz]
"""

import itertools
import sys

from common import long_log
from roby_log_bridge.gc_pacing import streaming_gc
from roby_log_bridge.logfile import LogReader
from roby_log_bridge.mapping import Mapper
from roby_log_bridge.mapping.messages import RosbagsBuilder


def main():
    """Run one mode over the first cycles; print the number of Roby messages."""
    count, mode = int(sys.argv[1]), sys.argv[2]
    log = long_log(sys.argv[3] if len(sys.argv) > 3 else None)
    with streaming_gc():
        cycles = list(itertools.islice(LogReader(log).cycles(), count))
        if mode in ('map', 'cdr'):
            mapper = Mapper()
            mapped = [mapper.map_cycle(cycle) for cycle in cycles]
            if mode == 'cdr':
                builder = RosbagsBuilder()
                serializers = {t.name: builder.serializer(t.type) for t in mapper.contract}
                for outs in mapped:
                    for out in outs:
                        serializers[out.topic](out.msg)
    print(sum(len(cycle.messages) for cycle in cycles))


if __name__ == '__main__':
    main()
