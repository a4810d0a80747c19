"""Threshold estimates: reversal means, maximum-likelihood fits, bootstrap intervals."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.staircases import psychometric
from experiments.staircases.estimates import bootstrap_ci, fit_psychometric, mean_of_last_reversals
from surfacedisplay.errors import InputError


def simulated(function, truth, levels, repeats, seed):
    rng = np.random.default_rng(seed)
    x = np.repeat(levels, repeats)
    p = psychometric.FUNCTIONS.get(function)(x, **truth)
    return x, rng.random(x.size) < p


def test_mean_of_last_reversals():
    assert mean_of_last_reversals([1, 2, 3, 4], 2) == 3.5
    assert mean_of_last_reversals([1, 100], geometric=True) == pytest.approx(10.0)
    with pytest.raises(InputError):
        mean_of_last_reversals([])
    with pytest.raises(InputError):
        mean_of_last_reversals([1.0], 0)


def test_fit_recovers_weibull_parameters():
    truth = dict(threshold=0.4, slope=3.0, guess=0.5, lapse=0.0)
    x, y = simulated("weibull", truth, np.linspace(0.1, 0.9, 9), 400, seed=4)
    fit = fit_psychometric(x, y, "weibull")
    assert fit.threshold == pytest.approx(0.4, rel=0.05)
    assert fit.parameters["slope"] == pytest.approx(3.0, rel=0.2)
    assert fit.free == ("threshold", "slope")


def test_fit_reaches_the_likelihood_maximum():
    truth = dict(threshold=1.0, slope=2.0, guess=0.0, lapse=0.0)
    x, y = simulated("logistic", truth, np.linspace(-1, 3, 9), 60, seed=8)
    fit = fit_psychometric(x, y, "logistic", fixed=dict(guess=0.0, lapse=0.0))
    fn = psychometric.FUNCTIONS.get("logistic")

    def ll(t, b):
        p = np.clip(fn(x, threshold=t, slope=b, guess=0.0, lapse=0.0), 1e-12, 1 - 1e-12)
        return float(np.sum(np.where(y, np.log(p), np.log1p(-p))))

    t, b = fit.parameters["threshold"], fit.parameters["slope"]
    assert fit.log_likelihood == pytest.approx(ll(t, b), abs=1e-6)
    for dt, db in [(0.02, 0), (-0.02, 0), (0, 0.05), (0, -0.05)]:
        assert ll(t + dt, b + db) <= fit.log_likelihood + 1e-9


def test_bootstrap_interval_covers_truth_and_shrinks_with_data():
    truth = dict(threshold=0.5, slope=4.0, guess=0.5, lapse=0.0)
    levels = np.linspace(0.2, 0.9, 8)
    small = bootstrap_ci(*simulated("weibull", truth, levels, 25, seed=1), "weibull", n_boot=60, seed=2)
    large = bootstrap_ci(*simulated("weibull", truth, levels, 250, seed=1), "weibull", n_boot=60, seed=2)
    low, high = large["threshold"]
    assert low < 0.5 < high
    assert (high - low) < (small["threshold"][1] - small["threshold"][0])
    again = bootstrap_ci(*simulated("weibull", truth, levels, 25, seed=1), "weibull", n_boot=60, seed=2)
    assert again == small


def test_fit_input_errors():
    with pytest.raises(InputError):
        fit_psychometric([1.0], [True])
    with pytest.raises(InputError):
        fit_psychometric([1.0, 2.0], [True, False], fixed=dict(bias=0.0))
    with pytest.raises(InputError):
        bootstrap_ci([1.0, 2.0], [True, False], level=1.5)
