"""Height maps for textured stimuli: a woven canvas and brush strokes.

Both are deterministic for their parameters (and seed), in metres, >= 0.

Canvas
    A plain weave: vertical warp and horizontal weft threads of round
    cross-section, one pitch apart, each passing alternately over and under
    the threads it crosses (a thread's height rises and falls sinusoidally
    along it, in opposite phase on neighbouring threads), plus a little
    seeded roughness. Where warp and weft cross the higher thread shows.
Brush
    Overlapping straight brush strokes with bristle grooves
    (:func:`surfacedisplay.render.surfaces.brush_strokes`).
"""

from __future__ import annotations

import numpy as np

from surfacedisplay.errors import InputError
from surfacedisplay.render.surfaces import brush_strokes

RELIEF_KINDS = ("canvas", "brush")


def canvas_height(shape: tuple[int, int], texel_m: float, pitch_m: float, relief_m: float,
                  seed: int = 0) -> np.ndarray:
    """A plain-weave canvas height map.

    Parameters
    ----------
    shape
        (rows, cols) of the map.
    texel_m
        Texel size, metres.
    pitch_m
        Distance between neighbouring threads, metres (at least two texels).
    relief_m
        Peak-to-valley height, metres.
    seed
        Seed of the fine roughness.

    Returns
    -------
    numpy.ndarray
        (rows, cols) heights, metres, in [0, relief_m].
    """
    rows, cols = (int(v) for v in shape)
    if pitch_m < 2.0 * texel_m:
        raise InputError(f"canvas pitch {pitch_m * 1e3:.3g} mm is below two texels ({2e3 * texel_m:.3g} mm)")
    if relief_m < 0:
        raise InputError("canvas relief must be >= 0")
    y, x = np.meshgrid((np.arange(rows) + 0.5) * texel_m / pitch_m, (np.arange(cols) + 0.5) * texel_m / pitch_m,
                       indexing="ij")
    # thread cross-section: a half-ellipse across each thread
    across_warp = np.sqrt(np.clip(1.0 - (2.0 * (x % 1.0) - 1.0) ** 2, 0.0, None))
    across_weft = np.sqrt(np.clip(1.0 - (2.0 * (y % 1.0) - 1.0) ** 2, 0.0, None))
    # over/under: opposite phase on neighbouring threads
    warp = across_warp * 0.5 * (1.0 + np.cos(np.pi * (y + np.floor(x))))
    weft = across_weft * 0.5 * (1.0 + np.cos(np.pi * (x + np.floor(y) + 1.0)))
    height = np.maximum(warp, weft)
    rng = np.random.default_rng(seed)
    height = height + 0.08 * rng.standard_normal(height.shape)
    height -= height.min()
    peak = height.max()
    return height * (relief_m / peak) if peak > 0 else height


def brush_height(shape: tuple[int, int], texel_m: float, relief_m: float, strokes: int, seed: int = 0) -> np.ndarray:
    """A brush-stroke height map (see the module docstring).

    Parameters
    ----------
    shape
        (rows, cols) of the map.
    texel_m
        Texel size, metres.
    relief_m
        Peak stroke height, metres.
    strokes
        Number of strokes.
    seed
        Random seed.

    Returns
    -------
    numpy.ndarray
        (rows, cols) heights, metres.
    """
    rows, cols = (int(v) for v in shape)
    height, _ = brush_strokes((cols, rows), (cols * texel_m, rows * texel_m), int(strokes), float(relief_m), int(seed))
    return height


def relief_height(kind: str, shape: tuple[int, int], texel_m: float, relief_m: float, *, pitch_m: float,
                  strokes: int, seed: int) -> np.ndarray:
    """A height map of ``kind`` (``canvas`` or ``brush``), see :func:`canvas_height` and :func:`brush_height`."""
    if kind == "canvas":
        return canvas_height(shape, texel_m, pitch_m, relief_m, seed)
    if kind == "brush":
        return brush_height(shape, texel_m, relief_m, strokes, seed)
    raise InputError(f"relief {kind!r} is not one of {', '.join(RELIEF_KINDS)}")
