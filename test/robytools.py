# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A real ``roby run`` of the shared RiDemo app, on 127.0.0.1, for the real-Roby checks.

Roby runs from sources (bench/README.md, "Roby from sources"): ``ROBY_SRC``
is a tools-roby checkout, ``ROBY_RUBYLIB`` the RUBYLIB that loads it.
Where there is none, ``roby_missing()`` says why and the tests skip.
test/roby_loopback.rb, loaded into Roby, binds its listeners to 127.0.0.1.
"""

import functools
import os
import pathlib
import shutil
import signal
import socket
import subprocess
import time

HERE = pathlib.Path(__file__).resolve().parent
APP = HERE / 'data' / 'roby-interface' / 'app'
LOOPBACK = HERE / 'roby_loopback.rb'


def roby_env():
    """Return the environment a Ruby loading Roby runs in (RUBYLIB, the loopback shim)."""
    return dict(os.environ, RUBYLIB=os.environ.get('ROBY_RUBYLIB', ''), RUBYOPT=f'-r{LOOPBACK}')


@functools.lru_cache(maxsize=None)
def roby_missing():
    """Return why no real Roby can run here (a sentence), or None when one can."""
    src, lib = os.environ.get('ROBY_SRC'), os.environ.get('ROBY_RUBYLIB')
    if not src or not lib:
        return ('no Roby from sources: ROBY_SRC and ROBY_RUBYLIB are not set '
                '(bench/README.md, "Roby from sources")')
    if shutil.which('ruby') is None:
        return 'no ruby'
    if not (pathlib.Path(src) / 'bin' / 'roby').is_file():
        return f'ROBY_SRC={src} has no bin/roby'
    probe = subprocess.run(
        ['ruby', '-e', 'require "roby"; require "roby/interface/v2"'], env=roby_env(),
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=120)
    if probe.returncode != 0:
        last = (probe.stderr.strip().splitlines() or ['(no output)'])[0]
        return f'ruby cannot load roby from ROBY_RUBYLIB: {last}'
    return None


def free_port():
    """Return a TCP port free on 127.0.0.1 now."""
    with socket.socket() as sock:
        sock.bind(('127.0.0.1', 0))
        return sock.getsockname()[1]


class RobyApp:
    """
    ``roby run --interface-versions=2 --port-v2=PORT`` of RiDemo in a directory of its own.

    ``host``, ``port``: the V2 interface; ``events_log()``: the events log it writes.
    """

    def __init__(self, workdir, ready_timeout=90.0):
        self.dir = pathlib.Path(workdir) / 'ri_demo'   # the directory's name gives RiDemo
        shutil.copytree(APP, self.dir)
        self.host, self.port = '127.0.0.1', free_port()
        self.output = self.dir / 'roby_run.txt'
        with self.output.open('wb') as out:
            self.proc = subprocess.Popen(
                ['ruby', str(pathlib.Path(os.environ['ROBY_SRC']) / 'bin' / 'roby'), 'run',
                 '--interface-versions=2', f'--port-v2={self.port}'],
                cwd=self.dir, env=roby_env(), stdin=subprocess.DEVNULL, stdout=out,
                stderr=subprocess.STDOUT, start_new_session=True)
        end = time.monotonic() + ready_timeout
        while 'ready' not in self.text():
            if self.proc.poll() is not None or time.monotonic() > end:
                self.stop()
                raise RuntimeError(f'roby run did not get ready: {self.text()[-2000:]}')
            time.sleep(0.2)

    def text(self):
        """Return what ``roby run`` printed so far."""
        return self.output.read_text(errors='replace')

    def events_log(self):
        """Return the events log of this run (logs/current/default-events.log)."""
        return self.dir / 'logs' / 'current' / 'default-events.log'

    def stop(self, timeout=30.0):
        """Stop Roby as Ctrl-C does (its log closed cleanly); kill it if it hangs."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


def listening_addresses(pid):
    """Return the (address, port) of every TCP socket process pid listens on (from /proc)."""
    inodes = set()
    for fd in pathlib.Path(f'/proc/{pid}/fd').iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith('socket:['):
            inodes.add(target[8:-1])
    found = []
    for table in ('tcp', 'tcp6'):
        for line in pathlib.Path(f'/proc/net/{table}').read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == '0A' and fields[9] in inodes:   # 0A: LISTEN
                address, port = fields[1].split(':')
                raw = bytes.fromhex(address)
                # /proc writes each 32-bit word in host (little-endian) order
                words = b''.join(raw[i:i + 4][::-1] for i in range(0, len(raw), 4))
                family = socket.AF_INET if table == 'tcp' else socket.AF_INET6
                found.append((socket.inet_ntop(family, words), int(port, 16)))
    return found
