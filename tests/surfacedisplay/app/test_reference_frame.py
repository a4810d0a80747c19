"""The reference frame: the renderer's nearest-texel rule, and one pixel per texel without a window size."""

from __future__ import annotations

import numpy as np

from surfacedisplay.app.reference_frame import reference_codes
from surfacedisplay.display.calibration_io import read_calibration
from surfacedisplay.render.gpu.texel_grid import texel_of_pixel
from surfacedisplay.render.scene import Scene


def test_texel_of_pixel_is_identity_at_one_to_one_and_blocks_when_magnified():
    rows, cols = texel_of_pixel((40, 60), (60, 40))
    np.testing.assert_array_equal(rows, np.arange(40)) and np.testing.assert_array_equal(cols, np.arange(60))
    rows, cols = texel_of_pixel((3, 2), (4, 6))
    np.testing.assert_array_equal(rows, [0, 0, 1, 1, 2, 2])
    np.testing.assert_array_equal(cols, [0, 0, 1, 1])
    rows, cols = texel_of_pixel((48, 64), (250, 190))  # non-integer: every texel used, in order
    assert rows[0] == 0 and rows[-1] == 47 and np.all(np.diff(rows) >= 0) and set(rows) == set(range(48))
    assert cols[0] == 0 and cols[-1] == 63 and np.all(np.diff(cols) >= 0) and set(cols) == set(range(64))


def test_magnified_reference_spreads_the_texels_counts(calibration_file):
    model = read_calibration(calibration_file).model
    scene = Scene.from_yaml("colorchecker")
    one = reference_codes(scene, model, output_bits=10)
    assert one.codes.shape == (40, 60, 3) and not one.dithered
    big = reference_codes(scene, model, output_bits=10, window_size=(120, 80))
    assert big.codes.shape == (80, 120, 3)
    np.testing.assert_array_equal(big.codes[::2, ::2], one.codes)
    np.testing.assert_array_equal(big.codes[1::2, 1::2], one.codes)
    dithered = reference_codes(scene, model, output_bits=8, window_size=(120, 80))
    assert dithered.dithered and dithered.codes.max() <= 255
    # the 8-bit dither averages to the 10-bit level over a patch
    block = dithered.codes[20:28, 8:16].astype(float).mean() * 1023 / 255
    assert abs(block - big.codes[20:28, 8:16].astype(float).mean()) < 4.0
