"""Property tests over random scene geometry (hypothesis)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from surfacedisplay.geometry import DisplayPose, normalize
from surfacedisplay.lighting import median_cut
from surfacedisplay.materials import directional_albedo, ward_dur
from surfacedisplay.render import reference


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    pitch=st.floats(-1.6, 1.6),
    roll=st.floats(-3.2, 3.2),
    eye=st.tuples(st.floats(-1, 1), st.floats(-0.5, 1.5), st.floats(-1, 2)),
)
def test_reference_is_finite_non_negative_over_random_poses(make_scene, pitch, roll, eye):
    scene = make_scene(pose=DisplayPose([0.0, 0.3, 0.0], [0.0, 0.0, 0.0], pitch, roll), observer=eye)
    xyz = reference.render(scene)
    assert np.all(np.isfinite(xyz)) and np.all(xyz[..., 1] >= 0)


@settings(max_examples=200, deadline=None)
@given(
    normal=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.05, 1)),
    wi=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    wo=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    alpha=st.floats(1e-5, 2.0),
)
def test_brdf_reciprocity_and_non_negativity_in_world_frames(normal, wi, wo, alpha):
    n, i, o = (normalize(np.array(v)) for v in (normal, wi, wo))
    f = ward_dur(n, i, o, 0.05, alpha)
    assert np.isfinite(f) and f >= 0
    assert f == pytest.approx(ward_dur(n, o, i, 0.05, alpha), rel=1e-12, abs=0)


@settings(max_examples=15, deadline=None)
@given(theta=st.floats(0.0, 1.55), alpha=st.floats(0.03, 0.5))
def test_albedo_within_bound(theta, alpha):
    assert 0 <= directional_albedo(theta, alpha, n_theta=300, n_phi=120) * np.cos(theta) <= 1.0 + 1e-3


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 64))
def test_median_cut_conserves_energy_on_random_images(seed, n):
    image = np.random.default_rng(seed).gamma(0.5, 100.0, size=(12, 20))
    lights = median_cut(image, n)
    assert np.isclose(lights.luminance_sum_cd_m2.sum(), image.sum(), rtol=1e-12)


@settings(max_examples=100, deadline=None)
@given(
    origin=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    direction=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_ray_plane_points_lie_on_the_booth_light(booth, origin, direction):
    d = normalize(np.array(direction))
    if np.linalg.norm(d) == 0:
        return
    hit = booth.light_plane.intersect(np.array(origin), d)
    if hit.valid:
        plane = booth.light_plane
        assert abs(np.dot(hit.point_m - plane.origin_tl_m, plane.normal)) < 1e-9 * max(1, hit.distance_m)
