"""Small scenes for the hard cases (fixtures only; no tests here).

The builders are tests/support/hard_case_scenes.py.
"""

from __future__ import annotations

import functools

import pytest
from hard_case_scenes import hard_case_basis, hard_case_booth, small_scene


@pytest.fixture(scope="session")
def basis():
    return hard_case_basis()


@pytest.fixture(scope="session")
def booth():
    return hard_case_booth()


@pytest.fixture
def make_scene(basis, booth):
    """Build a small scene: make_scene(maps=None, pitch_deg=45, observer=None, ...).

    See hard_case_scenes.small_scene.
    """
    return functools.partial(small_scene, basis, booth)
