"""The GPU renderer on every hard case of tests/hard_cases: it matches the reference there.

Each scene below is built as in tests/hard_cases/test_hard_cases.py (same
builders, tests/support/hard_case_scenes.py: same booth, maps, poses and
observers), and last the small lamp of Fig. 15
seen in mid-gloss lobe tails (reference.hybrid_weight's rare-hit error, as in
tests/surfacedisplay/render/test_reference.py). On each: no NaN or Inf, max ΔE00
≤ 0.05 against ``reference.render``, relative luminance error ≤ 1e-3 where
Y > 1 cd/m², and the scene's own variant equals the all-effects shader.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from hard_case_scenes import (
    hard_case_basis,
    hard_case_booth,
    light_at_the_horizon,
    observer_at_view_angle,
    ridge_shadow,
    small_scene,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tolerances import GPU_BRIGHT_Y_CD_M2, GPU_MAX_DELTA_E00, GPU_MAX_RELATIVE_Y, VARIANT_ATOL_FRACTION, VARIANT_RTOL

from surfacedisplay.geometry import DisplayPose
from surfacedisplay.lighting import LightBooth, LightSource
from surfacedisplay.render import reference, surfaces
from surfacedisplay.render.gpu import all_effects_variant

pytestmark = pytest.mark.gl


@pytest.fixture(scope="module")
def basis():
    return hard_case_basis()


@pytest.fixture(scope="module")
def booth():
    return hard_case_booth()


@pytest.fixture(scope="module")
def make_scene(basis, booth):
    return functools.partial(small_scene, basis, booth)


def white_for(scene, parts):
    from surfacedisplay.spectral import illuminant_xyz

    e_max = float(parts.illuminance_lx.max())
    y_white = e_max / np.pi if e_max > 0 else max(float(parts.xyz[..., 1].max()), 1.0)
    xyz = illuminant_xyz(scene.source.spectrum) if not scene.source.is_off else np.array([0.9505, 1.0, 1.089])
    return np.asarray(xyz, dtype=float) / xyz[1] * y_white


def check_matches_reference(gpu, scene):
    """The GPU frame against reference.render; returns (gpu, reference) frames."""
    from surfacedisplay.spectral import delta_e00

    parts = reference.render_components(scene)
    ref = parts.xyz
    out = gpu.render(scene)
    assert out.shape == ref.shape and out.dtype == np.float32
    assert np.all(np.isfinite(out))
    if not np.any(ref):
        assert np.max(np.abs(out)) <= 1e-6
    else:
        delta = delta_e00(out.astype(float), ref, white_for(scene, parts))
        assert np.all(np.isfinite(delta))
        worst = np.unravel_index(delta.argmax(), delta.shape)
        assert delta.max() <= GPU_MAX_DELTA_E00, f"max ΔE00 {delta.max():.4f} at {worst}"
    bright = ref[..., 1] > GPU_BRIGHT_Y_CD_M2
    if bright.any():
        relative = np.abs(out[..., 1].astype(float) - ref[..., 1])[bright] / ref[..., 1][bright]
        assert relative.max() <= GPU_MAX_RELATIVE_Y
    full = gpu.render(scene, variant=all_effects_variant(scene))
    atol = VARIANT_ATOL_FRACTION * max(1.0, float(np.abs(full).max()))
    np.testing.assert_allclose(out, full, rtol=VARIANT_RTOL, atol=atol)
    return out, ref


def test_view_at_89_9_degrees(gpu, make_scene):
    scene = make_scene()
    scene = scene.with_(observer_m=observer_at_view_angle(scene, np.radians(89.9)))
    out, _ = check_matches_reference(gpu, scene)
    assert out[..., 1].min() > 0


@pytest.mark.parametrize("alpha", [1e-4, 1.0])
def test_extreme_roughness(gpu, make_scene, basis, alpha):
    maps = surfaces.uniform(basis, 0.0, pixels=(6, 4), size_m=(0.03, 0.02), rho_s=0.05, alpha=alpha)
    out, _ = check_matches_reference(gpu, make_scene(maps))
    assert out[..., 1].max() > 1.0


def test_light_exactly_at_the_horizon_and_below(gpu, make_scene, booth):
    at, facing, below = light_at_the_horizon(make_scene, booth)
    check_matches_reference(gpu, at)
    check_matches_reference(gpu, facing)
    out, _ = check_matches_reference(gpu, below)
    assert np.all(out == 0.0)


def test_relief_shadow_blocks_a_low_light(gpu, make_scene, basis, booth):
    out, _ = check_matches_reference(gpu, ridge_shadow(make_scene, basis, booth))
    assert np.all(out[1:-1, :5, 1] == 0.0)
    assert np.all(out[:, 8:, 1] > 0.0)


def test_surface_facing_away_from_every_light(gpu, make_scene):
    scene = make_scene(pitch_deg=-90.0, observer=(0.0, -0.5, 0.0), pivot=(0.0, 0.3, 0.0), offset=(0, 0, 0))
    out, _ = check_matches_reference(gpu, scene)
    assert np.all(out == 0.0)


def test_ray_parallel_to_the_light_plane(gpu, make_scene, basis):
    maps = surfaces.uniform(basis, 0.3, pixels=(6, 4), size_m=(0.03, 0.02), rho_s=0.05, alpha=0.005)
    scene = make_scene(maps, pitch_deg=0.0, pivot=(0.0, 0.17, -0.28), offset=(0, 0, 0), observer=(0.0, 0.17, 0.6))
    check_matches_reference(gpu, scene)


def test_display_lying_flat_from_gravity(gpu, make_scene):
    pose = DisplayPose.from_gravity([0.0, 0.0, -9.81], [0.0, 0.05, 0.0], [0.0, 0.0, 0.0])
    check_matches_reference(gpu, make_scene(pose=pose, observer=(0.0, 0.5, 0.4)))


def test_booth_off_clears_without_a_pass(gpu, make_scene):
    from surfacedisplay.render.gpu import variant_for

    scene = make_scene(source="off")
    assert variant_for(scene).effects == frozenset()
    out, _ = check_matches_reference(gpu, scene)
    assert np.all(out == 0.0)
    # the scene's own variant (no effects) is never compiled: the target is only cleared
    assert variant_for(scene) not in gpu.compiled_variants


def test_black_surface(gpu, make_scene, basis):
    maps = surfaces.uniform(basis, 0.0, pixels=(6, 4), rho_s=0.0)
    out, _ = check_matches_reference(gpu, make_scene(maps))
    assert np.all(out == 0.0)


def test_normals_tilted_85_degrees(gpu, make_scene, basis):
    height = np.tile(np.arange(8) * 0.001 * np.tan(np.radians(85.0)), (6, 1))
    maps = surfaces.uniform(basis, 0.5, pixels=(8, 6), size_m=(0.008, 0.006), rho_s=0.05, alpha=0.2, height_m=height)
    check_matches_reference(gpu, make_scene(maps, shadows=False))


@pytest.mark.parametrize("where", ["in_plane", "behind"])
def test_observer_in_or_behind_the_screen_plane(gpu, make_scene, where):
    scene = make_scene()
    theta = np.pi / 2 if where == "in_plane" else 2.0
    scene = scene.with_(observer_m=observer_at_view_angle(scene, theta))
    out, ref = check_matches_reference(gpu, scene)
    if where == "behind":
        assert np.all(out == 0.0)
    else:
        # edge-on, the reference's float64 rounding decides which texels are in front;
        # the GPU reads that decision (the scene's mask) and matches it texel for texel
        np.testing.assert_array_equal(out[..., 1] > 0, ref[..., 1] > 0)


@pytest.mark.parametrize("distance_m", [1e-3, 1.0, 100.0])
def test_observer_distance_1mm_to_100m(gpu, make_scene, distance_m):
    scene = make_scene()
    check_matches_reference(gpu, scene.with_(observer_m=observer_at_view_angle(scene, 0.3, distance_m)))


def test_light_at_1mm(gpu, make_scene, booth):
    y = booth.light_plane.origin_tl_m[1] - 0.001
    scene = make_scene(pose=DisplayPose([0.0, y, 0.0], [0, 0, 0], np.pi / 2, 0.0), observer=(0.0, y - 0.0005, 0.3))
    check_matches_reference(gpu, scene)


def test_light_at_100m(gpu, make_scene, basis):
    far = LightBooth.default(image_shape=(10, 16), height_m=100.0, width_m=0.9, depth_m=0.6)
    maps = surfaces.uniform(basis, 0.5, pixels=(6, 4), rho_s=0.0)
    scene = make_scene(maps, booth_=far, pitch_deg=90.0, pivot=(0, 0, 0), offset=(0, 0, 0), observer=(0.0, 0.5, 0.3))
    out, _ = check_matches_reference(gpu, scene)
    assert out[..., 1].min() > 0


@settings(max_examples=25, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    pitch=st.floats(-1.6, 1.6),
    roll=st.floats(-3.2, 3.2),
    eye=st.tuples(st.floats(-1, 1), st.floats(-0.5, 1.5), st.floats(-1, 2)),
)
def test_random_poses_match_the_reference(gpu, make_scene, pitch, roll, eye):
    scene = make_scene(pose=DisplayPose([0.0, 0.3, 0.0], [0.0, 0.0, 0.0], pitch, roll), observer=eye)
    check_matches_reference(gpu, scene)


@pytest.mark.parametrize("alpha, view_deg", [(0.055, 16.5), (0.04, 14.5), (0.16, 30.0), (0.005, 7.5)])
def test_small_lamp_in_a_lobe_tail(gpu, make_scene, basis, alpha, view_deg):
    # Fig. 15's lamp (3.5 × 2.3 cm at 0.3 m, 7.5° off the normal): in the lobe tails FIS's samples
    # miss it and the rare-hit error gives the weight to median cut, on the GPU as in the reference;
    # at the mirror angle of a narrow lobe the two estimates are blended
    from surfacedisplay.geometry.rayplane import LightPlane

    centre = np.array([0.0, 0.3, 0.0])
    toward_lamp = np.array([-np.sin(np.radians(7.5)), 0.0, np.cos(np.radians(7.5))])
    a_dir, b_dir = np.array([0.0, 1.0, 0.0]), np.cross(-toward_lamp, np.array([0.0, 1.0, 0.0]))
    plane = LightPlane(centre + 0.3 * toward_lamp - 0.0175 * a_dir - 0.0115 * b_dir, a_dir, b_dir, 0.035, 0.023)
    lamp = LightBooth.default(image_shape=(10, 16)).with_source(
        LightSource("lamp", np.ones(81), np.full((12, 18), 4000.0), plane))
    maps = surfaces.uniform(basis, 0.0, pixels=(4, 3), size_m=(0.04, 0.03), rho_s=0.05, alpha=alpha)
    view = np.radians(view_deg)
    scene = make_scene(maps, booth_=lamp, source="lamp", pose=DisplayPose(centre, np.zeros(3), 0.0),
                       observer=centre + 0.5 * np.array([np.sin(view), 0.0, np.cos(view)]))
    weight = reference.render_components(scene).hybrid_weight
    assert (weight.max() < 0.05) if view_deg > 10.0 else (weight.max() > 0.2)
    check_matches_reference(gpu, scene)
