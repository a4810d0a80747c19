"""The texel-grid presenter on the session's headless context: magnified, it gives the direct draw's codes.

The windowed test (test_live_window.py) checks the same on a real window
under Xvfb; here the window is an offscreen framebuffer, so every
magnification and depth is cheap to try.
"""

from __future__ import annotations

import numpy as np
import pytest
from display_models import display_model

from surfacedisplay.app.presenter import DIRECT, GRID, TexelGridPresenter
from surfacedisplay.render.scene import load_scene

pytestmark = pytest.mark.gl


def draw_both_ways(gpu, scene, size, bits):
    """(grid codes, direct codes, modes) of one frame drawn into a (W, H) float framebuffer."""
    model = display_model()
    with gpu.activate():
        texture = gpu.ctx.texture(size, 4, dtype="f4")
        framebuffer = gpu.ctx.framebuffer(color_attachments=[texture])
        presenter = TexelGridPresenter(gpu, gpu.ctx)
        try:
            frames, modes = [], []
            for enabled in (True, False):
                presenter.enabled = enabled
                modes.append(presenter.draw(scene, framebuffer, model, bits))
                frames.append(np.frombuffer(texture.read(), dtype=np.float32).reshape(size[1], size[0], 4)[::-1, :, :3])
        finally:
            presenter.release()
            framebuffer.release()
            texture.release()
    levels = float((1 << bits) - 1)
    grid, direct = (np.rint(frame * levels).astype(np.uint16) for frame in frames)
    return grid, direct, modes


@pytest.mark.parametrize(("size", "bits"), [((250, 190), 8), ((131, 97), 10), ((128, 96), 8)])
def test_magnified_grid_frame_has_the_direct_codes(gpu, size, bits):
    scene = load_scene("impasto")  # 64 x 48 texels: relief, shadows, gloss
    grid, direct, modes = draw_both_ways(gpu, scene, size, bits)
    assert modes == [GRID, DIRECT]
    np.testing.assert_array_equal(grid, direct)
    assert len(np.unique(grid.reshape(-1, 3), axis=0)) > 100  # a real picture, not a cleared target


def test_no_larger_window_draws_directly(gpu):
    scene = load_scene("impasto")
    h, w = scene.shape
    presenter = TexelGridPresenter(gpu, gpu.ctx)

    class Target:
        size = (w, h)

    assert presenter.mode_for(scene, Target()) == DIRECT
    Target.size = (w + 1, h)
    assert presenter.mode_for(scene, Target()) == GRID
    presenter.enabled = False
    assert presenter.mode_for(scene, Target()) == DIRECT
