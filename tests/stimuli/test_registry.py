"""The stimulus-generator registry and its two minimal generators."""

from __future__ import annotations

import numpy as np
import pytest

from stimuli.registry import GENERATORS
from surfacedisplay.errors import InputError


def test_builtin_generators_are_discovered():
    assert {"uniform_patch", "two_patches"} <= set(GENERATORS.names())
    assert GENERATORS.entry("uniform_patch").meta["schema"]["additionalProperties"] is False


def test_unknown_name_suggests_the_closest():
    with pytest.raises(InputError, match="unknown stimulus generator 'uniform_pach' "
                                         r"\(did you mean 'uniform_patch'\?\); known: .*two_patches"):
        GENERATORS.get("uniform_pach")


def test_a_second_generator_under_a_taken_name_is_refused():
    taken = r"'uniform_patch' is already registered \(stimuli.uniform_patch.uniform_patch\)"
    with pytest.raises(InputError, match=taken):
        GENERATORS.register("uniform_patch", lambda params: params)
    with pytest.raises(InputError):
        GENERATORS.register("bad name")


def test_uniform_patch_builds_material_maps():
    maps = GENERATORS.get("uniform_patch")({"size_mm": [20, 10], "texels": [4, 2], "rho_d": [0.1, 0.2, 0.3],
                                          "channels": 3, "rho_s": 0.04, "alpha": 0.2})
    assert maps.rho_d.shape == (2, 4, 3)
    np.testing.assert_allclose(maps.rho_d[1, 3], [0.1, 0.2, 0.3])
    assert maps.size_m == (0.02, 0.01)
    assert float(maps.alpha[0, 0]) == 0.2 and float(maps.rho_s[0, 0, 0]) == 0.04
    with pytest.raises(InputError):
        GENERATORS.get("uniform_patch")({"rho_d": [0.1, 0.2], "channels": 3})


def test_two_patches_raises_the_target():
    maps = GENERATORS.get("two_patches")({"texels": [2, 2], "rho_d": 0.3, "delta_rho_d": 0.1, "target": 1,
                                        "gap_texels": 1})
    assert maps.rho_d.shape[1] == 5
    np.testing.assert_allclose(maps.rho_d[:, :2], 0.3)
    np.testing.assert_allclose(maps.rho_d[:, 2], 0.0)
    np.testing.assert_allclose(maps.rho_d[:, 3:], 0.4)
    with pytest.raises(InputError):
        GENERATORS.get("two_patches")({"target": 2})
