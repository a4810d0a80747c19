"""A simulated LCD panel: what the PR-655 twin measures.

It is the physical display in simulation, not a display model: spectral
radiance out of the panel for a drive level at a view direction. Its parts:

* real primary spectra: colour-science's ``MSDS_DISPLAY_PRIMARIES``
  (``"Apple Studio Display"``, an LCD), each scaled so that the full white is
  D65-coloured at the requested peak (400 cd/m² with the black included, as
  the EIZO RX220 of ImpastoR section 3.4.1);
* a black (light leaking through the closed cells) of 0.73 cd/m² on axis,
  slightly bluish, rising off axis;
* a gamma-like per-channel response with an offset ("toe"), different per
  channel, and quantisation of the input to the framebuffer's bits;
* angular fall-off ``cos(θ)^p(φ)`` with ``p(φ) = p_L cos²φ + p_P sin²φ``
  (landscape and portrait differ, as in Fig. 9) and no change of
  chromaticity; it is not an elliptical paraboloid, so the model's fit is a
  real approximation.

Radiance is in W sr⁻¹ m⁻² nm⁻¹ on the panel's wavelength sampling (the 5 nm
grid unless resampled with :meth:`SimulatedPanel.resampled`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # annotations only
    pass

from surfacedisplay.errors import InputError
from surfacedisplay.spectral.radiometry import radiance_to_xyz

#: Name of the colour-science primaries the default panel uses.
DEFAULT_PRIMARIES = "Apple Studio Display"
#: CIE 1931 chromaticity of D65.
D65_XY = (0.3127, 0.3290)


def _cmfs_on(wavelengths_nm: np.ndarray) -> np.ndarray:
    """CIE 1931 2° colour-matching functions sampled at ``wavelengths_nm`` (colour-science)."""
    import colour  # noqa: PLC0415 - heavy: colour-science 0.4.7 loads matplotlib.pyplot when imported (seconds)

    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    return np.asarray(cmfs[np.asarray(wavelengths_nm, dtype=float)], dtype=float)


def _xy_to_xyz(xy: tuple[float, float], luminance: float) -> np.ndarray:
    x, y = xy
    return np.array([x / y, 1.0, (1.0 - x - y) / y]) * luminance


@dataclass(frozen=True)
class SimulatedPanel:
    """Spectral radiance of a simulated LCD for drive levels and view angles.

    Parameters
    ----------
    wavelengths_nm
        (L,) sampling of the spectra.
    primaries
        (L, 3) radiance of each channel at full drive above black, on axis.
    black
        (L,) radiance at zero drive, on axis.
    gammas
        (3,) exponents of the channel responses.
    toe
        Offset of the gamma-like response (0 for a pure power law).
    input_bits
        Bits of the framebuffer the panel receives; drives are quantised to it.
    falloff_exponent_landscape, falloff_exponent_portrait
        p_L and p_P of the fall-off ``cos(θ)^p(φ)``.
    black_rise_at_30deg
        Relative rise of the black at 30° off axis (it grows as 1 − cos θ).
    """

    wavelengths_nm: np.ndarray
    primaries: np.ndarray
    black: np.ndarray
    gammas: tuple[float, float, float] = (2.20, 2.30, 2.10)
    toe: float = 0.03
    input_bits: int = 10
    falloff_exponent_landscape: float = 1.0
    falloff_exponent_portrait: float = 1.5
    black_rise_at_30deg: float = 0.25

    def __post_init__(self) -> None:
        wavelengths = np.asarray(self.wavelengths_nm, dtype=float)
        primaries = np.asarray(self.primaries, dtype=float)
        black = np.asarray(self.black, dtype=float)
        if primaries.shape != (wavelengths.size, 3) or black.shape != wavelengths.shape:
            raise InputError("simulated panel: primaries must be (L, 3) and black (L,) on the wavelengths")
        if np.any(primaries < 0) or np.any(black < 0):
            raise InputError("simulated panel: spectra must be non-negative")
        if not 1 <= int(self.input_bits) <= 16:
            raise InputError(f"simulated panel: input_bits must be 1..16, got {self.input_bits}")
        for array in (wavelengths, primaries, black):
            array.setflags(write=False)
        object.__setattr__(self, "wavelengths_nm", wavelengths)
        object.__setattr__(self, "primaries", primaries)
        object.__setattr__(self, "black", black)
        object.__setattr__(self, "gammas", tuple(float(g) for g in self.gammas))

    @classmethod
    def default(
        cls,
        *,
        peak_cd_m2: float = 400.0,
        black_cd_m2: float = 0.73,
        white_xy: tuple[float, float] = D65_XY,
        primaries_name: str = DEFAULT_PRIMARIES,
        **settings: object,
    ) -> SimulatedPanel:
        """The panel of ImpastoR: 400 cd/m² peak, 0.73 cd/m² black, D65 white.

        Parameters
        ----------
        peak_cd_m2
            Luminance of the full white (black included).
        black_cd_m2
            Luminance of the black on axis.
        white_xy
            Chromaticity of the full white.
        primaries_name
            Key of ``colour.MSDS_DISPLAY_PRIMARIES``.
        **settings
            Other fields of the class (gammas, toe, input_bits, ...).
        """
        import colour  # noqa: PLC0415 - heavy: colour-science 0.4.7 loads matplotlib.pyplot when imported (seconds)

        if not peak_cd_m2 > black_cd_m2 > 0:
            raise InputError("simulated panel: need peak > black > 0 cd/m²")
        try:
            msds = colour.MSDS_DISPLAY_PRIMARIES[primaries_name]
        except KeyError:
            names = ", ".join(colour.MSDS_DISPLAY_PRIMARIES.keys())
            raise InputError(f"simulated panel: unknown primaries {primaries_name!r} (known: {names})") from None
        wavelengths = np.arange(380.0, 781.0, 5.0)
        raw = np.asarray(msds.copy().align(colour.SpectralShape(380, 780, 5)).values, dtype=float)
        raw = np.clip(raw, 0.0, None)
        cmfs = _cmfs_on(wavelengths)
        raw_xyz = 683.0 * 5.0 * cmfs.T @ raw  # (3, 3): columns are the primaries' XYZ
        black_shape = raw @ np.array([0.8, 1.0, 1.6])
        black = black_shape * black_cd_m2 / (683.0 * 5.0 * cmfs[:, 1] @ black_shape)
        white_above_black = _xy_to_xyz(white_xy, peak_cd_m2) - 683.0 * 5.0 * cmfs.T @ black
        gains = np.linalg.solve(raw_xyz, white_above_black)
        if np.any(gains <= 0):
            raise InputError(f"simulated panel: white {white_xy} is outside the primaries' gamut")
        return cls(wavelengths, raw * gains, black, **settings)  # type: ignore[arg-type]

    def resampled(self, wavelengths_nm: np.ndarray) -> SimulatedPanel:
        """The same panel with spectra evaluated at other wavelengths.

        colour-science's interpolator of the tabulated spectra is taken as
        the continuous spectrum (its default for uniform data).
        """
        import colour  # noqa: PLC0415 - heavy: colour-science 0.4.7 loads matplotlib.pyplot when imported (seconds)

        wavelengths_nm = np.asarray(wavelengths_nm, dtype=float)

        def at(values: np.ndarray) -> np.ndarray:
            sd = colour.SpectralDistribution(values, self.wavelengths_nm)
            return np.clip(np.asarray(sd[wavelengths_nm], dtype=float), 0.0, None)

        primaries = np.stack([at(self.primaries[:, c]) for c in range(3)], axis=-1)
        return dataclasses.replace(self, wavelengths_nm=wavelengths_nm, primaries=primaries, black=at(self.black))

    # -- physics ------------------------------------------------------------------------------
    def quantise(self, drive: np.ndarray) -> np.ndarray:
        """Drive levels in [0, 1] as the framebuffer delivers them (``input_bits``)."""
        levels = (1 << int(self.input_bits)) - 1
        return np.round(np.clip(np.asarray(drive, dtype=float), 0.0, 1.0) * levels) / levels

    def response(self, drive: np.ndarray) -> np.ndarray:
        """Normalised channel output (0 at drive 0, 1 at drive 1) of (..., 3) drives."""
        drive = self.quantise(drive)
        gammas = np.asarray(self.gammas)
        base = (self.toe / (1.0 + self.toe)) ** gammas
        raised = ((drive + self.toe) / (1.0 + self.toe)) ** gammas
        return (raised - base) / (1.0 - base)

    def falloff(self, theta_rad: np.ndarray | float, phi_rad: np.ndarray | float) -> np.ndarray:
        """Luminance factor at the view angles (1 on axis)."""
        theta = np.asarray(theta_rad, dtype=float)
        phi = np.asarray(phi_rad, dtype=float)
        landscape = self.falloff_exponent_landscape * np.cos(phi) ** 2
        exponent = landscape + self.falloff_exponent_portrait * np.sin(phi) ** 2
        return np.clip(np.cos(theta), 0.0, 1.0) ** exponent

    def black_factor(self, theta_rad: np.ndarray | float) -> np.ndarray:
        """Black luminance at θ relative to on axis."""
        rise = (1.0 - np.cos(np.asarray(theta_rad, dtype=float))) / (1.0 - np.cos(np.pi / 6.0))
        return 1.0 + self.black_rise_at_30deg * rise

    def radiance(
        self, drive: np.ndarray, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """Spectral radiance towards a view for (..., 3) drives: (..., L)."""
        scalars = self.response(drive)
        factor = np.asarray(self.falloff(theta_rad, phi_rad))[..., None]
        black = np.asarray(self.black_factor(theta_rad))[..., None] * self.black
        return factor * (scalars @ self.primaries.T) + black

    def xyz(
        self, drive: np.ndarray, theta_rad: np.ndarray | float = 0.0, phi_rad: np.ndarray | float = 0.0
    ) -> np.ndarray:
        """Absolute XYZ of :meth:`radiance` by colour-science integration."""
        return radiance_to_xyz(self.wavelengths_nm, self.radiance(drive, theta_rad, phi_rad))
