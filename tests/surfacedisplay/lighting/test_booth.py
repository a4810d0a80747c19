"""The booth: geometry, sources, absolute scale, captured images."""

from __future__ import annotations

import numpy as np
import pytest

from surfacedisplay.errors import InputError
from surfacedisplay.lighting import (
    BOOTH_SOURCE_NAMES,
    DEFAULT_ILLUMINANCE_LX,
    SOURCE_NAMES,
    LightBooth,
    illuminance_lx,
    load_luminance_image,
)


@pytest.fixture(scope="module")
def booth():
    return LightBooth.default(image_shape=(20, 32))


def test_light_plane_is_on_the_ceiling_facing_down(booth):
    plane = booth.light_plane
    np.testing.assert_allclose(plane.normal, [0, -1, 0])
    assert plane.origin_tl_m[1] == pytest.approx(0.74)
    assert booth.contains(plane.centre_m)
    assert set(booth.walls()) == {"floor", "ceiling", "left", "right", "back"}


@pytest.mark.parametrize("name", ["A", "D50", "D65"])
def test_sources_have_spectra_and_absolute_scale(booth, name):
    source = booth.source(name)
    assert source.spectrum.shape == (81,) and source.spectrum.max() > 0
    e = illuminance_lx(source.luminance_cd_m2, booth.light_plane, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    assert e == pytest.approx(DEFAULT_ILLUMINANCE_LX[name])
    # the image has structure: tubes or bulbs are much brighter than the panel's dimmest part
    image = source.luminance_cd_m2
    assert image.max() > 3 * np.percentile(image, 10)


def test_off_source_is_off(booth):
    assert booth.source("off").is_off
    assert not booth.source("D65").is_off
    with pytest.raises(InputError, match="unknown booth source"):
        booth.source("F11")


def test_planar_emitter_bound(booth):
    # a receiver under a uniform panel gets less than π L; for a 0.8 m × 0.5 m
    # panel 0.2 m above, the rectangle's form factor (Lambert) is ≈ 0.62
    image = np.full((40, 64), 100.0)
    e = illuminance_lx(image, booth.light_plane, booth.light_plane.centre_m - [0, 0.2, 0], np.array([0.0, 1.0, 0.0]))
    a, b, c = 0.4, 0.25, 0.2
    form_factor = (2 / np.pi) * (
        a / np.hypot(a, c) * np.arctan(b / np.hypot(a, c)) + b / np.hypot(b, c) * np.arctan(a / np.hypot(b, c))
    )
    assert e <= np.pi * 100.0
    assert e == pytest.approx(np.pi * 100.0 * form_factor, rel=2e-3)


def test_resample_conserves_flux(booth):
    source = booth.source("A")
    coarse = source.resampled((10, 16))
    assert coarse.luminance_cd_m2.sum() * coarse.area_term_m2 == pytest.approx(
        source.luminance_cd_m2.sum() * source.area_term_m2
    )
    with pytest.raises(InputError):
        source.resampled((7, 16))


def test_load_captured_image(tmp_path, booth):
    rgb = np.ones((6, 10, 3))
    np.save(tmp_path / "cap.npy", rgb)
    image = load_luminance_image(tmp_path / "cap.npy", cd_m2_per_unit=2.0)
    np.testing.assert_allclose(image, 2.0)
    np.savez(tmp_path / "cap.npz", luminance=np.full((6, 10), 3.0))
    captured = booth.with_captured("D65", tmp_path / "cap.npz")
    assert captured.source("D65").luminance_cd_m2.shape == (6, 10)
    np.testing.assert_array_equal(captured.source("D65").spectrum, booth.source("D65").spectrum)
    np.save(tmp_path / "bad.npy", -np.ones((2, 2)))
    with pytest.raises(InputError, match="bad.npy"):
        load_luminance_image(tmp_path / "bad.npy")
    with pytest.raises(InputError, match="missing.npy: file not found"):
        load_luminance_image(tmp_path / "missing.npy")


def test_one_vocabulary_of_booth_source_names_names_every_source_the_booth_renders():
    assert set(BOOTH_SOURCE_NAMES.values()) == set(SOURCE_NAMES) == set(LightBooth.default().sources)
    assert {name: BOOTH_SOURCE_NAMES[name] for name in ("tungsten", "daylight", "off")} == \
        {"tungsten": "A", "daylight": "D65", "off": "off"}
    assert all(name == name.lower() for name in BOOTH_SOURCE_NAMES)
