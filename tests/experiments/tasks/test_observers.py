"""The simulated observers: adapted white, CAM16-UCS choice, key-by-key navigation, gloss function."""

from __future__ import annotations

import numpy as np
import pytest

from experiments.observers.gloss import GlossObserver
from experiments.observers.neutral_point import (
    NeutralPointObserver,
    adapted_white_uv,
    next_action,
)
from stimuli.patch_array import lattice_uv, layout_positions, move_cursor
from surfacedisplay.errors import InputError
from surfacedisplay.spectral.chromaticity import degree_of_adaptation, illuminant_uv


def test_d_places_the_white_between_the_reference_and_the_rendered_white():
    reference, rendered = illuminant_uv("D65"), illuminant_uv("A")
    assert np.allclose(adapted_white_uv(0.0, reference, rendered), reference)
    assert np.allclose(adapted_white_uv(1.0, reference, rendered), rendered)
    for degree in (0.1, 0.5, 0.9):
        assert degree_of_adaptation(adapted_white_uv(degree, reference, rendered), reference, rendered)[0] == \
            pytest.approx(degree)


def test_a_noiseless_observer_picks_the_lattice_point_at_its_white():
    observer = NeutralPointObserver.from_parameters({"degree_of_adaptation": [
        {"surround": "daylight", "D": 0.3}, {"surround": "tungsten", "D": 0.9}]})
    for surround in ("daylight", "tungsten"):
        white = observer.adapted_white({"surround": surround})
        uv = lattice_uv(white + np.array([0.004, -0.002]), 0.002)  # white at offset (-2, 1)
        choice = observer.choose(uv, 0.25, {"surround": surround}, np.random.default_rng(0))
        assert np.linalg.norm(uv[choice] - white) < 1e-9
    chroma = observer.ucs_chroma(uv, 0.25, observer.adapted_white({"surround": "tungsten"}))
    assert chroma.min() < 1e-6 and np.all(chroma >= 0)


def test_observer_parameters_are_checked():
    with pytest.raises(InputError, match="unknown key 'D'"):
        NeutralPointObserver.from_parameters({"D": 0.3})
    with pytest.raises(InputError, match="degree_of_adaptation is required"):
        NeutralPointObserver.from_parameters({})
    observer = NeutralPointObserver.from_parameters({"degree_of_adaptation": [{"surround": "off", "D": 0.5}]})
    with pytest.raises(InputError, match="no entry for the condition surround=daylight"):
        observer.degree({"surround": "daylight"})
    with pytest.raises(InputError, match=r"\[0\]"):
        NeutralPointObserver.from_parameters({"degree_of_adaptation": [{"surround": "off"}]})


def test_navigation_takes_a_shortest_path_and_avoids_the_missing_corners():
    cells = layout_positions()
    for start in range(len(cells)):
        for target in range(len(cells)):
            cursor, presses = start, 0
            while (action := next_action(cursor, target, cells)) != "select":
                cursor = move_cursor(cursor, action, cells)
                presses += 1
                assert presses <= 8
            (r0, c0), (r1, c1) = cells[start], cells[target]
            # the missing corners never lengthen a path: the inner neighbour is always there
            assert presses == abs(r0 - r1) + abs(c0 - c1)
            assert cursor == target


def test_gloss_observer_is_monotone_and_noise_makes_close_calls_uncertain():
    observer = GlossObserver()
    values = observer.perceived(np.array([1.0, 5.0, 20.0, 80.0]))
    assert np.all(np.diff(values) > 0)
    log = GlossObserver(function="log", knee=10.0)
    assert np.all(np.diff(log.perceived(np.array([1.0, 5.0, 20.0, 80.0]))) > 0)
    rng = np.random.default_rng(0)
    far = np.mean([observer.first_is_glossier(80.0, 5.0, rng) for _ in range(200)])
    close = np.mean([observer.first_is_glossier(21.0, 20.0, rng) for _ in range(400)])
    assert far == 1.0 and 0.3 < close < 0.8
    with pytest.raises(InputError, match="function"):
        GlossObserver(function="linear")
    with pytest.raises(InputError, match="unknown key"):
        GlossObserver.from_parameters({"gain": 2})
