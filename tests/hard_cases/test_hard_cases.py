"""Hard cases: finite, non-negative, bounded output, and agreement with brute force where defined."""

from __future__ import annotations

import numpy as np
import pytest
from hard_case_scenes import light_at_the_horizon, observer_at_view_angle, ridge_shadow

from surfacedisplay.geometry import DisplayPose
from surfacedisplay.lighting import LightBooth
from surfacedisplay.materials import COS_PRODUCT_MIN
from surfacedisplay.render import brute, reference, surfaces


def check_sane(scene, xyz):
    """Finite, non-negative and below the physical bound of the scene."""
    assert xyz.shape == scene.shape + (3,)
    assert np.all(np.isfinite(xyz))
    assert np.all(xyz[..., 1] >= 0.0)
    l_max = scene.source.luminance_cd_m2.max()
    cos_o = np.clip(np.einsum("hwk,hwk->hw", scene.view_dirs, scene.normals_world), COS_PRODUCT_MIN, 1.0)
    rho_d = scene.surface.rho_d.max()
    rho_s = scene.surface.rho_s.max()
    # E <= π L_max gives Y_d <= ρ_d L_max; the albedo bound gives Y_s <= ρ_s L_max / cosθ_o
    # (the channel basis may overshoot Y slightly: 5 % slack)
    bound = 1.05 * l_max * (rho_d + rho_s / cos_o)
    assert np.all(xyz[..., 1] <= bound + 1e-9)


def agree(scene, rtol, atol_cd_m2=1e-6):
    ref = reference.render(scene)
    truth = brute.render(scene)
    check_sane(scene, ref)
    check_sane(scene, truth)
    np.testing.assert_allclose(ref[..., 1], truth[..., 1], rtol=rtol, atol=atol_cd_m2)
    return ref, truth


def test_view_at_89_9_degrees(make_scene):
    scene = make_scene()
    scene = scene.with_(observer_m=observer_at_view_angle(scene, np.radians(89.9)))
    ref, truth = agree(scene, rtol=0.03)
    assert ref[..., 1].min() > 0


@pytest.mark.parametrize("alpha, rtol", [(1e-4, 0.05), (1.0, 0.02)])
def test_extreme_roughness(make_scene, basis, alpha, rtol):
    maps = surfaces.uniform(basis, 0.0, pixels=(6, 4), size_m=(0.03, 0.02), rho_s=0.05, alpha=alpha)
    scene = make_scene(maps)
    ref, truth = agree(scene, rtol=rtol, atol_cd_m2=0.05)
    assert truth[..., 1].max() > 1.0  # the mirror image of the panel is seen


def test_light_exactly_at_the_horizon_and_below(make_scene, booth):
    # an upright display whose plane contains the light's centre: the point light is exactly at the horizon
    at, facing_scene, below = light_at_the_horizon(make_scene, booth)
    ref = reference.render(at)
    truth = brute.render(at)
    check_sane(at, ref)
    check_sane(at, truth)
    # the median-cut light (at the texel's centre) has zero cosine: no diffuse light
    assert np.all(reference.render_components(at).illuminance_lx <= 1e-9)
    # what reaches the surface is the sliver of the texel in front of the plane: small next to facing it
    facing = brute.render(facing_scene)
    assert truth[..., 1].max() < 0.05 * facing[..., 1].min()
    assert ref[..., 1].max() < 0.05 * facing[..., 1].min()
    # moved forward past the texel's edge the whole light is below the horizon: both exactly zero
    ref, truth = agree(below, rtol=0.0, atol_cd_m2=0.0)
    assert np.all(ref == 0.0) and np.all(truth == 0.0)


def test_relief_shadow_blocks_a_low_light(make_scene, basis, booth):
    # a ridge across the surface; a single light texel low behind it
    scene = ridge_shadow(make_scene, basis, booth)
    ref = reference.render(scene)
    truth = brute.render(scene)
    check_sane(scene, ref)
    check_sane(scene, truth)
    # away from the map's top and bottom edges (where rays leave the map) they agree
    np.testing.assert_allclose(ref[1:-1, ..., 1], truth[1:-1, ..., 1], rtol=0.05, atol=1e-3)
    # left of the ridge the light (towards +x) is blocked by it
    assert np.all(truth[1:-1, :5, 1] == 0.0) and np.all(ref[1:-1, :5, 1] == 0.0)
    assert np.all(truth[:, 8:, 1] > 0.0) and np.all(ref[:, 8:, 1] > 0.0)


