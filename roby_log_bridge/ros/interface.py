# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
The interface node: ``ros2 run roby_log_bridge interface --ros-args -p port:=20203``.

Connects to a Roby app's remote interface (V2, ``roby run --v2``) and
publishes what it pushes: its jobs on <prefix>/jobs (latched, one status per
job, at every job progress), its exceptions on <prefix>/job_exceptions and
its notifications on <prefix>/notifications (msg_defs/topics.json,
``interface_topics``). With ``commands:=true`` it also offers
``~/start_job`` and ``~/kill_job`` (``rcl_interfaces/srv/SetParameters``:
typed action arguments, no interface package of our own). Off by default:
anyone on the DDS domain could otherwise start and kill Roby's jobs.
While Roby is away the node retries every ``reconnect_period``.
"""

import threading
from typing import Any, Iterable, Optional, Sequence, Union

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (
    FloatingPointRange, IntegerRange, Parameter, ParameterType, ParameterValue,
    SetParametersResult,
)
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import parameter_value_to_python
from rclpy.publisher import Publisher

from ..live.address import server_address
from ..errors import InterfaceError, one_line
from ..interface import (
    ExceptionReport, JobProgress, Notification, RobyInterface, to_json,
)
from ..interface.job_view import exception_status, JobView, notification_status, Status
from ..mapping.contract import interface_topics
from .common import BridgeNode, declare_parameters, descriptor, diagnostic_array, Finished, \
    Parameters, run, steady_clock, ThreadLog
from .publish import publish_reliably
from .qos import qos_profile

NAME = 'roby_log_bridge: interface'

PARAMETERS: Parameters = (
    ('host', 'localhost', descriptor("host of Roby's remote interface (V2)",
                                     ParameterType.PARAMETER_STRING)),
    ('port', 20203, descriptor("port of Roby's V2 interface (roby run --v2: 20203)",
                               ParameterType.PARAMETER_INTEGER,
                               integer_range=[IntegerRange(from_value=1, to_value=65535,
                                                           step=1)])),
    ('timeout', 10.0, descriptor('longest wait for a connection or a reply from Roby (s)',
                                 ParameterType.PARAMETER_DOUBLE,
                                 floating_point_range=[FloatingPointRange(
                                     from_value=0.1, to_value=600.0)])),
    ('reconnect_period', 1.0, descriptor('wait between two connection attempts (s)',
                                         ParameterType.PARAMETER_DOUBLE,
                                         floating_point_range=[FloatingPointRange(
                                             from_value=0.05, to_value=600.0)])),
    ('commands', False, descriptor(
        'offer ~/start_job and ~/kill_job: anyone on the DDS domain can then command Roby',
        ParameterType.PARAMETER_BOOL)),
    ('wait_for_subscribers', 0, descriptor(
        'before connecting, wait for this many subscribers on each of the topics (what '
        'Roby pushes before them would be lost: only <prefix>/jobs is latched)',
        ParameterType.PARAMETER_INTEGER,
        integer_range=[IntegerRange(from_value=0, to_value=1000, step=1)])),
    ('topic_prefix', '/roby', descriptor('prefix of the topics',
                                         ParameterType.PARAMETER_STRING)),
)
# the parameter of ~/start_job that names the action (the others are its arguments)
ACTION = 'action'


def diagnostic_status(status: Status, hardware_id: str) -> DiagnosticStatus:
    """Return the DiagnosticStatus of a job_view Status."""
    return DiagnosticStatus(level=bytes([status.level]), name=status.name,
                            message=status.message, hardware_id=hardware_id,
                            values=[KeyValue(key=k, value=v) for k, v in status.values.items()])


def python_value(name: str, value: ParameterValue) -> Any:
    """Return the Python value of a ParameterValue (a ValueError for what Roby cannot take)."""
    if value.type in (ParameterType.PARAMETER_NOT_SET, ParameterType.PARAMETER_BYTE_ARRAY):
        kind = 'no value' if value.type == ParameterType.PARAMETER_NOT_SET else 'a byte array'
        raise ValueError(f'argument {name!r} has {kind}: give a bool, integer, double, '
                         'string or an array of them')
    return parameter_value_to_python(value)


def job_request(parameters: Sequence[Parameter]) -> tuple[str, dict[str, Any]]:
    """Return (action, arguments) of a ~/start_job request: ``action`` and the rest by name."""
    given: dict[str, Any] = {}
    for p in parameters:
        if not p.name:
            raise ValueError('a parameter has no name')
        if p.name in given:
            raise ValueError(f'parameter {p.name!r} is given twice')
        given[p.name] = python_value(p.name, p.value)
    action = given.pop(ACTION, None)
    if not isinstance(action, str) or not action:
        raise ValueError(f"give the action's name as the string parameter {ACTION!r}")
    return action, given


class InterfaceNode(BridgeNode):
    """Publishes Roby's jobs, exceptions and notifications; commands them if allowed."""

    EXECUTABLE = 'interface'
    REQUIRED = '[-p host:=HOST] [-p port:=PORT]'
    PARAMETERS = PARAMETERS
    EXIT_STATUS = ('0 stopped by SIGINT or SIGTERM (it runs until then: Roby away or quitting '
                   'is reported and waited for); 2 a usage error')

    def __init__(self, **kwargs: Any) -> None:
        super().__init__('roby_interface', **kwargs)
        p = declare_parameters(self, PARAMETERS)
        self.host, self.port = p['host'], p['port']
        self.address = server_address(self.host, self.port)
        self.hardware_id = f'roby interface {self.address}'
        self.timeout, self.period = p['timeout'], p['reconnect_period']
        self.commands = p['commands']
        self.wait_for = p['wait_for_subscribers']
        topics = interface_topics(p['topic_prefix'])
        self.pubs: dict[str, Publisher] = {
            key: self.create_publisher(DiagnosticArray, t.name, qos_profile(t.qos))
            for key, t in topics.items()}
        self.view = JobView()
        self.exit_code = 0
        self.finished = Finished()
        self.state, self.detail = 'connecting', ''
        self.connections = 0
        self.errors = 0
        self._client: Optional[RobyInterface] = None
        self._lock = threading.Lock()          # the view and the client
        self._stop = threading.Event()
        self.diag_pub = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady_clock(self))
        if self.commands:
            self.create_service(SetParameters, '~/start_job', self._start_job)
            self.create_service(SetParameters, '~/kill_job', self._kill_job)
        self._say = ThreadLog(self)
        self._thread = threading.Thread(target=self._connect_loop, name='roby-interface',
                                        daemon=True)
        self._thread.start()

    # -- the connection

    def _connect_loop(self) -> None:
        """Connect, follow Roby until the connection ends, wait, connect again."""
        if self.wait_for:
            self.state = 'waiting for subscribers'
            while not self._stop.is_set() and any(
                    pub.get_subscription_count() < self.wait_for for pub in self.pubs.values()):
                self._stop.wait(0.02)
        while not self._stop.is_set():
            client = RobyInterface(self.host, self.port, timeout=self.timeout)
            client.on_message(self._on_message, [JobProgress, ExceptionReport, Notification])
            with self._lock:   # the jobs of the Roby connected to (a restarted one counts anew)
                self.view = JobView()
            try:
                client.connect()
                jobs = client.jobs()
            except InterfaceError as exc:
                client.close()
                self._set_state('disconnected', str(exc))
                self._stop.wait(self.period)
                continue
            with self._lock:
                self.view.seed(jobs)
                self._client = client
            self.connections += 1
            self._publish_jobs()
            self._set_state('connected', f'{len(client.actions())} actions, '
                                         f'{len(jobs)} jobs running')
            while not self._stop.is_set() and client.error is None:
                self._stop.wait(0.1)
            with self._lock:
                self._client = None
            error = client.error
            client.close()
            if error is not None and not self._stop.is_set():
                self._set_state('disconnected', str(error))
                self._stop.wait(self.period)

    def _set_state(self, state: str, detail: str) -> None:
        """Log a change of the connection's state (once, not at every retry)."""
        if (state, detail) != (self.state, self.detail):
            (self._say.info if state == 'connected' else self._say.warning)(
                one_line(f'{state}: {detail}'))
        self.state, self.detail = state, detail
        self._publish_diagnostics()

    # -- what Roby pushes (called in the client's reader thread)

    def _on_message(self, message: Union[JobProgress, ExceptionReport, Notification]) -> None:
        if isinstance(message, JobProgress):
            with self._lock:
                self.view.update(message)
            self._publish_jobs()
        elif isinstance(message, ExceptionReport):
            self._publish('job_exceptions', exception_status(message))
        else:
            self._publish('notifications', notification_status(message))

    def _array(self, statuses: Iterable[Status]) -> DiagnosticArray:
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.status = [diagnostic_status(s, self.hardware_id) for s in statuses]
        return msg

    def _publish_jobs(self) -> None:
        with self._lock:   # one array at a time: the latched topic ends with the last view
            self.pubs['jobs'].publish(self._array(self.view.statuses()))

    def _publish(self, key: str, status: Status) -> None:
        try:
            publish_reliably(self.pubs[key], self._array([status]), timeout=1.0)
        except Exception as exc:  # noqa: BLE001 - one lost message never stops the node
            self.errors += 1
            self._say.error(one_line(f'{key}: not published: {exc}'))

    # -- commands (when the parameter commands is true)

    def _connected(self) -> RobyInterface:
        with self._lock:
            client = self._client
        if client is None:
            raise ValueError(f'not connected to Roby at {self.address} ({self.state}: '
                             f'{self.detail})')
        return client

    def _start_job(self, request: SetParameters.Request,
                   response: SetParameters.Response) -> SetParameters.Response:
        result = SetParametersResult(successful=False)
        try:
            action, arguments = job_request(request.parameters)
            client = self._connected()
            model = client.action(action)
            if model is None:
                raise ValueError(f'Roby has no action {action!r} (it has '
                                 f"{', '.join(a.name for a in client.actions())})")
            job_id = client.start_job(action, **arguments)
            result.successful, result.reason = True, str(job_id)
            self._say.info(one_line(f'started job {job_id}: {action} {to_json(arguments)}'))
            missing = [a.name for a in model.arguments
                       if a.required and a.name not in arguments]
            if missing:   # Roby takes the job and fails its planning: say it now
                self._say.warning(one_line(
                    f"job {job_id}: {action} lacks its required argument(s) "
                    f"{', '.join(missing)}: Roby will fail its planning"))
        except (ValueError, InterfaceError) as exc:
            result.reason = one_line(str(exc))
        response.results = [result]
        return response

    def _kill_job(self, request: SetParameters.Request,
                  response: SetParameters.Response) -> SetParameters.Response:
        result = SetParametersResult(successful=False)
        try:
            values = {p.name: python_value(p.name, p.value) for p in request.parameters}
            job_id = values.get('job_id')
            if set(values) != {'job_id'} or not isinstance(job_id, int) \
                    or isinstance(job_id, bool):
                raise ValueError("give the job's id as the integer parameter 'job_id', "
                                 'and nothing else')
            if self._connected().kill_job(job_id):
                result.successful = True
                self._say.info(f'killed job {job_id}')
            else:
                result.reason = f'Roby has no job {job_id}'
        except (ValueError, InterfaceError) as exc:
            result.reason = one_line(str(exc))
        response.results = [result]
        return response

    # -- the node's own status

    def stop(self) -> None:
        """Close the connection and wait for the thread."""
        self._stop.set()
        self._say.stop()
        self._thread.join(timeout=self.timeout + 5)

    def _publish_diagnostics(self) -> None:
        level = DiagnosticStatus.OK if self.state == 'connected' else DiagnosticStatus.WARN
        with self._lock:
            jobs = len(self.view.statuses())
        values = {'server': self.address, 'state': self.state, 'jobs': str(jobs),
                  'connections': str(self.connections), 'errors': str(self.errors),
                  'commands': 'on' if self.commands else 'off'}
        msg = diagnostic_array(self.get_clock().now(), level, NAME, self.detail or self.state,
                               self.address, values)
        try:
            self.diag_pub.publish(msg)
        except Exception:  # noqa: BLE001 - called from the connection thread at shutdown
            pass


def main(args: Optional[list[str]] = None, interrupted: int = 0) -> int:
    """Run the interface node until a signal; return the exit code."""
    return run(InterfaceNode, args, interrupted)
