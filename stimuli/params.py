"""Reading a generator's parameters with defaults and one-line errors.

Protocol parameters are checked against the generator's JSON Schema when the
protocol loads; parameters a task sets at run time are not, so generators
read every value through :class:`Params`, which names the generator and the
parameter in its :class:`~surfacedisplay.errors.InputError`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from surfacedisplay.errors import InputError


class Params:
    """Typed access to a generator's parameters.

    Parameters
    ----------
    generator
        Generator name (for error messages).
    values
        The parameters.
    """

    def __init__(self, generator: str, values: Mapping[str, Any]) -> None:
        self.generator = generator
        self.values = dict(values)

    def error(self, name: str, message: str) -> InputError:
        """An InputError naming the generator and the parameter."""
        return InputError(f"{self.generator}: {name}: {message}")

    def has(self, name: str) -> bool:
        """Whether the parameter is given (and not None)."""
        return self.values.get(name) is not None

    def number(self, name: str, default: float | None = None, *, minimum: float | None = None,
               maximum: float | None = None, positive: bool = False) -> float:
        """A finite number within the bounds."""
        value = self.values.get(name, default)
        if value is None:
            raise self.error(name, "is required")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise self.error(name, f"expected a number, got {value!r}") from None
        if not math.isfinite(number):
            raise self.error(name, f"must be finite, got {value!r}")
        if positive and number <= 0:
            raise self.error(name, f"must be > 0, got {number:g}")
        if minimum is not None and number < minimum:
            raise self.error(name, f"must be >= {minimum:g}, got {number:g}")
        if maximum is not None and number > maximum:
            raise self.error(name, f"must be <= {maximum:g}, got {number:g}")
        return number

    def integer(self, name: str, default: int | None = None, *, minimum: int | None = None,
                maximum: int | None = None) -> int:
        """An integer within the bounds."""
        number = self.number(name, default, minimum=minimum, maximum=maximum)
        if number != int(number):
            raise self.error(name, f"expected an integer, got {number:g}")
        return int(number)

    def choice(self, name: str, default: str, choices: Sequence[str]) -> str:
        """One of ``choices``."""
        value = self.values.get(name, default)
        if value not in choices:
            raise self.error(name, f"must be one of {', '.join(map(str, choices))}, got {value!r}")
        return str(value)

    def flag(self, name: str, default: bool) -> bool:
        """A boolean."""
        value = self.values.get(name, default)
        if not isinstance(value, (bool, np.bool_)):
            raise self.error(name, f"expected true or false, got {value!r}")
        return bool(value)

    def array(self, name: str, default: Any = None, *, shape: tuple[int | None, ...] | None = None) -> np.ndarray:
        """A finite float array, optionally of a shape (None entries: any length)."""
        value = self.values.get(name, default)
        if value is None:
            raise self.error(name, "is required")
        try:
            array = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise self.error(name, f"expected numbers, got {value!r}") from None
        if not np.all(np.isfinite(array)):
            raise self.error(name, "contains NaN or Inf")
        if shape is not None:
            if array.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, array.shape)):
                wanted = " x ".join("N" if s is None else str(s) for s in shape)
                raise self.error(name, f"expected an array of shape {wanted}, got {array.shape}")
        return array