def test_surface_facing_away_from_every_light(make_scene):
    scene = make_scene(pitch_deg=-90.0, observer=(0.0, -0.5, 0.0), pivot=(0.0, 0.3, 0.0), offset=(0, 0, 0))
    ref, truth = agree(scene, rtol=0.0)
    assert np.all(ref == 0.0) and np.all(truth == 0.0)


def test_ray_parallel_to_the_light_plane(make_scene, basis):
    maps = surfaces.uniform(basis, 0.3, pixels=(6, 4), size_m=(0.03, 0.02), rho_s=0.05, alpha=0.005)
    # an upright display at the back of the booth, the observer level with its centre:
    # the mirror direction is horizontal, parallel to the ceiling light
    scene = make_scene(maps, pitch_deg=0.0, pivot=(0.0, 0.17, -0.28), offset=(0, 0, 0), observer=(0.0, 0.17, 0.6))
    ref, truth = agree(scene, rtol=0.02)


def test_display_lying_flat_from_gravity(make_scene):
    pose = DisplayPose.from_gravity([0.0, 0.0, -9.81], [0.0, 0.05, 0.0], [0.0, 0.0, 0.0])
    scene = make_scene(pose=pose, observer=(0.0, 0.5, 0.4))
    np.testing.assert_allclose(scene.pose.normal_world, [0, 1, 0], atol=1e-12)
    agree(scene, rtol=0.02)


def test_booth_off(make_scene):
    scene = make_scene(source="off")
    assert scene.effects() == frozenset()
    ref, truth = agree(scene, rtol=0.0)
    assert np.all(ref == 0.0) and np.all(truth == 0.0)


def test_black_surface(make_scene, basis):
    maps = surfaces.uniform(basis, 0.0, pixels=(6, 4), rho_s=0.0)
    ref, truth = agree(make_scene(maps), rtol=0.0)
    assert np.all(ref == 0.0) and np.all(truth == 0.0)


def test_normals_tilted_85_degrees(make_scene, basis):
    cols = np.arange(8)
    dx = 0.001
    height = np.tile(cols * dx * np.tan(np.radians(85.0)), (6, 1))
    maps = surfaces.uniform(basis, 0.5, pixels=(8, 6), size_m=(0.008, 0.006), rho_s=0.05, alpha=0.2, height_m=height)
    np.testing.assert_allclose(np.degrees(np.arccos(maps.normal_map[..., 2])), 85.0, atol=1e-9)
    scene = make_scene(maps, shadows=False)
    agree(scene, rtol=0.03, atol_cd_m2=1e-3)


@pytest.mark.parametrize("where", ["in_plane", "behind"])
def test_observer_in_or_behind_the_screen_plane(make_scene, where):
    scene = make_scene()
    theta = np.pi / 2 if where == "in_plane" else 2.0
    scene = scene.with_(observer_m=observer_at_view_angle(scene, theta))
    if where == "behind":
        ref, truth = agree(scene, rtol=0.0)
        assert np.all(ref == 0.0) and np.all(truth == 0.0)
    else:
        # edge-on: rounding decides which texels are in front; those agree like any others
        agree(scene, rtol=0.02)


@pytest.mark.parametrize("distance_m", [1e-3, 1.0, 100.0])
def test_observer_distance_1mm_to_100m(make_scene, distance_m):
    scene = make_scene()
    scene = scene.with_(observer_m=observer_at_view_angle(scene, 0.3, distance_m))
    agree(scene, rtol=0.03, atol_cd_m2=1e-3)


def test_light_at_1mm(make_scene, booth):
    # the surface lies flat 1 mm under the diffuser: finite and bounded; brute is exact (polygon integration)
    y = booth.light_plane.origin_tl_m[1] - 0.001
    scene = make_scene(pose=DisplayPose([0.0, y, 0.0], [0, 0, 0], np.pi / 2, 0.0), observer=(0.0, y - 0.0005, 0.3))
    ref = reference.render(scene)
    truth = brute.render(scene)
    check_sane(scene, ref)
    check_sane(scene, truth)
    parts = brute.render_components(scene)
    assert np.all(parts.illuminance_lx <= np.pi * scene.source.luminance_cd_m2.max() * (1 + 1e-9))


def test_light_at_100m(make_scene, basis):
    far = LightBooth.default(image_shape=(10, 16), height_m=100.0, width_m=0.9, depth_m=0.6)
    maps = surfaces.uniform(basis, 0.5, pixels=(6, 4), rho_s=0.0)
    scene = make_scene(maps, booth_=far, pitch_deg=90.0, pivot=(0, 0, 0), offset=(0, 0, 0), observer=(0.0, 0.5, 0.3))
    ref, truth = agree(scene, rtol=1e-3)
    assert ref[..., 1].min() > 0
