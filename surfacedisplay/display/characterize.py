"""Fit the display model from measurements (Day, Taplin & Berns 2004).

The method of Day, Taplin and Berns (Color Res. Appl. 29, 2004), which
ImpastoR section 3.4.1 follows: three 1-D LUTs for the channels' transfer
functions and a 3×4 matrix — the 3×3 primary matrix plus the black-level
offset — whose coefficients are estimated *statistically*, by minimising the
mean CIEDE2000 over a set sampling the display's gamut (here: the random
training colours and the four ramps). The LUTs are rebuilt from the ramps at
every step of the optimisation: for a candidate matrix M and black K, channel
c's scalar at a ramp level is the c-th component of ``M⁻¹ (XYZ_ramp − K)``.
The start point is the direct estimate (primary maxima minus the measured
black). scipy's Powell method does the minimisation.

One choice differs from a free 3×4 fit: the black column is held at the
measured black and only the 3×3 part is optimised. With LUTs rebuilt from the
ramps the black offset is not identifiable — any shift of K is absorbed by
the LUTs at count 0, leaving the predictions unchanged — and a free
optimiser drifts to an unphysical black (negative Z), which would break the
gamut test ``M⁻¹ (XYZ − K) ≥ 0`` and the black-vs-angle model.

Angles (section 3.4.2): the black XYZ measured at every view is fitted by an
:class:`~surfacedisplay.display.angular.AngularQuadric` (shifted so that on
axis it equals the optimised black), and the luminance above black of the
white, grays and primaries relative to on axis by the elliptical paraboloid
:class:`~surfacedisplay.display.angular.FalloffModel`. The default headroom is
the smallest fall-off factor over the measured views (rounded down to 0.01),
so every measured view can be compensated.

Accuracy is reported as ΔE00 over the verification colours, which the fit
never sees, on axis and (when measured) at the extreme views; the reference
white is the measured on-axis white.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.optimize import minimize

from surfacedisplay.display.angular import AngularQuadric, FalloffModel
from surfacedisplay.display.error_stats import ErrorStats
from surfacedisplay.display.gamut import GamutPolicy
from surfacedisplay.display.lut import COUNT_MAX, lut_from_samples
from surfacedisplay.display.measurements import RAMP_GROUPS, Measurement, MeasurementSet
from surfacedisplay.display.model import DisplayModel
from surfacedisplay.errors import InputError
from surfacedisplay.spectral.colorimetry import delta_e00


@dataclass(frozen=True)
class CharacterizationReport:
    """How well the fitted model predicts the measurements.

    Attributes
    ----------
    verification_on_axis : ErrorStats
        ΔE00 over the on-axis verification colours.
    verification_off_axis : ErrorStats
        ΔE00 over the off-axis verification colours (n = 0 without angles).
    training : ErrorStats
        ΔE00 over the training set after the optimisation.
    training_direct : ErrorStats
        The same with the direct (unoptimised) matrix, for comparison.
    additivity_delta_e : float
        ΔE00 between the measured white and the sum of the measured primaries
        (minus twice the black): a check of channel independence.
    white_xyz, black_xyz : numpy.ndarray
        Measured on-axis white and black.
    headroom : float
        Headroom given to the model.
    min_falloff : float
        Smallest fitted fall-off factor over the measured views (1 without angles).
    optimiser : dict
        Evaluations and whether the optimiser converged.
    """

    verification_on_axis: ErrorStats
    verification_off_axis: ErrorStats
    training: ErrorStats
    training_direct: ErrorStats
    additivity_delta_e: float
    white_xyz: np.ndarray
    black_xyz: np.ndarray
    headroom: float
    min_falloff: float
    optimiser: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """Plain-data form for JSON."""
        return {
            "verification_on_axis": self.verification_on_axis.to_dict(),
            "verification_off_axis": self.verification_off_axis.to_dict(),
            "training": self.training.to_dict(),
            "training_direct": self.training_direct.to_dict(),
            "additivity_delta_e": round(float(self.additivity_delta_e), 4),
            "white_xyz": [float(v) for v in self.white_xyz],
            "black_xyz": [float(v) for v in self.black_xyz],
            "headroom": self.headroom,
            "min_falloff": round(float(self.min_falloff), 4),
            "optimiser": dict(self.optimiser),
        }


def _delta_e(test: np.ndarray, reference: np.ndarray, white: np.ndarray) -> np.ndarray:
    return np.asarray(delta_e00(test, reference, white), dtype=float)


def _mean_xyz(items: list[Measurement], what: str) -> np.ndarray:
    if not items:
        raise InputError(f"characterization: the measurements have no {what}")
    return np.mean([m.xyz for m in items], axis=0)


def _counts(items: list[Measurement]) -> np.ndarray:
    return np.array([m.drive for m in items]) * COUNT_MAX


class _Ramps:
    """The on-axis ramps of the three channels, as arrays."""

    def __init__(self, data: MeasurementSet) -> None:
        self.counts: list[np.ndarray] = []
        self.xyz: list[np.ndarray] = []
        for channel, group in enumerate(RAMP_GROUPS):
            items = data.select(group, on_axis=True)
            if len({round(float(m.drive[channel]), 9) for m in items}) < 3:
                raise InputError(f"characterization: {group} needs at least three distinct levels")
            self.counts.append(np.array([m.drive[channel] for m in items]) * COUNT_MAX)
            self.xyz.append(np.array([m.xyz for m in items]))

    def scalars(self, inverse_matrix: np.ndarray, black: np.ndarray, channel: int) -> np.ndarray:
        return ((self.xyz[channel] - black) @ inverse_matrix.T)[:, channel]

    def luts_at(self, matrix: np.ndarray, black: np.ndarray, counts: np.ndarray) -> np.ndarray:
        """Scalars at (N, 3) counts from LUTs rebuilt for (M, K)."""
        inverse = np.linalg.inv(matrix)
        out = np.empty_like(counts, dtype=float)
        for channel in range(3):
            order = np.argsort(self.counts[channel])
            x = self.counts[channel][order]
            y = self.scalars(inverse, black, channel)[order]
            x, unique_index = np.unique(x, return_index=True)
            out[:, channel] = PchipInterpolator(x, y[unique_index])(np.clip(counts[:, channel], x[0], x[-1]))
        return out

    def full_luts(self, matrix: np.ndarray, black: np.ndarray) -> np.ndarray:
        inverse = np.linalg.inv(matrix)
        return np.stack(
            [lut_from_samples(self.counts[c], self.scalars(inverse, black, c)) for c in range(3)]
        )


def characterize(
    data: MeasurementSet,
    *,
    headroom: float | None = None,
    gamut_policy: GamutPolicy | str = GamutPolicy.CLIP,
    optimise: bool = True,
    max_evaluations: int = 4000,
) -> tuple[DisplayModel, CharacterizationReport]:
    """Fit :class:`DisplayModel` to a measurement set.

    Parameters
    ----------
    data
        Measurements of the standard plan (at least black, white, the three
        primary ramps and verification colours; the neutral ramp, training
        colours and angular sweeps are used when present).
    headroom
        On-axis peak fraction; None picks the smallest fall-off factor over
        the measured views (1 without angles).
    gamut_policy
        Setting stored in the model.
    optimise
        Run the ΔE00 optimisation of the 3×4 matrix (else the direct estimate).
    max_evaluations
        Budget of objective evaluations.

    Returns
    -------
    (DisplayModel, CharacterizationReport)
    """
    white = _mean_xyz(data.select("white", on_axis=True), "on-axis white")
    black_measured = _mean_xyz(data.select("black", on_axis=True), "on-axis black")
    ramps = _Ramps(data)
    maxima = []
    for channel in range(3):
        top = int(np.argmax(ramps.counts[channel]))
        maxima.append(ramps.xyz[channel][top])
    direct_matrix = np.stack(maxima, axis=1) - black_measured[:, None]
    if abs(np.linalg.det(direct_matrix)) <= 0:
        raise InputError("characterization: the primaries' maxima are not independent")

    training_items = data.select("training", on_axis=True) + data.select("ramp_neutral", on_axis=True)
    training_items += [m for g in RAMP_GROUPS for m in data.select(g, on_axis=True)]
    training_counts = _counts(training_items)
    training_xyz = np.array([m.xyz for m in training_items])

    def predict(matrix: np.ndarray, black: np.ndarray, counts: np.ndarray) -> np.ndarray:
        return ramps.luts_at(matrix, black, counts) @ matrix.T + black

    scale = np.abs(direct_matrix).ravel() + 1e-3 * white[1]

    def unpack(x: np.ndarray) -> np.ndarray:
        return (x * scale).reshape(3, 3)

    def objective(x: np.ndarray) -> float:
        matrix = unpack(x)
        if abs(np.linalg.det(matrix)) < 1e-9 * abs(np.linalg.det(direct_matrix)):
            return 1e6
        return float(np.mean(_delta_e(predict(matrix, black_measured, training_counts), training_xyz, white)))

    direct_training = ErrorStats.of(
        _delta_e(predict(direct_matrix, black_measured, training_counts), training_xyz, white)
    )
    optimiser: dict = {"method": "direct"}
    matrix, black_on_axis = direct_matrix, black_measured
    if optimise and training_items:
        result = minimize(
            objective,
            direct_matrix.ravel() / scale,
            method="Powell",
            options={"maxfev": int(max_evaluations), "xtol": 1e-5, "ftol": 1e-7},
        )
        if result.fun <= direct_training.mean:
            matrix = unpack(result.x)
        optimiser = {
            "method": "Powell (mean ΔE00)",
            "evaluations": int(result.nfev),
            "converged": bool(result.success),
            "initial_mean_delta_e": round(direct_training.mean, 4),
            "final_mean_delta_e": round(float(min(result.fun, direct_training.mean)), 4),
        }
    training_stats = ErrorStats.of(_delta_e(predict(matrix, black_on_axis, training_counts), training_xyz, white))
    luts = ramps.full_luts(matrix, black_on_axis)

    black_model, falloff, min_falloff = _fit_angles(data, black_on_axis)
    if headroom is None:
        headroom = min(1.0, math.floor(min_falloff * 100.0 + 1e-9) / 100.0)
    model = DisplayModel(luts, matrix, black_model, falloff, headroom=headroom,
                         gamut_policy=GamutPolicy.parse(gamut_policy))

    on_axis = data.select("verification", on_axis=True)
    if not on_axis:
        raise InputError("characterization: the measurements have no on-axis verification colours")
    off_axis = data.select("verification", on_axis=False)
    on_stats = _verify(model, on_axis, white)
    off_stats = _verify(model, off_axis, white) if off_axis else ErrorStats.of([])
    primaries_sum = direct_matrix.sum(axis=1) + black_measured
    additivity = float(_delta_e(primaries_sum, white, white))
    report = CharacterizationReport(
        verification_on_axis=on_stats,
        verification_off_axis=off_stats,
        training=training_stats,
        training_direct=direct_training,
        additivity_delta_e=additivity,
        white_xyz=white,
        black_xyz=black_measured,
        headroom=float(headroom),
        min_falloff=float(min_falloff),
        optimiser=optimiser,
    )
    return model, report


def _verify(model: DisplayModel, items: list[Measurement], white: np.ndarray) -> ErrorStats:
    counts = _counts(items)
    theta = np.array([m.theta_rad for m in items])
    phi = np.array([m.phi_rad for m in items])
    predicted = model.counts_to_xyz(counts, theta, phi)
    measured = np.array([m.xyz for m in items])
    return ErrorStats.of(_delta_e(predicted, measured, white))


def _fit_angles(data: MeasurementSet, black_on_axis: np.ndarray) -> tuple[AngularQuadric, FalloffModel, float]:
    """Black quadric, fall-off paraboloid and the smallest fall-off over the measured views."""
    angular = data.select("angular")
    if not any(m.theta_rad != 0.0 for m in angular):
        return AngularQuadric.constant(black_on_axis), FalloffModel.none(), 1.0
    blacks = [m for m in angular if m.label == "black"]
    if len(blacks) < 3:
        raise InputError("characterization: angular sweeps need the black at three or more views")
    theta_k = np.array([m.theta_rad for m in blacks])
    phi_k = np.array([m.phi_rad for m in blacks])
    black_fit = AngularQuadric.fit(theta_k, phi_k, np.array([m.xyz for m in blacks]))
    coefficients = black_fit.coefficients.copy()
    coefficients[0] = black_on_axis
    black_model = AngularQuadric(coefficients)

    def view_key(m: Measurement) -> tuple[float, float]:
        return (round(m.theta_rad, 9), round(m.phi_rad, 9) if m.theta_rad != 0.0 else 0.0)

    black_at = {view_key(m): m.xyz for m in blacks}
    reference: dict[str, float] = {}
    for m in angular:
        if m.theta_rad == 0.0 and m.label != "black":
            reference[m.label] = float(m.xyz[1] - black_at[view_key(m)][1])
    theta, phi, relative = [], [], []
    for m in angular:
        if m.label == "black" or m.label not in reference:
            continue
        key = view_key(m)
        if key not in black_at:
            raise InputError(f"characterization: no black measured at view θ={m.theta_rad:.4f}, φ={m.phi_rad:.4f}")
        above = float(m.xyz[1] - black_at[key][1])
        if reference[m.label] <= 0 or above <= 0:
            raise InputError(f"characterization: {m.label} is not brighter than black at θ={m.theta_rad:.4f}")
        theta.append(m.theta_rad)
        phi.append(m.phi_rad)
        relative.append(above / reference[m.label])
    if not theta:
        raise InputError("characterization: angular sweeps need the white, grays or primaries on axis")
    falloff = FalloffModel.fit(np.array(theta), np.array(phi), np.array(relative))
    views = np.array(sorted({view_key(m) for m in angular}))
    min_falloff = float(np.min(falloff(views[:, 0], views[:, 1])))
    return black_model, falloff, min_falloff
