"""A registry of psychometric functions (probability of a "correct" answer).

Every function is evaluated with numpy broadcasting: the stimulus and the
parameters may be arrays of any compatible shapes. Each takes the lower
asymptote ``guess`` (γ: 1/n for n-AFC, the false-alarm rate for yes/no) and
the ``lapse`` rate (δ: the upper asymptote is 1 - δ).

Registered functions
--------------------
``weibull``
    ``1 - δ - (1 - γ - δ) exp(-(x / threshold)**slope)`` (linear x > 0).
``weibull_log10``
    ``1 - δ - (1 - γ - δ) exp(-10**(slope (x - threshold)))`` (x in log10 units).
``weibull_db``
    ``1 - δ - (1 - γ - δ) exp(-10**(slope (x - threshold) / 20))`` (x in dB), the
    form of Watson's QUEST+ examples.
``logistic``
    ``γ + (1 - γ - δ) / (1 + exp(-slope (x - threshold)))``.
``norm_cdf``
    ``γ + (1 - γ - δ) Φ((x - mean) / sd)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
from scipy.special import expit, ndtr

from surfacedisplay.errors import InputError


@dataclass(frozen=True)
class PsychometricFunction:
    """A named psychometric function and the names of its parameters.

    Attributes
    ----------
    name
        Registry name.
    parameters
        Parameter names, in the order :attr:`evaluate` takes them as keywords.
    evaluate
        ``evaluate(x, **params) -> p`` with numpy broadcasting.
    location
        The parameter that is the threshold (location) of the function.
    """

    name: str
    parameters: tuple[str, ...]
    evaluate: Callable[..., np.ndarray]
    location: str

    def __call__(self, x: np.ndarray | float, **params: np.ndarray | float) -> np.ndarray:
        missing = [p for p in self.parameters if p not in params]
        unknown = [p for p in params if p not in self.parameters]
        if missing or unknown:
            raise InputError(
                f"psychometric function {self.name!r} takes {', '.join(self.parameters)}"
                + (f"; missing {', '.join(missing)}" if missing else "")
                + (f"; unknown {', '.join(unknown)}" if unknown else "")
            )
        return self.evaluate(np.asarray(x, dtype=float), **params)


def _weibull_linear(x, threshold, slope, guess, lapse):
    ratio = np.clip(x, 0.0, None) / threshold
    return 1.0 - lapse - (1.0 - guess - lapse) * np.exp(-(ratio**slope))


def _weibull_log10(x, threshold, slope, guess, lapse):
    return 1.0 - lapse - (1.0 - guess - lapse) * np.exp(-(10.0 ** (slope * (x - threshold))))


def _weibull_db(x, threshold, slope, guess, lapse):
    return 1.0 - lapse - (1.0 - guess - lapse) * np.exp(-(10.0 ** (slope * (x - threshold) / 20.0)))


def _logistic(x, threshold, slope, guess, lapse):
    return guess + (1.0 - guess - lapse) * expit(slope * (x - threshold))


def _norm_cdf(x, mean, sd, guess, lapse):
    return guess + (1.0 - guess - lapse) * ndtr((x - mean) / sd)


_FUNCTIONS: dict[str, PsychometricFunction] = {
    f.name: f
    for f in (
        PsychometricFunction("weibull", ("threshold", "slope", "guess", "lapse"), _weibull_linear, "threshold"),
        PsychometricFunction("weibull_log10", ("threshold", "slope", "guess", "lapse"), _weibull_log10, "threshold"),
        PsychometricFunction("weibull_db", ("threshold", "slope", "guess", "lapse"), _weibull_db, "threshold"),
        PsychometricFunction("logistic", ("threshold", "slope", "guess", "lapse"), _logistic, "threshold"),
        PsychometricFunction("norm_cdf", ("mean", "sd", "guess", "lapse"), _norm_cdf, "mean"),
    )
}


def register(function: PsychometricFunction) -> PsychometricFunction:
    """Add a psychometric function to the registry (QUEST+ and the fits can then use it).

    Raises
    ------
    InputError
        When the name is taken, or the function lacks ``guess`` / ``lapse`` or its location.
    """
    if function.name in _FUNCTIONS and _FUNCTIONS[function.name] is not function:
        raise InputError(f"psychometric function {function.name!r} is already registered")
    if function.location not in function.parameters:
        raise InputError(f"psychometric function {function.name!r}: location {function.location!r} is not a parameter")
    _FUNCTIONS[function.name] = function
    return function


def names() -> list[str]:
    """The registered function names."""
    return sorted(_FUNCTIONS)


def get(name: str) -> PsychometricFunction:
    """Look a psychometric function up by name.

    Raises
    ------
    InputError
        For an unknown name, with the closest known one.
    """
    if name not in _FUNCTIONS:
        from surfacedisplay.config.suggest import did_you_mean

        raise InputError(f"unknown psychometric function {name!r}{did_you_mean(name, _FUNCTIONS)}")
    return _FUNCTIONS[name]


def functions() -> Mapping[str, PsychometricFunction]:
    """A read-only view of the registry."""
    return dict(_FUNCTIONS)
