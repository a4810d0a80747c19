"""SurfaceDisplay: a photometrically calibrated surface display.

The package holds the surface display itself -- spectral core, materials,
lighting, geometry, display model, devices, renderers and the live loop.
Experiment logic lives in the separate ``experiments`` package.
Importing this package has no side effects.
"""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _version

try:
    __version__ = _version("surfacedisplay")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
