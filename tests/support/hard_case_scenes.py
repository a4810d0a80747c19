"""Builders of the small hard-case scenes.

tests/hard_cases and the GPU's test_gpu_hard_cases.py build the same ones.
"""

import numpy as np

from surfacedisplay.geometry import DisplayPose
from surfacedisplay.lighting import LightBooth, LightSource
from surfacedisplay.render import surfaces
from surfacedisplay.render.scene import RenderSettings, Scene
from surfacedisplay.spectral import ChannelBasis

#: Light image of the hard-case booth (rows, columns).
BOOTH_IMAGE_SHAPE = (10, 16)


def hard_case_basis() -> ChannelBasis:
    """The default six-channel basis."""
    return ChannelBasis.default(6)


def hard_case_booth() -> LightBooth:
    """The default booth with a small light image."""
    return LightBooth.default(image_shape=BOOTH_IMAGE_SHAPE)


def small_scene(basis, booth, maps=None, pitch_deg=45.0, roll_deg=0.0, observer=(0.0, 0.2, 0.65), source="D65",
                booth_=None, pivot=(0.0, 0.05, 0.05), offset=(0.0, 0.12, 0.0), pose=None, **settings) -> Scene:
    """A small scene: 8 x 6 glossy texels, tilted ``pitch_deg`` about ``pivot``, seen from ``observer``.

    ``maps`` replaces the glossy texels, ``booth_`` the booth, ``pose`` the pose built from pivot,
    offset, pitch and roll; the other keywords are :class:`RenderSettings`.
    """
    if maps is None:
        maps = surfaces.uniform(basis, 0.5, pixels=(8, 6), size_m=(0.04, 0.03), rho_s=0.05, alpha=0.1)
    if pose is None:
        pose = DisplayPose(pivot, offset, np.radians(pitch_deg), np.radians(roll_deg))
    return Scene(
        booth=booth if booth_ is None else booth_,
        source_name=source,
        pose=pose,
        observer_m=np.asarray(observer, dtype=float),
        surface=maps,
        basis=basis,
        settings=RenderSettings(**settings),
    )


def observer_at_view_angle(scene: Scene, theta_rad: float, distance_m: float = 0.5) -> np.ndarray:
    """An eye ``distance_m`` from the screen centre, ``theta_rad`` from the normal towards the screen's +y."""
    centre = scene.pose.screen_frame.origin_m
    return centre + distance_m * (scene.pose.rotation @ np.array([0.0, np.sin(theta_rad), np.cos(theta_rad)]))


def single_texel_booth(booth: LightBooth, row: int, col: int, luminance: float = 1e4) -> LightBooth:
    """The booth with a source ``spot``: D65's spectrum, one lit texel of its light image."""
    image = np.zeros(booth.source("D65").luminance_cd_m2.shape)
    image[row, col] = luminance
    return booth.with_source(LightSource("spot", booth.source("D65").spectrum, image, booth.light_plane))


def light_at_the_horizon(make_scene, booth: LightBooth) -> tuple[Scene, Scene, Scene]:
    """A single light texel exactly in the plane of an upright display (``at``), the display turned to face it, and
    the display moved forward past the texel's edge so that the whole light is below its horizon (``below``).

    Returns
    -------
    at, facing, below : Scene
    """
    spot = single_texel_booth(booth, 5, 8)
    light = spot.source("spot")
    centre = light.texel_positions_m()[5, 8]
    half_texel_z = 0.5 * light.plane.length_b_m / light.luminance_cd_m2.shape[0]
    pivot = (0.0, centre[1] - 0.3, centre[2])
    at = make_scene(source="spot", booth_=spot, pitch_deg=0.0, pivot=pivot, offset=(0, 0, 0),
                    observer=(0.0, centre[1] - 0.3, centre[2] + 0.5))
    facing = at.with_(pose=DisplayPose(list(pivot), [0, 0, 0], np.pi / 2, 0.0))
    below = at.with_(pose=DisplayPose([pivot[0], pivot[1], pivot[2] + half_texel_z + 1e-6], [0, 0, 0], 0.0, 0.0))
    return at, facing, below


def ridge_shadow(make_scene, basis, booth: LightBooth) -> Scene:
    """A 2 cm ridge across a 12 x 6 texel surface (column 6), a single light texel low behind it towards +x."""
    height = np.zeros((6, 12))
    height[:, 6] = 0.02
    maps = surfaces.uniform(basis, 0.5, pixels=(12, 6), size_m=(0.012, 0.006), height_m=height)
    spot = single_texel_booth(booth, 5, 15)
    return make_scene(maps, pitch_deg=90.0, source="spot", booth_=spot, pivot=(-0.38, 0.0, 0.0), offset=(0, 0, 0),
                      observer=(-0.38, 0.5, 0.0))
