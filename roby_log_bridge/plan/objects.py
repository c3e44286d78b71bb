# Copyright 2026 The roby_log_bridge developers. Licensed under BSD-3-Clause.

"""The rebuilt plan objects, identified by their droby id."""

from dataclasses import dataclass, field
from typing import Any, Optional


@dataclass(eq=False, slots=True)
class Model:
    """
    A task model, event model or exception class, by name (None: an anonymous class).

    A task model's dump names the arguments it declares itself and every event
    it has, inherited ones too (Roby's ``__arguments`` and ``each_event``).
    """

    id: Any
    name: Optional[str]
    supermodel: Any = None
    arguments: list[str] = field(default_factory=list)
    events: list[str] = field(default_factory=list)

    def all_arguments(self) -> list[str]:
        """Return the arguments a task of the model takes: its own, then its supermodels'."""
        names: dict[str, None] = {}   # in order, each once (an update keeps a name's place)
        model: Any = self
        seen: set[int] = set()
        while isinstance(model, Model) and id(model) not in seen:   # a hostile log may loop
            seen.add(id(model))
            names.update(dict.fromkeys(model.arguments))
            model = model.supermodel
        return list(names)


@dataclass(eq=False, slots=True)
class Task:
    """A task: model, arguments, flags and the state derived from its events."""

    id: int
    model: Model
    arguments: dict[Any, Any]
    first_cycle: int
    state: str = 'pending'
    mission: bool = False
    permanent: bool = False
    mission_ever: bool = False
    permanent_ever: bool = False
    emitted: set[Optional[str]] = field(default_factory=set)
    garbage: bool = False
    quarantined: bool = False
    finalized: bool = False
    transitions: list[Any] = field(default_factory=list)

    @property
    def model_name(self) -> Optional[str]:
        """Return the name of the task's model."""
        return self.model.name


@dataclass(eq=False, slots=True)
class TaskEvent:
    """An event generator of a task, named by its symbol."""

    id: int
    task: Task
    symbol: Optional[str]   # None: a dumped symbol that is no Ruby String or Symbol


@dataclass(eq=False, slots=True)
class FreeEvent:
    """An event generator that belongs to no task."""

    id: int
    model: Model

    @property
    def model_name(self) -> Optional[str]:
        """Return the name of the generator's model."""
        return self.model.name


@dataclass(eq=False, slots=True)
class Plan:
    """A plan: the executable plan, or a transaction merged into it."""

    id: Any
    kind: str = 'Roby::ExecutablePlan'


@dataclass(eq=False, slots=True)
class Unknown:
    """An id the log refers to but never introduced (or already finalized)."""

    id: Any
    name: str = '<unknown>'
