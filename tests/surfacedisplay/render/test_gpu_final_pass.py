"""The renderer's optional final pass (display_inverse.glsl) against the numpy final pass."""

from __future__ import annotations

import numpy as np
import pytest
from display_models import display_model
from tolerances import CODE_TOLERANCE, SAME_CODE_FRACTION, SAME_GAMUT_FRACTION

from surfacedisplay.app.reference_frame import frame_final_pass
from surfacedisplay.render.gpu.final import final_pass_inputs
from surfacedisplay.render.scene import RenderSettings, load_scene

pytestmark = pytest.mark.gl


@pytest.mark.parametrize(
    ("name", "policy", "output_bits"),
    [("colorchecker", "clip", 10), ("gloss_sweep", "scale", 8), ("impasto", "clip", 10)],
)
def test_gpu_final_pass_within_one_count_of_numpy(gpu, name, policy, output_bits):
    scene = load_scene(name)
    model = display_model(policy)
    xyz = gpu.render(scene)
    expected = frame_final_pass(scene, xyz, model, output_bits=output_bits)
    got = gpu.render_counts(scene, model, output_bits=output_bits)
    assert got.codes.shape == scene.shape + (3,) and got.codes.dtype == np.uint16
    difference = np.abs(got.codes.astype(np.int64) - expected.codes.astype(np.int64))
    assert difference.max() <= CODE_TOLERANCE
    assert np.mean(difference == 0) > SAME_CODE_FRACTION
    in_gamut = ~expected.out_of_gamut
    # Fractional counts (float32 GPU against float64 numpy) within one count, the tolerance.
    assert np.max(np.abs(got.counts - expected.counts)[in_gamut], initial=0.0) < 1.0
    assert np.mean(got.out_of_gamut == expected.out_of_gamut) > SAME_GAMUT_FRACTION


def test_draw_with_display_writes_normalised_codes(gpu):
    scene = load_scene("colorchecker")
    model = display_model()
    h, w = scene.shape
    counts = gpu.render_counts(scene, model, output_bits=10)
    with gpu.activate():
        texture = gpu.ctx.texture((w, h), 4, dtype="f4")
        framebuffer = gpu.ctx.framebuffer(color_attachments=[texture])
        try:
            gpu.draw(scene, framebuffer, display=model, output_bits=10)
            drawn = np.frombuffer(texture.read(), dtype=np.float32).reshape(h, w, 4)[::-1, :, :3]
        finally:
            framebuffer.release()
            texture.release()
    np.testing.assert_array_equal(np.rint(drawn * 1023.0).astype(np.uint16), counts.codes)


def test_after_pass_hook_runs_after_each_pass_of_a_draw(gpu):
    """The live loop's GIL-free glFinish goes between the passes; codes are unchanged by it."""
    scene = load_scene("colorchecker")
    model = display_model()
    h, w = scene.shape
    calls = []
    gpu.after_pass = lambda: calls.append(gpu.ctx.finish())
    try:
        with gpu.activate():
            texture = gpu.ctx.texture((w, h), 4, dtype="f4")
            framebuffer = gpu.ctx.framebuffer(color_attachments=[texture])
            try:
                gpu.draw(scene, framebuffer, display=model, output_bits=10)
                assert len(calls) == 2  # after the surface pass and after the final pass
                drawn = np.frombuffer(texture.read(), dtype=np.float32).reshape(h, w, 4)[::-1, :, :3]
                gpu.draw(scene, framebuffer)  # XYZ only: one pass, no hook
                assert len(calls) == 2
            finally:
                framebuffer.release()
                texture.release()
    finally:
        gpu.after_pass = None
    counts = gpu.render_counts(scene, model, output_bits=10)
    np.testing.assert_array_equal(np.rint(drawn * 1023.0).astype(np.uint16), counts.codes)


def test_no_flare_term_with_the_booth_off():
    model = display_model()
    lit = load_scene("colorchecker")
    off = lit.with_(source_name="off")
    assert final_pass_inputs(lit, model).uniforms["sd_flare_light_count"] == lit.lights.count
    assert final_pass_inputs(off, model).uniforms["sd_flare_light_count"] == 0
    assert final_pass_inputs(lit, model, flare=False).uniforms["sd_flare_light_count"] == 0
    many = lit.with_(settings=RenderSettings(median_cut_lights=128))
    assert final_pass_inputs(many, model).uniforms["sd_flare_light_count"] == 64


def test_booth_off_final_pass_matches_numpy(gpu):
    scene = load_scene("colorchecker", source="off")
    model = display_model()
    xyz = gpu.render(scene)
    assert np.all(xyz == 0.0)
    expected = frame_final_pass(scene, xyz, model, output_bits=10)
    got = gpu.render_counts(scene, model, output_bits=10)
    assert np.abs(got.codes.astype(np.int64) - expected.codes.astype(np.int64)).max() <= CODE_TOLERANCE
