"""The YAML scene format: its schema (:data:`SCENE`) and :func:`read_scene`, which builds a scene's parts.

Example (every key but ``surface`` is optional; lengths in metres unless the
key says ``_mm``, angles in degrees at this edge)::

    name: gloss sweep
    source: D65                 # A, D50, D65, off (or a captured source)
    booth:
      image_shape: [50, 80]     # rows (along B), cols (along A) of the light images
      captured:                 # optional captured HDR images
        D65: {path: d65.npy, cd_m2_per_unit: 1.0}
    display:
      pitch_deg: 45             # or gravity: [gx, gy, gz] (display frame)
      roll_deg: 0
      pivot_m: [0.0, 0.05, 0.05]
      screen_offset_m: [0.0, 0.12, 0.0]
    observer_m: [0.0, 0.2, 0.65]
    surface:
      kind: gloss_samples       # colorchecker | gloss_samples | impasto | uniform
      pixels: [60, 40]          # W, H
      size_mm: [60, 40]
      offset_mm: [0, 0]
      alphas: [0.005, 0.01, 0.03, 0.1, 0.3]
    render:
      channels: 9               # default: spectral.DEFAULT_CHANNELS (from the Pareto front)
      median_cut_lights: 32
      fis_samples: 32
      horizon_sectors: 18
      specular: hybrid

Relative paths resolve against the YAML file. The file is read by the one
reader (:func:`surfacedisplay.config.reader.load_yaml`, :data:`SCENE_LIMITS`)
and checked against :data:`SCENE`, one :class:`~surfacedisplay.config.spec.Obj`
per section (each field's description gives its unit); errors are one line,
``scene.yaml:12:14: display.pitch_deg: expected a number, got str 'steep'``,
with a did-you-mean for unknown keys.

:func:`read_scene` returns the :class:`SceneParts` (the keyword arguments of
:class:`~surfacedisplay.render.scene.Scene`); ``Scene.from_yaml(path)`` and
:func:`surfacedisplay.render.scene.load_scene` build the scene from them.
This module does not import :mod:`surfacedisplay.render.scene`, which
imports it.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.limits import YAML_LIMITS
from surfacedisplay.config.reader import Document, load_yaml
from surfacedisplay.config.spec import (
    Bool,
    ByKind,
    Choice,
    Field,
    Int,
    Level,
    ListOf,
    MapOf,
    Num,
    Obj,
    Str,
    Tagged,
    Vector,
)
from surfacedisplay.config.suggest import did_you_mean
from surfacedisplay.errors import InputError
from surfacedisplay.geometry import DisplayPose
from surfacedisplay.lighting import LightBooth
from surfacedisplay.lighting.booth import DEFAULT_IMAGE_SHAPE
from surfacedisplay.materials import MaterialMaps
from surfacedisplay.render import surfaces
from surfacedisplay.render.settings import SPECULAR_MODES, RenderSettings
from surfacedisplay.spectral import DEFAULT_CHANNELS, ChannelBasis

#: The limits of a scene file (bytes, nodes, depth).
SCENE_LIMITS = YAML_LIMITS

#: Defaults of the optional fields (the units are in the field names).
DEFAULT_SOURCE = "D65"
DEFAULT_PITCH_DEG = 45.0
DEFAULT_ROLL_DEG = 0.0
DEFAULT_PIVOT_M = (0.0, 0.05, 0.05)
DEFAULT_SCREEN_OFFSET_M = (0.0, 0.12, 0.0)
DEFAULT_OBSERVER_M = (0.0, 0.2, 0.65)
DEFAULT_PIXELS = (60, 40)
DEFAULT_SIZE_MM = (60.0, 40.0)
DEFAULT_OFFSET_MM = (0.0, 0.0)


def _section(spec: Obj) -> ByKind:
    """A section that may also be left empty (``render:`` with nothing after it)."""
    return ByKind(spec.description, mapping=spec, null=Choice([None]))


RENDER = Obj(
    {
        "channels": Field(Int(description=f"reflectance channels of the default basis (default {DEFAULT_CHANNELS})")),
        "median_cut_lights": Field(Int(1, description="n of the median cut (lights)")),
        "fis_samples": Field(Int(1, description="importance samples per pixel for narrow lobes")),
        "lod_bias": Field(Num(description="mip-level bias of filtered importance sampling (levels)")),
        "horizon_sectors": Field(Int(1, description="azimuth sectors of the horizon maps")),
        "shadows": Field(Bool("horizon-map shadows when the surface has relief")),
        "specular": Field(Str(enum=SPECULAR_MODES, description="specular estimator")),
        "fis_alpha_min": Field(Num(description="Ward alpha at or below which the hybrid uses FIS alone (1)")),
        "fis_alpha_max": Field(Num(description="Ward alpha at or above which the hybrid uses median cut alone (1)")),
        "chunk_pixels": Field(Int(1, description="pixels the reference renderer processes at once")),
    },
    description="render settings (surfacedisplay.render.settings.RenderSettings) and the basis",
)

CAPTURED = Obj(
    {
        "path": Field(Str(max_length=4096, description=".npy or .npz luminance image, relative to the scene file"),
                      required=True),
        "cd_m2_per_unit": Field(Num(description="calibration of the stored values (cd/m² per unit; default 1)")),
    },
    description="a captured HDR light image replacing (or adding) a booth source",
)

BOOTH = Obj(
    {
        "image_shape": Field(Vector(2, integer=True, minimum=1,
                                    description=f"rows, columns of the light images (texels; default "
                                                f"{list(DEFAULT_IMAGE_SHAPE)})")),
        "captured": Field(ByKind("captured light images by source name", mapping=MapOf(CAPTURED),
                                 null=Choice([None]))),
    },
    description="the light booth",
)

DISPLAY = Obj(
    {
        "pitch_deg": Field(Num(description=f"display pitch (degrees; default {DEFAULT_PITCH_DEG:g})")),
        "roll_deg": Field(Num(description=f"display roll (degrees; default {DEFAULT_ROLL_DEG:g})")),
        "gravity": Field(Vector(3, description="gravity in the display frame, instead of pitch_deg (any unit)")),
        "pivot_m": Field(Vector(3, description="pivot of the display, world (metres; default "
                                               f"{list(DEFAULT_PIVOT_M)})")),
        "screen_offset_m": Field(Vector(3, description="screen centre from the pivot, display frame (metres; default "
                                                       f"{list(DEFAULT_SCREEN_OFFSET_M)})")),
    },
    description="the display pose",
)

_SURFACE_COMMON = {
    "pixels": Field(Vector(2, integer=True, minimum=1,
                           description=f"width, height (texels; default {list(DEFAULT_PIXELS)})")),
    "size_mm": Field(Vector(2, description=f"width, height (millimetres; default {list(DEFAULT_SIZE_MM)})")),
    "offset_mm": Field(Vector(2, description="surface centre from the screen centre, (s, t) (millimetres; default "
                                             f"{list(DEFAULT_OFFSET_MM)})")),
}

SURFACE = Tagged(
    {
        "colorchecker": Obj({**_SURFACE_COMMON,
                             "chart": Field(Str(max_length=200, description="colour-science chart name"))},
                            description="a matte ColorChecker"),
        "gloss_samples": Obj({**_SURFACE_COMMON,
                              "alphas": Field(ListOf(Num(), min_items=1, description="Ward alpha of each sample (1)")),
                              "rho_d": Field(Num(description="diffuse reflectance (1; default 0.1)")),
                              "rho_s": Field(Num(description="specular reflectance (1; default 0.05)"))},
                             description="flat grey gloss samples"),
        "impasto": Obj({**_SURFACE_COMMON,
                        "strokes": Field(Num(description="brush strokes (count, truncated to a whole number; "
                                                         "default 14)")),
                        "relief_mm": Field(Num(description="stroke relief (millimetres; default 0.8)")),
                        "seed": Field(Num(description="random seed (truncated to a whole number; default 7)")),
                        "paint_set": Field(Str(max_length=200, description="colour-science reflectance set"))},
                       description="brush-stroke relief with varying paint and gloss"),
        "uniform": Obj({**_SURFACE_COMMON,
                        "reflectance": Field(Num(description="diffuse reflectance (1; default 0.5)")),
                        "rho_s": Field(Num(description="specular reflectance (1; default 0)")),
                        "alpha": Field(Num(description="Ward alpha (1; default 0.1)"))},
                       description="one flat material"),
    },
    tag="kind",
    description="the surface shown on the display",
)

#: The schema of a scene file.
SCENE = Obj(
    {
        "name": Field(Level("label used in reports (default: the file name)")),
        "source": Field(Str(max_length=200, description=f"active booth source (default {DEFAULT_SOURCE})")),
        "booth": Field(_section(BOOTH)),
        "display": Field(_section(DISPLAY)),
        "observer_m": Field(Vector(3, description=f"eye position, world (metres; default {list(DEFAULT_OBSERVER_M)})")),
        "surface": Field(SURFACE, required=True),
        "render": Field(_section(RENDER)),
    },
    description="SurfaceDisplay scene",
)


class SceneParts(NamedTuple):
    """What a scene file describes: the keyword arguments of :class:`~surfacedisplay.render.scene.Scene`."""

    booth: LightBooth
    source_name: str
    pose: DisplayPose
    observer_m: np.ndarray
    surface: MaterialMaps
    basis: ChannelBasis
    settings: RenderSettings
    surface_offset_m: tuple[float, float]
    name: str


def json_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of scene files, for editors."""
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **SCENE.json_schema()}


