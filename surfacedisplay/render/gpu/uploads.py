"""GPU resources built from a scene: material maps, the light pyramid, horizon maps, lights.

Textures are addressed with ``texelFetch`` at (column, row) with row 0 the
top row of the numpy array, so nothing is flipped on upload. Material and
horizon maps may be stored as float32 (``"f4"``) or float16 (``"f2"``); the
light pyramid is always float32.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from surfacedisplay.errors import InputError
from surfacedisplay.render.gpu.constants import PYRAMID_BORDER

if TYPE_CHECKING:  # pragma: no cover
    import moderngl

    from surfacedisplay.lighting import MipPyramid
    from surfacedisplay.materials import HorizonMap, MaterialMaps

#: Map storage formats.
MAP_DTYPES = {"f4": np.float32, "f2": np.float16}


def check_map_dtype(dtype: str) -> str:
    """``"f4"`` or ``"f2"`` (InputError otherwise)."""
    if dtype not in MAP_DTYPES:
        raise InputError(f"GPU map dtype must be one of {', '.join(MAP_DTYPES)}, got {dtype!r}")
    return dtype


def nearest_sampling(texture: moderngl.Texture | moderngl.TextureArray) -> None:
    """Sample a texture at its texels only (NEAREST filtering, no wrap-around); every pass reads with ``texelFetch``."""
    import moderngl  # noqa: PLC0415 - optional heavy dependency (moderngl): only an upload needs it

    texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
    texture.repeat_x = False
    texture.repeat_y = False


def _layers(values: np.ndarray, dtype: str) -> tuple[np.ndarray, int]:
    """(H, W, K) -> (layers, H, W, 4) zero-padded RGBA layers."""
    h, w, k = values.shape
    layers = (k + 3) // 4
    padded = np.zeros((h, w, layers * 4))
    padded[..., :k] = values
    stacked = padded.reshape(h, w, layers, 4).transpose(2, 0, 1, 3)
    return np.ascontiguousarray(stacked, dtype=MAP_DTYPES[dtype]), layers


@dataclass
class SurfaceTextures:
    """The surface's maps on the GPU.

    Attributes
    ----------
    height, alpha, normal : moderngl.Texture
        (W, H) height (m), roughness, surface-frame normals.
    rho_d, rho_s : moderngl.TextureArray
        RGBA layers of the C (or 1) reflectance channels.
    height_range_m : tuple of float
        (min, max) of the height map.
    """

    height: moderngl.Texture
    alpha: moderngl.Texture
    normal: moderngl.Texture
    rho_d: moderngl.TextureArray
    rho_s: moderngl.TextureArray
    height_range_m: tuple[float, float]

    def release(self) -> None:
        """Free the textures."""
        for texture in (self.height, self.alpha, self.normal, self.rho_d, self.rho_s):
            texture.release()


def upload_surface(ctx: moderngl.Context, maps: MaterialMaps, dtype: str = "f4") -> SurfaceTextures:
    """Upload a surface's material maps.

    Parameters
    ----------
    ctx
        moderngl context.
    maps
        The material maps.
    dtype
        ``"f4"`` or ``"f2"``.

    Returns
    -------
    SurfaceTextures
    """
    dtype = check_map_dtype(dtype)
    np_dtype = MAP_DTYPES[dtype]
    h, w = maps.shape

    def plain(values: np.ndarray, components: int) -> moderngl.Texture:
        texture = ctx.texture((w, h), components, np.ascontiguousarray(values, dtype=np_dtype).tobytes(), dtype=dtype)
        nearest_sampling(texture)
        return texture

    def array(values: np.ndarray) -> moderngl.TextureArray:
        data, layers = _layers(values, dtype)
        texture = ctx.texture_array((w, h, layers), 4, data.tobytes(), dtype=dtype)
        nearest_sampling(texture)
        return texture

    return SurfaceTextures(
        height=plain(maps.height_m, 1),
        alpha=plain(maps.alpha, 1),
        normal=plain(maps.normal_map, 3),
        rho_d=array(maps.rho_d),
        rho_s=array(maps.rho_s),
        height_range_m=(float(np.min(maps.height_m)), float(np.max(maps.height_m))),
    )


#: Most levels (array layers) a light pyramid may have.
PYRAMID_MAX_LEVELS = 24


@dataclass
class PyramidTexture:
    """The light image's mip pyramid as one zero-bordered array texture, a layer per level.

    Attributes
    ----------
    texture : moderngl.TextureArray
        R32F, ``max_level + 1`` layers of (w0 + 2 border) × (h0 + 2 border)
        texels; level k at texel (border, border) of layer k, zeros elsewhere.
    sizes : list of tuple of int
        (w_k, h_k) of each level: ceil(w0 / 2^k), ceil(h0 / 2^k), which the
        shader computes from (w0, h0) and k.
    max_level : int
        Coarsest level (1×1).
    image_texels : tuple of int
        (w0, h0) of the light image.
    """

    texture: moderngl.TextureArray
    sizes: list[tuple[int, int]]
    max_level: int
    image_texels: tuple[int, int]

    def release(self) -> None:
        """Free the texture."""
        self.texture.release()


def pyramid_layers(pyramid: MipPyramid, border: int = PYRAMID_BORDER) -> np.ndarray:
    """The levels in layers of one zero array: level k at (border, border) of layer k.

    A layer has level 0's size plus ``border`` zero texels on each side, so
    every level keeps at least ``border`` zeros around it and a bilinear
    lookup clamped to [-2, size + 1] in level texels reads only the level and
    zeros. Every level must have the size ``MipPyramid.build`` gives it,
    ceil(w0 / 2^k) × ceil(h0 / 2^k) (the shader computes it; InputError
    otherwise).

    Returns
    -------
    numpy.ndarray
        (levels, rows, cols) float32.
    """
    levels = pyramid.levels
    h0, w0 = levels[0].shape
    layers = np.zeros((len(levels), h0 + 2 * border, w0 + 2 * border), dtype=np.float32)
    for k, level in enumerate(levels):
        expected = (-(-h0 // 2**k), -(-w0 // 2**k))
        if level.shape != expected:
            raise InputError(
                f"light pyramid: level {k} is {level.shape}, expected {expected} (ceil of level 0 / 2^{k})"
            )
        layers[k, border : border + level.shape[0], border : border + level.shape[1]] = level
    return layers


def upload_pyramid(ctx: moderngl.Context, pyramid: MipPyramid) -> PyramidTexture:
    """Upload a :class:`MipPyramid` (exact levels, nothing regenerated by GL) as an array texture."""
    if pyramid.max_level + 1 > PYRAMID_MAX_LEVELS:
        raise InputError(f"light pyramid: {pyramid.max_level + 1} levels, the shader holds {PYRAMID_MAX_LEVELS}")
    layers = pyramid_layers(pyramid)
    texture = ctx.texture_array((layers.shape[2], layers.shape[1], layers.shape[0]), 1, layers.tobytes(), dtype="f4")
    nearest_sampling(texture)
    h0, w0 = pyramid.levels[0].shape
    sizes = [(int(level.shape[1]), int(level.shape[0])) for level in pyramid.levels]
    return PyramidTexture(texture, sizes, pyramid.max_level, (int(w0), int(h0)))


@dataclass
class HorizonTexture:
    """Horizon angles per sector (or a single 'nothing blocks' texel).

    Attributes
    ----------
    texture : moderngl.TextureArray
        RG, K layers: layer k holds the angles (radians) of sectors k and
        k + 1 (mod K).
    sectors : int
        K.
    """

    texture: moderngl.TextureArray
    sectors: int

    def release(self) -> None:
        """Free the texture."""
        self.texture.release()


def upload_horizon(ctx: moderngl.Context, horizon: HorizonMap | None, dtype: str = "f4") -> HorizonTexture:
    """Upload a horizon map; None (shadows off: never read) gives one texel at -π/2."""
    dtype = check_map_dtype(dtype)
    angles = np.full((1, 1, 1), -0.5 * np.pi) if horizon is None else horizon.angles_rad
    k, h, w = angles.shape
    pairs = np.stack([angles, np.roll(angles, -1, axis=0)], axis=-1)  # (K, H, W, 2)
    data = np.ascontiguousarray(pairs, dtype=MAP_DTYPES[dtype]).tobytes()
    texture = ctx.texture_array((w, h, k), 2, data, dtype=dtype)
    nearest_sampling(texture)
    return HorizonTexture(texture, int(k))


def upload_mask(ctx: moderngl.Context, mask: np.ndarray) -> moderngl.Texture:
    """A boolean (H, W) mask as an R8 texture (1 where True)."""
    mask = np.asarray(mask, dtype=bool)
    h, w = mask.shape
    texture = ctx.texture((w, h), 1, np.ascontiguousarray(np.where(mask, 255, 0), dtype=np.uint8).tobytes(), dtype="f1")
    nearest_sampling(texture)
    return texture
