"""Which surface texel each pixel of a render target shows: the numpy twin of ``texel_grid.glsl``.

A target of W pixels across shows S texels across: pixel p takes texel
``((2·p + 1)·S) // (2·W)``, the texel whose extent holds the pixel's centre,
clamped to the surface; likewise down the target, in OpenGL's pixel order
(row 0 at the bottom). Every pass that fills a target other than the
surface's size uses this rule (the surface pass, the final pass and the
texel-grid presenter's magnification), and the reference frames of the
live loop spread texels over a window with the same one.
"""

from __future__ import annotations

import numpy as np


def nearest_texel(pixel: np.ndarray, texels: int, pixels: int) -> np.ndarray:
    """The texel index of each pixel index along one axis (``sd_grid_texel`` in ``texel_grid.glsl``).

    Parameters
    ----------
    pixel
        Pixel indices (integers, any shape), in OpenGL order along that axis.
    texels
        Texels of the surface along the axis.
    pixels
        Pixels of the target along the axis.

    Returns
    -------
    numpy.ndarray
        Texel indices in [0, texels - 1], same order as the pixels.

    Examples
    --------
    >>> nearest_texel(np.arange(6), 4, 6).tolist()
    [0, 1, 1, 2, 3, 3]
    """
    pixel = np.asarray(pixel, dtype=np.int64)
    return np.clip(((2 * pixel + 1) * int(texels)) // (2 * int(pixels)), 0, int(texels) - 1)


def texel_of_pixel(surface_shape: tuple[int, int], window_size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """Surface texel (row, column) of every row and column of a target (``sd_texel_of_pixel``).

    Parameters
    ----------
    surface_shape
        (H_s, W_s) texels.
    window_size
        (W, H) pixels.

    Returns
    -------
    rows, cols : numpy.ndarray
        (H,) texel rows of the target's rows and (W,) texel columns, rows
        counted from the top on both sides.

    Examples
    --------
    >>> rows, cols = texel_of_pixel((2, 3), (6, 4))
    >>> rows.tolist(), cols.tolist()
    ([0, 0, 1, 1], [0, 0, 1, 1, 2, 2])
    """
    texels_h, texels_w = surface_shape
    width, height = window_size
    cols = nearest_texel(np.arange(width), texels_w, width)
    rows_gl = nearest_texel(np.arange(height)[::-1], texels_h, height)  # window row r is GL row height - 1 - r
    return texels_h - 1 - rows_gl, cols


def texel_grid_uniforms(surface_shape: tuple[int, int], target_pixels: tuple[int, int]) -> dict[str, tuple[int, int]]:
    """The uniforms of ``texel_grid.glsl``: ``u_surface_texels`` and ``u_target_pixels``, both (W, H).

    Parameters
    ----------
    surface_shape
        (H_s, W_s) texels.
    target_pixels
        (W, H) of the target.

    Returns
    -------
    dict
    """
    texels_h, texels_w = surface_shape
    return {
        "u_surface_texels": (int(texels_w), int(texels_h)),
        "u_target_pixels": (int(target_pixels[0]), int(target_pixels[1])),
    }
