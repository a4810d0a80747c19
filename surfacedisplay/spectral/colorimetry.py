"""Full spectral integration and colour differences (the ground truth).

The scale is absolute: a spectral radiance S (W sr⁻¹ m⁻² nm⁻¹) reflected by a
reflectance R gives ``XYZ = 683 lm/W · Σ R(λ) S(λ) x̄(λ) Δλ`` with Δλ = 5 nm,
so Y is the luminance in cd/m². A perfect white (R = 1) reflects Y equal to
the luminance S carries. This is colour-science's ``"Integration"`` method of
:func:`colour.sd_to_XYZ` with ``k = 683``; the tests check that.

Colour differences are CIEDE2000 from colour-science, computed in CIELAB with
a stated reference white.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only
    pass

from surfacedisplay.spectral.datasets import cmfs
from surfacedisplay.spectral.grid import K_M_LM_PER_W, WAVELENGTH_STEP_NM, as_spectrum


def spectral_xyz(reflectance: np.ndarray, illuminant: np.ndarray) -> np.ndarray:
    """Full spectral integration of R·S with the CIE 1931 2° observer.

    Parameters
    ----------
    reflectance
        (..., 81) reflectance factors.
    illuminant
        (..., 81) spectral radiance (or relative power); broadcasts against
        ``reflectance``.

    Returns
    -------
    numpy.ndarray
        (..., 3) XYZ on the absolute scale of the module docstring.
    """
    r = as_spectrum(reflectance, name="reflectance")
    s = as_spectrum(illuminant, name="illuminant")
    return K_M_LM_PER_W * WAVELENGTH_STEP_NM * np.einsum("...l,lk->...k", r * s, cmfs())


def illuminant_xyz(illuminant: np.ndarray) -> np.ndarray:
    """XYZ of a perfect white under ``illuminant``: (..., 81) -> (..., 3)."""
    s = as_spectrum(illuminant, name="illuminant")
    return K_M_LM_PER_W * WAVELENGTH_STEP_NM * np.einsum("...l,lk->...k", s, cmfs())


def luminance_cd_m2(illuminant: np.ndarray) -> np.ndarray:
    """Luminance Y carried by a spectral radiance: (..., 81) -> (...)."""
    return illuminant_xyz(illuminant)[..., 1]


def xyz_to_lab(xyz: np.ndarray, white_xyz: np.ndarray) -> np.ndarray:
    """CIELAB of ``xyz`` relative to ``white_xyz`` (colour-science).

    Parameters
    ----------
    xyz
        (..., 3) on any absolute scale.
    white_xyz
        (..., 3) reference white on the same scale (broadcasts).

    Returns
    -------
    numpy.ndarray
        (..., 3) L*, a*, b*.
    """
    import colour  # noqa: PLC0415 - heavy: colour-science 0.4.7 loads matplotlib.pyplot when imported (seconds)

    xyz = np.asarray(xyz, dtype=float)
    white = np.broadcast_to(np.asarray(white_xyz, dtype=float), xyz.shape)
    white_y = white[..., 1:2]
    white_xy = colour.XYZ_to_xy(white / white_y)
    return colour.XYZ_to_Lab(xyz / white_y, white_xy)


def delta_e00(xyz_test: np.ndarray, xyz_reference: np.ndarray, white_xyz: np.ndarray) -> np.ndarray:
    """CIEDE2000 between two XYZ arrays under one reference white.

    Parameters
    ----------
    xyz_test, xyz_reference
        (..., 3) XYZ.
    white_xyz
        (..., 3) reference white (broadcasts).

    Returns
    -------
    numpy.ndarray
        (...) ΔE00 (colour-science ``delta_E(method="CIE 2000")``).
    """
    import colour  # noqa: PLC0415 - heavy: colour-science 0.4.7 loads matplotlib.pyplot when imported (seconds)

    return colour.delta_E(
        xyz_to_lab(xyz_test, white_xyz), xyz_to_lab(xyz_reference, white_xyz), method="CIE 2000"
    )
