"""Eq. 5–8: ray / light-plane intersection and (a, b) coordinates."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from surfacedisplay.errors import InputError
from surfacedisplay.geometry import Frame, LightPlane, normalize, observer_from_tracker, view_directions


def ceiling() -> LightPlane:
    return LightPlane([-0.4, 0.75, -0.25], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.8, 0.5)


def test_normal_points_down_and_corners_map_to_unit_square():
    plane = ceiling()
    np.testing.assert_allclose(plane.normal, [0.0, -1.0, 0.0])
    a, b = plane.coordinates(np.array([[-0.4, 0.75, -0.25], [0.4, 0.75, 0.25], [0.0, 0.75, 0.0]]))
    np.testing.assert_allclose(a, [0.0, 1.0, 0.5])
    np.testing.assert_allclose(b, [0.0, 1.0, 0.5])
    assert plane.area_m2 == pytest.approx(0.4)


def test_straight_up_ray_hits_above_point():
    plane = ceiling()
    hit = plane.intersect(np.array([0.2, 0.1, 0.05]), np.array([0.0, 1.0, 0.0]))
    assert hit.valid and hit.inside
    assert hit.distance_m == pytest.approx(0.65)
    np.testing.assert_allclose(hit.point_m, [0.2, 0.75, 0.05])
    assert hit.a == pytest.approx(0.75) and hit.b == pytest.approx(0.6)


def test_parallel_and_away_rays_are_invalid_and_finite():
    plane = ceiling()
    origins = np.array([[0.0, 0.1, 0.0]] * 3)
    directions = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], normalize(np.array([1.0, 1e-14, 0.0]))])
    hit = plane.intersect(origins, directions)
    assert not hit.valid.any()
    for field in (hit.distance_m, hit.point_m, hit.a, hit.b):
        assert np.all(np.isfinite(field))
    np.testing.assert_allclose(hit.a, -1.0)
    assert not hit.inside.any()


def test_rejects_degenerate_plane():
    with pytest.raises(InputError):
        LightPlane([0, 0, 0], [1, 0, 0], [2, 0, 0], 1.0, 1.0)
    with pytest.raises(InputError):
        LightPlane([0, 0, 0], [1, 0, 0], [0, 0, 1], 0.0, 1.0)


unit = st.floats(-1.0, 1.0)


@settings(max_examples=200, deadline=None)
@given(
    origin=st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(-2, 2)),
    direction=st.tuples(unit, unit, unit),
    plane_origin=st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
    a_dir=st.tuples(unit, unit, unit),
    b_dir=st.tuples(unit, unit, unit),
)
def test_hits_lie_on_the_plane_and_coordinates_reconstruct(origin, direction, plane_origin, a_dir, b_dir):
    a_dir, b_dir, direction = (np.array(v) for v in (a_dir, b_dir, direction))
    if min(np.linalg.norm(a_dir), np.linalg.norm(b_dir), np.linalg.norm(direction)) < 1e-3:
        return
    if np.linalg.norm(np.cross(normalize(a_dir), normalize(b_dir))) < 1e-3:
        return
    plane = LightPlane(plane_origin, a_dir, b_dir, 0.7, 0.3)
    hit = plane.intersect(np.array(origin), normalize(direction))
    assert np.all(np.isfinite(hit.point_m))
    if hit.valid:
        assert hit.distance_m > 0
        offset = np.dot(hit.point_m - plane.origin_tl_m, plane.normal)
        assert abs(offset) <= 1e-9 * max(1.0, hit.distance_m)
        np.testing.assert_allclose(plane.point_at(hit.a, hit.b), hit.point_m, atol=1e-9 * max(1.0, hit.distance_m))


def test_observer_from_tracker_and_view_directions():
    tracker = Frame([0.0, 0.5, 0.8], np.eye(3))
    eye = observer_from_tracker([0.0, 0.1, -0.2], tracker, [0.0, -0.05, 0.0])
    np.testing.assert_allclose(eye, [0.0, 0.55, 0.6])
    points = np.array([[0.0, 0.55, 0.0], [0.0, 0.55, 0.6]])
    w = view_directions(points, eye)
    np.testing.assert_allclose(w[0], [0.0, 0.0, 1.0])
    np.testing.assert_allclose(w[1], [0.0, 0.0, 0.0])