def resolve_scene_path(path: str | Path) -> Path:
    """A scene file, or the shipped scene of that name.

    Parameters
    ----------
    path
        A path, or a name in ``surfacedisplay/render/scenes`` (``.yaml`` optional).

    Returns
    -------
    pathlib.Path
        The file; a path that exists but is no regular file is returned as it
        is, for the reader to refuse with what it is.

    Raises
    ------
    ConfigError
        When there is no such file and no shipped scene of that name.
    """
    candidate = Path(path)
    if candidate.is_file():
        return candidate
    name = candidate.name if candidate.suffix == ".yaml" else f"{candidate.name}.yaml"
    shipped = resources.files("surfacedisplay.render") / "scenes" / name
    if len(candidate.parts) == 1 and shipped.is_file():
        return Path(str(shipped))
    if candidate.exists() or candidate.is_symlink():
        return candidate
    raise ConfigError(str(path), 0, 0, "", f"no such scene file (shipped scenes: {', '.join(shipped_scenes())})")


def shipped_scenes() -> tuple[str, ...]:
    """Names of the scenes shipped as package data.

    Examples
    --------
    >>> shipped_scenes()
    ('colorchecker', 'gloss_sweep', 'impasto')
    """
    folder = resources.files("surfacedisplay.render") / "scenes"
    return tuple(sorted(entry.name[:-5] for entry in folder.iterdir() if entry.name.endswith(".yaml")))


