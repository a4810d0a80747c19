"""From sensor snapshots to frame scenes: which value each device gives, stale, absent, refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from surfacedisplay.app.scene_state import USED_LAST_GOOD, USED_SCENE, USED_SENSOR, LiveScene, LiveSceneBuilder
from surfacedisplay.app.sensors import DeviceReading, SensorSnapshot
from surfacedisplay.devices.accelerometer import Tilt, up_from_tilt
from surfacedisplay.devices.head_tracker import HeadPose
from surfacedisplay.errors import InputError
from surfacedisplay.lighting.classify import BoothLightState, booth_sensor_spectra
from surfacedisplay.render import reference
from surfacedisplay.render.scene import Scene


@pytest.fixture(scope="module")
def base():
    return Scene.from_yaml("gloss_sweep")


@pytest.fixture(scope="module")
def sensor_spectra():
    return booth_sensor_spectra()


def head(eye, *, stale=False, index=0):
    raw = tuple(np.asarray(eye) * 100) + (0.0, 0.0, 0.0)
    value = HeadPose(eye_m=np.asarray(eye, dtype=float), rotation=np.eye(3), raw=raw)
    return DeviceReading("head_tracker", value, index, 1000 + index, 0.2 if stale else 0.001, stale, True)


def tilt(pitch_rad, roll_rad=0.0, *, stale=False, index=0):
    value = Tilt(up_from_tilt(pitch_rad, roll_rad), pitch_rad, roll_rad, True, 1.0, 5, index, 0.02 * index)
    return DeviceReading("accelerometer", value, index, 2000 + index, 0.5 if stale else 0.002, stale, True, index)


def booth(source, spectrum, basis, *, stale=False, index=0):
    channels = None if spectrum is None else np.asarray(basis.illuminant_to_channels(spectrum))
    spectrum = np.zeros(81) if spectrum is None else spectrum
    value = BoothLightState(source, spectrum, channels, 3000 + index, 3000, index)
    return DeviceReading("spectrometer", value, index, 3000 + index, 1.0 if stale else 0.05, stale, True, index)


def absent(kind):
    return DeviceReading(kind, None, None, None, None, True, False)


def snap(*readings):
    return SensorSnapshot(taken_ns=10_000, readings={r.kind: r for r in readings})


def test_without_devices_the_scene_is_the_files(base):
    scene, inputs = LiveSceneBuilder(base).build(snap())
    assert isinstance(scene, LiveScene) and scene.source_name == base.source_name
    np.testing.assert_array_equal(scene.observer_m, base.observer_m)
    assert scene.pose.pitch_rad == base.pose.pitch_rad and inputs.used == {}
    np.testing.assert_allclose(scene.illuminant_channels, base.illuminant_channels)


def test_fresh_samples_set_source_channels_eye_and_pose(base, sensor_spectra):
    builder = LiveSceneBuilder(base)
    eye = [0.03, 0.25, 0.6]
    scene, inputs = builder.build(
        snap(booth("A", sensor_spectra["A"], base.basis), head(eye), tilt(math.radians(30.0), math.radians(2.0)))
    )
    assert scene.source_name == "A" and inputs.booth_source == "A" and inputs.map_source == "A"
    assert inputs.used == {"spectrometer": USED_SENSOR, "head_tracker": USED_SENSOR, "accelerometer": USED_SENSOR}
    np.testing.assert_array_equal(scene.observer_m, eye)
    assert scene.pose.pitch_rad == math.radians(30.0) and scene.pose.roll_rad == math.radians(2.0)
    np.testing.assert_array_equal(scene.pose.pivot_world_m, base.pose.pivot_world_m)
    # the measured spectrum's channels (white Y = 1), which for the booth's own A spectrum are the source's
    a_scene = base.with_(source_name="A")
    np.testing.assert_allclose(scene.illuminant_channels, a_scene.illuminant_channels, rtol=1e-9)
    assert float(scene.illuminant_channels @ base.basis.matrix[1]) == pytest.approx(1.0)


def test_measured_channels_are_what_is_rendered(base, sensor_spectra):
    """A warmer measured spectrum under the same map renders as a booth whose source has that spectrum."""
    from dataclasses import replace

    builder = LiveSceneBuilder(base)
    warm = sensor_spectra["D65"] * np.linspace(0.7, 1.3, 81)
    scene, inputs = builder.build(snap(booth("D65", warm, base.basis)))
    expected = base.basis.normalised_illuminant_channels(warm)
    np.testing.assert_allclose(scene.illuminant_channels, expected, rtol=1e-12)
    np.testing.assert_allclose(inputs.channels, expected, rtol=1e-12)
    warm_booth = base.booth.with_source(replace(base.booth.source("D65"), spectrum=warm))
    oracle = base.with_(booth=warm_booth)
    frame = reference.render(scene)
    np.testing.assert_allclose(frame, reference.render(oracle), rtol=1e-9, atol=1e-9)
    assert not np.allclose(frame, reference.render(base), rtol=1e-3)


def test_stale_devices_keep_their_last_good_value_and_say_so(base, sensor_spectra):
    builder = LiveSceneBuilder(base)
    scene, inputs = builder.build(
        snap(
            booth("D50", sensor_spectra["D50"], base.basis, stale=True),
            head([0.1, 0.2, 0.7], stale=True),
            tilt(0.5, stale=True),
        )
    )
    assert inputs.used == dict.fromkeys(("spectrometer", "head_tracker", "accelerometer"), USED_LAST_GOOD)
    assert scene.source_name == "D50"
    np.testing.assert_array_equal(scene.observer_m, [0.1, 0.2, 0.7])
    assert scene.pose.pitch_rad == 0.5


def test_absent_devices_leave_the_scenes_values(base):
    snapshot = snap(absent("spectrometer"), absent("head_tracker"), absent("accelerometer"))
    scene, inputs = LiveSceneBuilder(base).build(snapshot)
    assert inputs.used == {"spectrometer": USED_SCENE, "head_tracker": USED_SCENE, "accelerometer": USED_SCENE}
    assert scene.source_name == base.source_name and inputs.booth_source is None
    np.testing.assert_array_equal(scene.observer_m, base.observer_m)


def test_non_finite_values_are_refused(base):
    scene, inputs = LiveSceneBuilder(base).build(snap(head([math.nan, 0.2, 0.6]), tilt(math.nan)))
    assert set(inputs.rejected) == {"head_tracker", "accelerometer"}
    assert inputs.used == {"head_tracker": USED_SCENE, "accelerometer": USED_SCENE}
    np.testing.assert_array_equal(scene.observer_m, base.observer_m)
    assert scene.pose.pitch_rad == base.pose.pitch_rad


def test_off_unknown_and_back(base, sensor_spectra):
    builder = LiveSceneBuilder(base)
    scene, _ = builder.build(snap(booth("A", sensor_spectra["A"], base.basis, index=0)))
    assert scene.source_name == "A"
    # an unknown light keeps the last map, with the measured channels
    odd = 0.5 * sensor_spectra["A"] + 0.5 * sensor_spectra["D65"]
    scene, inputs = builder.build(snap(booth("unknown", odd, base.basis, index=1)))
    assert scene.source_name == "A" and inputs.booth_source == "unknown"
    np.testing.assert_allclose(scene.illuminant_channels, base.basis.normalised_illuminant_channels(odd), rtol=1e-12)
    # off: the dark booth, nothing lit
    scene, inputs = builder.build(snap(booth("off", None, base.basis, index=2)))
    assert scene.source_name == "off" and inputs.map_source == "off"
    assert not np.any(scene.illuminant_channels) and not np.any(reference.render(scene))
    # an unknown light after off: the scene's own map
    scene, _ = builder.build(snap(booth("unknown", odd, base.basis, index=3)))
    assert scene.source_name == base.source_name
    scene, _ = builder.build(snap(booth("D50", sensor_spectra["D50"], base.basis, index=4)))
    assert scene.source_name == "D50"


def test_frames_share_per_source_data(base, sensor_spectra):
    builder = LiveSceneBuilder(base)
    first, _ = builder.build(snap(booth("D65", sensor_spectra["D65"], base.basis), head([0.0, 0.2, 0.6])))
    second, _ = builder.build(snap(booth("D65", sensor_spectra["D65"], base.basis, index=1), head([0.05, 0.2, 0.6])))
    assert first is not second
    assert first.lights is second.lights and first.pyramid is second.pyramid
    np.testing.assert_array_equal(first.lights.position_m, base.lights.position_m)
    third, _ = builder.build(snap(booth("A", sensor_spectra["A"], base.basis, index=2)))
    assert third.lights is not first.lights and third.lights.count == base.with_(source_name="A").lights.count


def test_a_live_scene_renders_like_its_scene(base):
    """With the source's own channels, a live scene is the file's scene (reference renderer)."""
    live = LiveScene(
        booth=base.booth, source_name=base.source_name, pose=base.pose, observer_m=base.observer_m,
        surface=base.surface, basis=base.basis, settings=base.settings, surface_offset_m=base.surface_offset_m,
        measured_channels=base.illuminant_channels,
    )  # fmt: skip
    np.testing.assert_allclose(reference.render(live), reference.render(base), rtol=1e-12, atol=1e-12)


def test_live_scene_refuses_bad_channels(base):
    with pytest.raises(InputError, match="measured channels"):
        LiveScene(
            booth=base.booth, source_name="D65", pose=base.pose, observer_m=base.observer_m, surface=base.surface,
            basis=base.basis, measured_channels=np.full(base.basis.channels + 1, 0.1),
        )  # fmt: skip
