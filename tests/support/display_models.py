"""A synthetic calibrated display model for the GPU final-pass tests (no calibration run needed)."""

import numpy as np

from surfacedisplay.display import AngularQuadric, DisplayModel, FalloffModel
from surfacedisplay.display.lut import COUNT_MAX, LUT_SIZE


def display_model(policy: str = "clip") -> DisplayModel:
    """Gamma-like LUTs (one with a ripple), an LCD-like primary matrix, black and fall-off quadrics, 80 % headroom."""
    d = np.arange(LUT_SIZE) / COUNT_MAX
    lut = np.stack([d**2.2, d**2.3 + 1e-4 * np.sin(40 * d), d**2.1])
    matrix = np.array([[193.9, 113.5, 74.1], [98.0, 255.4, 48.0], [4.6, 29.8, 403.3]])
    black = np.zeros((5, 3))
    black[0] = [0.638, 0.730, 1.021]
    black[3] = [0.3, 0.35, 0.5]
    falloff = FalloffModel(AngularQuadric(np.array([1.0, 0.002, -0.001, -0.45, -0.7])))
    return DisplayModel(lut, matrix, AngularQuadric(black), falloff, headroom=0.8, gamut_policy=policy)
