"""The PR-655 driver against its twin over a real pseudo-terminal."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from surfacedisplay.devices.pr655 import (
    PR655,
    IllegalCommandError,
    LightNotConstantError,
    PR655Error,
    WeakLightError,
    format_status,
    wavelengths_for,
)
from surfacedisplay.errors import DeviceError
from surfacedisplay.lab.pr655_twin import InstrumentNoise, PR655Twin
from surfacedisplay.lab.simulated_panel import SimulatedPanel


@pytest.fixture(scope="module")
def panel():
    return SimulatedPanel.default()


@pytest.fixture
def twin(panel):
    with PR655Twin(panel, time_scale=0.0, seed=1) as running:
        yield running


def _driver(path: str, **settings) -> PR655:
    defaults = dict(handshake_timeout_s=0.5, command_timeout_s=1.0, measurement_overhead_s=2.0)
    defaults.update(settings)
    return PR655(path, **defaults)


def _wait_for(predicate, timeout_s=2.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.01)
    return predicate()


def test_remote_mode_model_and_sampling(twin):
    with _driver(twin.path) as device:
        assert device.model == "PR-655"
        assert device.wavelengths_nm[0] == 380 and device.wavelengths_nm[-1] == 780
        assert np.allclose(np.diff(device.wavelengths_nm), 4.0)
    assert twin.commands[:2] == ["PHOTO", "D111"]
    assert _wait_for(lambda: twin.commands[-1] == "Q"), twin.commands


def test_pr670_samples_every_2nm(panel):
    with PR655Twin(panel, model="PR-670", time_scale=0.0) as twin670, _driver(twin670.path) as device:
        assert device.model == "PR-670"
        measurement = device.measure_spectrum()
        assert measurement.wavelengths_nm.size == 201
        assert np.array_equal(measurement.wavelengths_nm, wavelengths_for("PR-670"))


def test_spectrum_measures_the_panel(twin, panel):
    twin.show([1.0, 1.0, 1.0])
    with _driver(twin.path) as device:
        before = time.perf_counter_ns()
        measurement = device.measure_spectrum()
        after = time.perf_counter_ns()
    assert before <= measurement.t_ns <= after
    truth = panel.xyz([1.0, 1.0, 1.0])
    assert measurement.luminance_cd_m2 == pytest.approx(400.0, rel=0.02)
    assert np.allclose(measurement.xyz, truth, rtol=0.02)
    assert measurement.radiance.shape == (101,)
    assert 380 <= measurement.peak_nm <= 780


def test_tristimulus_agrees_with_spectrum(twin):
    twin.show([0.2, 0.7, 0.4])
    with _driver(twin.path) as device:
        xyz = device.measure_xyz().xyz
        spectral = device.measure_spectrum().xyz
    assert np.allclose(xyz, spectral, rtol=0.02)


def test_exposure_is_sent_and_scales_the_timeout(twin):
    with _driver(twin.path, measurement_overhead_s=1.0, adaptive_exposure_max_s=6.0) as device:
        assert device.measurement_timeout_s() == pytest.approx(13.0)
        device.set_exposure_ms(250)
        assert "SE250" in twin.commands
        assert device.measurement_timeout_s() == pytest.approx(1.5)
        with pytest.raises(DeviceError):
            device.set_exposure_ms(-3)
        with pytest.raises(IllegalCommandError):
            device.set_exposure_ms(99999)
        assert device.exposure_ms == 250


@pytest.mark.parametrize(
    ("code", "error_type"),
    [(-1, LightNotConstantError), (-8, WeakLightError), (-1000, IllegalCommandError), (-5, PR655Error)],
)
def test_status_codes_become_typed_errors(twin, code, error_type):
    with _driver(twin.path) as device:
        twin.inject_status(code)
        with pytest.raises(error_type) as caught:
            device.measure_spectrum()
        assert caught.value.code == code
        assert caught.value.command == "M5"
        assert str(code) in str(caught.value)
        # The instrument is usable afterwards.
        assert device.measure_spectrum().luminance_cd_m2 > 0


def test_status_error_on_tristimulus(twin):
    with _driver(twin.path) as device:
        twin.inject_status(-1)
        with pytest.raises(LightNotConstantError):
            device.measure_xyz()


def test_weak_light_from_a_dark_patch(panel):
    noise = InstrumentNoise(weak_light_cd_m2=1.0)
    with PR655Twin(panel, noise=noise, time_scale=0.0) as dim, _driver(dim.path) as device:
        dim.show([0.0, 0.0, 0.0])  # 0.73 cd/m² is below this instrument's floor
        with pytest.raises(WeakLightError):
            device.measure_spectrum()
        dim.show([0.5, 0.5, 0.5])
        assert device.measure_spectrum().luminance_cd_m2 > 1.0


def test_unknown_command_is_illegal(twin):
    with _driver(twin.path) as device:
        with pytest.raises(IllegalCommandError):
            device.send_command("XYZZY")


def test_garbage_before_the_answer_is_skipped(twin):
    with _driver(twin.path) as device:
        twin.inject_garbage(b"\x00\xff\xfe#%garbage\r\nmore junk\r\n")
        measurement = device.measure_spectrum()
        assert measurement.luminance_cd_m2 > 0
        assert device.garbage_lines >= 2


def test_stray_bytes_are_flushed_before_a_command(twin):
    twin.show([1.0, 0.0, 0.0])
    with _driver(twin.path) as device:
        # An unsolicited, well-formed status line that is not the answer.
        twin.port.write(b"0000,1,9.9e9,9.9e9,9.9e9\r\n")
        time.sleep(0.1)
        xyz = device.measure_xyz().xyz
    assert xyz[1] < 1000.0


def test_garbled_data_line_is_retried(twin):
    with _driver(twin.path) as device:
        twin.garble_next_spectrum()
        measurement = device.measure_spectrum()
        assert device.retried_measurements == 1
        assert np.all(np.isfinite(measurement.radiance))


def test_garbled_on_every_try_fails(twin):
    with _driver(twin.path, measurement_tries=1) as device:
        twin.garble_next_spectrum()
        with pytest.raises(DeviceError, match="garbled"):
            device.measure_spectrum()


def test_unplug_mid_measurement_then_reconnect(twin):
    device = _driver(twin.path).open()
    try:
        twin.unplug_during_next_measurement(after_lines=20)
        with pytest.raises(DeviceError, match="connection lost"):
            device.measure_spectrum()
        assert not twin.port.connected
        with pytest.raises(DeviceError):
            device.measure_spectrum()
        twin.replug()
        device.reconnect()
        assert device.measure_spectrum().luminance_cd_m2 > 0
    finally:
        device.close()


def test_unplugged_port_cannot_open(twin):
    twin.unplug()
    with pytest.raises(DeviceError, match="cannot open"):
        _driver(twin.path).open()


def test_handshake_gives_up_after_its_tries(twin):
    twin.mute()
    with pytest.raises(DeviceError, match="after 3 tries"):
        _driver(twin.path, handshake_timeout_s=0.1, handshake_tries=3).open()


def test_handshake_retries_until_the_instrument_answers(twin):
    twin.mute()
    threading.Timer(0.25, twin.mute, args=(False,)).start()
    with _driver(twin.path, handshake_timeout_s=0.15, handshake_tries=10) as device:
        assert device.model == "PR-655"


def test_silence_during_measurement_times_out(twin):
    with _driver(twin.path, measurement_overhead_s=0.2) as device:
        device.set_exposure_ms(10)
        twin.mute()
        start = time.monotonic()
        with pytest.raises(DeviceError, match="timed out"):
            device.measure_spectrum()
        assert time.monotonic() - start < 2.0


def test_status_format_round_trips():
    assert format_status(0) == "0000"
    assert int(format_status(-8)) == -8
    assert int(format_status(-1000)) == -1000
