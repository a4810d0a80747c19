"""``two_patches``: two uniform patches side by side, one of them (the target) lighter.

The stimulus of a spatial two-alternative forced choice: the patch at
position ``target`` (0 left, 1 right) has its diffuse reflectance raised by
``delta_rho_d`` in every channel.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from stimuli.registry import GENERATORS
from stimuli.uniform_patch import SCHEMA as _PATCH_SCHEMA
from stimuli.uniform_patch import uniform_patch
from surfacedisplay.errors import InputError
from surfacedisplay.materials.maps import MaterialMaps

SCHEMA: dict[str, Any] = {
    "type": "object",
    "properties": {
        **_PATCH_SCHEMA["properties"],
        "target": {"type": "integer", "minimum": 0, "maximum": 1, "description": "0: left patch, 1: right patch"},
        "delta_rho_d": {"type": "number", "minimum": 0.0, "maximum": 1.0,
                        "description": "increment of the target's diffuse reflectance"},
        "gap_texels": {"type": "integer", "minimum": 0, "maximum": 1024, "description": "dark gap between patches"},
    },
    "additionalProperties": False,
}


@GENERATORS.register("two_patches", schema=SCHEMA)
def two_patches(params: Mapping[str, Any]):
    """Two uniform patches side by side; the ``target`` one has ``rho_d + delta_rho_d``.

    Returns
    -------
    surfacedisplay.materials.MaterialMaps
        One map twice as wide as each patch (plus the gap).
    """
    target = int(params.get("target", 0))
    if target not in (0, 1):
        raise InputError(f"two_patches: target must be 0 or 1, got {target!r}")
    delta = float(params.get("delta_rho_d", 0.0))
    base = {k: v for k, v in params.items() if k in _PATCH_SCHEMA["properties"]}
    plain = uniform_patch(base)
    rho_target = np.clip(plain.rho_d + delta, 0.0, 1.0)
    gap = int(params.get("gap_texels", 1))
    rows, cols, channels = plain.rho_d.shape
    halves = [plain.rho_d, plain.rho_d]
    halves[target] = rho_target
    dark = np.zeros((rows, gap, channels))
    rho_d = np.concatenate([halves[0], dark, halves[1]], axis=1)
    width_m, height_m = plain.size_m
    total_cols = 2 * cols + gap
    return MaterialMaps(
        size_m=(width_m * total_cols / cols, height_m),
        rho_d=rho_d,
        rho_s=np.full((rows, total_cols, 1), float(plain.rho_s[0, 0, 0])),
        alpha=np.full((rows, total_cols), float(plain.alpha[0, 0])),
    )
