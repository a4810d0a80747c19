"""Tasks: how a trial's stimulus is built and what the subject's answer means.

:func:`register` adds a :class:`~experiments.tasks.base.Task` subclass to
:data:`TASKS` under a name; the first lookup in :data:`TASKS` imports every
module of this package, so that a new task is a new module.
"""

from __future__ import annotations

from collections.abc import Callable

from experiments.tasks.base import Continue, Done, Outcome, Task, TrialContext, TrialState
from surfacedisplay.registry import Registry

__all__ = ["TASKS", "Continue", "Done", "Outcome", "Task", "TrialContext", "TrialState", "register"]

#: Every task class by the name protocols give in ``task.name``.
TASKS: Registry[type[Task]] = Registry("task", package=__name__)


def register(name: str) -> Callable[[type[Task]], type[Task]]:
    """Class decorator registering a task in :data:`TASKS` under ``name`` (and setting its ``name``).

    Raises
    ------
    InputError
        When another class is registered under ``name``, or the name is malformed.
    """

    def decorate(cls: type[Task]) -> type[Task]:
        TASKS.register(name, cls)
        cls.name = name
        return cls

    return decorate
