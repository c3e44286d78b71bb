# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The plan model: Roby's plan rebuilt from decoded cycles."""

from .model import PlanModel
from .objects import FreeEvent, Model, Plan, Task, TaskEvent, Unknown

__all__ = ['FreeEvent', 'Model', 'Plan', 'PlanModel', 'Task', 'TaskEvent', 'Unknown']
