# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The tail node: ``ros2 run roby_log_bridge tail --ros-args -p path:=LOG_OR_DIR``.

Publishes every cycle of a log as soon as Roby has written it completely,
following a file or the newest log of a directory (``path``), or Roby's log
server (``server`` = HOST[:PORT]). Runs until stopped: bad input (a damaged
file, a lying server, a cycle that cannot be mapped or published) is
reported on the node's log and /diagnostics (``errors``, level ERROR, the
line naming the file and offset or HOST:PORT) and following goes on.
"""

import threading
import time
from typing import Any, Optional, Union

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterType
import rclpy.logging

from ..live.address import parse_address
from ..errors import one_line
from ..gc_pacing import streaming_gc
from ..live import LogFollower, NewLog, ServerSource, Status
from ..live.server import DEFAULT_PORT
from ..logfile.reader import Cycle
from ..mapping import Mapper
from ..playback.player import unpublished
from .common import (
    BridgeNode, CONTRACT_PARAMETERS, contract_of, ContractPublishers, declare_parameters,
    descriptor, diagnostic_array, Finished, Parameters, run, steady_clock, ThreadLog,
)
from . import discovery, summary
from .discovery import DiscoveryWait
from .publish import PublisherSink
from .summary import start_line, Tally

NAME = 'roby_log_bridge: tail'
ERROR_STATES = ('error', 'damaged', 'disconnected')


PARAMETERS: Parameters = (
    ('path', '', descriptor('log file or Roby log directory to follow',
                            ParameterType.PARAMETER_STRING)),
    ('server', '', descriptor("Roby log server HOST[:PORT], [IPV6][:PORT] or IPV6 "
                              "(instead of 'path')",
                              ParameterType.PARAMETER_STRING)),
    ('poll_period', 0.05, descriptor(
        'longest wait between two looks at the file (inotify wakes up earlier)',
        ParameterType.PARAMETER_DOUBLE,
        floating_point_range=[FloatingPointRange(from_value=0.001, to_value=10.0)])),
    ('wait_for_subscribers', 0, descriptor(
        'before reading, wait for this many subscribers on <prefix>/events (nothing '
        'is lost meanwhile: the log is read from its start)',
        ParameterType.PARAMETER_INTEGER,
        integer_range=[IntegerRange(from_value=0, to_value=1000, step=1)])),
    discovery.PARAMETER,
    summary.PARAMETER,
) + CONTRACT_PARAMETERS


def make_source(path: str, server: str, poll: float) -> Union[LogFollower, ServerSource]:
    """Return the live source for the parameters (a follower or a server client)."""
    if server and path:
        raise ValueError(f"give parameter 'path' or 'server', not both (path {path!r}, "
                         f"server {server!r})")
    if server:
        try:
            return ServerSource(*parse_address(server, DEFAULT_PORT))
        except ValueError as exc:
            raise ValueError(f"parameter 'server': {exc}") from None
    if not path:
        raise ValueError("parameter 'path' or 'server' is required")
    return LogFollower(path, poll=poll)


class TailNode(BridgeNode):
    """Publishes cycles as they appear; ``finished`` only after a stop."""

    EXECUTABLE = 'tail'
    REQUIRED = '-p path:=LOG_OR_DIR | -p server:=HOST[:PORT]'
    PARAMETERS = PARAMETERS
    EXIT_STATUS = ('0 stopped by SIGINT or SIGTERM (it runs until then: bad input is '
                   'reported and following goes on); 1 following cannot go on; 2 a usage '
                   'error')

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('roby_tail', **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.source = make_source(p['path'], p['server'], p['poll_period'])
        self.source_name = p['server'] or p['path']
        self._server = p['server']
        self.wait_for = p['wait_for_subscribers']
        self.contract = contract_of(p)
        self.out = ContractPublishers(self, self.contract, p['qos_profile_overrides_path'])
        self.quiet = p['quiet']
        self.tally = Tally(self.out.pubs)
        self.sink = PublisherSink(self.out, lambda: not self._stop and self.context.ok(),
                                  on_published=self.tally.add)
        # an explicit count of subscribers to wait for replaces the discovery wait
        self._discovery = DiscoveryWait(self, self.out, p['discovery_wait']) \
            if not self.wait_for and p['discovery_wait'] > 0 else None
        self.exit_code = 0
        self.finished = Finished()
        self.state = 'starting'
        self.detail = ''
        self.log = ''
        self.logs = 0
        self.cycles = 0
        self.published = 0
        self.errors = 0
        self.warnings = 0
        self.lag = 0.0
        self._stop = False
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady_clock(self))
        self._say = ThreadLog(self)   # what the follower thread logs
        self._thread = threading.Thread(target=self._follow, name='roby-tail', daemon=True)
        self._thread.start()

    def _follow(self) -> None:
        try:
            self._wait_to_start()
            self._read()
        except Exception as exc:  # noqa: BLE001 - a stopped context ends the thread
            if not self._stop and self.context.ok():
                self._say.error(str(exc))
                self.exit_code = 1
                self.finished.set()

    def _wait_to_start(self) -> None:
        """Wait for the subscribers asked for, or for discovery (a signal may stop it)."""
        if self.wait_for and 'events' in self.contract:
            self.state = 'waiting for subscribers'
            while not self._stop and not self.out.ready(self, 'events', self.wait_for):
                time.sleep(0.02)
        elif self._discovery is not None:
            self.state = 'waiting for discovery'
            while not self._stop and not self._discovery.settled():
                time.sleep(0.02)
            self._info(self._discovery.outcome())

    def _read(self) -> None:
        """Publish what the source gives until stopped."""
        mapper = Mapper(self.contract)
        kind = 'server' if self._server else 'path'
        self._info(start_line(f'reading {kind} {self.source_name}', self.out.pubs))
        self.tally.start()
        with streaming_gc():
            for item in self.source.items(lambda: self._stop):
                if isinstance(item, Cycle):
                    self._publish_cycle(mapper, item)
                elif isinstance(item, NewLog):
                    mapper = Mapper(self.contract, source=item.name)
                    self.tally.gap()
                    self.log, self.logs = item.name, self.logs + 1
                    self._say.info(one_line(f'following {item.name} ({item.reason})'))
                    self._on_status(Status('following', f'{item.reason}: {item.name}'))
                elif isinstance(item, Status):
                    self._on_status(item)

    def _publish_cycle(self, mapper: Mapper, cycle: Cycle) -> None:
        """Publish one cycle; what fails in it is reported, the next cycle comes anyway."""
        failure: Optional[Exception] = None
        what = 'cycle'
        try:
            outs = mapper.map_cycle(cycle)
        except Exception as exc:  # noqa: BLE001 - one cycle never stops the bridge
            failure, outs = exc, []
        warnings = mapper.take_warnings()
        self.warnings += len(warnings)
        for warning in warnings:
            self._say.warning(str(warning))
        try:
            self.sink.write(outs)
        except Exception as exc:  # noqa: BLE001 - reported below, once per cycle
            if self._stop or not self.context.ok():
                raise
            failure, what = failure or exc, 'some messages'
        finally:
            self.published = self.sink.published
        if failure is not None:
            err = unpublished(self.log or self.source_name, cycle, failure, what)
            self._on_status(Status('error', str(err)))
            return
        self.cycles += 1
        if cycle.messages:
            self.lag = time.time() - cycle.messages[-1].time
        if self.state == 'error':   # back to normal after a bad cycle
            self.state, self.detail = 'following', ''

    def _on_status(self, item: Status) -> None:
        """Take a source's state change: log what went wrong, count errors, publish."""
        if item.state in ('error', 'damaged'):
            self.errors += 1
            self._say.error(item.detail)
        elif item.state == 'disconnected' and self.state != 'disconnected':
            self._say.warning(item.detail)
        elif item.state == 'waiting':
            self._say.info(item.detail)
        self.state, self.detail = item.state, item.detail
        self._publish_diagnostics()

    def stop(self) -> None:
        """Stop following and wait for the thread."""
        self._stop = True
        self._say.stop()
        self._thread.join(timeout=5)

    def destroy_node(self) -> None:
        """Destroy the node, then log the end summary (unless ``quiet``)."""
        name = self.get_logger().name
        super().destroy_node()
        if not self.quiet:   # once the node is gone: after a signal, /rosout would fail
            rclpy.logging.get_logger(name).info(
                self.tally.summary(f'stopped reading {self.source_name}'))

    def _info(self, text: str) -> None:
        if not self.quiet:
            self._say.info(text)

    def _publish_diagnostics(self) -> None:
        level = DiagnosticStatus.ERROR if self.state in ERROR_STATES else DiagnosticStatus.OK
        values = {'source': self.source_name, 'state': self.state, 'log': self.log,
                  'logs': str(self.logs), 'cycles': str(self.cycles),
                  'messages_published': str(self.published), 'errors': str(self.errors),
                  'warnings': str(self.warnings),
                  'lag': f'{self.lag:.6f}'}
        msg = diagnostic_array(self.get_clock().now(), level, NAME, self.detail or self.state,
                               self.source_name, values)
        try:
            self.diag_pub.publish(msg)
        except Exception:  # noqa: BLE001 - called from the follower thread at shutdown
            pass


def main(args: Optional[list[str]] = None, interrupted: int = 0) -> int:
    """Run the tail node until a signal; return the exit code."""
    return run(TailNode, args, interrupted)
