# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The timepoint analysis as a CTF 1.8 trace (Trace Compass, babeltrace2).

Groups become LTTng-UST ``lttng_ust_cyg_profile_fast:func_entry`` /
``func_exit`` pairs (what Trace Compass's call-stack view reads, with the
thread as ``vtid`` and ``procname``), timepoints ``roby:timepoint`` events.
Events come from the analysis, not the raw messages, so entries and exits
always pair up, including for the groups an analysis closes itself (opened
before the log, open at its end). The directory holds ``metadata`` and one
stream file; ``DIR.names`` maps the function addresses to group names in
``nm`` format, for Trace Compass's symbol provider. Time is in µs.
"""

import os
import re
import stat
import struct
import pathlib
import uuid as uuidlib
from typing import Optional

from .analysis import Analysis, Group
from .source import ruby_to_s
from ...errors import OutputError, StrPath
from ...escape import c_string, one_line, tsdl_string
from ...output_path import OutputKind

MAGIC = 0xC1FC1FC1
EVENT_TIMEPOINT, EVENT_ENTRY, EVENT_EXIT = 0, 1, 2

METADATA = """/* CTF 1.8 */

typealias integer { size = 8; align = 8; signed = false; } := uint8_t;
typealias integer { size = 32; align = 8; signed = false; } := uint32_t;
typealias integer { size = 64; align = 8; signed = false; } := uint64_t;

trace {
\tmajor = 1;
\tminor = 8;
\tuuid = "%(uuid)s";
\tbyte_order = le;
\tpacket.header := struct {
\t\tuint32_t magic;
\t\tuint8_t uuid[16];
\t\tuint32_t stream_id;
\t};
};

env {
\tdomain = "ust";
\ttracer_name = "lttng-ust";
\ttracer_major = 2;
\ttracer_minor = 13;
\tprocname = "roby";
\troby_log = "%(log)s";
};

clock {
\tname = "roby_log";
\tdescription = "Roby log time, microseconds since offset_s (seconds since the epoch)";
\tfreq = 1000000;
\toffset_s = %(offset_s)d;
\tabsolute = TRUE;
};

typealias integer { size = 64; align = 8; signed = false; map = clock.roby_log.value; }
\t:= uint64_clock_t;

stream {
\tid = 0;
\tpacket.context := struct {
\t\tuint64_clock_t timestamp_begin;
\t\tuint64_clock_t timestamp_end;
\t\tuint64_t content_size;
\t\tuint64_t packet_size;
\t\tuint32_t cpu_id;
\t};
\tevent.header := struct {
\t\tuint32_t id;
\t\tuint64_clock_t timestamp;
\t};
\tevent.context := struct {
\t\tuint32_t _vtid;
\t\tstring _procname;
\t};
};

event {
\tname = "roby:timepoint";
\tid = %(timepoint)d;
\tstream_id = 0;
\tfields := struct { string _name; };
};

event {
\tname = "lttng_ust_cyg_profile_fast:func_entry";
\tid = %(entry)d;
\tstream_id = 0;
\tfields := struct { uint64_t _addr; string _name; };
};

