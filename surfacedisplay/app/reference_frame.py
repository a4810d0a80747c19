"""The frame the live loop should show, computed with the float64 reference.

:func:`reference_codes` renders a scene with
:func:`surfacedisplay.render.reference.render` and takes it through the numpy
final pass (:func:`surfacedisplay.display.final_pass.final_pass`) the way the
GPU's ``final_pass.frag.glsl`` does (:func:`frame_final_pass`, for any XYZ
frame of the scene): each pixel's screen point is its surface
texel's centre on the screen plane (relief not included: the LCD pixel is
there), its view angles and the predicted screen flare come from the eye and
the booth's median-cut lights (:func:`surfacedisplay.render.gpu.final.flare_lights`,
numpy only), and the counts are encoded for the framebuffer's depth with the
same ordered dither. It is the live frame's truth, at one pixel per texel or
spread over a larger window as the renderer spreads it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from surfacedisplay.display.final_pass import (
    FinalPassResult,
    encode_counts,
    final_pass,
    predicted_flare_xyz,
    view_angles,
)
from surfacedisplay.display.model import DisplayModel
from surfacedisplay.render import reference
from surfacedisplay.render.gpu.final import flare_lights
from surfacedisplay.render.gpu.texel_grid import texel_of_pixel
from surfacedisplay.render.scene import Scene


def screen_points_m(scene: Scene) -> np.ndarray:
    """(H, W, 3) world positions of the texel centres on the screen plane (no relief)."""
    s, t = scene.surface.texel_centres_m()
    return scene.pose.screen_points_world(s + scene.surface_offset_m[0], t + scene.surface_offset_m[1], 0.0)


def frame_final_pass(
    scene: Scene, xyz: np.ndarray, display_model: DisplayModel, *, output_bits: int = 10, flare: bool = True
) -> FinalPassResult:
    """The numpy final pass of an XYZ frame of a scene, one pixel per texel, as ``final_pass.frag.glsl`` takes it.

    Parameters
    ----------
    scene
        The scene (its observer, pose and source).
    xyz
        (H, W, 3) absolute XYZ of the scene's texels, row 0 at the top.
    display_model
        The calibrated display model.
    output_bits
        Framebuffer depth (dithered below 10).
    flare
        Subtract the predicted screen flare.

    Returns
    -------
    surfacedisplay.display.final_pass.FinalPassResult
    """
    points = screen_points_m(scene)
    normal = scene.pose.normal_world
    x_axis = scene.pose.rotation[:, 0]
    theta, phi = view_angles(points, normal, x_axis, scene.observer_m)
    lights = flare_lights(scene) if flare else None
    flare_xyz = None if lights is None else predicted_flare_xyz(points, normal, scene.observer_m, lights)
    xyz = np.asarray(xyz, dtype=float)
    return final_pass(xyz, theta, phi, display_model, flare_xyz=flare_xyz, output_bits=output_bits)


def reference_codes(
    scene: Scene,
    display_model: DisplayModel,
    *,
    output_bits: int = 10,
    flare: bool = True,
    window_size: tuple[int, int] | None = None,
) -> FinalPassResult:
    """Reference frame codes of a scene.

    Parameters
    ----------
    scene, display_model, output_bits, flare
        As for :func:`frame_final_pass`.
    window_size
        (W, H) of the window the frame fills; None for one pixel per texel.
        The texels' counts are spread over the window by the renderer's
        nearest-texel rule (:func:`surfacedisplay.render.gpu.texel_grid.texel_of_pixel`)
        and encoded per window pixel (the dither counted from the window's top row).

    Returns
    -------
    surfacedisplay.display.final_pass.FinalPassResult
        ``codes`` is (H, W, 3) uint16, row 0 at the top; with ``window_size``
        every field is per window pixel.
    """
    result = frame_final_pass(scene, reference.render(scene), display_model, output_bits=output_bits, flare=flare)
    if window_size is None or tuple(window_size) == (scene.shape[1], scene.shape[0]):
        return result
    rows, cols = texel_of_pixel(scene.shape, window_size)
    counts = result.counts[rows[:, None], cols[None, :]]
    return replace(
        result,
        codes=encode_counts(counts, output_bits, dither=result.dithered),
        counts=counts,
        out_of_gamut=result.out_of_gamut[rows[:, None], cols[None, :]],
        flare_deficit=result.flare_deficit[rows[:, None], cols[None, :]],
    )
