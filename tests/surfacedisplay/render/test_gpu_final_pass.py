"""The renderer's optional final pass (display_inverse.glsl) against the numpy final pass."""

from __future__ import annotations

import numpy as np
import pytest

from surfacedisplay.display import AngularQuadric, DisplayModel, FalloffModel
from surfacedisplay.display.final_pass import final_pass, predicted_flare_xyz, view_angles
from surfacedisplay.display.lut import COUNT_MAX, LUT_SIZE
from surfacedisplay.render.gpu import GpuRenderer
from surfacedisplay.render.gpu.final import final_pass_inputs, flare_lights
from surfacedisplay.render.scene import RenderSettings
from surfacedisplay.render.scene import load_scene

pytestmark = pytest.mark.gl


def display_model(policy: str = "clip") -> DisplayModel:
    d = np.arange(LUT_SIZE) / COUNT_MAX
    lut = np.stack([d**2.2, d**2.3 + 1e-4 * np.sin(40 * d), d**2.1])
    matrix = np.array([[193.9, 113.5, 74.1], [98.0, 255.4, 48.0], [4.6, 29.8, 403.3]])
    black = np.zeros((5, 3))
    black[0] = [0.638, 0.730, 1.021]
    black[3] = [0.3, 0.35, 0.5]
    falloff = FalloffModel(AngularQuadric(np.array([1.0, 0.002, -0.001, -0.45, -0.7])))
    return DisplayModel(lut, matrix, AngularQuadric(black), falloff, headroom=0.8, gamut_policy=policy)


@pytest.fixture(scope="module")
def gpu():
    renderer = GpuRenderer()
    yield renderer
    renderer.release()


def numpy_final_pass(scene, xyz, model, output_bits, flare=True):
    """The numpy reference on the same XYZ frame, with the same screen points and flare lights."""
    s, t = scene.surface.texel_centres_m()
    points = scene.pose.screen_points_world(s + scene.surface_offset_m[0], t + scene.surface_offset_m[1], 0.0)
    normal = scene.pose.normal_world
    theta, phi = view_angles(points, normal, scene.pose.rotation[:, 0], scene.observer_m)
    lights = flare_lights(scene) if flare else None
    flare_xyz = None if lights is None else predicted_flare_xyz(points, normal, scene.observer_m, lights)
    return final_pass(xyz.astype(float), theta, phi, model, flare_xyz=flare_xyz, output_bits=output_bits)


@pytest.mark.parametrize(("name", "policy", "output_bits"), [("colorchecker", "clip", 10), ("gloss_sweep", "scale", 8), ("impasto", "clip", 10)])
def test_gpu_final_pass_within_one_count_of_numpy(gpu, name, policy, output_bits):
    scene = load_scene(name)
    model = display_model(policy)
    xyz = gpu.render(scene)
    expected = numpy_final_pass(scene, xyz, model, output_bits)
    got = gpu.render_counts(scene, model, output_bits=output_bits)
    assert got.codes.shape == scene.shape + (3,) and got.codes.dtype == np.uint16
    difference = np.abs(got.codes.astype(np.int64) - expected.codes.astype(np.int64))
    assert difference.max() <= 1
    assert np.mean(difference == 0) > 0.95
    in_gamut = ~expected.out_of_gamut
    # Fractional counts (float32 GPU against float64 numpy) within one count, the tolerance.
    assert np.max(np.abs(got.counts - expected.counts)[in_gamut], initial=0.0) < 1.0
    assert np.mean(got.out_of_gamut == expected.out_of_gamut) > 0.99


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
    expected = numpy_final_pass(scene, xyz, model, 10)
    got = gpu.render_counts(scene, model, output_bits=10)
    assert np.abs(got.codes.astype(np.int64) - expected.codes.astype(np.int64)).max() <= 1