event {
\tname = "lttng_ust_cyg_profile_fast:func_exit";
\tid = %(exit)d;
\tstream_id = 0;
\tfields := struct { uint64_t _addr; string _name; };
};
"""


# an event of the trace: time (µs), event id, vtid, thread name, name
Event = tuple[int, int, int, str, str]


def trace_events(analysis: Analysis) -> list[Event]:
    """Return ``[(time µs, event id, vtid, thread name, name)]``, sorted by time."""
    events: list[Event] = []
    for number, (tid, root) in enumerate(analysis.roots.items()):
        logged = getattr(tid, 'id', None)
        vtid = logged if isinstance(logged, int) and 0 <= logged < 2 ** 32 else number + 1
        thread = ruby_to_s(analysis.thread_names.get(tid))
        _walk(root, vtid, thread, events)
    events.sort(key=lambda e: e[0])   # stable: a thread's own order is kept
    return events


def _walk(group: Group, vtid: int, thread: str, events: list[Event]) -> None:
    for item in group.items:
        if isinstance(item, Group):
            name = ruby_to_s(item.name)
            events.append((item.start_time, EVENT_ENTRY, vtid, thread, name))
            _walk(item, vtid, thread, events)
            events.append((item.end_time, EVENT_EXIT, vtid, thread, name))
        else:
            events.append((item.time, EVENT_TIMEPOINT, vtid, thread, ruby_to_s(item.name)))


TRACE_FILES = ('channel0_0', 'metadata')


# how each file of a trace begins: what a file of the user's of that name would not
_TRACE_HEADS = {'channel0_0': struct.pack('<I', MAGIC), 'metadata': METADATA[:14].encode()}


def _not_a_trace(path: pathlib.Path) -> Optional[str]:
    if not stat.S_ISDIR(os.lstat(path).st_mode):
        return 'not a directory'
    entries = set(os.listdir(path))
    others = sorted(entries - set(TRACE_FILES))
    if others:
        return f"it holds files that are not the trace's: {', '.join(others[:3])}"
    for name in sorted(entries):
        if not stat.S_ISREG(os.lstat(path / name).st_mode):
            return f'{name} is not a regular file'
        with open(path / name, 'rb') as io:
            if io.read(len(_TRACE_HEADS[name])) != _TRACE_HEADS[name]:
                return f"{name} is not a trace's"
    return None


def _not_a_names_file(path: pathlib.Path) -> Optional[str]:
    if not stat.S_ISREG(os.lstat(path).st_mode):
        return 'not a regular file'
    with open(path, 'rb') as io:
        first = io.readline(4096)
    return None if not first or re.match(rb'[0-9a-f]{16} T ', first) \
        else 'a file that is not a symbol list'


# what an earlier trace is, the only thing --ctf replaces: its directory, its names
TRACE = OutputKind('CTF trace', _not_a_trace)
NAMES = OutputKind('symbol list', _not_a_names_file)


def write_trace(analysis: Analysis, directory: StrPath, log_name: str = '',
                names: Optional[StrPath] = None) -> int:
    """Write the trace in ``directory`` (created) and ``names`` (``directory.names``)."""
    events = trace_events(analysis)
    offset_s = events[0][0] // 1_000_000 if events else 0
    base = offset_s * 1_000_000
    addresses: dict[str, int] = {}
    body = bytearray()
    for time, event_id, vtid, thread, name in events:
        body += struct.pack('<IQI', event_id, time - base, vtid) + c_string(thread)
        if event_id != EVENT_TIMEPOINT:
            body += struct.pack('<Q', addresses.setdefault(name, len(addresses) + 1))
        body += c_string(name)
    trace_uuid = uuidlib.uuid4()
    begin = events[0][0] - base if events else 0
    end = events[-1][0] - base if events else 0
    size_bits = (24 + 36 + len(body)) * 8
    packet = (struct.pack('<I16sI', MAGIC, trace_uuid.bytes, 0)
              + struct.pack('<QQQQI', begin, end, size_bits, size_bits, 0) + body)
    metadata = METADATA % {
        'uuid': trace_uuid, 'offset_s': offset_s,
        'log': tsdl_string(log_name),
        'timepoint': EVENT_TIMEPOINT, 'entry': EVENT_ENTRY, 'exit': EVENT_EXIT}
    directory = os.path.normpath(directory)
    try:
        os.makedirs(directory, exist_ok=True)
        with open(os.path.join(directory, 'metadata'), 'w', encoding='utf-8') as io:
            io.write(metadata)
        with open(os.path.join(directory, 'channel0_0'), 'wb') as io:
            io.write(packet)
        with open(names or directory + '.names', 'w', encoding='utf-8') as io:
            for name, addr in addresses.items():
                io.write(f'{addr:016x} T {one_line(name)}\n')
    except OSError as exc:
        raise OutputError(f'cannot write the CTF trace: {exc.strerror}', directory) from None
    return len(events)
