"""Front-surface reflection: diffuse rho/π E, specular lobe, lights vs luminance field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from surfacedisplay.display.flare import (
    FlareLights,
    ScreenReflectance,
    diffuse_flare,
    lobe_quadrature,
    mirror_directions,
    screen_flare,
    specular_flare_from_lights,
    specular_flare_from_luminance,
)
from surfacedisplay.errors import InputError

UP = np.array([0.0, 0.0, 1.0])


def panel_lights(height_m=1.0, size_m=0.4, n=40, luminance=1000.0, centre_xy=(0.0, 0.0)):
    """A square emitter above the origin, facing down, as a grid of light points."""
    edge = (np.arange(n) + 0.5) / n * size_m - size_m / 2
    x, y = np.meshgrid(edge + centre_xy[0], edge + centre_xy[1], indexing="ij")
    positions = np.stack([x.ravel(), y.ravel(), np.full(x.size, height_m)], axis=-1)
    area = (size_m / n) ** 2
    return FlareLights(positions, [0.0, 0.0, -1.0], np.full(x.size, luminance), area)


def test_lobe_shape_and_normalisation():
    r = ScreenReflectance()
    assert r.lobe(0.0) == pytest.approx(1.0)
    assert r.lobe(r.specular_cutoff_rad) == pytest.approx(1e-3)
    assert r.lobe(math.radians(10.5)) == 0.0
    _, _, weights = lobe_quadrature(r)
    assert weights.sum() == pytest.approx(0.011, rel=1e-6)


def test_uniform_surround_reflects_the_peak_fraction():
    r = ScreenReflectance()
    eye = np.array([0.2, 0.0, 1.0])
    flare = specular_flare_from_luminance(lambda o, d: np.full(len(d), 250.0), np.zeros(3), UP, eye, r)
    assert flare[0] == pytest.approx(0.011 * 250.0, rel=1e-5)


def test_specular_negligible_beyond_ten_degrees():
    lights = panel_lights(size_m=0.05, n=5)  # a small source straight above
    eye_specular = np.array([0.0, 0.0, 1.0])  # looking straight down: mirror direction is up
    eye_off = np.array([math.tan(math.radians(12)), 0.0, 1.0])  # mirror direction 12° off the source
    on = specular_flare_from_lights(lights, np.zeros(3), UP, eye_specular)
    off = specular_flare_from_lights(lights, np.zeros(3), UP, eye_off)
    assert on[0] > 0
    assert off[0] == 0.0


def test_lights_and_luminance_field_agree_for_an_extended_source():
    """The same uniform panel as light points and as a luminance field."""
    lights = panel_lights(height_m=0.5, size_m=0.6, n=60, luminance=800.0)
    eye = np.array([0.05, 0.02, 0.7])

    def luminance_at(origins, directions):
        t = (0.5 - origins[:, 2]) / np.where(directions[:, 2] > 1e-9, directions[:, 2], np.inf)
        hit = origins + t[:, None] * directions
        inside = (t > 0) & (np.abs(hit[:, 0]) <= 0.3) & (np.abs(hit[:, 1]) <= 0.3)
        return np.where(inside, 800.0, 0.0)

    from_points = specular_flare_from_lights(lights, np.zeros(3), UP, eye)
    from_field = specular_flare_from_luminance(luminance_at, np.zeros(3), UP, eye, rings=16, azimuths=48)
    assert from_field[0] == pytest.approx(0.011 * 800.0, rel=1e-3)  # the lobe sees only the panel
    assert from_points[0] == pytest.approx(from_field[0], rel=0.02)


def test_diffuse_is_rho_over_pi_times_illuminance():
    lights = panel_lights(height_m=2.0, size_m=0.02, n=2, luminance=1e6)
    # Illuminance from a small source straight overhead: L A / d² (both cosines 1).
    expected_e = 1e6 * 0.02**2 / 4.0
    flare = diffuse_flare(lights, np.zeros(3), UP)
    assert flare[0] == pytest.approx(0.002 / math.pi * expected_e, rel=1e-4)


def test_lights_behind_the_screen_or_facing_away_give_nothing():
    lights = FlareLights([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0]], [[0, 0, 1.0], [0, 0, 1.0]], [500.0, 500.0], 0.01)
    # First light is behind the screen; second faces up, away from the screen.
    assert diffuse_flare(lights, np.zeros(3), UP)[0] == 0.0
    assert specular_flare_from_lights(lights, np.zeros(3), UP, np.array([0.0, 0.0, 1.0]))[0] == 0.0


def test_colour_components_and_per_pixel_shapes():
    lights = panel_lights(n=4)
    xyz_per_light = np.tile([0.95, 1.0, 1.09], (lights.n_lights, 1))
    coloured = FlareLights(lights.positions_m, lights.plane_normal, lights.luminance_cd_m2, lights.area_term_m2,
                           xyz_per_light)
    points = np.zeros((2, 3, 3))
    points[..., 0] = np.linspace(-0.1, 0.1, 3)
    flare = screen_flare(points, UP, np.array([0.0, 0.3, 1.0]), coloured)
    assert flare.total.shape == (2, 3, 3)
    assert np.allclose(flare.total[..., 0] / flare.total[..., 1], 0.95)
    luminance_only = screen_flare(points, UP, np.array([0.0, 0.3, 1.0]), lights)
    assert np.allclose(luminance_only.total[..., 0], flare.total[..., 1])


def test_mirror_direction():
    m = mirror_directions(np.zeros(3), UP, np.array([1.0, 0.0, 1.0]))
    assert np.allclose(m, np.array([-1.0, 0.0, 1.0]) / math.sqrt(2))


def test_bad_light_arrays_are_refused():
    with pytest.raises(InputError, match="positions_m"):
        FlareLights(np.zeros((3, 2)), UP, np.ones(3), 0.1)
    with pytest.raises(InputError, match="luminance_cd_m2"):
        FlareLights(np.zeros((3, 3)), UP, np.ones(2), 0.1)
    with pytest.raises(InputError, match="non-negative"):
        FlareLights(np.zeros((1, 3)), UP, [-1.0], 0.1)
    with pytest.raises(InputError, match="components"):
        lights = panel_lights(n=2)
        screen_flare(np.zeros(3), UP, np.array([0, 0, 1.0]), lights, luminance_at=lambda o, d: np.ones((len(d), 3)))


def test_median_cut_lights_and_the_light_image_feed_the_flare():
    from surfacedisplay.display.flare import plane_luminance_function
    from surfacedisplay.geometry.rayplane import LightPlane
    from surfacedisplay.lighting.median_cut import median_cut

    # A 0.6 m square panel 0.5 m above the screen, facing down, uniform 800 cd/m².
    plane = LightPlane([-0.3, 0.3, 0.5], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0], 0.6, 0.6)
    assert np.allclose(plane.normal, [0.0, 0.0, -1.0])
    image = np.full((60, 60), 800.0)
    cut = median_cut(image, 32, plane)
    lights = FlareLights.from_median_cut(cut, plane.normal)
    assert lights.n_lights == 32
    eye = np.array([0.05, 0.02, 0.7])
    luminance_at = plane_luminance_function(image, plane)
    flare = screen_flare(np.zeros(3), UP, eye, lights, luminance_at=luminance_at)
    assert flare.specular[0] == pytest.approx(0.011 * 800.0, rel=1e-3)
    dense = panel_lights(height_m=0.5, size_m=0.6, n=60, luminance=800.0)
    assert flare.diffuse[0] == pytest.approx(diffuse_flare(dense, np.zeros(3), UP)[0], rel=0.02)
    # Seen from behind (above the plane) it emits nothing.
    assert luminance_at(np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, -1.0]]))[0] == 0.0
    with pytest.raises(InputError, match="light plane"):
        FlareLights.from_median_cut(median_cut(image, 4), plane.normal)
