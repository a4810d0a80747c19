"""The display model the live loop's final pass inverts.

With a calibration file (``surfacedisplay calibrate ... --out CAL.json``) the
live loop uses its fitted model. A simulated run without one calibrates the
simulated display first, exactly as ``surfacedisplay calibrate --instrument
simulated --peak-cd-m2 320`` would (the PR-655 twin measuring the simulated
panel through the real driver; a few seconds), so the frames are encoded for
the display the simulation stands for.
"""

from __future__ import annotations

from pathlib import Path

from surfacedisplay.display.calibration_io import read_calibration
from surfacedisplay.display.model import DisplayModel
from surfacedisplay.lab.calibration import PEAK_CD_M2 as SIMULATED_PEAK_CD_M2
from surfacedisplay.lab.calibration import calibrate_simulated_display


def load_display_model(path: str | Path) -> DisplayModel:
    """The :class:`~surfacedisplay.display.DisplayModel` of a calibration file."""
    return read_calibration(path).model


def simulated_display_model(peak_cd_m2: float = SIMULATED_PEAK_CD_M2, seed: int = 0) -> DisplayModel:
    """Calibrate the simulated display and return its model.

    Parameters
    ----------
    peak_cd_m2
        On-axis peak white the model is limited to (sets the headroom).
    seed
        Seed of the twin's noise.

    Returns
    -------
    surfacedisplay.display.DisplayModel
    """
    return calibrate_simulated_display(seed=seed, peak_cd_m2=peak_cd_m2).model
