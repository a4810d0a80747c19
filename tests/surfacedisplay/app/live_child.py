"""Child process of the windowed live-loop tests (run under Xvfb; no EGL context in the same process).

    python live_child.py booth SCENE CAL OUT_DIR
    python live_child.py highlight SCENE CAL OUT_DIR
    python live_child.py present SCENE CAL OUT_DIR

Runs a simulated live session on the real window, drives the twins, and
captures the back buffer of chosen frames (``window.read_back()`` in the
loop's ``on_frame`` hook, i.e. exactly what is swapped). Writes
``OUT_DIR/frames.npz`` (``codes``: (N, H, W, 3) uint16) and
``OUT_DIR/result.json`` (each captured frame's log record and what was done
when). The checks against the reference renderer are made by the test.
``present`` draws one frame of the scene both ways — at the texel grid,
magnified (the presenter), and directly at the window's size — and saves the
two back buffers.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from surfacedisplay.app.session import LiveConfig, LiveSession

#: How long the booth run keeps capturing after the switch.
AFTER_SWITCH_S = 1.2
#: Head move and tilt of the highlight run.
HEAD_STEP_CM = (4.0, 0.0, 0.0)
TILT_TO_RAD = math.radians(48.0)
#: The accelerometer averages 0.1 s of readings: noise-free once this long after the noise is off.
STILL_AFTER_NS = 300_000_000
#: Longest a phase may take before the child gives up.
PHASE_TIMEOUT_S = 20.0


class Script:
    """A small state machine run from the loop's on_frame hook."""

    def __init__(self, session: LiveSession) -> None:
        self.session = session
        self.captures: list[np.ndarray] = []
        self.records: list[dict] = []
        self.events: dict[str, int] = {}
        self.phase_started = time.monotonic()
        self.frames_in_phase = 0
        self.noise_off_ns = time.perf_counter_ns()

    def still(self, context) -> bool:
        """Whether the accelerometer's average holds only noise-free readings (the twin's noise is off)."""
        reading = context.snapshot.get("accelerometer")
        if reading is None or reading.arrival_ns is None:
            return False
        return reading.arrival_ns > self.noise_off_ns + STILL_AFTER_NS

    def capture(self, context) -> None:
        self.captures.append(context.window.read_back())
        self.records.append(context.record)  # completed by the loop after the swap

    def next_phase(self) -> None:
        self.phase_started = time.monotonic()
        self.frames_in_phase = 0

    def check_timeout(self, phase: str) -> None:
        if time.monotonic() - self.phase_started > PHASE_TIMEOUT_S:
            raise RuntimeError(f"live child: phase {phase!r} did not finish within {PHASE_TIMEOUT_S} s")


class BoothScript(Script):
    """Settle under D65, capture; switch the booth to A; capture every frame for AFTER_SWITCH_S."""

    def __init__(self, session: LiveSession) -> None:
        super().__init__(session)
        self.phase = "settle"

    def __call__(self, context) -> None:
        self.frames_in_phase += 1
        light = self.session.devices.booth_light
        if self.phase == "settle":
            self.check_timeout("settle")
            if context.inputs.booth_source == "D65" and self.still(context) and self.frames_in_phase >= 3:
                self.capture(context)
                light.switch("A")
                self.events["switch_ns"] = light.switched_at_ns
                self.phase = "after"
                self.next_phase()
        elif self.phase == "after":
            self.capture(context)
            if context.snapshot.taken_ns - self.events["switch_ns"] > AFTER_SWITCH_S * 1e9:
                self.session.loop.request_stop()


class HighlightScript(Script):
    """Capture at the start; move the head, capture; tilt the display, capture."""

    def __init__(self, session: LiveSession) -> None:
        super().__init__(session)
        self.phase = "settle"
        from surfacedisplay.lab.simulation import tracker_values_for

        base = session.scene
        self.eye_moved = np.asarray(base.observer_m) + np.asarray(HEAD_STEP_CM) / 100.0
        self.head_values = tracker_values_for(self.eye_moved, session.devices.head_tracker.transform)

    def __call__(self, context) -> None:
        self.frames_in_phase += 1
        twins = self.session.devices.twins
        inputs = context.inputs
        base = self.session.scene
        if self.phase == "settle":
            self.check_timeout("settle")
            steady = self.still(context) and inputs.map_source == "A"
            if steady and np.allclose(inputs.observer_m, base.observer_m) and self.frames_in_phase >= 3:
                self.capture(context)
                twins["head_tracker"].move_to(self.head_values)
                self.events["head_moved_ns"] = time.perf_counter_ns()
                self.phase = "head"
                self.next_phase()
        elif self.phase == "head":
            self.check_timeout("head")
            if np.allclose(inputs.observer_m, self.eye_moved, atol=1e-9):
                self.capture(context)
                twins["accelerometer"].set_tilt(TILT_TO_RAD, 0.0)
                self.events["tilted_ns"] = time.perf_counter_ns()
                self.phase = "tilt"
                self.next_phase()
        elif self.phase == "tilt":
            self.check_timeout("tilt")
            if abs(inputs.pitch_rad - TILT_TO_RAD) < 2e-4:
                self.capture(context)
                self.session.loop.request_stop()


def present_both_ways(scene: str, calibration: str, out: Path) -> int:
    """Draw the scene's first live frame with the presenter and directly; save both read-backs."""
    from surfacedisplay.app.scene_state import LiveSceneBuilder

    config = LiveConfig(scene=scene, simulate=True, calibration=calibration, frames=1, warmup_s=10.0)
    with LiveSession(config) as session:
        frame, _ = LiveSceneBuilder(session.scene).build(session.loop.sensors.snapshot())
        window, presenter = session.window, session.presenter
        captures, modes = [], []
        for enabled in (True, False):
            presenter.enabled = enabled
            modes.append(presenter.draw(frame, window.framebuffer, session.display_model, window.bits))
            captures.append(window.read_back())
            window.swap()
        size, bits = list(window.size), window.bits
    np.savez_compressed(out / "frames.npz", codes=np.stack(captures))
    (out / "result.json").write_text(json.dumps({"modes": modes, "size": size, "bits": bits, "records": [{}, {}]}))
    return 0


def main(mode: str, scene: str, calibration: str, out_dir: str) -> int:
    out = Path(out_dir)
    if mode == "present":
        return present_both_ways(scene, calibration, out)
    config = LiveConfig(scene=scene, simulate=True, calibration=calibration, seconds=120.0, warmup_s=10.0)
    with LiveSession(config) as session:
        # A still display: the twin's accelerometer noise off, so every frame has the same pose.
        session.devices.twins["accelerometer"].noise_g = 0.0
        script = BoothScript(session) if mode == "booth" else HighlightScript(session)  # notes when the noise went off
        result = session.run(on_frame=script)
        size = list(session.window.size)
        bits = session.window.bits
        renderer = session.renderer.gl_renderer
    np.savez_compressed(out / "frames.npz", codes=np.stack(script.captures))
    (out / "result.json").write_text(
        json.dumps(
            {
                "records": script.records,
                "events": script.events,
                "size": size,
                "bits": bits,
                "gl_renderer": renderer,
                "stop": result.stop,
                "frames": result.frames,
            },
            default=lambda value: value.tolist() if isinstance(value, np.ndarray) else str(value),
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
