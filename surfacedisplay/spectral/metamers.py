"""A metamer pair (ImpastoR Fig. 4): two reflectances that match under A and not under D65.

The pair is built, not looked up: the second reflectance is the first plus a
smooth *metameric black* of illuminant A -- a combination of Gaussian bumps
constrained to integrate to zero XYZ under A -- the smallest one (least
squares in the bump coefficients, SLSQP from scipy) whose CIEDE2000
difference under D65 reaches ``target_delta_e``, with both reflectances
within [``floor``, ``ceiling``]. Under A the two are metamers exactly (to the
solver's tolerance); under D65 they differ by ``target_delta_e``. The
smallest perturbation keeps the second spectrum smooth, like a real paint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from surfacedisplay.spectral.colorimetry import delta_e00, illuminant_xyz, spectral_xyz
from surfacedisplay.spectral.datasets import cmfs, illuminant
from surfacedisplay.spectral.grid import WAVELENGTHS


@dataclass(frozen=True)
class MetamerPair:
    """Two reflectances (81,) each, metamers under ``match`` but not under ``mismatch``."""

    first: np.ndarray
    second: np.ndarray
    match: str
    mismatch: str


def metamer_pair(
    base_reflectance: float | np.ndarray = 0.4,
    match: str = "A",
    mismatch: str = "D65",
    n_bumps: int = 12,
    floor: float = 0.03,
    ceiling: float = 0.95,
    target_delta_e: float = 6.0,
) -> MetamerPair:
    """Build a metamer pair.

    Parameters
    ----------
    base_reflectance
        The first reflectance: a constant (a neutral grey) or an (81,) array.
    match
        Illuminant under which the pair matches.
    mismatch
        Illuminant under which the difference is maximised.
    n_bumps
        Gaussian bumps spanning the metameric black.
    floor, ceiling
        Bounds on both reflectances.
    target_delta_e
        The CIEDE2000 difference wanted under ``mismatch``.

    Returns
    -------
    MetamerPair
    """
    first = np.broadcast_to(np.asarray(base_reflectance, dtype=float), WAVELENGTHS.shape).copy()
    centres = np.linspace(400.0, 700.0, n_bumps)
    width = centres[1] - centres[0]
    bumps = np.exp(-0.5 * ((WAVELENGTHS[:, None] - centres[None, :]) / width) ** 2)
    s_match = illuminant(match)
    s_mismatch = illuminant(mismatch)
    constraint_matrix = (s_match[:, None] * cmfs()).T @ bumps  # (3, n_bumps)
    constraint_matrix /= np.abs(constraint_matrix).max()
    white = illuminant_xyz(s_mismatch)
    xyz_first = spectral_xyz(first, s_mismatch)

    def mismatch_delta_e(coefficients: np.ndarray) -> float:
        second = np.clip(first + bumps @ coefficients, 0.0, None)
        return float(delta_e00(spectral_xyz(second, s_mismatch), xyz_first, white))

    def objective(coefficients: np.ndarray) -> float:
        return float(coefficients @ coefficients)

    constraints = [
        {"type": "ineq", "fun": lambda c: mismatch_delta_e(c) - target_delta_e},
        {"type": "eq", "fun": lambda c: constraint_matrix @ c, "jac": lambda c: constraint_matrix},
        {"type": "ineq", "fun": lambda c: first + bumps @ c - floor, "jac": lambda c: bumps},
        {"type": "ineq", "fun": lambda c: ceiling - first - bumps @ c, "jac": lambda c: -bumps},
    ]
    rng = np.random.default_rng(1)
    start = rng.normal(0.0, 0.05, n_bumps)
    start -= np.linalg.pinv(constraint_matrix) @ (constraint_matrix @ start)
    result = minimize(
        objective, start, jac=lambda c: 2.0 * c, method="SLSQP", constraints=constraints,
        options={"maxiter": 500, "ftol": 1e-12},
    )
    second = np.clip(first + bumps @ result.x, floor, ceiling)
    return MetamerPair(first=first, second=second, match=match, mismatch=mismatch)
