"""The simulated observer of gloss judgements: perceived gloss a monotone function of physical gloss, with noise.

Perceived gloss ψ of a sample of 60° gloss G (gloss units) is

``power`` (default)
    ψ = scale · (G / 100) ^ exponent -- a compressive power law (exponent
    0.5 by default): equal ratios of physical gloss look roughly equally
    different, as in magnitude-estimation studies of gloss.
``log``
    ψ = scale · ln(1 + G / knee).

Each presentation adds independent Gaussian noise of standard deviation
``sd`` to every sample's ψ (Thurstone's case V: equal variances, no
correlation), and the observer calls the sample with the larger noisy ψ the
glossier. The noise-free ψ is the truth a gloss scale is scored against.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from surfacedisplay.errors import InputError

FUNCTIONS = ("power", "log")


@dataclass(frozen=True)
class GlossObserver:
    """A gloss observer (see the module docstring).

    Parameters
    ----------
    function
        ``power`` or ``log``.
    exponent
        Exponent of the power law.
    knee
        G at which the log law bends (gloss units).
    scale
        Multiplier of ψ.
    sd
        Noise of ψ per sample and presentation (in ψ units).
    """

    function: str = "power"
    exponent: float = 0.5
    knee: float = 10.0
    scale: float = 10.0
    sd: float = 0.3

    def __post_init__(self) -> None:
        if self.function not in FUNCTIONS:
            raise InputError(f"simulation.observer.function: {self.function!r} is not one of {', '.join(FUNCTIONS)}")
        for name in ("exponent", "knee", "scale"):
            if not (np.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise InputError(f"simulation.observer.{name}: must be a positive number")
        if not (np.isfinite(self.sd) and self.sd >= 0):
            raise InputError("simulation.observer.sd: must be >= 0")

    @classmethod
    def from_parameters(cls, parameters: Mapping[str, Any]) -> GlossObserver:
        """Build from ``simulation.observer`` (keys: function, exponent, knee, scale, sd)."""
        known = {"function", "exponent", "knee", "scale", "sd"}
        unknown = sorted(set(parameters) - known)
        if unknown:
            raise InputError(f"simulation.observer: unknown key {unknown[0]!r}; keys: {', '.join(sorted(known))}")
        values: dict[str, Any] = {}
        for key in ("exponent", "knee", "scale", "sd"):
            if key in parameters:
                value = parameters[key]
                if isinstance(value, bool) or not isinstance(value, (int, float)):
                    raise InputError(f"simulation.observer.{key}: expected a number, got {value!r}")
                values[key] = float(value)
        if "function" in parameters:
            values["function"] = str(parameters["function"])
        return cls(**values)

    def perceived(self, gloss_units: np.ndarray | float) -> np.ndarray:
        """Noise-free perceived gloss ψ of physical gloss (strictly increasing)."""
        g = np.asarray(gloss_units, dtype=float)
        if np.any(g < 0):
            raise InputError("perceived gloss: gloss units must be >= 0")
        if self.function == "power":
            return self.scale * (g / 100.0) ** self.exponent
        return self.scale * np.log1p(g / self.knee)

    def first_is_glossier(self, first_gu: float, second_gu: float, rng: np.random.Generator) -> bool:
        """One noisy comparison: is the first sample seen as the glossier?"""
        psi = self.perceived(np.array([first_gu, second_gu], dtype=float))
        psi = psi + self.sd * rng.standard_normal(2)
        return bool(psi[0] > psi[1])
