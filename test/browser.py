# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
A real browser for the tests: Debian's headless chromium.

It is driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``:
JSON messages ended by NUL on fds 3/4), so no websocket library and no driver
binary are needed.

``python test/browser.py PAGE.html OUT.png [WIDTH HEIGHT]`` takes a screenshot
and prints the load figures.
"""

import base64
import json
import os
import pathlib
import select
import shutil
import subprocess
import sys
import tempfile
import time


def chromium_path():
    """Return Debian's chromium (installed by scripts/setup.sh), or None."""
    return shutil.which('chromium') or shutil.which('chromium-browser')


class Browser:
    """One headless chromium with one page; console errors are collected."""

    def __init__(self, width=1400, height=900, timeout=60):
        self.timeout = timeout
        self.profile = tempfile.mkdtemp(prefix='timeline-chromium-')
        to_child, self._out = os.pipe()     # we write, chromium reads on fd 3
        self._in, from_child = os.pipe()    # chromium writes on fd 4, we read

        def fds():
            os.dup2(to_child, 3)
            os.dup2(from_child, 4)

        self.proc = subprocess.Popen(
            [chromium_path(), '--headless=new', '--no-sandbox', '--disable-gpu',
             '--remote-debugging-pipe', '--no-first-run', '--no-default-browser-check',
             '--disable-dev-shm-usage', '--disable-extensions', '--hide-scrollbars',
             f'--user-data-dir={self.profile}', f'--window-size={width},{height}',
             'about:blank'],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(3, 4), preexec_fn=fds)
        os.close(to_child)
        os.close(from_child)
        self._buf = b''
        self._next = 0
        self.events = []
        target = self.call('Target.createTarget', {'url': 'about:blank'})['targetId']
        self.session = self.call('Target.attachToTarget',
                                 {'targetId': target, 'flatten': True})['sessionId']
        for domain in ('Runtime', 'Log', 'Page'):
            self.call(f'{domain}.enable', session=True)
        self.call('Emulation.setDeviceMetricsOverride',
                  {'width': width, 'height': height, 'deviceScaleFactor': 1,
                   'mobile': False}, session=True)

    def close(self):
        """Stop the browser (asked first, killed if it does not quit) and remove its profile."""
        try:
            self.timeout = 5
            self.call('Browser.close')
        except (EOFError, OSError, TimeoutError, RuntimeError):
            pass   # it quit before answering
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._out)
        os.close(self._in)
        shutil.rmtree(self.profile, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _read(self, deadline):
        while b'\0' not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._in], [], [], left)[0]:
                raise TimeoutError('chromium did not answer in time')
            chunk = os.read(self._in, 1 << 20)
            if not chunk:
                raise EOFError('chromium closed the DevTools pipe')
            self._buf += chunk
        raw, self._buf = self._buf.split(b'\0', 1)
        return json.loads(raw)

    def call(self, method, params=None, session=False):
        """Send one command and return its result (events seen meanwhile are kept)."""
        self._next += 1
        msg = {'id': self._next, 'method': method, 'params': params or {}}
        if session:
            msg['sessionId'] = self.session
        os.write(self._out, json.dumps(msg).encode() + b'\0')
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read(deadline)
            if reply.get('id') == self._next:
                if 'error' in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply['result']
            self.events.append(reply)

    def wait_event(self, method):
        """Wait for an event of the page (or return it if it came already)."""
        deadline = time.monotonic() + self.timeout
        while True:
            for e in self.events:
                if e.get('method') == method:
                    self.events.remove(e)
                    return e
            self.events.append(self._read(deadline))

    def load(self, path):
        """Open a local file; return the seconds until its load event."""
        began = time.monotonic()
        self.call('Page.navigate', {'url': pathlib.Path(path).resolve().as_uri()},
                  session=True)
        self.wait_event('Page.loadEventFired')
        return time.monotonic() - began

    def evaluate(self, expression):
        """Return the value of a JavaScript expression in the page (promises awaited)."""
        result = self.call('Runtime.evaluate', {'expression': expression,
                                                'returnByValue': True, 'awaitPromise': True},
                           session=True)
        if 'exceptionDetails' in result:
            raise RuntimeError(f"page error: {result['exceptionDetails']}")
        return result['result'].get('value')

    def errors(self):
        """Return the console errors and uncaught exceptions of the page so far."""
        out = []
        for e in self.events:
            method, params = e.get('method'), e.get('params', {})
            if method == 'Runtime.exceptionThrown':
                details = params['exceptionDetails']
                out.append(details.get('exception', {}).get('description')
                           or details.get('text', 'exception'))
            elif method == 'Runtime.consoleAPICalled' and params.get('type') in (
                    'error', 'assert', 'warning'):
                out.append(' '.join(str(a.get('value', a.get('description')))
                                    for a in params.get('args', [])))
            elif method == 'Log.entryAdded' and params['entry'].get('level') in (
                    'error', 'warning'):
                out.append(params['entry'].get('text'))
        return out

    def screenshot(self, path):
        """Write a PNG of the page as it is shown."""
        data = self.call('Page.captureScreenshot', {'format': 'png'}, session=True)['data']
        pathlib.Path(path).write_bytes(base64.b64decode(data))


# the page's first frame, in ms after navigation start
FIRST_FRAME = 'new Promise(r => requestAnimationFrame(() => r(performance.now())))'


def main(argv):
    """Screenshot a page; print its size, load time and first frame."""
    page, out = argv[0], argv[1]
    width, height = (int(argv[2]), int(argv[3])) if len(argv) > 3 else (1400, 900)
    with Browser(width, height) as browser:
        seconds = browser.load(page)
        frame = browser.evaluate(FIRST_FRAME)
        browser.screenshot(out)
        print(f'{page}: {os.path.getsize(page):,} bytes, load event after {seconds:.2f} s, '
              f'first frame at {frame / 1000:.2f} s, console errors: {browser.errors()}')


if __name__ == '__main__':
    main(sys.argv[1:])
