"""The live loop on a real window (Xvfb) against the reference renderer.

The session runs in a child process (``live_child.py``) with the simulated
twins on their real transports; it captures the back buffer of chosen frames
just before their swap. Here each captured frame is compared with the frame
the float64 reference renderer and the numpy final pass give for the sensor
state that frame logged (:func:`surfacedisplay.app.reference_frame.reference_codes`,
spread over the window as the renderer spreads texels, for the magnified
gloss sample).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import ndimage
from tolerances import CODE_TOLERANCE

from surfacedisplay.app.reference_frame import reference_codes
from surfacedisplay.display.calibration_io import read_calibration
from surfacedisplay.geometry import DisplayPose
from surfacedisplay.render.scene import Scene

pytestmark = pytest.mark.windowed

DATA = Path(__file__).parent / "data"
#: Dither is an 8x8 Bayer pattern: compare 8x8 block means of the codes.
BLOCK = 8


def run(live_child, xvfb, mode, scene_file, size, calibration_file, tmp_path):
    display = xvfb(*size)
    proc = live_child(display, [mode, str(scene_file), str(calibration_file), str(tmp_path)], timeout_s=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads((tmp_path / "result.json").read_text())
    codes = np.load(tmp_path / "frames.npz")["codes"]
    assert result["size"] == list(size)
    assert len(result["records"]) == codes.shape[0]
    return result, codes


def frame_scene(base: Scene, record: dict, source: str) -> Scene:
    """The base scene at the eye and pose a frame logged, under ``source``."""
    logged = record["scene"]
    pose = DisplayPose(base.pose.pivot_world_m, base.pose.screen_offset_m, logged["pitch_rad"], logged["roll_rad"])
    return base.with_(observer_m=np.asarray(logged["observer_m"]), pose=pose, source_name=source)


def block_means(codes: np.ndarray) -> np.ndarray:
    h, w, _ = codes.shape
    blocks = codes[: h - h % BLOCK, : w - w % BLOCK].astype(float).reshape(h // BLOCK, BLOCK, w // BLOCK, BLOCK, 3)
    return blocks.mean(axis=(1, 3))


def test_booth_switch_reaches_the_reference_a_image_within_half_a_second(live_child, xvfb, calibration_file, tmp_path):
    scene_file = DATA / "live_colorchecker.yaml"
    result, codes = run(live_child, xvfb, "booth", scene_file, (120, 80), calibration_file, tmp_path)
    records = result["records"]
    switch_ns = result["events"]["switch_ns"]
    model = read_calibration(calibration_file).model
    base = Scene.from_yaml(scene_file)
    # the display is still (twin noise off): every captured frame has the same eye and pose
    for record in records:
        assert record["scene"]["observer_m"] == records[0]["scene"]["observer_m"]
        assert abs(record["scene"]["pitch_rad"] - records[0]["scene"]["pitch_rad"]) < 1e-4
    expected = {
        source: block_means(
            reference_codes(frame_scene(base, records[0], source), model, output_bits=result["bits"]).codes
        )
        for source in ("D65", "A")
    }
    # the test can tell the two apart: the chart's codes differ by far more than the tolerance
    assert np.abs(expected["A"] - expected["D65"]).max() > 20.0

    def matches(frame_codes, source):
        return float(np.abs(block_means(frame_codes) - expected[source]).max()) <= 1.0

    assert matches(codes[0], "D65"), "the frame before the switch is not the reference D65 image"
    after = [(record, frame) for record, frame in zip(records[1:], codes[1:])]
    first_a = next((k for k, (_, frame) in enumerate(after) if matches(frame, "A")), None)
    assert first_a is not None, "no frame after the switch shows the reference A image"
    delay_s = (after[first_a][0]["swap_end_ns"] - switch_ns) * 1e-9
    assert 0.0 < delay_s <= 0.5
    # before it, the D65 image; from it on, the A image in every frame (no flicker back)
    for record, frame in after[:first_a]:
        assert matches(frame, "D65") and record["scene"]["map_source"] == "D65"
    for record, frame in after[first_a:]:
        assert matches(frame, "A"), f"frame {record['frame']} fell back from A"
        assert record["scene"]["booth_source"] == "A" and record["scene"]["map_source"] == "A"
    # and the frames kept coming while the booth switched
    assert (records[-1]["swap_end_ns"] - switch_ns) * 1e-9 >= 1.0


def highlight_centroids(codes: np.ndarray, min_pixels: int = 50) -> np.ndarray:
    """(K, 2) row/column centroids of the specular highlights of a frame (green codes), largest first.

    A highlight is a connected region brighter than half-way between the
    frame's median and its peak; its centroid is weighted by the excess.
    """
    green = codes[..., 1].astype(float)
    median, peak = float(np.median(green)), float(green.max())
    threshold = median + 0.5 * (peak - median)
    excess = np.clip(green - threshold, 0.0, None)
    labels, count = ndimage.label(excess > 0)
    found = []
    for label in range(1, count + 1):
        mask = labels == label
        if mask.sum() < min_pixels:
            continue
        weights = excess * mask
        rows, cols = np.indices(green.shape)
        total = weights.sum()
        found.append((mask.sum(), (rows * weights).sum() / total, (cols * weights).sum() / total))
    found.sort(reverse=True)
    return np.array([[r, c] for _, r, c in found])


def test_head_and_tilt_move_the_highlight_where_the_reference_puts_it(live_child, xvfb, calibration_file, tmp_path):
    scene_file = DATA / "live_gloss.yaml"
    result, codes = run(live_child, xvfb, "highlight", scene_file, (400, 300), calibration_file, tmp_path)
    records = result["records"]
    assert len(records) == 3  # start, head moved 4 cm, display tilted to 48 degrees
    start, moved, tilted = (record["scene"] for record in records)
    assert np.allclose(moved["observer_m"], np.add(start["observer_m"], [0.04, 0.0, 0.0]))
    assert abs(np.degrees(tilted["pitch_rad"]) - 48.0) < 0.05 and abs(np.degrees(start["pitch_rad"]) - 45.0) < 0.05
    model = read_calibration(calibration_file).model
    base = Scene.from_yaml(scene_file)
    live_centroids, reference_centroids = [], []
    for record, frame in zip(records, codes):
        assert record["scene"]["map_source"] == "A"
        scene = frame_scene(base, record, "A")
        expected = reference_codes(scene, model, output_bits=result["bits"], window_size=(400, 300)).codes
        assert record["present"] == "grid" and scene.shape == (150, 200)  # 200x150 texels magnified on 400x300
        # the live frame is the reference's, code for code up to one count of GPU rounding
        assert np.abs(frame.astype(int) - expected.astype(int)).max() <= CODE_TOLERANCE
        got, want = highlight_centroids(frame), highlight_centroids(expected)
        assert len(want) >= 1 and len(got) == len(want), (got, want)
        distance = np.linalg.norm(got[:, None, :] - want[None, :, :], axis=-1)
        # every reference highlight has a live one within 2 px (and the other way round)
        assert distance.min(axis=0).max() <= 2.0, distance
        assert distance.min(axis=1).max() <= 2.0, distance
        live_centroids.append(got)
        reference_centroids.append(want)
    # the highlights did move: by many pixels, across for the head, down the screen for the tilt
    for later in (1, 2):
        shift = reference_centroids[later][:, None, :] - reference_centroids[0][None, :, :]
        nearest = shift[np.arange(len(shift)), np.argmin(np.linalg.norm(shift, axis=-1), axis=1)]
        assert np.all(np.linalg.norm(nearest, axis=-1) >= 10.0), nearest


def test_texel_grid_presenter_gives_the_direct_draws_codes(live_child, xvfb, calibration_file, tmp_path):
    """Magnifying the texel-grid frame gives exactly the codes of drawing at the window's size (dither included).

    The impasto (64x48 texels: relief, shadows, gloss) on a 250x190 window: a non-integer magnification.
    """
    scene, size = "impasto", (250, 190)
    result, codes = run(live_child, xvfb, "present", scene, size, calibration_file, tmp_path)
    assert result["modes"] == ["grid", "direct"] and result["bits"] == 8
    grid, direct = codes
    assert grid.shape == (size[1], size[0], 3)
    np.testing.assert_array_equal(grid, direct)
    assert len(np.unique(grid.reshape(-1, 3), axis=0)) > 100  # a real picture, not a cleared screen
