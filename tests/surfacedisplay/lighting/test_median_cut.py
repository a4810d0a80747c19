"""Median cut: exact partition, energy conservation, placement."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from surfacedisplay.errors import InputError
from surfacedisplay.lighting import LightBooth, median_cut


def coverage(lights):
    h, w = lights.image_shape
    counts = np.zeros((h, w), dtype=int)
    for r0, r1, c0, c1 in lights.regions:
        counts[r0:r1, c0:c1] += 1
    return counts


@settings(max_examples=80, deadline=None)
@given(
    image=hnp.arrays(np.float64, hnp.array_shapes(min_dims=2, max_dims=2, min_side=1, max_side=24),
                     elements=st.floats(0, 1e4)),
    n=st.integers(1, 40),
)
def test_energy_is_conserved_and_regions_partition(image, n):
    n = min(n, image.size)
    lights = median_cut(image, n)
    assert lights.count == n
    assert np.all(coverage(lights) == 1)
    for (r0, r1, c0, c1), total in zip(lights.regions, lights.luminance_sum_cd_m2):
        assert total == image[r0:r1, c0:c1].sum()
    assert math.fsum(lights.luminance_sum_cd_m2) == pytest.approx(math.fsum(image.ravel()), rel=1e-12, abs=1e-9)
    assert np.all((lights.a >= 0) & (lights.a <= 1) & (lights.b >= 0) & (lights.b <= 1))


def test_equal_energy_on_uniform_image():
    lights = median_cut(np.ones((32, 64)), 32)
    np.testing.assert_allclose(lights.luminance_sum_cd_m2, 64.0)


def test_single_bright_texel_gets_a_light_on_it():
    image = np.zeros((16, 16))
    image[3, 11] = 5.0
    lights = median_cut(image, 4)
    k = int(np.argmax(lights.luminance_sum_cd_m2))
    assert lights.luminance_sum_cd_m2[k] == 5.0
    assert lights.a[k] == pytest.approx(11.5 / 16) and lights.b[k] == pytest.approx(3.5 / 16)


def test_booth_lights_have_world_positions_and_area_term():
    booth = LightBooth.default(image_shape=(20, 32))
    source = booth.source("D65")
    lights = median_cut(source.luminance_cd_m2, 32, booth.light_plane)
    assert lights.position_m.shape == (32, 3)
    np.testing.assert_allclose(lights.position_m[:, 1], booth.light_plane.origin_tl_m[1])
    assert lights.area_term_m2 == pytest.approx(booth.light_plane.area_m2 / (20 * 32))
    # the energy splits evenly on a smooth image (within a texel row/column's worth)
    spread = lights.luminance_sum_cd_m2.std() / lights.luminance_sum_cd_m2.mean()
    assert spread < 0.25


def test_zero_image_and_bad_input():
    lights = median_cut(np.zeros((4, 4)), 8)
    assert lights.count == 8 and np.all(lights.luminance_sum_cd_m2 == 0)
    with pytest.raises(InputError):
        median_cut(np.ones((2, 2)), 5)
    with pytest.raises(InputError):
        median_cut(-np.ones((2, 2)), 1)
