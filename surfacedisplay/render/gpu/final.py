"""Inputs of the display's final pass for a scene (the GPU side of ``display.final_pass``).

The final pass (``display_inverse.glsl``, numpy twin
:func:`surfacedisplay.display.final_pass.final_pass`) needs the display
model's uniforms and LUT, and the booth's light points for the screen
flare. The flare lights are the scene's median-cut lights, with the
source's colour as XYZ / Y; the shader holds at most
:data:`~surfacedisplay.display.final_pass.MAX_FLARE_LIGHTS`, so a scene
with more median-cut lights gets a separate cut of that many for the flare.
With the booth off (or ``flare=False``) the light count is 0 and the flare
loop does not run.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from surfacedisplay.display.final_pass import MAX_FLARE_LIGHTS, ShaderInputs, shader_inputs
from surfacedisplay.display.flare import FlareLights
from surfacedisplay.lighting import median_cut
from surfacedisplay.spectral import illuminant_xyz

if TYPE_CHECKING:  # pragma: no cover
    from surfacedisplay.display.model import DisplayModel
    from surfacedisplay.render.scene import Scene


def flare_lights(scene: Scene) -> FlareLights | None:
    """The booth's light points for the screen flare, in XYZ; None with the source off.

    Parameters
    ----------
    scene
        Whose source's median-cut lights (or a cut of at most
        :data:`~surfacedisplay.display.final_pass.MAX_FLARE_LIGHTS`) and
        spectrum give the points and their colour.

    Returns
    -------
    FlareLights or None
    """
    source = scene.source
    if source.is_off:
        return None
    lights = scene.lights
    if lights.count > MAX_FLARE_LIGHTS:
        lights = median_cut(source.luminance_cd_m2, MAX_FLARE_LIGHTS, source.plane)
    xyz = np.asarray(illuminant_xyz(source.spectrum), dtype=float)
    return FlareLights.from_median_cut(lights, source.plane.normal, colour=xyz / xyz[1])


def final_pass_inputs(
    scene: Scene,
    display: DisplayModel,
    *,
    output_bits: int = 10,
    dither: bool | None = None,
    viewport_height: int = 1,
    flare: bool = True,
) -> ShaderInputs:
    """Uniforms and LUT of ``display_inverse.glsl`` for a scene.

    Parameters
    ----------
    scene
        The scene (its source gives the flare lights).
    display
        Calibrated display model.
    output_bits, dither
        Framebuffer depth and ordered dithering (default on below 10 bits).
    viewport_height
        Rows of the target.
    flare
        Subtract the predicted screen flare.

    Returns
    -------
    surfacedisplay.display.final_pass.ShaderInputs
    """
    lights = flare_lights(scene) if flare else None
    return shader_inputs(display, output_bits=output_bits, dither=dither, viewport_height=viewport_height,
                         lights=lights)
