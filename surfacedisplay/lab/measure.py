"""Running a measurement plan through a rig: a display with an instrument in front of it.

:func:`run_plan` shows and measures every patch of a plan
(:func:`surfacedisplay.display.measurements.standard_plan`) on a
:class:`MeasurementRig` (:class:`surfacedisplay.lab.rigs.SimulatedRig` or
:class:`surfacedisplay.lab.rigs.InstrumentRig`) and returns the
:class:`~surfacedisplay.display.measurements.MeasurementSet` that
:func:`surfacedisplay.display.characterize.characterize` fits.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from surfacedisplay.devices.pr655 import LightNotConstantError
from surfacedisplay.display.measurements import Measurement, MeasurementSet, PlannedPatch


class MeasurementRig(Protocol):
    """A display with an instrument in front of it."""

    description: str

    def set_view(self, theta_rad: float, phi_rad: float) -> None:
        """Place the instrument at the view (a real rig asks the operator)."""

    def show(self, drive: tuple[float, float, float]) -> None:
        """Show a full-screen patch of normalised drive levels."""

    def measure(self) -> tuple[np.ndarray, int]:
        """Measure: (XYZ (3,), perf_counter_ns stamp)."""


def run_plan(
    plan: Sequence[PlannedPatch],
    rig: MeasurementRig,
    *,
    input_bits: int = 10,
    progress: Callable[[int, int], None] | None = None,
    light_not_constant_tries: int = 3,
) -> MeasurementSet:
    """Show and measure every patch of ``plan`` in order.

    The view changes only when the plan moves to another view. A measurement
    that fails with "light not constant" (status −1) is repeated up to
    ``light_not_constant_tries`` times; every other error propagates, so a
    caller writes nothing half-done.

    Parameters
    ----------
    plan
        The patches.
    rig
        Display and instrument.
    input_bits
        Framebuffer depth the plan was made for.
    progress
        Called as ``progress(done, total)`` after each patch.
    light_not_constant_tries
        Attempts per patch when the light was not constant.

    Returns
    -------
    MeasurementSet
    """
    measurements: list[Measurement] = []
    view: tuple[float, float] | None = None
    for index, patch in enumerate(plan):
        if view != (patch.theta_rad, patch.phi_rad):
            view = (patch.theta_rad, patch.phi_rad)
            rig.set_view(*view)
        rig.show(patch.drive)
        for attempt in range(light_not_constant_tries):
            try:
                xyz, t_ns = rig.measure()
                break
            except LightNotConstantError:
                if attempt == light_not_constant_tries - 1:
                    raise
        measurements.append(
            Measurement(
                group=patch.group,
                label=patch.label,
                drive=np.asarray(patch.drive, dtype=float),
                theta_rad=patch.theta_rad,
                phi_rad=patch.phi_rad,
                xyz=np.asarray(xyz, dtype=float),
                t_ns=int(t_ns),
            )
        )
        if progress is not None:
            progress(index + 1, len(plan))
    return MeasurementSet(tuple(measurements), input_bits=input_bits)
