"""Shared fixtures of the analysis tests: synthetic data sets with known answers, figure checks."""

from __future__ import annotations

import numpy as np
import pytest
from synthetic import GlossTruth, paper_like_truth, write_adaptation_sessions, write_gloss_sessions


@pytest.fixture(scope="session")
def adaptation_data(tmp_path_factory):
    """Eight subjects, surround effect (D 0.85 / 0.45 / 0.35), no rendering effect; (folder, truth)."""
    folder = tmp_path_factory.mktemp("adaptation")
    truth = write_adaptation_sessions(folder, paper_like_truth(subjects=8), seed=3)
    return folder, truth


@pytest.fixture(scope="session")
def gloss_data(tmp_path_factory):
    """Six subjects matching five references under PSE = 100 (g/100)^0.8; (folder, true PSEs)."""
    folder = tmp_path_factory.mktemp("gloss")
    return folder, write_gloss_sessions(folder, GlossTruth(), seed=5)


def data_pixels(png_path, box, background=(1.0, 1.0, 1.0), tolerance=0.02):
    """Fraction of the pixels inside ``box`` (row0, row1, col0, col1) that differ from the background.

    The box's outer 3 pixels (the axes frame) are left out.
    """
    import matplotlib.image as mpimg

    image = mpimg.imread(str(png_path))[..., :3]
    r0, r1, c0, c1 = box
    inner = image[r0 + 3:r1 - 3, c0 + 3:c1 - 3]
    differs = np.any(np.abs(inner - np.asarray(background)) > tolerance, axis=-1)
    return float(differs.mean())


def marked_near(png_path, box, limits, x, y, log_x=False, radius=6, tolerance=0.1, log_y=False):
    """True when a pixel within ``radius`` of data point (x, y) differs from white."""
    import matplotlib.image as mpimg

    image = mpimg.imread(str(png_path))[..., :3]
    row, col = _pixel(box, limits, x, y, log_x, log_y)
    patch = image[max(row - radius, 0):row + radius + 1, max(col - radius, 0):col + radius + 1]
    return bool(np.any(np.abs(patch - 1.0) > tolerance))


def _pixel(box, limits, x, y, log_x=False, log_y=False):
    r0, r1, c0, c1 = box
    x0, x1, y0, y1 = limits
    if log_x:
        fx = (np.log10(x) - np.log10(x0)) / (np.log10(x1) - np.log10(x0))
    else:
        fx = (x - x0) / (x1 - x0)
    if log_y:
        fy = (np.log10(y) - np.log10(y0)) / (np.log10(y1) - np.log10(y0))
    else:
        fy = (y - y0) / (y1 - y0)
    col = int(round(c0 + fx * (c1 - c0)))
    row = int(round(r1 - fy * (r1 - r0)))
    return row, col


@pytest.fixture
def figure_pixels():
    """The figure-content helpers: ``.data_pixels(png, box)`` and ``.marked_near(png, box, limits, x, y)``."""
    from types import SimpleNamespace

    return SimpleNamespace(data_pixels=data_pixels, marked_near=marked_near)
