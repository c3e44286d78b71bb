# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""
What Roby's interface pushes, as the statuses of the interface node's topics (no rclpy).

``JobView`` follows the jobs from ``jobs()`` and each ``JobProgress`` and
gives one status per job (the ``jobs`` topic of msg_defs/topics.json's
``interface_topics``); ``exception_status`` and ``notification_status``
give the statuses of the other two. A status is a plain ``Status``: the
node makes the DiagnosticStatus of it.
"""

from dataclasses import dataclass, field
import json
from typing import Any

from . import ExceptionReport, JobInfo, JobProgress, Notification, Task, to_json
from .protocol import ActionModel

# DiagnosticStatus levels (diagnostic_msgs), as plain numbers: the core has no rclpy
OK, WARN, ERROR = 0, 1, 2
# Roby's Interface.terminal_state?, 'finalized' aside: the job's result
RESULTS = ('success', 'failed', 'planning_failed', 'finished')
ERROR_STATES = ('failed', 'planning_failed')
# finalized jobs kept in the view (Roby's jobs forgets them at once)
KEPT_FINALIZED = 100


@dataclass(frozen=True)
class Status:
    """One status of an interface topic: DiagnosticStatus' fields, values in order."""

    level: int
    name: str
    message: str
    values: dict[str, str]


def _json(value: Any) -> str:
    return json.dumps(to_json(value), ensure_ascii=False)


def _task_id(task: Any) -> str:
    return str(task.id) if isinstance(task, Task) else ''


@dataclass
class _Job:
    job_id: int
    action: str = ''
    arguments: Any = None
    task_id: str = ''
    job_name: str = ''
    states: list[str] = field(default_factory=list)
    state: str = ''

    def take_job_task(self, task: Any) -> None:
        """Read the action and its arguments from the job task (a ``Roby::Actions::Task``)."""
        if not isinstance(task, Task):
            return
        model = task.arguments.get('action_model')
        if isinstance(model, ActionModel):
            self.action = str(model.name)
        if 'action_arguments' in task.arguments:
            self.arguments = task.arguments['action_arguments']

    @property
    def result(self) -> str:
        return next((s for s in self.states if s in RESULTS), '')

    @property
    def level(self) -> int:
        if any(s in ERROR_STATES for s in self.states):
            return ERROR
        if 'lost' in self.states:
            return WARN
        if 'dropped' in self.states and \
                not any(s in RESULTS for s in self.states[:self.states.index('dropped')]):
            return WARN
        return OK

    def status(self) -> Status:
        return Status(self.level, f'roby: job {self.job_id}', self.state, {
            'job_id': str(self.job_id), 'action': self.action, 'state': self.state,
            'result': self.result, 'arguments': _json(self.arguments if self.arguments
                                                      is not None else {}),
            'task_id': self.task_id, 'job_name': self.job_name,
            'states': json.dumps(self.states)})


class JobView:
    """Every job the interface told of, by job id; finalized ones up to KEPT_FINALIZED."""

    def __init__(self) -> None:
        self._jobs: dict[int, _Job] = {}
        self._finalized: list[int] = []

    def seed(self, jobs: dict[int, JobInfo]) -> None:
        """Take Roby's ``jobs()`` (after connecting): the jobs running before we came."""
        for job_id, info in jobs.items():
            job = self._jobs.setdefault(job_id, _Job(job_id))
            job.take_job_task(info.task)
            job.task_id = _task_id(info.placeholder) or job.task_id
            if not job.states:
                job.state = info.state
                job.states.append(info.state)

    def update(self, progress: JobProgress) -> None:
        """Take one job progress: a state, and what ``monitored`` and ``replaced`` add."""
        job = self._jobs.setdefault(progress.job_id, _Job(progress.job_id))
        job.job_name = progress.job_name or job.job_name
        job.states.append(progress.kind)
        if progress.kind == 'replaced':   # not a state: a new task for the same job
            job.task_id = _task_id(progress.extra[0] if progress.extra else None) \
                or job.task_id
            return
        job.state = progress.kind
        if progress.kind == 'monitored' and len(progress.extra) >= 2:
            job.task_id = _task_id(progress.extra[0]) or job.task_id
            job.take_job_task(progress.extra[1])
        if progress.kind == 'finalized' and job.job_id not in self._finalized:
            self._finalized.append(job.job_id)
            while len(self._finalized) > KEPT_FINALIZED:
                self._jobs.pop(self._finalized.pop(0), None)

    def statuses(self) -> list[Status]:
        """Return one status per job, in job id order."""
        return [self._jobs[job_id].status() for job_id in sorted(self._jobs)]


def exception_status(report: ExceptionReport) -> Status:
    """Return the status of an exception Roby's interface pushed."""
    error, task = report.error, report.failed_task
    class_name = str(error.class_name) if error is not None else ''
    message = str(error.message) if error is not None else repr(report.exception)
    first = (message.strip().splitlines() or [''])[0].strip()
    level = {'fatal': ERROR, 'nonfatal': WARN, 'handled': OK}.get(report.kind, ERROR)
    return Status(level, f'roby: {class_name or "exception"}', first, {
        'kind': report.kind, 'exception_class': class_name, 'message': message,
        'failed_task_id': _task_id(task),
        'failed_task_model': str(task.model) if task is not None else '',
        'involved_task_ids': json.dumps([t.id for t in report.tasks if isinstance(t, Task)]),
        'job_ids': json.dumps(list(report.job_ids))})


def notification_status(note: Notification) -> Status:
    """Return the status of a notification (``Roby.app.notify``)."""
    source, level, message = (str(v) if v is not None else ''
                              for v in (note.source, note.level, note.message))
    code = OK if level in ('INFO', 'DEBUG') else WARN if level == 'WARN' else ERROR
    return Status(code, f'roby: notification {source}', message,
                  {'source': source, 'level': level, 'message': message})
