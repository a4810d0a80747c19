"""The other generators: colorchecker, gloss_samples, metamer_pair, impasto, print, and the textures."""

from __future__ import annotations

import numpy as np
import pytest

from stimuli.glossmeter import Glossmeter
from stimuli.registry import GENERATORS
from stimuli.textures import canvas_height
from surfacedisplay.errors import InputError


def test_every_generator_of_the_issue_is_registered_with_a_schema():
    for name in ("patch_array", "colorchecker", "gloss_samples", "metamer_pair", "impasto", "print"):
        entry = GENERATORS.entry(name)
        assert entry.meta["schema"]["additionalProperties"] is False
        assert entry.description


def test_colorchecker_has_the_real_size_and_the_datasets_spectra():
    from surfacedisplay.spectral import datasets

    maps = GENERATORS.get("colorchecker")({"texel_mm": 4})
    assert maps.size_m == pytest.approx((0.2794, 0.2159))
    _, spectra = datasets.reflectances("ColorChecker N Ohta")
    index = maps.rho_d_spectral.weights.argmax(axis=-1)
    assert set(np.unique(index)) == set(range(25))
    assert np.allclose(maps.rho_d_spectral.spectra[1:], spectra[:24])
    # patch 1 (dark skin) sits in the top-left, patch 24 (black) bottom-right
    rows, cols = np.nonzero(index == 1)
    assert rows.mean() < index.shape[0] / 4 and cols.mean() < index.shape[1] / 6
    rows, cols = np.nonzero(index == 24)
    assert rows.mean() > 3 * index.shape[0] / 4 and cols.mean() > 5 * index.shape[1] / 6
    with pytest.raises(InputError, match="patch_mm"):
        GENERATORS.get("colorchecker")({"patch_mm": 60})


def test_gloss_samples_read_their_gloss_on_the_virtual_glossmeter():
    maps = GENERATORS.get("gloss_samples")({"gloss_units": [10, 40, 80], "texel_mm": 4})
    meter = Glossmeter()
    samples = maps.description["samples"]
    for sample in samples:
        reading = meter.gloss_units(sample["rho_d"], sample["rho_s"], sample["alpha"])
        assert reading == pytest.approx(sample["gloss_units"], abs=1e-3)
    alphas = [s["alpha"] for s in samples]
    assert alphas[0] > alphas[1] > alphas[2]
    # left to right on the map
    index = maps.rho_d_spectral.weights.argmax(axis=-1)
    middle = index.shape[0] // 2
    order = [v for v in dict.fromkeys(index[middle]) if v]
    assert order == [1, 2, 3]
    assert maps.alpha[middle][index[middle] == 1][0] == pytest.approx(alphas[0])


def test_a_test_reference_pair_puts_the_test_on_its_side():
    left = GENERATORS.get("gloss_samples")({"test_gloss_units": 60, "reference_gloss_units": 10, "test_side": 0})
    right = GENERATORS.get("gloss_samples")({"test_gloss_units": 60, "reference_gloss_units": 10, "test_side": 1})
    assert [s["gloss_units"] for s in left.description["samples"]] == [60, 10]
    assert [s["gloss_units"] for s in right.description["samples"]] == [10, 60]
    with pytest.raises(InputError, match="gloss_units"):
        GENERATORS.get("gloss_samples")({"rho_d": 0.2})


def test_metamer_pair_matches_under_a_and_not_under_d65():
    maps = GENERATORS.get("metamer_pair")({"target_delta_e": 5.0, "texel_mm": 5})
    assert maps.description["delta_e00"]["A"] < 0.05
    assert maps.description["delta_e00"]["D65"] == pytest.approx(5.0, abs=0.05)
    first, second = maps.rho_d_spectral.spectra[1:]
    assert not np.allclose(first, second)


def test_impasto_varies_gloss_and_colour_over_a_relief():
    maps = GENERATORS.get("impasto")({"texel_mm": 3, "strokes": 10})
    assert maps.has_relief
    assert np.ptp(maps.alpha) > 0.05 and np.ptp(maps.rho_s) > 0.01
    assert np.ptp(maps.rho_d[..., 2]) > 0.1


def test_print_split_paper_is_matte_canvas_left_and_glossy_smooth_right():
    maps = GENERATORS.get("print")({"texel_mm": 4, "colours": 12})
    width = maps.shape[1]
    left, right = slice(0, width // 2), slice(width // 2, width)
    assert np.allclose(maps.rho_s[:, left], 0.01) and np.allclose(maps.rho_s[:, right], 0.06)
    assert np.ptp(maps.height_m[:, left]) > 0 and np.ptp(maps.height_m[:, right]) == 0
    assert maps.description["inks"] <= 12
    glossy = GENERATORS.get("print")({"texel_mm": 4, "colours": 12, "paper": "glossy_smooth"})
    assert not glossy.has_relief
    with pytest.raises(InputError, match="cannot read"):
        GENERATORS.get("print")({"image": "/nonexistent/photo.png", "texel_mm": 4})


def test_canvas_relief_is_bounded_and_needs_two_texels_per_thread():
    height = canvas_height((40, 40), 0.5e-3, 3e-3, 0.2e-3, seed=1)
    assert height.min() == 0.0 and height.max() == pytest.approx(0.2e-3)
    assert not np.array_equal(height, canvas_height((40, 40), 0.5e-3, 3e-3, 0.2e-3, seed=2))
    with pytest.raises(InputError, match="two texels"):
        canvas_height((10, 10), 1e-3, 1.5e-3, 1e-4)
