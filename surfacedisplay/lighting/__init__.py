"""Lighting: the light booth and its sources, median cut, filtered importance sampling.

Public API
----------
``LightBooth``, ``LightSource``, ``load_luminance_image``, ``illuminance_lx``
    Booth geometry, source spectra and absolute luminance images.
``BOOTH_SOURCE_NAMES``
    The one vocabulary of booth-source names (protocols, presenters, analysis) and the source each names.
``median_cut``, ``MedianCutLights``
    Debevec's median cut with exact energy conservation.
``MipPyramid``, ``fis_level``, ``hammersley``
    Filtered importance sampling of the light image.

The source classifier (``classify``) is a separate module of this package.
"""

from surfacedisplay.lighting.booth import (
    BOOTH_SOURCE_NAMES,
    DEFAULT_ILLUMINANCE_LX,
    SOURCE_NAMES,
    LightBooth,
    LightSource,
    illuminance_lx,
    load_luminance_image,
)
from surfacedisplay.lighting.fis import DEFAULT_LOD_BIAS, MipPyramid, fis_level, hammersley
from surfacedisplay.lighting.median_cut import DEFAULT_LIGHTS, MedianCutLights, median_cut

__all__ = [
    "BOOTH_SOURCE_NAMES",
    "DEFAULT_ILLUMINANCE_LX",
    "DEFAULT_LIGHTS",
    "DEFAULT_LOD_BIAS",
    "SOURCE_NAMES",
    "LightBooth",
    "LightSource",
    "MedianCutLights",
    "MipPyramid",
    "fis_level",
    "hammersley",
    "illuminance_lx",
    "load_luminance_image",
    "median_cut",
]
