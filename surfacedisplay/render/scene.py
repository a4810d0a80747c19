"""A renderable scene: booth and active source, display pose, observer, surface, settings.

Everything the renderers need is derived here once and cached (surface points
and normals in the world, view vectors, horizon map, median-cut lights, mip
pyramid), so the reference renderer, the brute-force renderer and the GPU
renderer read one description.

Surface placement: the surface's centre sits at ``surface_offset_m`` (s, t)
from the screen centre, its rows running down the screen and its columns to
the right; texel (r, c) is at screen point (s, t) of
:meth:`MaterialMaps.texel_centres_m` plus the offset, raised by its height
along the screen normal. The rendered image has one value per texel.

A scene file (:mod:`surfacedisplay.render.scene_yaml`) becomes a scene with
:func:`load_scene` or :meth:`Scene.from_yaml`; :class:`RenderSettings` lives in
:mod:`surfacedisplay.render.settings` and is re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from surfacedisplay.errors import InputError
from surfacedisplay.geometry import DisplayPose, view_directions
from surfacedisplay.lighting import LightBooth, LightSource, MedianCutLights, MipPyramid, median_cut
from surfacedisplay.materials import HorizonMap, MaterialMaps, horizon_map
from surfacedisplay.render.effects import Effect, scene_effects
from surfacedisplay.render.scene_yaml import read_scene
from surfacedisplay.render.settings import SPECULAR_MODES, RenderSettings
from surfacedisplay.spectral import ChannelBasis

__all__ = ["SPECULAR_MODES", "RenderSettings", "Scene", "load_scene"]

@dataclass(frozen=True)
class Scene:
    """Everything that determines a frame.

    Parameters
    ----------
    booth
        The light booth.
    source_name
        Active source (``A``, ``D50``, ``D65``, ``off`` or a custom one).
    pose
        Display pose.
    observer_m
        (3,) eye position, world, metres.
    surface
        Material maps.
    basis
        Channel basis; its channel count must match the maps'.
    settings
        Render settings.
    surface_offset_m
        (s, t) of the surface centre on the screen, metres.
    name
        Label used in reports.
    """

    booth: LightBooth
    source_name: str
    pose: DisplayPose
    observer_m: np.ndarray
    surface: MaterialMaps
    basis: ChannelBasis
    settings: RenderSettings = field(default_factory=RenderSettings)
    surface_offset_m: tuple[float, float] = (0.0, 0.0)
    name: str = "scene"

    def __post_init__(self) -> None:
        observer = np.array(self.observer_m, dtype=float).reshape(3)
        if not np.all(np.isfinite(observer)):
            raise InputError("scene observer position must be finite")
        observer.setflags(write=False)
        object.__setattr__(self, "observer_m", observer)
        self.booth.source(self.source_name)
        if self.surface.channels != self.basis.channels:
            raise InputError(
                f"surface has {self.surface.channels} reflectance channels but the basis has {self.basis.channels}"
            )
        offset = tuple(float(v) for v in self.surface_offset_m)
        if len(offset) != 2 or not all(np.isfinite(offset)):
            raise InputError("scene surface_offset_m must be two finite lengths")
        object.__setattr__(self, "surface_offset_m", offset)

    # -- loading ---------------------------------------------------------------------
    @classmethod
    def from_yaml(cls, path: str | Path, source: str | None = None) -> Scene:
        """Load a scene description (see :mod:`surfacedisplay.render.scene_yaml`).

        Parameters
        ----------
        path
            A YAML file, or the name of a scene shipped in
            ``surfacedisplay/render/scenes`` (with or without ``.yaml``).
        source
            Override of the active source.

        Returns
        -------
        Scene

        Raises
        ------
        surfacedisplay.config.errors.ConfigError
            One line naming the file, line, column and field.
        """
        return cls(**read_scene(path, source)._asdict())

    def with_(self, **changes: Any) -> Scene:
        """A copy with fields replaced (caches are not carried over)."""
        return replace(self, **changes)

    # -- derived data --------------------------------------------------------------------
    @property
    def source(self) -> LightSource:
        """The active source."""
        return self.booth.source(self.source_name)

    def effects(self) -> frozenset[Effect]:
        """The effects this scene calls for (see :mod:`surfacedisplay.render.effects`)."""
        return scene_effects(self)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W) of the rendered image (one pixel per surface texel)."""
        return self.surface.shape

    @cached_property
    def surface_points_m(self) -> np.ndarray:
        """(H, W, 3) world positions of the texel centres (relief included), metres."""
        s, t = self.surface.texel_centres_m()
        return self.pose.screen_points_world(
            s + self.surface_offset_m[0], t + self.surface_offset_m[1], self.surface.height_m
        )

    @cached_property
    def normals_world(self) -> np.ndarray:
        """(H, W, 3) unit normal-mapped surface normals in the world."""
        return self.surface.normal_map @ self.pose.rotation.T

    @cached_property
    def view_dirs(self) -> np.ndarray:
        """(H, W, 3) unit vectors from each texel to the observer (zero if coincident)."""
        return view_directions(self.surface_points_m, self.observer_m)

    @cached_property
    def seen(self) -> np.ndarray:
        """(H, W) bool: the observer is in front of the screen plane at the texel."""
        return (self.view_dirs @ self.pose.normal_world) > 0.0

    @cached_property
    def horizon(self) -> HorizonMap | None:
        """The surface's horizon map, or None without relief or with shadows off."""
        if not (self.surface.has_relief and self.settings.shadows):
            return None
        return horizon_map(self.surface.height_m, self.surface.texel_size_m, self.settings.horizon_sectors)

    @cached_property
    def lights(self) -> MedianCutLights:
        """Median-cut lights of the active source."""
        image = self.source.luminance_cd_m2
        n = min(self.settings.median_cut_lights, image.size)
        return median_cut(image, n, self.source.plane)

    @cached_property
    def pyramid(self) -> MipPyramid:
        """Mip pyramid of the active source's luminance image."""
        return MipPyramid.build(self.source.luminance_cd_m2)

    @cached_property
    def illuminant_channels(self) -> np.ndarray:
        """(C,) the source spectrum in channels, scaled so a perfect white gives Y = 1."""
        if self.source.is_off:
            return np.zeros(self.basis.channels)
        return self.basis.normalised_illuminant_channels(self.source.spectrum)

    def directions_in_screen_frame(self, directions: np.ndarray) -> np.ndarray:
        """World directions in the screen frame: (..., 3) -> (..., 3) (x right, y up, z normal)."""
        return np.asarray(directions, dtype=float) @ self.pose.rotation


def load_scene(path: str | Path, source: str | None = None) -> Scene:
    """:meth:`Scene.from_yaml` as a function: the scene of a YAML file or shipped scene name."""
    return Scene.from_yaml(path, source)
