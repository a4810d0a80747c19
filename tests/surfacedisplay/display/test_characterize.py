"""Characterization of the simulated display from its own simulated measurements."""

from __future__ import annotations

import math

import numpy as np
import pytest

from surfacedisplay.display.calibration_io import Calibration, now_utc, read_calibration, write_calibration
from surfacedisplay.display.characterize import characterize
from surfacedisplay.display.measurements import MeasurementSet, standard_plan
from surfacedisplay.errors import DeviceError, InputError
from surfacedisplay.lab.measure import run_plan
from surfacedisplay.lab.pr655_twin import InstrumentNoise
from surfacedisplay.lab.rigs import SimulatedRig
from surfacedisplay.lab.simulated_panel import SimulatedPanel


@pytest.fixture(scope="module")
def panel():
    return SimulatedPanel.default()


@pytest.fixture(scope="module")
def small_set(panel):
    plan = standard_plan(ramp_levels=17, training=12, verification=20, angles_deg=range(-30, 31, 10), seed=4)
    with SimulatedRig(panel, exposure_ms=0, seed=4) as rig:
        rig.twin.time_scale = 0.0
        return run_plan(plan, rig)


@pytest.fixture(scope="module")
def fitted(small_set):
    return characterize(small_set, max_evaluations=800)


def test_plan_contents():
    plan = standard_plan(ramp_levels=5, training=3, verification=4, angles_deg=[-30, 0, 30])
    groups = [p.group for p in plan]
    assert groups.count("black") == 1 and groups.count("white") == 1
    assert groups.count("ramp_red") == groups.count("ramp_neutral") == 5
    assert groups.count("training") == 3
    # 5 views × 8 stimuli; 6 extra verification colours at each of the 4 extreme views.
    assert groups.count("angular") == 5 * 8
    assert groups.count("verification") == 4 + 4 * 6
    assert all(v * 1023 == pytest.approx(round(v * 1023)) for p in plan for v in p.drive)


def test_verification_mean_below_half_a_delta_e(fitted):
    model, report = fitted
    assert report.verification_on_axis.n == 20
    assert report.verification_on_axis.mean <= 0.5
    assert report.verification_off_axis.n == 24
    assert report.verification_off_axis.mean <= 1.0
    assert report.training.mean <= report.training_direct.mean + 1e-9


def test_fit_recovers_the_panel(fitted, panel):
    model, report = fitted
    assert report.white_xyz[1] == pytest.approx(400.0, rel=0.01)
    assert report.black_xyz[1] == pytest.approx(0.73, rel=0.03)
    truth_white = panel.xyz([1.0, 1.0, 1.0])
    assert np.allclose(model.counts_to_xyz(np.full(3, 2047.0)), truth_white, rtol=0.01)
    theta = math.radians(30)
    for phi in (0.0, math.pi / 2):
        assert model.falloff(theta, phi) == pytest.approx(panel.falloff(theta, phi), abs=0.01)
    assert model.black_xyz(theta, 0.0)[1] == pytest.approx(0.73 * panel.black_factor(theta), rel=0.05)
    # Headroom from the weakest measured view (portrait 30°: cos^1.5 = 0.806).
    assert model.headroom == pytest.approx(0.80, abs=0.011)
    assert report.min_falloff == pytest.approx(0.806, abs=0.01)


def test_without_angles_no_falloff(small_set):
    on_axis = MeasurementSet(tuple(m for m in small_set.measurements if m.theta_rad == 0.0 and m.group != "angular"))
    model, report = characterize(on_axis, optimise=False)
    assert model.headroom == 1.0
    assert model.falloff(0.5, 0.0) == 1.0
    assert report.verification_off_axis.n == 0
    assert report.optimiser["method"] == "direct"


def test_missing_groups_are_named(small_set):
    no_white = MeasurementSet(tuple(m for m in small_set.measurements if m.group != "white"))
    with pytest.raises(InputError, match="white"):
        characterize(no_white)
    no_ramp = MeasurementSet(tuple(m for m in small_set.measurements if m.group != "ramp_green"))
    with pytest.raises(InputError, match="ramp_green"):
        characterize(no_ramp)


def test_calibration_file_round_trip_and_errors(tmp_path, fitted, small_set):
    model, report = fitted
    calibration = Calibration(model, small_set, {"kind": "simulated", "model": "PR-655"}, now_utc(), report.to_dict())
    path = write_calibration(tmp_path / "cal.json", calibration)
    again = read_calibration(path)
    assert np.array_equal(again.model.lut, model.lut)
    assert len(again.measurements.measurements) == len(small_set.measurements)
    assert again.instrument["model"] == "PR-655"
    assert again.accuracy["verification_on_axis"]["n"] == 20
    text = path.read_text()
    (tmp_path / "bad.json").write_text(text.replace('"version": 1', '"version": 99'))
    with pytest.raises(InputError, match=r"bad.json:3:13: version: 99 is not supported"):
        read_calibration(tmp_path / "bad.json")
    (tmp_path / "broken.json").write_text('{\n "format": "surfacedisplay-calibration",\n oops\n}')
    with pytest.raises(InputError, match=r"broken.json:3:2: JSON syntax error"):
        read_calibration(tmp_path / "broken.json")
    (tmp_path / "lut.json").write_text(text.replace('"lut_size": 2048', '"lut_size": 256'))
    with pytest.raises(InputError, match="lut.json: model: field lut_size"):
        read_calibration(tmp_path / "lut.json")


def test_unplug_part_way_raises(panel):
    plan = standard_plan(ramp_levels=3, training=0, verification=3)
    with SimulatedRig(panel, exposure_ms=1, seed=1, noise=InstrumentNoise()) as rig:
        rig.twin.time_scale = 0.0
        done = []

        def progress(k, n):
            done.append(k)
            if k == 5:
                rig.twin.unplug_during_next_measurement(after_lines=3)

        with pytest.raises(DeviceError, match="connection lost"):
            run_plan(plan, rig, progress=progress)
    assert done[-1] == 5
