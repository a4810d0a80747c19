"""The built-in tasks: scoring, adjustment moves, ratings, model observers, the registry."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.protocol import ConfigError
from experiments.tasks import TASKS, Task, register
from experiments.tasks.base import Continue, Done, TrialContext
from surfacedisplay.config.nodes import Shared, Where, compose
from surfacedisplay.errors import InputError


def parameters(task_cls, text):
    return task_cls.parameters_spec.check(Where("t.yaml", (), compose(text, "t.yaml"), Shared()))


def context(level=None, condition=None, index=0):
    return TrialContext(index, "main", condition or {}, "p" if level is not None else None, level,
                        "delta" if level is not None else None)


def test_registry_lists_and_suggests():
    assert {"forced_choice", "rating", "adjustment"} <= set(TASKS.names())
    with pytest.raises(InputError, match="did you mean 'rating'"):
        TASKS.get("ratin")
    assert TASKS.get("rating").name == "rating"
    assert TASKS.entry("adjustment").description


def test_a_second_task_under_a_taken_name_is_refused():
    class Other(Task):
        """Not a real task."""

    with pytest.raises(InputError, match=r"task 'rating' is already registered \(experiments.tasks.rating.Rating"):
        register("rating")(Other)
    assert Other.name == "" and TASKS.get("rating") is not Other


def test_forced_choice_scores_the_target_position():
    cls = TASKS.get("forced_choice")
    task = cls(parameters(cls, "choices: [a, b, c]\n"))
    state = task.start(context(level=0.3), np.random.default_rng(1))
    target = state.truth["target"]
    assert state.stimulus == {"target": target, "delta": 0.3}
    assert isinstance(task.respond(state, "enter"), Continue)
    right = task.respond(state, "abc"[target])
    wrong = task.respond(state, "abc"[(target + 1) % 3])
    assert isinstance(right, Done) and right.outcome.correct is True
    assert wrong.outcome.correct is False and wrong.outcome.fields == {"target": "abc"[target]}


def test_forced_choice_observer_follows_its_psychometric_function():
    cls = TASKS.get("forced_choice")
    task = cls(parameters(cls, "{}"))
    observer = {"function": "weibull", "parameters": {"threshold": 0.1, "slope": 3.0}}
    rng = np.random.default_rng(0)
    for level, expected in ((0.02, 0.5 + 0.5 * (1 - np.exp(-(0.2**3)))), (0.2, 0.5 + 0.5 * (1 - np.exp(-8.0)))):
        hits = 0
        for i in range(4000):
            state = task.start(context(level=level, index=i), rng)
            hits += task.respond(state, task.simulate(state, context(level), observer, rng)).outcome.correct
        assert hits / 4000 == pytest.approx(expected, abs=0.03)
    with pytest.raises(InputError):
        task.simulate(state, context(None), observer, rng)


def test_rating_maps_actions_to_values_and_observer_tracks_the_factor():
    cls = TASKS.get("rating")
    task = cls(parameters(cls, "values: {low: 1, mid: 2, high: 3}\n"))
    state = task.start(context(condition={"gloss": 0.2}), np.random.default_rng(0))
    assert task.respond(state, "high").outcome.value == 3.0
    assert task.respond(state, "high").outcome.correct is None
    observer = {"mean": "gloss", "scale": 10, "sd": 0.0}
    assert task.simulate(state, context(condition={"gloss": 0.2}), observer, np.random.default_rng(0)) == "mid"
    with pytest.raises(ConfigError, match="needs at least 2"):
        parameters(cls, "values: {only: 1}\n")


def test_adjustment_moves_clamps_and_selects():
    cls = TASKS.get("adjustment")
    spec = ("axes:\n  - {parameter: u, start: 0.95, step: 0.1, min: 0.0, max: 1.0, increase: right, decrease: left}\n"
            "  - {parameter: v, start_range: [0.2, 0.4], step: 0.05, min: 0.0, max: 1.0, increase: up,"
            " decrease: down}\n"
            "select: select\n")
    task = cls(parameters(cls, spec))
    assert set(task.actions()) == {"right", "left", "up", "down", "select"}
    state = task.start(context(), np.random.default_rng(3))
    assert 0.2 <= state.stimulus["v"] <= 0.4
    step = task.respond(state, "right")
    assert isinstance(step, Continue) and step.stimulus["u"] == 1.0  # clamped at max
    task.respond(state, "left")
    done = task.respond(state, "select")
    assert done.outcome.value == {"u": pytest.approx(0.9), "v": state.stimulus["v"]}


@pytest.mark.parametrize(
    "text, message",
    [
        ("axes: [{parameter: u, step: 0.1, min: 0, max: 1, increase: a, decrease: b}]\n", "start"),
        ("axes: [{parameter: u, start: 2, step: 0.1, min: 0, max: 1, increase: a, decrease: b}]\n", "within"),
        ("axes: [{parameter: u, start: 0.5, step: 0.1, min: 1, max: 0, increase: a, decrease: b}]\n", "below max"),
        ("axes: [{parameter: u, start: 0.5, step: 0.1, min: 0, max: 1, increase: a, decrease: a}]\n", "different"),
        ("axes: []\n", "at least 1"),
    ],
)
def test_adjustment_parameter_errors(text, message):
    with pytest.raises(ConfigError, match=message):
        parameters(TASKS.get("adjustment"), text)
