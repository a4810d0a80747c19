"""The display: Eq. 1 forward and inverse, fall-off, screen flare, characterization.

Public API
----------
``DisplayModel``, ``InverseResult``
    Eq. 1 of ImpastoR with 2048-entry LUTs, headroom and a gamut policy
    (:mod:`surfacedisplay.display.model`).
``GamutPolicy``
    ``clip`` or ``scale`` (:mod:`surfacedisplay.display.gamut`).
``AngularQuadric``, ``FalloffModel``
    Black and fall-off as functions of the view angles (:mod:`surfacedisplay.display.angular`).
``ScreenReflectance``, ``FlareLights``, ``screen_flare``
    Front-surface reflection (:mod:`surfacedisplay.display.flare`).
``characterize``
    The fit from measurements (:mod:`surfacedisplay.display.characterize`).
``final_pass``
    Target XYZ image to digital counts (:mod:`surfacedisplay.display.final_pass`).

The simulated LCD, the instruments in front of it and the measurement
procedures live in :mod:`surfacedisplay.lab`: the model knows no driver.
"""

from surfacedisplay.display.angular import AngularQuadric, FalloffModel
from surfacedisplay.display.characterize import CharacterizationReport, characterize
from surfacedisplay.display.final_pass import FinalPassResult, final_pass
from surfacedisplay.display.flare import FlareLights, ScreenReflectance, screen_flare
from surfacedisplay.display.gamut import GamutPolicy
from surfacedisplay.display.lut import COUNT_MAX, LUT_SIZE
from surfacedisplay.display.model import DisplayModel, InverseResult

__all__ = [
    "AngularQuadric",
    "FalloffModel",
    "CharacterizationReport",
    "characterize",
    "FinalPassResult",
    "final_pass",
    "FlareLights",
    "ScreenReflectance",
    "screen_flare",
    "GamutPolicy",
    "COUNT_MAX",
    "LUT_SIZE",
    "DisplayModel",
    "InverseResult",
]
