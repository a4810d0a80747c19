"""``print``: a photograph printed on matte/canvas or glossy/smooth paper (soft proofing, ImpastoR Fig. 20).

The image (an sRGB file given as ``stimulus.files: {image: photo.png}``, or
by default the photograph ``grace_hopper.jpg`` shipped with matplotlib's
sample data) is resampled to the print's texels, reduced to ``colours``
inks by k-means in CIELAB (scipy), and each ink is given a reflectance
spectrum: the ink's sRGB colour, adapted to D50 (the graphic-arts viewing
illuminant) with CAT02 and scaled so that the sRGB white prints as the
paper's white, is recovered under D50 with colour-science
(:mod:`stimuli.recovery`). An ink outside the gamut of surface colours is
pulled towards the neutral of its lightness until a reflectance reproduces
it (a simple chroma-clipping gamut map).

Paper (``paper``):

``matte_canvas``
    A woven canvas relief (:func:`stimuli.textures.canvas_height`) and a
    weak, broad sheen (ρ_s = 0.01, α = 0.25).
``glossy_smooth``
    No relief and a strong, narrow gloss (ρ_s = 0.06, α = 0.03).
``split``
    Left half matte/canvas, right half glossy/smooth, as in Fig. 20.

The ρ_s/α values are representative choices for matte and glossy inkjet
papers, not measurements. Rendered under the booth's own source.
"""

from __future__ import annotations

import io
from collections.abc import Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from stimuli.colorimetry import illuminant_white_xyz
from stimuli.maps import with_stimulus
from stimuli.params import Params
from stimuli.recovery import recover_reflectances
from stimuli.registry import GENERATORS
from stimuli.textures import canvas_height
from surfacedisplay.config.errors import ConfigError
from surfacedisplay.config.limits import MAX_STIMULUS_IMAGE_BYTES
from surfacedisplay.config.reader import read_bytes
from surfacedisplay.errors import InputError
from surfacedisplay.materials.maps import MaterialMaps, SpectralMap
from surfacedisplay.spectral import DEFAULT_CHANNELS, ChannelBasis

PAPERS = {"matte_canvas": {"rho_s": 0.01, "alpha": 0.25, "relief": True},
          "glossy_smooth": {"rho_s": 0.06, "alpha": 0.03, "relief": False}}

SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "image": {"type": "string", "maxLength": 4096, "description": "sRGB image file (default: a sample photograph)"},
        "paper": {"type": "string", "enum": ["matte_canvas", "glossy_smooth", "split"]},
        "width_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 2000.0},
        "texel_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 50.0},
        "colours": {"type": "integer", "minimum": 2, "maximum": 256, "description": "inks after colour reduction"},
        "paper_white": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1.0},
        "relief_mm": {"type": "number", "minimum": 0.0, "maximum": 5.0},
        "canvas_pitch_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 50.0},
        "seed": {"type": "integer", "minimum": 0},
        "channels": {"type": "integer", "minimum": 1, "maximum": 64},
    },
    "additionalProperties": False,
}


def _read_image(p: Params) -> tuple[np.ndarray, str]:
    import matplotlib.image  # noqa: PLC0415 - optional heavy dependency (matplotlib)

    if p.has("image"):
        path = Path(str(p.values["image"]))
    else:
        import matplotlib.cbook  # noqa: PLC0415 - optional heavy dependency (matplotlib)

        path = Path(matplotlib.cbook.get_sample_data("grace_hopper.jpg", asfileobj=False))
    try:
        raw = read_bytes(path, MAX_STIMULUS_IMAGE_BYTES)
    except ConfigError as error:
        raise p.error("image", f"cannot read {path}: {error.message}") from None
    try:
        image = np.asarray(matplotlib.image.imread(io.BytesIO(raw), format=path.suffix.lstrip(".").lower() or None),
                           dtype=float)
    except (OSError, ValueError, SyntaxError) as error:
        raise p.error("image", f"cannot read {path}: {error}") from None
    if image.ndim == 2:
        image = np.repeat(image[..., None], 3, axis=-1)
    if image.ndim != 3 or image.shape[-1] < 3:
        raise p.error("image", f"{path} is not an RGB image")
    if image.max() > 1.0:
        image = image / 255.0
    return np.clip(image[..., :3], 0.0, 1.0), path.name


