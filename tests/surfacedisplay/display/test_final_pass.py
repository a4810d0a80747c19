"""The numpy final pass: flare subtraction, per-pixel angles, 10-bit and dithered 8-bit output."""

from __future__ import annotations

import math

import numpy as np
import pytest

from surfacedisplay.display import AngularQuadric, DisplayModel, FalloffModel, FlareLights
from surfacedisplay.display.final_pass import (
    bayer_index,
    encode_counts,
    final_pass,
    predicted_flare_xyz,
    shader_inputs,
    view_angles,
)
from surfacedisplay.display.lut import COUNT_MAX, LUT_SIZE
from surfacedisplay.errors import InputError
from surfacedisplay.render.gpu.source import compose, uniforms_anywhere


def make_model(headroom=0.8) -> DisplayModel:
    d = np.arange(LUT_SIZE) / COUNT_MAX
    lut = np.stack([d**2.2, d**2.3, d**2.1])
    matrix = np.array([[193.9, 113.5, 74.1], [98.0, 255.4, 48.0], [4.6, 29.8, 403.3]])
    black = np.zeros((5, 3))
    black[0] = [0.638, 0.730, 1.021]
    black[3] = black[4] = 0.5 * black[0]
    falloff = FalloffModel(AngularQuadric(np.array([1.0, 0.0, 0.0, -0.45, -0.7])))
    return DisplayModel(lut, matrix, AngularQuadric(black), falloff, headroom=headroom)


def test_bayer_matrix_is_a_permutation_with_even_spread():
    rows, cols = np.indices((8, 8))
    index = bayer_index(rows, cols)
    assert sorted(index.ravel().tolist()) == list(range(64))
    assert index[0, 0] == 0
    # Each 2×2 block holds one value from each quarter of the range.
    quarters = index[:2, :2].ravel() // 16
    assert sorted(quarters.tolist()) == [0, 1, 2, 3]


def test_dithered_8_bit_keeps_the_11_bit_level_on_average():
    level = 1234.4  # between 8-bit codes
    counts = np.full((64, 64, 3), level)
    codes = encode_counts(counts, 8)
    mean_code = codes.astype(float).mean(axis=(0, 1))
    assert np.allclose(mean_code, level / COUNT_MAX * 255, atol=1.0 / 64)
    assert set(np.unique(codes).tolist()) == {int(level / COUNT_MAX * 255), int(level / COUNT_MAX * 255) + 1}
    plain = encode_counts(counts, 8, dither=False)
    assert abs(plain.astype(float).mean() - level / COUNT_MAX * 255) > 0.2


def test_10_bit_rounds():
    counts = np.array([[[0.0, 2047.0, 1023.5]]])
    assert encode_counts(counts, 10).tolist() == [[[0, 1023, 512]]]
    with pytest.raises(InputError):
        encode_counts(counts, 0)


def test_view_angles():
    points = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]])
    theta, phi = view_angles(points, [0, 0, 1.0], [1.0, 0, 0], np.array([0.0, 0.0, 0.5]))
    assert theta[0] == pytest.approx(0.0)
    assert theta[1] == pytest.approx(math.atan2(0.1, 0.5))
    assert phi[1] == pytest.approx(math.pi)
    _, phi_up = view_angles(np.zeros(3), [0, 0, 1.0], [1.0, 0, 0], np.array([0.0, 0.3, 0.5]))
    assert phi_up == pytest.approx(math.pi / 2)


def test_flare_is_subtracted_and_deficit_reported():
    model = make_model()
    target = np.full((2, 2, 3), 50.0)
    target[0, 0] = [0.5, 0.5, 0.5]  # darker than the flare below
    flare = np.full((2, 2, 3), 2.0)
    with_flare = final_pass(target, 0.0, 0.0, model, flare_xyz=flare)
    # What the panel emits plus the flare is the target.
    emitted = model.counts_to_xyz(with_flare.counts[1, 1])
    assert np.allclose(emitted + 2.0, 50.0, atol=1e-6)
    assert with_flare.deficit_mask.tolist() == [[True, False], [False, False]]
    assert np.allclose(with_flare.flare_deficit[0, 0], 1.5)
    assert with_flare.out_of_gamut[0, 0]
    summary = with_flare.summary()
    assert summary["flare_deficit_pixels"] == 1 and summary["out_of_gamut"] >= 1


def test_per_pixel_angles_compensate_falloff():
    model = make_model()
    target = np.full((1, 3, 3), 100.0)
    theta = np.array([[0.0, math.radians(20), math.radians(30)]])
    result = final_pass(target, theta, 0.0, model, output_bits=16)
    assert np.all(np.diff(result.counts[0, :, 1]) > 0)
    for column in range(3):
        shown = model.counts_to_xyz(result.counts[0, column], theta[0, column], 0.0)
        assert np.allclose(shown, 100.0, rtol=1e-6)


def test_predicted_flare_needs_xyz_colours():
    lights = FlareLights([[0.0, 1.0, 1.0]], [0.0, -1.0, 0.0], [1000.0], 0.01)
    with pytest.raises(InputError, match="XYZ"):
        predicted_flare_xyz(np.zeros((1, 1, 3)), [0, 0, 1.0], [0, 0, 1.0], lights)


def test_shader_inputs_and_source():
    model = make_model()
    inputs = shader_inputs(model, output_bits=8, viewport_height=20)
    assert inputs.lut_texture.shape == (1, 2048, 3) and inputs.lut_texture.dtype == np.float32
    assert inputs.uniforms["sd_dither"] == 1 and inputs.uniforms["sd_viewport_height"] == 20
    m = np.array(inputs.uniforms["sd_xyz_to_scalars"]).reshape(3, 3).T
    assert np.allclose(m, model.inverse_matrix)
    assert set(inputs.uniforms) <= uniforms_anywhere("final_pass.frag.glsl")
    source = compose("final_pass.frag.glsl")
    assert "sd_display_counts" in source and "sd_encode" in source
