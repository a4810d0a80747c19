"""The display model of ImpastoR Eq. 1, forward and inverse.

Forward, from 11-bit digital counts ``c`` at view angles (θ, φ) to absolute
XYZ (Y in cd/m²)::

    s   = LUT(c)                                   (per channel, 2048 entries)
    XYZ = L_factor(θ, φ) · M · s + K(θ, φ)

with ``M`` the 3×3 matrix whose columns are the XYZ of each primary at its
maximum minus the black, measured on axis, ``K(θ, φ)`` the black XYZ at that
view and ``L_factor`` the fall-off (an elliptical paraboloid, 1 on axis).

Inverse, from a target XYZ::

    s_eq    = M⁻¹ (XYZ − K(θ, φ))          on-axis-equivalent scalars
    s_eq    → gamut policy into [0, headroom]   (mask of what changed)
    s_drive = s_eq / L_factor(θ, φ)         boost off axis (≤ 1 by headroom)
    c       = LUT⁻¹(s_drive)

*Headroom*: the on-axis peak is restricted to ``headroom`` times the panel's
maximum (the paper keeps 320 of 400 cd/m², 0.8) so that a colour looks the
same from every view in the measured range: off axis, where the panel is
dimmer, the drive is raised by 1/L_factor and still fits. A view so oblique
that even the full drive cannot compensate is reported out of gamut for that
pixel, and its drive is brought to the panel's limit by the same policy.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from surfacedisplay.display.angular import AngularQuadric, FalloffModel
from surfacedisplay.display.gamut import GamutPolicy, map_into_gamut, out_of_gamut
from surfacedisplay.display.lut import COUNT_MAX, LUT_SIZE, lut_forward, lut_inverse, monotone_lut, validate_lut
from surfacedisplay.errors import InputError


@dataclass(frozen=True)
class InverseResult:
    """What :meth:`DisplayModel.xyz_to_counts` returns.

    Attributes
    ----------
    counts : numpy.ndarray
        (..., 3) fractional counts on the 11-bit scale, in [0, 2047].
    out_of_gamut : numpy.ndarray
        (...,) True where the target could not be shown as asked and the
        gamut policy changed it.
    drive_scalars : numpy.ndarray
        (..., 3) the normalised scalars actually driven (after the policy
        and the fall-off boost).
    """

    counts: np.ndarray
    out_of_gamut: np.ndarray
    drive_scalars: np.ndarray

    @property
    def n_out_of_gamut(self) -> int:
        """How many colours were out of gamut."""
        return int(np.count_nonzero(self.out_of_gamut))


@dataclass(frozen=True)
class DisplayModel:
    """Eq. 1 with its LUTs, matrix, black and fall-off.

    Parameters
    ----------
    lut
        (3, 2048) forward LUTs: normalised scalar of each channel at counts 0..2047.
    primary_matrix_xyz
        (3, 3) columns: XYZ of the red, green, blue maximum minus the black, on axis (cd/m²).
    black
        Black XYZ as a function of view angles (an :class:`AngularQuadric` with (5, 3) coefficients).
    falloff
        The fall-off factor L_factor(θ, φ).
    headroom
        On-axis peak as a fraction of the panel's maximum (0 < headroom ≤ 1).
    gamut_policy
        ``"clip"`` or ``"scale"`` (see :mod:`surfacedisplay.display.gamut`).
    """

    lut: np.ndarray
    primary_matrix_xyz: np.ndarray
    black: AngularQuadric
    falloff: FalloffModel
    headroom: float = 0.8
    gamut_policy: GamutPolicy = GamutPolicy.CLIP
    # derived in __post_init__ (not arguments, not compared): M⁻¹ and the strictly increasing LUTs
    _inverse_matrix: np.ndarray = field(init=False, repr=False, compare=False)
    _monotone_lut: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        lut = validate_lut(self.lut, where="display model lut")
        matrix = np.asarray(self.primary_matrix_xyz, dtype=float)
        if matrix.shape != (3, 3) or not np.all(np.isfinite(matrix)):
            raise InputError(f"display model primary_matrix_xyz: expected finite (3, 3), got {matrix.shape}")
        if abs(np.linalg.det(matrix)) < 1e-12 * max(1.0, np.abs(matrix).max()) ** 3:
            raise InputError("display model primary_matrix_xyz is singular")
        if np.any(matrix[1] <= 0):
            raise InputError("display model primary_matrix_xyz: every primary needs a positive luminance")
        if self.black.coefficients.shape != (5, 3):
            raise InputError(f"display model black: expected (5, 3) coefficients, got {self.black.coefficients.shape}")
        if not 0.0 < float(self.headroom) <= 1.0:
            raise InputError(f"display model headroom must be in (0, 1], got {self.headroom}")
        lut = lut.copy()
        lut.setflags(write=False)
        matrix = matrix.copy()
        matrix.setflags(write=False)
        inverse_matrix = np.linalg.inv(matrix)
        inverse_matrix.setflags(write=False)
        monotone = np.stack([monotone_lut(channel) for channel in lut])
        monotone.setflags(write=False)
        object.__setattr__(self, "lut", lut)
        object.__setattr__(self, "primary_matrix_xyz", matrix)
        object.__setattr__(self, "headroom", float(self.headroom))
        object.__setattr__(self, "gamut_policy", GamutPolicy.parse(self.gamut_policy))
        object.__setattr__(self, "_inverse_matrix", inverse_matrix)
        object.__setattr__(self, "_monotone_lut", monotone)

    # -- derived quantities -----------------------------------------------------------------
    @property
    def inverse_matrix(self) -> np.ndarray:
        """M⁻¹: XYZ above black to on-axis scalars."""
        return self._inverse_matrix

    @property
    def monotone_lut(self) -> np.ndarray:
        """(3, 2048) strictly increasing LUTs the inverse uses."""
        return self._monotone_lut

    @property
    def luminance_weights(self) -> np.ndarray:
        """(3,) luminance of each primary at scalar 1 above black (the Y row of M)."""
        return self.primary_matrix_xyz[1].copy()

    def black_xyz(self, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0) -> np.ndarray:
        """K(θ, φ): (..., 3) black XYZ at the view angles."""
        return self.black(theta_rad, phi_rad)

    def peak_white_xyz(self, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0) -> np.ndarray:
        """XYZ of the brightest white the model shows the same from every view (headroom · M · 1 + K)."""
        return self.headroom * self.primary_matrix_xyz.sum(axis=1) + self.black_xyz(theta_rad, phi_rad)

    def with_settings(self, **changes: Any) -> DisplayModel:
        """A copy with some fields changed (for example ``headroom`` or ``gamut_policy``)."""
        return dataclasses.replace(self, **changes)

    def with_peak_luminance(self, peak_cd_m2: float) -> DisplayModel:
        """A copy whose on-axis peak white is ``peak_cd_m2`` (sets the headroom).

        ImpastoR restricted its 400 cd/m² display to a 320 cd/m² peak to leave
        headroom for the fall-off compensation (Ferwerda 2014, section 3.4).

        Parameters
        ----------
        peak_cd_m2
            On-axis luminance of the brightest white the model will show, cd/m².

        Raises
        ------
        InputError
            When the peak is not between the display's black and its full white.

        Notes
        -----
        The headroom is the fraction of the range above black that is used:
        ``(peak - black) / (white - black)``; a peak at full white keeps
        headroom 1.
        """
        black_y = float(self.black_xyz()[1])
        white_y = black_y + float(self.luminance_weights.sum())
        headroom = (float(peak_cd_m2) - black_y) / (white_y - black_y)
        if not (math.isfinite(headroom) and 0 < headroom <= 1):
            raise InputError(f"peak {peak_cd_m2:g} cd/m² is outside the display's range "
                             f"({black_y:.2f}..{white_y:.1f} cd/m²)")
        return self.with_settings(headroom=headroom)

    # -- Eq. 1 -----------------------------------------------------------------------------------
    def counts_to_scalars(self, counts: np.ndarray) -> np.ndarray:
        """(..., 3) counts to (..., 3) normalised scalars through the forward LUTs."""
        counts = _as_triplets(counts, "counts")
        return np.stack([lut_forward(self.lut[c], counts[..., c]) for c in range(3)], axis=-1)

    def scalars_to_counts(self, scalars: np.ndarray) -> np.ndarray:
        """(..., 3) scalars to (..., 3) fractional counts through the inverse LUTs."""
        scalars = _as_triplets(scalars, "scalars")
        return np.stack([lut_inverse(self.monotone_lut[c], scalars[..., c]) for c in range(3)], axis=-1)

    def counts_to_xyz(
        self, counts: np.ndarray, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """Forward Eq. 1.

        Parameters
        ----------
        counts
            (..., 3) counts on the 11-bit scale (fractional allowed).
        theta_rad, phi_rad
            View angles, broadcasting to (...).

        Returns
        -------
        numpy.ndarray
            (..., 3) absolute XYZ (Y in cd/m²).
        """
        return self.scalars_to_xyz(self.counts_to_scalars(counts), theta_rad, phi_rad)

    def scalars_to_xyz(
        self, scalars: np.ndarray, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """Forward Eq. 1 from the normalised scalars (the LUTs' outputs): ``L_factor · M s + K``.

        Parameters
        ----------
        scalars
            (..., 3) normalised scalars.
        theta_rad, phi_rad
            View angles, broadcasting to (...).

        Returns
        -------
        numpy.ndarray
            (..., 3) absolute XYZ (Y in cd/m²).
        """
        scalars = _as_triplets(scalars, "scalars")
        factor = self.falloff(theta_rad, phi_rad)[..., None]
        return factor * (scalars @ self.primary_matrix_xyz.T) + self.black_xyz(theta_rad, phi_rad)

    def equivalent_scalars(
        self, xyz: np.ndarray, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """On-axis-equivalent scalars ``M⁻¹ (XYZ − K(θ, φ))`` before any gamut mapping."""
        xyz = _as_triplets(xyz, "xyz")
        return (xyz - self.black_xyz(theta_rad, phi_rad)) @ self.inverse_matrix.T

    def xyz_to_counts(
        self,
        xyz: np.ndarray,
        theta_rad: np.ndarray | float = 0.0,
        phi_rad: np.ndarray | float = 0.0,
        *,
        gamut_policy: GamutPolicy | str | None = None,
    ) -> InverseResult:
        """Inverse Eq. 1 with headroom and a gamut policy.

        Parameters
        ----------
        xyz
            (..., 3) target absolute XYZ.
        theta_rad, phi_rad
            View angles, broadcasting to (...).
        gamut_policy
            Overrides :attr:`gamut_policy` for this call.

        Returns
        -------
        InverseResult
            Counts, out-of-gamut mask and driven scalars.
        """
        policy = self.gamut_policy if gamut_policy is None else GamutPolicy.parse(gamut_policy)
        equivalent = self.equivalent_scalars(xyz, theta_rad, phi_rad)
        outside = out_of_gamut(equivalent, self.headroom)
        mapped = map_into_gamut(equivalent, self.headroom, policy, self.luminance_weights)
        factor = np.broadcast_to(self.falloff(theta_rad, phi_rad), mapped.shape[:-1])
        drive = mapped / factor[..., None]
        too_oblique = out_of_gamut(drive, 1.0)
        if np.any(too_oblique):
            drive = np.where(
                too_oblique[..., None], map_into_gamut(drive, 1.0, policy, self.luminance_weights), drive
            )
        counts = np.clip(self.scalars_to_counts(drive), 0.0, COUNT_MAX)
        return InverseResult(counts=counts, out_of_gamut=outside | too_oblique, drive_scalars=drive)

    # -- persistence -------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """Plain-data form for JSON (see :mod:`surfacedisplay.display.calibration_io`)."""
        return {
            "lut_size": LUT_SIZE,
            "lut": self.lut.tolist(),
            "primary_matrix_xyz": self.primary_matrix_xyz.tolist(),
            "black": self.black.to_dict(),
            "falloff": self.falloff.to_dict(),
            "headroom": self.headroom,
            "gamut_policy": self.gamut_policy.value,
        }

    @classmethod
    def from_dict(cls, data: dict, *, where: str = "display model") -> DisplayModel:
        """Inverse of :meth:`to_dict`.

        Raises
        ------
        InputError
            Naming ``where`` and the field that is missing or wrong.
        """
        if not isinstance(data, dict):
            raise InputError(f"{where}: expected an object")
        try:
            field = "lut_size"
            if int(data.get("lut_size", LUT_SIZE)) != LUT_SIZE:
                raise InputError(f"{where}: lut_size must be {LUT_SIZE}")
            field = "lut"
            lut = validate_lut(np.asarray(data["lut"], dtype=float), where=f"{where}: lut")
            field = "primary_matrix_xyz"
            matrix = np.asarray(data["primary_matrix_xyz"], dtype=float)
            field = "black"
            black = AngularQuadric.from_dict(data["black"])
            field = "falloff"
            falloff = FalloffModel.from_dict(data["falloff"])
            field = "headroom"
            headroom = float(data.get("headroom", 0.8))
            field = "gamut_policy"
            policy = GamutPolicy.parse(data.get("gamut_policy", "clip"))
        except InputError as error:
            raise InputError(f"{where}: field {field}: {error}") from None
        except (KeyError, TypeError, ValueError) as error:
            raise InputError(f"{where}: field {field}: {type(error).__name__}: {error}") from None
        try:
            return cls(lut, matrix, black, falloff, headroom=headroom, gamut_policy=policy)
        except InputError as error:
            raise InputError(f"{where}: {error}") from None


def _as_triplets(values: np.ndarray, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.shape[-1:] != (3,):
        raise InputError(f"{name}: last axis must have 3 entries, got shape {array.shape}")
    return array
