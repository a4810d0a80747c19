"""patch_array: layout, lattice, shuffling, cursor frame, texture, and the colours it renders."""

from __future__ import annotations

import numpy as np
import pytest

from stimuli.colorimetry import channel_xyz, reflectance_xyz
from stimuli.maps import StimulusMaps
from stimuli.patch_array import lattice_offsets, lattice_uv, layout_positions, move_cursor
from stimuli.registry import GENERATORS
from surfacedisplay.errors import InputError
from surfacedisplay.spectral.chromaticity import illuminant_uv, xyz_to_uv

CENTRE = [0.24, 0.51]


def build(**params):
    base = {"center_uv": CENTRE, "spacing_uv": 0.008, "texel_mm": 2.0}
    return GENERATORS.get("patch_array")({**base, **params})


def test_default_layout_is_a_5x5_grid_without_corners():
    cells = layout_positions()
    assert len(cells) == 21
    assert not {(0, 0), (0, 4), (4, 0), (4, 4)} & set(cells)
    offsets = lattice_offsets()
    assert offsets.shape == (21, 2)
    assert np.allclose(offsets.mean(axis=0), 0.0)
    assert np.abs(offsets).max() == 2
    # the centre cell holds the zero offset; up is +v', right is +u'
    assert np.allclose(offsets[cells.index((2, 2))], [0, 0])
    assert np.allclose(offsets[cells.index((1, 2))], [0, 1])
    assert np.allclose(offsets[cells.index((2, 3))], [1, 0])


def test_cursor_moves_one_cell_and_is_blocked_by_missing_corners_and_edges():
    cells = layout_positions()
    start = cells.index((0, 1))
    assert move_cursor(start, "left", cells) == start
    assert move_cursor(start, "up", cells) == start
    assert cells[move_cursor(start, "right", cells)] == (0, 2)
    assert cells[move_cursor(start, "down", cells)] == (1, 1)


def test_rendered_chromaticities_are_the_requested_ones_under_the_illuminant():
    maps = build(shuffle_seed=4)
    assert isinstance(maps, StimulusMaps)
    assert maps.render_source == "A"
    requested = np.array([p["uv"] for p in maps.description["patches"]])
    rendered = np.array([p["rendered_uv"] for p in maps.description["patches"]])
    # channel pipeline under A against the request: the 6-channel basis error only
    assert np.abs(rendered - requested).max() < 0.002
    # the lattice: centre + spacing * offsets, shuffled over the positions
    assert sorted(map(tuple, np.round(requested, 9))) == sorted(map(tuple, np.round(lattice_uv(CENTRE, 0.008), 9)))
    spectra = maps.rho_d_spectral.spectra[2:]
    assert np.abs(xyz_to_uv(reflectance_xyz(spectra, "A")) - requested).max() < 2e-4
    assert np.allclose(reflectance_xyz(spectra, "A")[:, 1], 0.25, rtol=2e-3)
    assert np.allclose(maps.description["background_uv"], illuminant_uv("A"))


def test_order_and_shuffle_decide_which_colour_sits_where():
    order = list(range(21))[::-1]
    maps = build(order=order)
    first = maps.description["patches"][0]
    assert first["lattice"] == 20
    assert np.allclose(first["uv"], np.asarray(CENTRE) + 0.008 * lattice_offsets()[20])
    a = [p["lattice"] for p in build(shuffle_seed=1).description["patches"]]
    b = [p["lattice"] for p in build(shuffle_seed=2).description["patches"]]
    assert sorted(a) == sorted(b) == list(range(21)) and a != b
    with pytest.raises(InputError, match="order"):
        build(order=[0] * 21)


def test_cursor_frame_surrounds_only_the_cursor_patch_and_keeps_its_colour():
    plain = build(shuffle_seed=3)
    marked = build(shuffle_seed=3, cursor=7)
    assert np.array_equal(plain.rho_d_spectral.spectra, marked.rho_d_spectral.spectra)
    index_plain = plain.rho_d_spectral.weights.argmax(axis=-1)
    index_marked = marked.rho_d_spectral.weights.argmax(axis=-1)
    assert not np.any(index_plain == 1)
    frame = np.argwhere(index_marked == 1)
    patch = np.argwhere(index_marked == 2 + 7)
    assert frame.size and patch.size
    assert np.array_equal(index_marked == 2 + 7, index_plain == 2 + 7)
    # the frame hugs the patch: within one texel of its bounding box
    low, high = patch.min(axis=0), patch.max(axis=0)
    assert np.all(frame >= low - 1) and np.all(frame <= high + 1)
    assert marked.description["cursor"] == 7


def test_textured_boards_have_relief_and_flat_ones_none():
    flat = build(texture="flat")
    canvas = build(texture="textured", relief="canvas", canvas_pitch_mm=4.0, relief_mm=0.4)
    brush = build(texture="textured", relief="brush", relief_mm=0.4)
    assert not flat.has_relief
    assert canvas.has_relief and brush.has_relief
    assert canvas.height_m.max() == pytest.approx(0.4e-3)
    assert not np.array_equal(canvas.height_m, brush.height_m)
    # texture changes the relief, not the colours
    assert np.allclose(flat.rho_d, canvas.rho_d)


def test_explicit_patch_uv_and_bad_input():
    white = illuminant_uv("A")
    uv = np.tile(white, (21, 1)) + np.linspace(-0.01, 0.01, 21)[:, None]
    maps = build(patch_uv=uv.tolist())
    assert np.allclose([p["uv"] for p in maps.description["patches"]], uv)
    with pytest.raises(InputError, match="patch_uv"):
        build(patch_uv=uv[:5].tolist())
    beyond_locus = uv.copy()
    beyond_locus[0] = [0.30, 0.58]  # no reflectance in [0, 1] is this yellow under A
    with pytest.raises(InputError, match=r"u'v' = \(0\.3000, 0\.5800\).*outside the gamut"):
        build(patch_uv=beyond_locus.tolist())
    with pytest.raises(InputError, match="spacing_uv"):
        build(spacing_uv=-0.01)


def test_channel_pipeline_helper_matches_the_description():
    maps = build(shuffle_seed=9)
    from surfacedisplay.spectral import DEFAULT_CHANNELS, ChannelBasis

    basis = ChannelBasis.default(DEFAULT_CHANNELS)
    channels = basis.reflectance_to_channels(maps.rho_d_spectral.spectra[2:])
    rendered = xyz_to_uv(channel_xyz(channels, "A", basis))
    assert np.allclose(rendered, [p["rendered_uv"] for p in maps.description["patches"]])
