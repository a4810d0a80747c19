"""``impasto``: a painting-like surface -- brush-stroke relief with spatially varying ρ_d, ρ_s and α.

ImpastoR Fig. 1, 5 and 6: paint strokes, each with its own pigment (a
spectrum of a reflectance set), gloss (ρ_s in [0.02, 0.08]) and roughness
(α in [0.04, 0.3]), on a matte off-white canvas, with the strokes' relief
shading and shadowing the surface (built by
:func:`surfacedisplay.render.surfaces.impasto`). Rendered under the booth's
own source.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from stimuli.maps import with_stimulus
from stimuli.params import Params
from stimuli.registry import GENERATORS
from surfacedisplay.render.surfaces import impasto as build
from surfacedisplay.spectral import DEFAULT_CHANNELS, ChannelBasis

SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "size_mm": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 2000.0},
                    "minItems": 2, "maxItems": 2},
        "texel_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 50.0},
        "strokes": {"type": "integer", "minimum": 1, "maximum": 2000},
        "relief_mm": {"type": "number", "minimum": 0.0, "maximum": 20.0},
        "seed": {"type": "integer", "minimum": 0},
        "paint_set": {"type": "string", "enum": ["CIE 2017 CES 99", "rawtoaces 190", "CIE TCS", "NIST CQS VS"]},
        "channels": {"type": "integer", "minimum": 1, "maximum": 64},
    },
    "additionalProperties": False,
}


@GENERATORS.register("impasto", schema=SCHEMA)
def impasto(params: Mapping[str, Any]):
    """Brush strokes with their own paint, gloss and relief on a matte canvas (see the module docstring).

    Returns
    -------
    stimuli.maps.StimulusMaps
    """
    p = Params("impasto", params)
    width_mm, height_mm = p.array("size_mm", [96.0, 72.0], shape=(2,))
    if width_mm <= 0 or height_mm <= 0:
        raise p.error("size_mm", "must be positive")
    texel_mm = p.number("texel_mm", 1.0, positive=True)
    pixels = (max(2, int(round(width_mm / texel_mm))), max(2, int(round(height_mm / texel_mm))))
    strokes = p.integer("strokes", 24, minimum=1)
    seed = p.integer("seed", 7, minimum=0)
    paint_set = p.choice("paint_set", "CIE 2017 CES 99", SCHEMA["properties"]["paint_set"]["enum"])
    maps = build(ChannelBasis.default(p.integer("channels", DEFAULT_CHANNELS, minimum=1)), pixels=pixels,
                 size_m=(width_mm / 1e3, height_mm / 1e3), strokes=strokes,
                 relief_m=p.number("relief_mm", 1.5, minimum=0.0) / 1e3, seed=seed, paint_set=paint_set)
    description = {"kind": "impasto", "strokes": strokes, "seed": seed, "paint_set": paint_set,
                   "texels": list(pixels)}
    return with_stimulus(maps, None, description)
