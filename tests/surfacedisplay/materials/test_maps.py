"""MaterialMaps, SpectralMap, normals from height."""

from __future__ import annotations

import numpy as np
import pytest

from surfacedisplay.errors import InputError
from surfacedisplay.materials import MaterialMaps, SpectralMap, normal_map_from_height


def test_normals_of_a_tilted_plane():
    rows, cols = np.mgrid[0:6, 0:8]
    dx, dy = 1e-4, 2e-4
    x = cols * dx
    y = -rows * dy
    height = 0.3 * x + 0.1 * y
    n = normal_map_from_height(height, (dx, dy))
    expected = np.array([-0.3, -0.1, 1.0]) / np.linalg.norm([-0.3, -0.1, 1.0])
    np.testing.assert_allclose(n, np.broadcast_to(expected, n.shape), atol=1e-12)


def test_flat_normals_point_out():
    n = normal_map_from_height(np.zeros((3, 1)), (1e-3, 1e-3))
    np.testing.assert_allclose(n, np.broadcast_to([0.0, 0.0, 1.0], (3, 1, 3)))


def test_validation_errors_name_the_field():
    good = dict(size_m=(0.1, 0.05), rho_d=np.full((2, 3, 6), 0.5), rho_s=np.zeros((2, 3, 1)),
                alpha=np.full((2, 3), 0.1))
    MaterialMaps(**good)
    with pytest.raises(InputError, match="alpha"):
        MaterialMaps(**{**good, "alpha": np.zeros((2, 3))})
    with pytest.raises(InputError, match="rho_s"):
        MaterialMaps(**{**good, "rho_s": np.zeros((2, 3, 4))})
    with pytest.raises(InputError, match="size_m"):
        MaterialMaps(**{**good, "size_m": (0.1, -1.0)})
    with pytest.raises(InputError, match="height_m"):
        MaterialMaps(**{**good, "height_m": np.full((2, 3), np.nan)})


def test_texel_centres_and_size():
    maps = MaterialMaps((0.2, 0.1), np.zeros((2, 4, 3)), np.zeros((2, 4)), np.full((2, 4), 0.1))
    assert maps.texel_size_m == (0.05, 0.05)
    s, t = maps.texel_centres_m()
    np.testing.assert_allclose(s[0], [-0.075, -0.025, 0.025, 0.075])
    np.testing.assert_allclose(t[:, 0], [0.025, -0.025])
    assert not maps.has_relief


def test_spectral_map_projects_linearly():
    from surfacedisplay.spectral import ChannelBasis

    basis = ChannelBasis.default(6)
    spectra = np.stack([np.linspace(0.1, 0.9, 81), np.full(81, 0.3)])
    index = np.array([[0, 1], [1, 0]])
    spectral = SpectralMap.from_index(spectra, index)
    maps = MaterialMaps.from_spectra((0.01, 0.01), spectral, basis, rho_s=0.04, alpha=0.1)
    np.testing.assert_allclose(maps.rho_d[0, 0], basis.reflectance_to_channels(spectra[0]))
    np.testing.assert_allclose(spectral.values()[0, 1], spectra[1])
    assert maps.rho_s.shape == (2, 2, 1)
    np.testing.assert_allclose(maps.spectral_rho_s().values(), 0.04)
    with pytest.raises(InputError):
        SpectralMap.from_index(spectra, np.array([[0, 2]]))
