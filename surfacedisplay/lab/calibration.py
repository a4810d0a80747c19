"""The one calibration of the simulated surface display.

The simulated panel (:class:`surfacedisplay.lab.simulated_panel.SimulatedPanel`)
is measured with the standard plan of ImpastoR section 3.4
(:func:`surfacedisplay.display.measurements.standard_plan`) by the PR-655
twin read through the real driver (:class:`surfacedisplay.lab.rigs.SimulatedRig`),
in a dark room, and characterized
(:func:`surfacedisplay.display.characterize.characterize`); the on-axis
peak is then restricted to ``peak_cd_m2`` — 320 cd/m², as the paper
restricted its 400 cd/m² EIZO RX220 (Ferwerda 2014, section 3.4).

``surfacedisplay calibrate --instrument simulated --peak-cd-m2 320`` writes
the same model to a file; the demo, the live display without a calibration
file, the screen validation and the gloss reproduction all calibrate here.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from surfacedisplay.display.characterize import CharacterizationReport, characterize
from surfacedisplay.display.measurements import MeasurementSet, standard_plan
from surfacedisplay.display.model import DisplayModel
from surfacedisplay.lab.measure import run_plan
from surfacedisplay.lab.rigs import SimulatedRig
from surfacedisplay.lab.simulated_panel import SimulatedPanel

#: On-axis peak white of the simulated calibration, cd/m² (ImpastoR section 3.4: 320 of 400 cd/m²).
PEAK_CD_M2 = 320.0


@dataclass(frozen=True)
class SimulatedCalibration:
    """A calibrated simulated display.

    Attributes
    ----------
    panel
        The panel that was measured.
    measurements
        What the PR-655 twin read.
    model
        The fitted display model with the peak restricted.
    report
        The characterization's accuracy report.
    """

    panel: SimulatedPanel
    measurements: MeasurementSet
    model: DisplayModel
    report: CharacterizationReport

    def summary(self) -> dict[str, float | int]:
        """Measurements, on-axis verification ΔE00 mean and peak white (cd/m²), rounded for printing."""
        return {"measurements": len(self.measurements.measurements),
                "verification_delta_e00_mean": round(float(self.report.verification_on_axis.mean), 3),
                "peak_white_cd_m2": round(float(self.model.peak_white_xyz()[1]), 1)}


def calibrate_simulated_display(
    *,
    panel: SimulatedPanel | None = None,
    seed: int = 0,
    peak_cd_m2: float | None = PEAK_CD_M2,
    angles_deg: Iterable[float] | None = None,
) -> SimulatedCalibration:
    """Measure and characterize the simulated display.

    Parameters
    ----------
    panel
        The panel to measure (:meth:`SimulatedPanel.default` when None).
    seed
        Seed of the plan's random patches and of the twin's instrument noise.
    peak_cd_m2
        On-axis peak the model is restricted to (None: the panel's full white).
    angles_deg
        Views of the goniometric sweeps (None: on axis only).

    Returns
    -------
    SimulatedCalibration

    Raises
    ------
    InputError
        When the peak is outside the panel's range.
    """
    panel = panel if panel is not None else SimulatedPanel.default()
    with SimulatedRig(panel, seed=seed) as rig:
        data = run_plan(standard_plan(angles_deg=angles_deg, seed=seed), rig)
    model, report = characterize(data)
    if peak_cd_m2 is not None:
        model = model.with_peak_luminance(peak_cd_m2)
    return SimulatedCalibration(panel, data, model, report)