def read_scene_document(path: str | Path) -> Document:
    """Read and check a scene file against :data:`SCENE` (structure only; see :func:`read_scene`).

    Parameters
    ----------
    path
        Scene file or shipped scene name.

    Returns
    -------
    surfacedisplay.config.reader.Document
        The checked data (no defaults filled in) and the position of every field.

    Raises
    ------
    ConfigError
        One line naming the file, line, column and field.
    """
    return load_yaml(resolve_scene_path(path), SCENE, limits=SCENE_LIMITS, empty="a scene must be a YAML mapping")


def read_scene(path: str | Path, source: str | None = None) -> SceneParts:
    """Read a scene file and build its parts.

    Parameters
    ----------
    path
        Scene file or shipped scene name.
    source
        Override of the active source.

    Returns
    -------
    SceneParts
        ``Scene(**parts._asdict())`` is the scene.

    Raises
    ------
    ConfigError
        One line naming the file, line, column and field of the first problem
        (a field the schema refuses, or one the builders refuse).
    """
    document = read_scene_document(path)
    return build_scene(document, source)


def build_scene(document: Document, source: str | None = None) -> SceneParts:
    """The parts of a checked scene document (defaults filled in, cross-checks done).

    Raises
    ------
    ConfigError
        At the field whose value a builder refuses.
    """
    data = document.data
    file_path = Path(document.file)

    render = data.get("render") or {}
    basis = _basis(document, render.get("channels", DEFAULT_CHANNELS))
    settings_kwargs = {key: value for key, value in render.items() if key != "channels"}
    try:
        settings = RenderSettings(**settings_kwargs)
    except InputError as error:
        key = next((k for k in settings_kwargs if k in str(error)), None)
        raise document.error(("render", key) if key else ("render",), str(error)) from None

    booth = _booth(document, data.get("booth") or {}, file_path.parent)
    source_name = source if source is not None else data.get("source", DEFAULT_SOURCE)
    if source_name not in booth.sources:
        raise document.error(("source",), f"unknown booth source {source_name!r}"
                                          f"{did_you_mean(source_name, booth.sources)}"
                                          f" (have: {', '.join(booth.sources)})")

    pose = _pose(document, data.get("display") or {})
    observer = np.array(data.get("observer_m", DEFAULT_OBSERVER_M), dtype=float)
    surface = data["surface"]
    maps = _surface(document, surface, basis)
    offset_m = tuple(np.array(surface.get("offset_mm", DEFAULT_OFFSET_MM), dtype=float) / 1000.0)
    return SceneParts(
        booth=booth,
        source_name=str(source_name),
        pose=pose,
        observer_m=observer,
        surface=maps,
        basis=basis,
        settings=settings,
        surface_offset_m=offset_m,
        name=str(data.get("name", file_path.stem)),
    )


