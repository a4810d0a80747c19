"""The sensor hub on the real drivers and twins: latest good samples, ages, staleness, no waiting."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from surfacedisplay.app.sensors import SensorHub
from surfacedisplay.devices.head_tracker import TrackerTransform
from surfacedisplay.lab.hardware import open_devices
from surfacedisplay.lab.simulation import place_twins, tracker_values_for
from surfacedisplay.lighting.classify import BoothLightMonitor, SourceClassifier
from surfacedisplay.render.scene import Scene

TIMEOUT_S = 10.0


@pytest.fixture(scope="module")
def scene():
    return Scene.from_yaml("gloss_sweep")


@pytest.fixture
def devices(scene):
    devices = open_devices(None, simulate=True, basis=scene.basis)
    monitor = BoothLightMonitor(devices.spectrometer, SourceClassifier(devices.references))
    place_twins(devices, scene)
    devices.start()
    for driver in devices.drivers.values():
        driver.wait_for_sample(timeout_s=TIMEOUT_S)
    deadline = time.monotonic() + TIMEOUT_S
    while monitor.state() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    yield devices, monitor
    devices.close()


def test_snapshot_holds_the_scenes_state_from_the_twins(devices, scene):
    devices, monitor = devices
    hub = SensorHub(devices.drivers, monitor)
    snapshot = hub.snapshot()
    assert set(snapshot.readings) == {"spectrometer", "head_tracker", "accelerometer"}
    for reading in snapshot.readings.values():
        assert reading.present and not reading.stale and reading.connected
        assert 0.0 <= reading.age_s < 1.0 and reading.arrival_ns <= snapshot.taken_ns
    assert snapshot.get("spectrometer").value.source == scene.source_name
    assert snapshot.get("spectrometer").seq is not None and snapshot.get("accelerometer").seq is not None
    np.testing.assert_allclose(snapshot.get("head_tracker").value.eye_m, scene.observer_m, atol=1e-12)
    assert abs(snapshot.get("accelerometer").value.pitch_rad - scene.pose.pitch_rad) < math.radians(0.5)


def test_a_silent_device_goes_stale_and_keeps_its_last_sample(devices):
    devices, monitor = devices
    hub = SensorHub(devices.drivers, monitor)
    tracker = devices.head_tracker
    devices.twins["head_tracker"].drop_out(1.0)
    time.sleep(0.1)
    first = hub.snapshot().get("head_tracker")
    time.sleep(tracker.stale_limit_s + 0.05)
    started = time.perf_counter()
    later = hub.snapshot().get("head_tracker")
    assert time.perf_counter() - started < 0.01  # a snapshot never waits for the device
    assert later.present and later.stale and later.index == first.index
    assert later.age_s > tracker.stale_limit_s
    np.testing.assert_array_equal(later.value.eye_m, first.value.eye_m)


def test_hub_refuses_unknown_kinds_and_a_spectrometer_without_classifier(devices):
    devices, _ = devices
    with pytest.raises(ValueError, match="unknown device kind"):
        SensorHub({"keypad": object()})
    with pytest.raises(ValueError, match="booth monitor"):
        SensorHub(devices.drivers)


def test_tracker_values_invert_the_tracker_transform():
    transform = TrackerTransform.from_config(
        {"rotation_deg": [10, 170, -5], "translation_m": [0.05, 0.45, 0.9], "eye_offset_m": [0.0, -0.08, 0.02]}
    )
    eye = np.array([0.03, 0.31, 0.62])
    values = tracker_values_for(eye, transform)
    world, _ = transform.apply(values)
    np.testing.assert_allclose(world, eye, atol=1e-12)
