"""``colorchecker``: the ColorChecker chart at its real size, from spectral data (ImpastoR section 5.1).

The chart is 279 × 216 mm (11 × 8.5 in, the X-Rite ColorChecker Classic's
card) with its 24 patches in 4 rows of 6 on a black frame, each patch's
reflectance one spectrum of a ColorChecker data set shipped with
colour-science (``ColorChecker N Ohta`` by default: N. Ohta's measurements;
``BabelColor Average``: the average of 30 charts measured by BabelColor), so
the renderer takes its full spectra through the channel basis like any
surface.

Where the numbers come from: the card size is the chart's published 11 ×
8.5 in; the patch pitch and frame are not in the data sets, so the 24 squares
are laid out evenly -- ``patch_mm`` (default 40 mm, an approximation: X-Rite's
drawing of the patch size could not be checked here) with equal gaps across
and down. The frame's reflectance is not measured either; by default it is
the chart's own "black" patch (the last of the set), which is what the frame
is printed with to the eye.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from stimuli.maps import with_stimulus
from stimuli.params import Params
from stimuli.registry import GENERATORS
from surfacedisplay.materials.maps import MaterialMaps, SpectralMap
from surfacedisplay.spectral import DEFAULT_CHANNELS, ChannelBasis, datasets

#: The card, millimetres (11 × 8.5 inches).
CHART_SIZE_MM = (279.4, 215.9)
CHARTS = ("ColorChecker N Ohta", "BabelColor Average")

SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "chart": {"type": "string", "enum": list(CHARTS), "description": "colour-science data set"},
        "size_mm": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 2000.0},
                    "minItems": 2, "maxItems": 2, "description": "card width and height (default 279.4 x 215.9)"},
        "patch_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 500.0},
        "texel_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 50.0},
        "frame_reflectance": {"type": "number", "minimum": 0.0, "maximum": 1.0,
                              "description": "flat frame reflectance (default: the chart's black patch)"},
        "rho_s": {"type": "number", "minimum": 0.0, "maximum": 1.0},
        "alpha": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 1.0},
        "channels": {"type": "integer", "minimum": 1, "maximum": 64},
    },
    "additionalProperties": False,
}


@GENERATORS.register("colorchecker", schema=SCHEMA)
def colorchecker(params: Mapping[str, Any]):
    """The 24-patch ColorChecker at 279 × 216 mm from spectral data (see the module docstring).

    Returns
    -------
    stimuli.maps.StimulusMaps
        Rendered under the booth's own source; ``description.patches`` names every patch.
    """
    p = Params("colorchecker", params)
    chart = p.choice("chart", CHARTS[0], CHARTS)
    width_mm, height_mm = p.array("size_mm", list(CHART_SIZE_MM), shape=(2,))
    patch_mm = p.number("patch_mm", 40.0, positive=True)
    texel_mm = p.number("texel_mm", 2.0, positive=True)
    if 6 * patch_mm >= width_mm or 4 * patch_mm >= height_mm:
        raise p.error("patch_mm", f"{patch_mm:g} mm patches do not fit a {width_mm:g} x {height_mm:g} mm card")
    labels, spectra = datasets.reflectances(chart)
    spectra = spectra[:24]
    frame = spectra[23] if not p.has("frame_reflectance") else np.full(81, p.number("frame_reflectance"))
    gap_x = (width_mm - 6 * patch_mm) / 7.0
    gap_y = (height_mm - 4 * patch_mm) / 5.0
    shape = (max(4, int(round(height_mm / texel_mm))), max(6, int(round(width_mm / texel_mm))))
    x = (np.arange(shape[1]) + 0.5) * width_mm / shape[1]
    y = (np.arange(shape[0]) + 0.5) * height_mm / shape[0]
    index = np.zeros(shape, dtype=int)
    for k in range(24):
        row, col = divmod(k, 6)
        x0 = gap_x + col * (patch_mm + gap_x)
        y0 = gap_y + row * (patch_mm + gap_y)
        index[np.ix_((y >= y0) & (y < y0 + patch_mm), (x >= x0) & (x < x0 + patch_mm))] = k + 1
    palette = np.vstack([frame[None, :], spectra])
    basis = ChannelBasis.default(p.integer("channels", DEFAULT_CHANNELS, minimum=1))
    maps = MaterialMaps.from_spectra((width_mm / 1e3, height_mm / 1e3), SpectralMap.from_index(palette, index), basis,
                                     rho_s=p.number("rho_s", 0.0, minimum=0.0, maximum=1.0),
                                     alpha=p.number("alpha", 1.0, positive=True, maximum=1.0))
    description = {"kind": "colorchecker", "chart": chart, "size_mm": [float(width_mm), float(height_mm)],
                   "patches": [{"index": k, "name": labels[k], "cell": list(divmod(k, 6))} for k in range(24)]}
    return with_stimulus(maps, None, description)
