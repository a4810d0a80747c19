"""Table 1's screen-output columns through the simulated display and instrument."""

from __future__ import annotations

import math

import numpy as np
import pytest

from surfacedisplay.display.characterize import characterize
from surfacedisplay.display.flare import illuminance
from surfacedisplay.display.measurements import standard_plan
from surfacedisplay.errors import InputError
from surfacedisplay.lab.measure import run_plan
from surfacedisplay.lab.rigs import SimulatedRig
from surfacedisplay.lab.screen_validation import ValidationBooth, format_screen_table, validate_screen


def spectral_identity_basis():
    """An 81-channel basis that is exact spectral integration (isolates the display chain)."""
    from surfacedisplay.spectral import ChannelBasis, datasets

    eye = np.eye(81)
    return ChannelBasis(eye, eye, 683.0 * 5.0 * datasets.cmfs().T)


@pytest.fixture(scope="module")
def model():
    plan = standard_plan(ramp_levels=17, training=10, verification=5, seed=2)
    with SimulatedRig(seed=2, exposure_ms=0) as rig:
        rig.twin.time_scale = 0.0
        data = run_plan(plan, rig)
    fitted, _ = characterize(data, max_evaluations=600)
    headroom = (320.0 - fitted.black_xyz()[1]) / fitted.luminance_weights.sum()
    return fitted.with_settings(headroom=headroom)


@pytest.fixture(scope="module")
def report(model):
    return validate_screen(model=model, basis=spectral_identity_basis(), illuminants=("D65", "A"), seed=3)


def test_booth_scales_the_source_to_the_white():
    booth = ValidationBooth()
    luminance = booth.luminance_for_white(200.0)
    e = illuminance(booth.lights(luminance, np.ones(1)), np.asarray(booth.screen_centre_m), booth.screen_normal)
    assert e[0] / math.pi == pytest.approx(200.0)
    with pytest.raises(InputError):
        validate_screen(white_cd_m2=-1.0)


def test_d65_screen_output_within_target(report):
    d65 = report["results"]["D65"]
    assert d65["n"] == 24
    assert d65["n_out_of_gamut"] == 0
    assert d65["all"]["mean"] <= 0.8
    assert d65["simulation"]["max"] < 1e-6  # the identity basis renders exactly
    assert d65["flare_cd_m2"] == pytest.approx(0.002 * 200.0, rel=0.01)
    assert d65["flare_deficit_patches"] == []


def test_source_a_reports_in_and_out_of_gamut_separately(report):
    a = report["results"]["A"]
    assert a["n_out_of_gamut"] >= 1
    assert a["in_gamut"]["n"] + a["out_of_gamut"]["n"] == 24
    warm = {"orange", "orange yellow", "yellow", "yellow green", "red", "black 2 (1.5 D)"}
    assert set(a["out_of_gamut_patches"]) <= warm
    assert a["in_gamut"]["mean"] <= 0.8
    assert a["out_of_gamut"]["mean"] > a["in_gamut"]["mean"]
    assert a["all"]["max"] == pytest.approx(max(a["per_patch_delta_e"].values()), abs=1e-3)


def test_table_text(report):
    text = format_screen_table(report)
    assert "D65" in text and "A in gamut" in text and "out of gamut:" in text


def test_validate_color_screen_command(tmp_path, model, capsys):
    import json

    from surfacedisplay.cli.main import main
    from surfacedisplay.display.calibration_io import Calibration, now_utc, write_calibration
    from surfacedisplay.display.measurements import MeasurementSet

    path = write_calibration(tmp_path / "cal.json", Calibration(model, MeasurementSet(()), {"kind": "test"}, now_utc()))
    assert main(["validate", "color", "--screen", "--json", "--calibration", str(path)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert set(report["results"]) == {"D65", "D50", "A"}
    assert report["channels"] == 6
    for name in ("D65", "D50"):
        assert report["results"][name]["all"]["mean"] <= 0.8
    a = report["results"]["A"]
    assert a["in_gamut"]["n"] + a["out_of_gamut"]["n"] == 24
    assert main(["validate", "color", "--screen", "--calibration", str(tmp_path / "missing.json")]) == 2
    assert "missing.json" in capsys.readouterr().err
