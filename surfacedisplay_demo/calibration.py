"""A display model for the simulated surface display, measured like the real one.

The one simulated calibration (:func:`surfacedisplay.lab.calibration.calibrate_simulated_display`):
the simulated panel measured through the simulated PR-655 with the standard
plan of ImpastoR section 3.4, characterized, the on-axis peak restricted to
320 cd/m² (the paper's).
"""

from __future__ import annotations

from typing import Any

from surfacedisplay.display.model import DisplayModel
from surfacedisplay.lab.calibration import PEAK_CD_M2, calibrate_simulated_display


def simulated_display_model(seed: int = 0, peak_cd_m2: float = PEAK_CD_M2) -> tuple[DisplayModel, dict[str, Any]]:
    """Calibrate the simulated panel and return ``(DisplayModel, report)``.

    Raises
    ------
    InputError
        When the peak is outside the simulated panel's range.
    """
    calibration = calibrate_simulated_display(seed=seed, peak_cd_m2=peak_cd_m2)
    return calibration.model, calibration.summary()
