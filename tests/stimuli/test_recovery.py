"""Spectral recovery: every method reproduces the colour under its illuminant; failures are one line."""

from __future__ import annotations

import numpy as np
import pytest

from stimuli.colorimetry import reflectance_xyz
from stimuli.recovery import recover_palette, recover_reflectances
from surfacedisplay.errors import InputError
from surfacedisplay.spectral.chromaticity import illuminant_uv, uv_to_xyz, xyz_to_uv


@pytest.mark.parametrize("method", ["Otsu 2018", "Jakob 2019"])
@pytest.mark.parametrize("illuminant", ["A", "D65"])
def test_recovered_spectra_reproduce_u_v_and_y(method, illuminant):
    white = illuminant_uv(illuminant)
    uv = white + np.array([[0.0, 0.0], [0.02, -0.01], [-0.015, -0.02]])
    target = uv_to_xyz(uv, 0.3)
    reflectances = recover_reflectances(target, illuminant, method)
    assert reflectances.shape == (3, 81)
    assert reflectances.min() >= 0.0 and reflectances.max() <= 1.0
    got = reflectance_xyz(reflectances, illuminant)
    assert np.abs(xyz_to_uv(got) - uv).max() < 2e-4
    assert np.allclose(got[:, 1], 0.3, rtol=2e-3)


def test_single_colour_gives_one_spectrum_and_the_palette_is_memoised_read_only():
    xyz = uv_to_xyz(illuminant_uv("A") + 0.01, 0.25)
    assert recover_reflectances(xyz, "A").shape == (81,)
    first = recover_palette(xyz[None], "A")
    assert recover_palette(xyz[None], "A") is first
    assert not first.flags.writeable


def test_impossible_colours_and_bad_arguments_are_refused():
    with pytest.raises(InputError, match="outside the gamut of surface colours"):
        recover_reflectances(uv_to_xyz(np.array([0.30, 0.58]), 0.25), "A", fallback=False)
    with pytest.raises(InputError, match="not one of"):
        recover_reflectances(np.array([0.3, 0.3, 0.3]), "A", method="Smits 1999")
    with pytest.raises(InputError, match="Y > 0"):
        recover_reflectances(np.array([0.3, 0.0, 0.3]), "A")