def _resample(image: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    rows = np.minimum((np.arange(shape[0]) + 0.5) * image.shape[0] / shape[0], image.shape[0] - 1).astype(int)
    cols = np.minimum((np.arange(shape[1]) + 0.5) * image.shape[1] / shape[1], image.shape[1] - 1).astype(int)
    return image[np.ix_(rows, cols)]


def _ink_reflectances(xyz: np.ndarray) -> np.ndarray:
    """Reflectances for ink XYZ under D50, chroma pulled in where needed."""
    white = illuminant_white_xyz("D50")
    out = np.empty((xyz.shape[0], 81))
    for index, target in enumerate(xyz):
        grey = white * target[1]
        for keep in (1.0, 0.9, 0.8, 0.65, 0.5, 0.35, 0.2, 0.0):
            try:
                out[index] = recover_reflectances(grey + keep * (target - grey), "D50", fallback=keep == 0.0)
                break
            except InputError:
                continue
    return out


@lru_cache(maxsize=8)
def _separation(image: str | None, width_mm: float, texel_mm: float, colours: int, paper_white: float,
                seed: int) -> tuple[np.ndarray, np.ndarray, str]:
    """The print's inks (K, 81) and ink index per texel (H, W) -- memoised, a pure function of its arguments."""
    import colour  # noqa: PLC0415 - heavy dependency (colour), loaded on first use
    from scipy.cluster.vq import kmeans2  # noqa: PLC0415 - heavy dependency (scipy), loaded on first use

    p = Params("print", {"image": image} if image is not None else {})
    picture, name = _read_image(p)
    width_m = width_mm / 1e3
    texel_m = texel_mm / 1e3
    height_m = width_m * picture.shape[0] / picture.shape[1]
    shape = (max(2, int(round(height_m / texel_m))), max(2, int(round(width_m / texel_m))))
    if shape[0] * shape[1] > 2048 * 2048:
        raise p.error("texel_mm", f"makes a {shape[1]} x {shape[0]} texel print; use larger texels")
    rgb = _resample(picture, shape).reshape(-1, 3)
    white_d50 = illuminant_white_xyz("D50")
    xyz_d65 = colour.sRGB_to_XYZ(rgb)
    d65 = colour.xy_to_XYZ(colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"])
    xyz = colour.chromatic_adaptation(xyz_d65, d65, white_d50, method="Von Kries", transform="CAT02")
    xyz = np.clip(xyz * paper_white, 1e-4, None)
    lab = colour.XYZ_to_Lab(xyz, colour.XYZ_to_xy(white_d50))
    k = min(int(colours), rgb.shape[0])
    centroids, labels = kmeans2(lab, k, minit="++", seed=int(seed))
    used = np.unique(labels)
    remap = np.full(k, -1)
    remap[used] = np.arange(used.size)
    ink_xyz = np.clip(np.asarray(colour.Lab_to_XYZ(centroids[used], colour.XYZ_to_xy(white_d50)), dtype=float),
                      1e-3, None)
    inks = _ink_reflectances(ink_xyz)
    index = remap[labels].reshape(shape)
    inks.setflags(write=False)
    index.setflags(write=False)
    return inks, index, name


@GENERATORS.register("print", schema=SCHEMA)
def print_proof(params: Mapping[str, Any]):
    """A photograph printed on matte/canvas or glossy/smooth paper (see the module docstring).

    Returns
    -------
    stimuli.maps.StimulusMaps
    """
    p = Params("print", params)
    paper = p.choice("paper", "split", ("matte_canvas", "glossy_smooth", "split"))
    inks, index, name = _separation(str(p.values["image"]) if p.has("image") else None,
                                    p.number("width_mm", 120.0, positive=True),
                                    p.number("texel_mm", 1.0, positive=True),
                                    p.integer("colours", 48, minimum=2, maximum=256),
                                    p.number("paper_white", 0.9, positive=True, maximum=1.0),
                                    p.integer("seed", 0, minimum=0))
    texel_m = p.number("texel_mm", 1.0, positive=True) / 1e3
    shape = index.shape
    cols = np.arange(shape[1])
    matte = np.ones(shape, dtype=bool) if paper == "matte_canvas" else (
        np.zeros(shape, dtype=bool) if paper == "glossy_smooth" else np.broadcast_to(cols < shape[1] // 2, shape))
    rho_s = np.where(matte, PAPERS["matte_canvas"]["rho_s"], PAPERS["glossy_smooth"]["rho_s"])
    alpha = np.where(matte, PAPERS["matte_canvas"]["alpha"], PAPERS["glossy_smooth"]["alpha"])
    height = None
    if matte.any():
        pitch_m = max(p.number("canvas_pitch_mm", 3.0, positive=True) / 1e3, 2.0 * texel_m)
        canvas = canvas_height(shape, texel_m, pitch_m, p.number("relief_mm", 0.15, minimum=0.0) / 1e3,
                               seed=p.integer("seed", 0, minimum=0))
        height = np.where(matte, canvas, 0.0)
    basis = ChannelBasis.default(p.integer("channels", DEFAULT_CHANNELS, minimum=1))
    maps = MaterialMaps.from_spectra((shape[1] * texel_m, shape[0] * texel_m), SpectralMap.from_index(inks, index),
                                     basis, rho_s=rho_s, alpha=alpha, height_m=height)
    description = {"kind": "print", "image": name, "paper": paper, "inks": int(inks.shape[0]),
                   "texels": [shape[1], shape[0]]}
    return with_stimulus(maps, None, description)
