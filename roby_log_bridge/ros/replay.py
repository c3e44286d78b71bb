# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The replay node: ``ros2 run roby_log_bridge replay --ros-args -p log_file:=LOG``.

Publishes a Roby log onto the contract topics at its log-time offsets scaled
by ``rate``, with the controls of ``ros2 bag play``: rate (changeable while
playing), loop, start offset, delay, playback duration / until, start paused,
pause / resume / toggle / play next / is_paused / get_rate services, set_rate
and seek topics, keyboard controls on a terminal, and /clock. The bridge is
the time source: its playback and timers run on the steady clock, never on
ROS time, so it also runs under ``use_sim_time:=true`` (where it may be the
only /clock source itself).
"""

import math
import sys
import threading
import time
from typing import Any, Optional

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult,
)
import rclpy.logging
from rclpy.impl.rcutils_logger import RcutilsLogger
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from ..errors import RobyLogError
from ..gc_pacing import streaming_gc
from ..logfile.reader import MAX_SEC
from ..playback.keyboard import HELP, Keyboard, on_a_terminal
from ..playback.player import LogClock, Player, Window
from .common import (
    BridgeNode, CONTRACT_PARAMETERS, contract_of, ContractPublishers, declare_parameters,
    descriptor, diagnostic_array, Finished, out_of_range, Parameters, run, steady_clock,
    warning_logger,
)
from . import discovery, summary
from .discovery import DiscoveryWait
from .publish import PublisherSink
from .summary import start_line, Tally

NAME = 'roby_log_bridge: replay'
MAX_RATE = 1000.0
MIN_SPACING = 0.0005
RATE_STEP = 1.1   # the up / down arrow keys
# past any log time (the time rule: seconds up to MAX_SEC): the end of a window
LOG_TIME_LIMIT = float(MAX_SEC + 1)
RATE = descriptor(
    'playback rate: log seconds per wall second; 0 = as fast as possible '
    '(a double or an integer)',
    ParameterType.PARAMETER_NOT_SET, read_only=False, dynamic_typing=True,
    floating_point_range=[FloatingPointRange(from_value=0.0, to_value=MAX_RATE)],
    integer_range=[IntegerRange(from_value=0, to_value=int(MAX_RATE), step=1)])


def _window_end(description: str) -> ParameterDescriptor:
    """Return the descriptor of a window end: at most LOG_TIME_LIMIT, negative: none."""
    return descriptor(description, ParameterType.PARAMETER_DOUBLE,
                      additional_constraints='negative: to the end',
                      floating_point_range=[FloatingPointRange(from_value=-math.inf,
                                                               to_value=LOG_TIME_LIMIT)])


PARAMETERS: Parameters = (
    ('log_file', '', descriptor('Roby event log to play', ParameterType.PARAMETER_STRING)),
    ('rate', 1.0, RATE),
    ('loop', False, descriptor('restart at the end of the log', ParameterType.PARAMETER_BOOL)),
    ('start_offset', 0.0, descriptor(
        'seconds into the log to start at', ParameterType.PARAMETER_DOUBLE,
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e9)])),
    ('start_paused', False, descriptor('start paused (see ~/resume, ~/play_next)',
                                       ParameterType.PARAMETER_BOOL)),
    ('delay', 0.0, descriptor(
        'wall seconds to wait before playing (each loop)', ParameterType.PARAMETER_DOUBLE,
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1e6)])),
    ('playback_duration', -1.0, _window_end(
        'log seconds to play from the start offset (negative: to the end)')),
    ('playback_until', -1.0, _window_end(
        'log time (seconds since the epoch) to play until (negative: to the end)')),
    ('min_spacing', MIN_SPACING, descriptor(
        'at a rate > 0, the fewest wall seconds between two publications, so that '
        'subscribers with a short history get the bursts of a log (0: exact log times)',
        ParameterType.PARAMETER_DOUBLE,
        floating_point_range=[FloatingPointRange(from_value=0.0, to_value=1.0)])),
    ('disable_keyboard_controls', False, descriptor(
        'no keyboard controls, even on a terminal', ParameterType.PARAMETER_BOOL)),
    ('publish_clock', False, descriptor('publish log time on /clock',
                                        ParameterType.PARAMETER_BOOL)),
    ('clock_frequency', 100.0, descriptor(
        '/clock publication frequency (Hz)', ParameterType.PARAMETER_DOUBLE,
        floating_point_range=[FloatingPointRange(from_value=0.1, to_value=10000.0)])),
    ('wait_for_subscribers', 0, descriptor(
        'before playing, wait for this many subscribers on <prefix>/events',
        ParameterType.PARAMETER_INTEGER,
        integer_range=[IntegerRange(from_value=0, to_value=1000, step=1)])),
    discovery.PARAMETER,
    summary.PARAMETER,
) + CONTRACT_PARAMETERS


class ReplayNode(BridgeNode):
    """Publishes one Roby log; ``finished`` and ``exit_code`` tell the main loop."""

    EXECUTABLE = 'replay'
    REQUIRED = '-p log_file:=LOG'
    PARAMETERS = PARAMETERS
    EXIT_STATUS = ('0 at the end of the log, or stopped by SIGINT or SIGTERM; 1 a damaged '
                   'log, or cycles left unpublished (each reported); 2 a usage error')

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('roby_replay', **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.exit_code = 0
        self.finished = Finished()
        if not p['log_file']:
            raise ValueError('parameter log_file is required')
        self.contract = contract_of(p)
        self.out = ContractPublishers(self, self.contract, p['qos_profile_overrides_path'],
                                      extra_topics=['/clock'])
        self.clock = LogClock(float(p['rate']), paused=p['start_paused'])
        window = Window(
            start_offset=p['start_offset'], delay=p['delay'], min_spacing=p['min_spacing'],
            duration=p['playback_duration'] if p['playback_duration'] >= 0 else None,
            until_ns=int(p['playback_until'] * 1e9) if p['playback_until'] >= 0 else None)
        self.quiet = p['quiet']
        self.tally = Tally(self.out.pubs, lateness=self._lateness)
        self.sink = PublisherSink(self.out, lambda: not self._stopping and self.context.ok(),
                                  on_published=self.tally.add)
        self.player = Player(p['log_file'], self.contract, self.clock, self.sink,
                             loop=p['loop'], window=window, on_loop=self._announce_loop,
                             on_error=self._cycle_failed, on_warning=warning_logger(self))
        self.log_file = p['log_file']
        self.wait_for = p['wait_for_subscribers']
        # an explicit count of subscribers to wait for replaces the discovery wait
        self._discovery = DiscoveryWait(self, self.out, p['discovery_wait']) \
            if not self.wait_for and p['discovery_wait'] > 0 else None
        self._summarized = False
        self.last_failure: Optional[str] = None
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.steady = steady_clock(self)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        if p['publish_clock']:
            self.clock_pub: Publisher = self.create_publisher(
                Clock, '/clock', self.out.qos('/clock', self.contract.clock_qos))
            self.create_timer(1.0 / p['clock_frequency'], self._publish_clock,
                              clock=self.steady)
        for name, handler in (('pause', self._srv_pause), ('resume', self._srv_resume),
                              ('toggle_paused', self._srv_toggle),
                              ('play_next', self._srv_play_next),
                              ('is_paused', self._srv_is_paused),
                              ('get_rate', self._srv_get_rate)):
            self.create_service(Trigger, f'~/{name}', handler)
        self.create_subscription(Float64, '~/set_rate', self._on_set_rate, 10)
        self.create_subscription(Time, '~/seek', self._on_seek, 10)
        self.keyboard: Optional[Keyboard] = None
        if not p['disable_keyboard_controls'] and on_a_terminal(sys.stdin):
            self.keyboard = Keyboard(sys.stdin.fileno(), self._on_key)
            self.get_logger().info(HELP)
        self._thread: Optional[threading.Thread] = None
        self._stopping = False
        self._waiting = self.create_timer(0.05, self._maybe_start, clock=self.steady)
        self._last_cycles = (0, self.steady.now())

    # -- playing -------------------------------------------------------------

    def _maybe_start(self) -> None:
        if self.wait_for and 'events' in self.contract \
                and not self.out.ready(self, 'events', self.wait_for):
            return
        if self._discovery is not None:
            if not self._discovery.settled():
                return
            self._info(self._discovery.outcome())
        self._waiting.cancel()
        self._info(start_line(f'playing {self.log_file} at rate {self.clock.rate:g}',
                              self.out.pubs))
        self.tally.start()
        self._thread = threading.Thread(target=self._play, name='roby-replay', daemon=True)
        self._thread.start()

    def _play(self) -> None:
        with streaming_gc():   # the node's policy: the Player leaves the collector alone
            self.player.run()
        if self._stopping or not self.context.ok():
            self.finished.set()   # a signal shut the context down: nothing to report
            return
        if self.player.state.note is not None:
            self.get_logger().warning(f'{self.log_file}: {self.player.state.note}')
        if self.player.state.error is not None:
            self.get_logger().error(str(self.player.state.error))
            self.exit_code = 1
        elif self.player.state.failed:
            self.exit_code = 1   # played to the end, but cycles were left out: reported
        closing = time.monotonic()
        try:
            self.sink.close()   # until subscribers acknowledged everything
        except Exception:  # noqa: BLE001 - the context went away meanwhile (a signal)
            pass
        if not self._stopping and self.context.ok():
            self._summarize(f'played {self.log_file}', time.monotonic() - closing)
        self.finished.set()

    def _lateness(self, stamp_ns: int) -> Optional[float]:
        """Return how late a message went out (s), None at rate 0 or paused."""
        if self.clock.rate == 0 or self.clock.paused:
            return None
        return self.clock.lateness(stamp_ns)

    def _info(self, text: str) -> None:
        if not self.quiet:
            self.get_logger().info(text)

    def _summarize(self, what: str, acked: Optional[float] = None,
                   logger: Optional[RcutilsLogger] = None) -> None:
        """Log the end summary once (not with ``quiet``)."""
        if self._summarized or self.quiet:
            return
        self._summarized = True
        (logger or self.get_logger()).info(self.tally.summary(what, acked))

    def _cycle_failed(self, err: RobyLogError) -> None:
        if self._stopping or not self.context.ok():
            return   # a signal shut the context down meanwhile
        self.last_failure = str(err)
        self.get_logger().error(self.last_failure)
        self._publish_diagnostics()

    def _announce_loop(self, loops: int) -> None:
        self.tally.gap()
        self.get_logger().info(f'end of {self.log_file}: restarting (loop {loops})')
        self._publish_diagnostics()

    def stop(self) -> None:
        """Stop playing, wait for the player thread, give the terminal back."""
        self._stopping = True
        self.player.stop()
        if self._thread is not None:
            self._thread.join(timeout=5)
        self._close_keyboard()

    def _close_keyboard(self) -> None:
        if self.keyboard is not None:
            self.keyboard.close()
            self.keyboard = None

    def destroy_node(self) -> None:
        """Destroy the node; the terminal gets its settings back in any case."""
        self._close_keyboard()
        name = self.get_logger().name
        super().destroy_node()
        if self._thread is not None:   # stopped before the end: said once the node is gone
            # (its /rosout publisher too: after a signal, publishing there would fail)
            self._summarize(f'stopped playing {self.log_file}',
                            logger=rclpy.logging.get_logger(name))

    # -- controls ------------------------------------------------------------

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        rates = [param.value for param in params if param.name == 'rate']
        for rate in rates:
            if (why := out_of_range(RATE, rate)) is not None:
                return SetParametersResult(successful=False, reason=f'rate {why}')
        for rate in rates:
            self.clock.set_rate(float(rate))
        return SetParametersResult(successful=True)

    def _srv_pause(self, request: Trigger.Request,
                   response: Trigger.Response) -> Trigger.Response:
        self.clock.pause()
        response.success, response.message = True, 'paused'
        return response

    def _srv_resume(self, request: Trigger.Request,
                    response: Trigger.Response) -> Trigger.Response:
        self.clock.resume()
        response.success, response.message = True, 'playing'
        return response

    def _srv_toggle(self, request: Trigger.Request,
                    response: Trigger.Response) -> Trigger.Response:
        if self.clock.paused:
            return self._srv_resume(request, response)
        return self._srv_pause(request, response)

    def _srv_play_next(self, request: Trigger.Request,
                       response: Trigger.Response) -> Trigger.Response:
        response.success = self.clock.step()
        response.message = 'next message released' if response.success \
            else 'play_next works only while paused'
        return response

    def _srv_is_paused(self, request: Trigger.Request,
                       response: Trigger.Response) -> Trigger.Response:
        response.success = self.clock.paused
        response.message = 'paused' if self.clock.paused else 'playing'
        return response

    def _srv_get_rate(self, request: Trigger.Request,
                      response: Trigger.Response) -> Trigger.Response:
        response.success, response.message = True, repr(self.clock.rate)
        return response

    def _set_rate(self, rate: float) -> SetParametersResult:
        """Set the ``rate`` parameter (checked as ``ros2 param set`` is); return the result."""
        result = self.set_parameters([Parameter('rate', value=rate)])[0]
        if not result.successful:
            self.get_logger().warning(f'rate {rate!r} refused: {result.reason}')
        return result

    def _on_set_rate(self, msg: Float64) -> None:
        self._set_rate(msg.data)

    def _on_seek(self, msg: Time) -> None:
        target = msg.sec * 1_000_000_000 + msg.nanosec
        self.get_logger().info(f'seeking to log time {target / 1e9:.6f}')
        self.tally.gap()
        self.player.seek(target)

    def _on_key(self, action: str) -> None:
        if action == 'toggle_paused':
            self.clock.resume() if self.clock.paused else self.clock.pause()
        elif action == 'play_next':
            self.clock.step()
        else:
            rate = self.clock.rate * RATE_STEP if action == 'faster' \
                else self.clock.rate / RATE_STEP
            self._set_rate(min(rate, MAX_RATE))
        self.get_logger().info(f"{'paused' if self.clock.paused else 'playing'}, "
                               f'rate {self.clock.rate:.3g}')

    # -- clock and health ----------------------------------------------------

    def _publish_clock(self) -> None:
        now = self.clock.now()
        if now is not None:
            msg = Clock()
            msg.clock.sec, msg.clock.nanosec = divmod(now, 1_000_000_000)
            self.clock_pub.publish(msg)

    def _publish_diagnostics(self) -> None:
        state = self.player.state
        steady = self.steady.now()
        cycles, then = self._last_cycles
        dt = (steady - then).nanoseconds / 1e9
        rate = (state.cycles - cycles) / dt if dt > 0 else 0.0
        self._last_cycles = (state.cycles, steady)
        if state.error is not None:
            level, message = DiagnosticStatus.ERROR, f'error: {state.error}'
        elif self.last_failure is not None:
            level, message = DiagnosticStatus.ERROR, f'error: {self.last_failure}'
        elif state.finished:
            level, message = DiagnosticStatus.OK, 'finished'
        else:
            level = DiagnosticStatus.OK
            message = 'paused' if self.clock.paused else (
                'playing' if self._thread is not None else
                'waiting for subscribers' if self._discovery is None else
                'waiting for discovery')
        position = (state.position_ns - state.origin_ns) / 1e9 \
            if state.position_ns is not None and state.origin_ns is not None else 0.0
        values = {'log_file': self.log_file, 'position': f'{position:.6f}',
                  'log_time': f'{(state.position_ns or 0) / 1e9:.6f}',
                  'cycle': str(state.cycles), 'cycles_per_s': f'{rate:.1f}',
                  'messages_published': str(state.published), 'lag': f'{state.last_lag:.6f}',
                  'errors': str(state.failed + (state.error is not None)),
                  'warnings': str(state.warnings),
                  'rate': str(self.clock.rate), 'paused': str(self.clock.paused).lower(),
                  'loops': str(state.loops)}
        self.diag_pub.publish(diagnostic_array(self.get_clock().now(), level, NAME, message,
                                               self.log_file, values))


def main(args: Optional[list[str]] = None, interrupted: int = 0) -> int:
    """Run the replay node until the end of the log (or a signal); return the exit code."""
    return run(ReplayNode, args, interrupted)
