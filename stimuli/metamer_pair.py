"""``metamer_pair``: two patches that match under one illuminant and not under another (ImpastoR Fig. 4).

The spectra come from :func:`surfacedisplay.spectral.metamers.metamer_pair`:
the first is ``base_reflectance`` (a flat grey), the second the first plus the
smallest smooth metameric black of ``match`` whose CIEDE2000 difference
under ``mismatch`` is ``target_delta_e``. Rendered under the booth's own
source, the two patches look alike under A and differ under D65, as the
paper's figure shows.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache
from typing import Any

import numpy as np

from stimuli.colorimetry import reflectance_xyz
from stimuli.maps import with_stimulus
from stimuli.params import Params
from stimuli.registry import GENERATORS
from surfacedisplay.materials.maps import MaterialMaps, SpectralMap
from surfacedisplay.spectral import DEFAULT_CHANNELS, ChannelBasis, delta_e00
from surfacedisplay.spectral.metamers import metamer_pair as build_pair

SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        "base_reflectance": {"type": "number", "minimum": 0.05, "maximum": 0.9},
        "match": {"type": "string", "enum": ["A", "D50", "D65"]},
        "mismatch": {"type": "string", "enum": ["A", "D50", "D65"]},
        "target_delta_e": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 30.0},
        "patch_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 500.0},
        "gap_mm": {"type": "number", "minimum": 0.0, "maximum": 500.0},
        "texel_mm": {"type": "number", "exclusiveMinimum": 0.0, "maximum": 50.0},
        "background_reflectance": {"type": "number", "minimum": 0.0, "maximum": 1.0},
        "channels": {"type": "integer", "minimum": 1, "maximum": 64},
    },
    "additionalProperties": False,
}


@lru_cache(maxsize=16)
def _pair(base_reflectance: float, match: str, mismatch: str, target_delta_e: float):
    """The pair's spectra (memoised: SLSQP takes seconds and the result is a pure function)."""
    pair = build_pair(base_reflectance, match=match, mismatch=mismatch, target_delta_e=target_delta_e)
    pair.first.setflags(write=False)
    pair.second.setflags(write=False)
    return pair


@GENERATORS.register("metamer_pair", schema=SCHEMA)
def metamer_pair(params: Mapping[str, Any]):
    """Two patches side by side, metamers under ``match`` (default A), different under ``mismatch`` (D65).

    Returns
    -------
    stimuli.maps.StimulusMaps
        Rendered under the booth's own source.
    """
    p = Params("metamer_pair", params)
    match = p.choice("match", "A", ("A", "D50", "D65"))
    mismatch = p.choice("mismatch", "D65", ("A", "D50", "D65"))
    if match == mismatch:
        raise p.error("mismatch", "must differ from match")
    pair = _pair(p.number("base_reflectance", 0.4, minimum=0.05, maximum=0.9), match, mismatch,
                 p.number("target_delta_e", 6.0, positive=True, maximum=30.0))
    patch_m = p.number("patch_mm", 40.0, positive=True) / 1e3
    gap_m = p.number("gap_mm", 10.0, minimum=0.0) / 1e3
    texel_m = p.number("texel_mm", 2.0, positive=True) / 1e3
    size_m = (2 * patch_m + 3 * gap_m, patch_m + 2 * gap_m)
    shape = (max(1, int(round(size_m[1] / texel_m))), max(2, int(round(size_m[0] / texel_m))))
    x = (np.arange(shape[1]) + 0.5) * size_m[0] / shape[1]
    y = (np.arange(shape[0]) + 0.5) * size_m[1] / shape[0]
    index = np.zeros(shape, dtype=int)
    rows = (y >= gap_m) & (y < gap_m + patch_m)
    for k in range(2):
        x0 = gap_m + k * (patch_m + gap_m)
        index[np.ix_(rows, (x >= x0) & (x < x0 + patch_m))] = k + 1
    background = np.full(81, p.number("background_reflectance", 0.2, minimum=0.0, maximum=1.0))
    palette = np.vstack([background, pair.first, pair.second])
    basis = ChannelBasis.default(p.integer("channels", DEFAULT_CHANNELS, minimum=1))
    maps = MaterialMaps.from_spectra(size_m, SpectralMap.from_index(palette, index), basis, rho_s=0.0, alpha=1.0)
    differences = {}
    for name in (match, mismatch):
        xyz = reflectance_xyz(np.stack([pair.first, pair.second]), name)
        white = reflectance_xyz(np.ones(81), name)
        differences[name] = float(delta_e00(xyz[1], xyz[0], white))
    description = {"kind": "metamer_pair", "match": match, "mismatch": mismatch, "delta_e00": differences}
    return with_stimulus(maps, None, description)
