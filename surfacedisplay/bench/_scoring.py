"""How the accuracy benchmarks score a frame against brute force (``bench reference``, ``bench accuracy``).

Not a benchmark itself (the leading underscore keeps ``bench`` from listing it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from surfacedisplay.spectral import illuminant_xyz

if TYPE_CHECKING:
    from surfacedisplay.render.scene import Scene


def reference_white(scene: Scene, illuminance_lx: np.ndarray) -> np.ndarray:
    """The CIEDE2000 reference white of a frame: a perfect diffuser at its highest illuminance.

    Parameters
    ----------
    scene
        The scene (its booth source gives the white's chromaticity).
    illuminance_lx
        (H, W) illuminance of the frame (the brute-force integrator's), lux.

    Returns
    -------
    numpy.ndarray
        (3,) absolute XYZ, Y in cd/m².
    """
    xyz = np.asarray(illuminant_xyz(scene.source.spectrum), dtype=float)
    return xyz / xyz[1] * float(np.max(illuminance_lx)) / np.pi


def delta_e00_summary(delta_e00: np.ndarray) -> dict[str, float]:
    """Mean, 95th percentile and maximum of CIEDE2000 differences."""
    return {
        "mean": float(np.mean(delta_e00)), "p95": float(np.percentile(delta_e00, 95)), "max": float(np.max(delta_e00))
    }