def _basis(document: Document, channels: int) -> ChannelBasis:
    try:
        return ChannelBasis.default(int(channels))
    except InputError as error:
        raise document.error(("render", "channels"), str(error)) from None


def _booth(document: Document, section: dict[str, Any], folder: Path) -> LightBooth:
    shape = section.get("image_shape", DEFAULT_IMAGE_SHAPE)
    booth = LightBooth.default(image_shape=(int(shape[0]), int(shape[1])))
    for name, entry in (section.get("captured") or {}).items():
        image_path = Path(entry["path"])
        if not image_path.is_absolute():
            image_path = folder / image_path
        try:
            booth = booth.with_captured(str(name), image_path, entry.get("cd_m2_per_unit", 1.0))
        except InputError as error:
            raise document.error(("booth", "captured", name), str(error)) from None
    return booth


def _pose(document: Document, display: dict[str, Any]) -> DisplayPose:
    pivot = np.array(display.get("pivot_m", DEFAULT_PIVOT_M), dtype=float)
    offset = np.array(display.get("screen_offset_m", DEFAULT_SCREEN_OFFSET_M), dtype=float)
    roll_rad = np.radians(display.get("roll_deg", DEFAULT_ROLL_DEG))
    if "gravity" not in display:
        return DisplayPose(pivot, offset, np.radians(display.get("pitch_deg", DEFAULT_PITCH_DEG)), roll_rad)
    if "pitch_deg" in display:
        raise document.error(("display", "gravity"), "give either gravity or pitch_deg/roll_deg, not both")
    try:
        return DisplayPose.from_gravity(np.array(display["gravity"], dtype=float), pivot, offset, roll_rad)
    except InputError as error:
        raise document.error(("display", "gravity"), str(error)) from None


def _surface(document: Document, surface: dict[str, Any], basis: ChannelBasis) -> MaterialMaps:
    pixels = surface.get("pixels", DEFAULT_PIXELS)
    pixels_t = (int(pixels[0]), int(pixels[1]))
    size_m = tuple(np.array(surface.get("size_mm", DEFAULT_SIZE_MM), dtype=float) / 1000.0)
    kind = surface["kind"]
    try:
        if kind == "colorchecker":
            return surfaces.colorchecker(basis, pixels_t, size_m, chart=surface.get("chart", "ColorChecker N Ohta"))
        if kind == "gloss_samples":
            return surfaces.gloss_samples(basis, tuple(surface.get("alphas", surfaces.GLOSS_ALPHAS)), pixels_t, size_m,
                                          rho_d=surface.get("rho_d", 0.1), rho_s=surface.get("rho_s", 0.05))
        if kind == "impasto":
            return surfaces.impasto(basis, pixels_t, size_m, strokes=int(surface.get("strokes", 14)),
                                    relief_m=surface.get("relief_mm", 0.8) / 1000.0, seed=int(surface.get("seed", 7)),
                                    paint_set=surface.get("paint_set", "CIE 2017 CES 99"))
        return surfaces.uniform(basis, surface.get("reflectance", 0.5), pixels_t, size_m,
                                rho_s=surface.get("rho_s", 0.0), alpha=surface.get("alpha", 0.1))
    except InputError as error:
        if isinstance(error, ConfigError):
            raise
        raise document.error(("surface",), str(error)) from None
