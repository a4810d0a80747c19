"""Tasks: how a trial's stimulus is built and what the subject's answer means.

:func:`register` adds a :class:`~experiments.tasks.base.Task` subclass under a
name; :func:`get` finds it, importing every module of this package once so
that a new task is a new module.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Callable

from surfacedisplay.config.suggest import did_you_mean
from experiments.tasks.base import Continue, Done, Outcome, Task, TrialContext, TrialState
from surfacedisplay.errors import InputError

__all__ = ["Continue", "Done", "Outcome", "Task", "TrialContext", "TrialState", "get", "names", "register"]

_TASKS: dict[str, type[Task]] = {}
_DISCOVERED: list[bool] = []


def register(name: str) -> Callable[[type[Task]], type[Task]]:
    """Class decorator registering a task under ``name``."""

    def decorate(cls: type[Task]) -> type[Task]:
        existing = _TASKS.get(name)
        if existing is not None and existing.__qualname__ != cls.__qualname__:
            raise InputError(f"task {name!r} is already registered by {existing.__module__}.{existing.__qualname__}")
        cls.name = name
        _TASKS[name] = cls
        return cls

    return decorate


def _discover() -> None:
    if _DISCOVERED:
        return
    _DISCOVERED.append(True)
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if not info.name.startswith("_") and info.name != "base":
            importlib.import_module(f"{__name__}.{info.name}")


def get(name: str) -> type[Task]:
    """The task class registered under ``name``.

    Raises
    ------
    InputError
        For an unknown name, with the closest known one.
    """
    _discover()
    if name not in _TASKS:
        raise InputError(f"unknown task {name!r}{did_you_mean(name, _TASKS)}; known: {', '.join(sorted(_TASKS))}")
    return _TASKS[name]


def names() -> list[str]:
    """Every registered task name."""
    _discover()
    return sorted(_TASKS)
