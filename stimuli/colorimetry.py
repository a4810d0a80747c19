"""Relative colorimetry of the stimuli: XYZ of whites, reflectances and channel values under named illuminants.

Everything here is relative colorimetry: XYZ with Y the luminance factor
(a perfect white under the illuminant has Y = 1). The u′v′ conversions are
the core's (:mod:`surfacedisplay.spectral.chromaticity`).
"""

from __future__ import annotations

import numpy as np

from surfacedisplay.spectral import datasets, illuminant_xyz, spectral_xyz


def illuminant_white_xyz(illuminant: str) -> np.ndarray:
    """XYZ of a perfect white under a named illuminant, normalised to Y = 1 (full integration)."""
    xyz = np.asarray(illuminant_xyz(datasets.illuminant(illuminant)), dtype=float)
    return xyz / xyz[1]


def reflectance_xyz(reflectance: np.ndarray, illuminant: str) -> np.ndarray:
    """Relative XYZ of reflectances under a named illuminant by full integration: (..., 81) -> (..., 3)."""
    spectrum = datasets.illuminant(illuminant)
    white = np.asarray(spectral_xyz(np.ones(81), spectrum), dtype=float)
    return np.asarray(spectral_xyz(np.asarray(reflectance, dtype=float), spectrum), dtype=float) / white[1]


def channel_xyz(channels: np.ndarray, illuminant: str, basis) -> np.ndarray:
    """Relative XYZ the channel pipeline renders for channel reflectances under an illuminant.

    Parameters
    ----------
    channels
        (..., C) channel-coded diffuse reflectances.
    illuminant
        CIE illuminant name.
    basis
        The :class:`surfacedisplay.spectral.ChannelBasis`.

    Returns
    -------
    numpy.ndarray
        (..., 3), a perfect white has Y = 1.
    """
    s_c = basis.normalised_illuminant_channels(datasets.illuminant(illuminant))
    return np.asarray(basis.channels_to_xyz(np.asarray(channels, dtype=float) * s_c), dtype=float)
