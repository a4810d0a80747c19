"""Simulated observers: a policy answers through the same interface as a keypad.

:class:`SimulatedResponder` asks its *policy* for a key at every poll of an
open response window and hands it back as a
:class:`~experiments.responses.base.Response` whose host time is the swap
time plus the policy's response time -- no sleeping, so simulated sessions run
as fast as the engine allows. A simulated observer has no device clock. :func:`task_observer` builds the usual policy
from a task's own model observer (:meth:`experiments.tasks.base.Task.simulate`,
which looks at the display through the query's ``view`` where the presenter
gives one) and the protocol's key map, with a random generator per trial and key press
derived from the session seed, so a resumed run answers identically.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from experiments.responses.base import Query, Response
from surfacedisplay.errors import InputError

#: ``policy(query) -> key`` or ``(key, response_time_s)``; ``None`` gives no answer.
Policy = Callable[[Query], "str | tuple[str, float] | None"]


class SimulatedResponder:
    """A response source driven by a policy callable.

    Parameters
    ----------
    policy
        Called with the :class:`Query` at each :meth:`arm`.
    default_rt_s
        Response time used when the policy gives only a key.
    name
        Device name in the records.

    Attributes
    ----------
    answers_at_once : bool
        True: a poll that returns nothing means the policy gives no answer
        (the runner does not wait for one).
    """

    answers_at_once = True

    def __init__(self, policy: Policy, default_rt_s: float = 0.5, name: str = "simulated") -> None:
        self.policy = policy
        self.default_rt_s = float(default_rt_s)
        self.name = name
        self._query: Query | None = None
        self._since_ns = 0

    def arm(self, swap_time_ns: int, query: Query) -> None:
        """A response window opens: the policy will be asked for its answer."""
        self._query = query
        self._since_ns = swap_time_ns

    def poll(self, timeout_s: float) -> Response | None:
        """The policy's next answer in the open window (None when it gives none).

        Each poll asks the policy again, so an observer whose key was not
        mapped answers anew, as a subject would; the host time of an answer
        is the previous one's (or the swap's) plus the response time.
        """
        if self._query is None:
            return None
        answer = self.policy(self._query)
        if answer is None:
            return None
        key, rt_s = (answer, self.default_rt_s) if isinstance(answer, str) else answer
        rt_ns = int(round(float(rt_s) * 1e9))
        self._since_ns += rt_ns
        return Response(str(key), self._since_ns, None, self.name)

    def describe(self) -> dict[str, Any]:
        """What the session records."""
        return {"kind": "simulated", "name": self.name, "default_rt_s": self.default_rt_s}

    def close(self) -> None:
        """Nothing to release."""


def task_observer(task: Any, keys: Mapping[str, str], observer: Mapping[str, Any], seed: int,
                  response_time_s: float = 0.5) -> Policy:
    """A policy that answers as the task's model observer, through the key map.

    Parameters
    ----------
    task
        The session's task.
    keys
        The protocol's ``{key: action}`` map.
    observer
        The observer's parameters (``simulation.observer`` of the protocol).
    seed
        Session seed; the generator of each answer is seeded with
        ``(seed, trial index, key presses so far)``.
    response_time_s
        Response time of every answer.

    Raises
    ------
    InputError
        When an action the observer picks has no key.
    """
    key_of: dict[str, str] = {}
    for key, action in keys.items():
        key_of.setdefault(action, key)

    def policy(query: Query) -> tuple[str, float] | None:
        if query.kind != "trial":
            action = "continue" if "continue" in key_of else next(
                (a for a in key_of if a != "abort"), None)
            return None if action is None else (key_of[action], response_time_s)
        rng = np.random.default_rng([seed, 3, query.context.index, query.state.steps])
        action = task.simulate(query.state, query.context, observer, rng, view=query.view)
        if action not in key_of:
            raise InputError(f"simulated observer chose action {action!r}, which no key is mapped to")
        return key_of[action], response_time_s

    return policy
