"""Table 1 from the real validation reports; Fig. 15's physics, pipeline and content."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from analysis import validation
from analysis.gloss_reproduction import (
    GLOSS_SAMPLES,
    GlossSample,
    Goniometer,
    detector_angles_deg,
    gloss_reproduction,
    model_luminance,
)
from analysis.script import run_script
from analysis.validation import plot_gloss_reproduction, read_report, table1_markdown, table1_rows
from surfacedisplay.errors import InputError


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    """The JSON of 'validate color --json' and 'validate color --screen --json', run here."""
    from surfacedisplay.lab.screen_validation import validate_screen
    from surfacedisplay.spectral import ChannelBasis
    from surfacedisplay.spectral.validation import validate_color

    folder = tmp_path_factory.mktemp("reports")
    basis = ChannelBasis.default(6)
    simulation = folder / "color.json"
    simulation.write_text(json.dumps(validate_color(basis)))
    screen = folder / "screen.json"
    screen.write_text(json.dumps(validate_screen(basis=basis)))
    return simulation, screen


@pytest.fixture(scope="module")
def small_reproduction():
    """Fig. 15 for two samples at a few angles, through the whole simulated pipeline."""
    angles = [6.0, 7.0, 7.5, 8.0, 10.0, 14.0, 30.0]
    return gloss_reproduction((GLOSS_SAMPLES[0], GLOSS_SAMPLES[-1]), angles)


def test_reports_are_recognised_and_table1_has_the_papers_rows(reports):
    simulation, screen = reports
    kind_sim, sim = read_report(simulation)
    kind_scr, scr = read_report(screen)
    assert (kind_sim, kind_scr) == ("simulation", "screen")
    rows = table1_rows(sim, scr)
    labels = [r["label"] for r in rows]
    assert labels[:3] == ["D65 (24)", "D50 (24)", "A (24)"]
    by_source = {r["label"]: r for r in rows}
    chart_rows = {r["illuminant"]: r for r in sim["results"] if r["chart"] == scr["chart"]}
    for source in ("D65", "D50", "A"):
        row = by_source[f"{source} (24)"]
        assert row["sim_mean"] == pytest.approx(chart_rows[source]["mean"])
        assert row["screen_p90"] == pytest.approx(scr["results"][source]["all"]["p90"])
        assert row["paper_screen_mean"] is not None and row["paper_sim_max"] is not None
    if scr["results"]["A"]["n_out_of_gamut"]:
        inside = by_source[f"A ({scr['results']['A']['in_gamut']['n']} in gamut)"]
        assert inside["sim_mean"] is None
        assert inside["screen_max"] == pytest.approx(scr["results"]["A"]["in_gamut"]["max"])
        assert inside["paper_screen_mean"] == 1.8


def test_table1_files(reports, tmp_path):

    assert run_script(validation, [str(reports[0]), str(reports[1]), "-o", str(tmp_path / "table1.md")]) == 0
    with open(tmp_path / "table1.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert rows[0]["label"] == "D65 (24)" and float(rows[0]["sim_mean"]) > 0
    markdown = (tmp_path / "table1.md").read_text()
    assert markdown.count("\n| ") >= 5 and "| D50 (24) |" in markdown and "(0.8)" in markdown


def test_only_one_report_and_bad_reports(reports, tmp_path):
    _, sim = read_report(reports[0])
    rows = table1_rows(sim, None)
    assert all(r["screen_mean"] is None for r in rows) and {"FL11", "LED-B3"} <= {r["source"] for r in rows}
    assert "— (0.8)" in table1_markdown(rows)
    with pytest.raises(InputError, match="chart 'nope' is not in the simulation report"):
        table1_rows(sim, None, chart="nope")
    with pytest.raises(InputError, match="needs a 'validate color --json'"):
        table1_rows(None, None)
    bad = tmp_path / "bad.json"
    bad.write_text("{\n  \"results\": [1, 2\n")
    with pytest.raises(InputError, match=r"bad.json:3:1: JSON syntax error"):
        read_report(bad)
    bad.write_text(json.dumps({"results": [{"chart": "x", "illuminant": "A", "n": 1, "mean": 1}]}))
    with pytest.raises(InputError, match=r"results\[0\] has no field 'std'"):
        read_report(bad)
    bad.write_text(json.dumps({"numbers": []}))
    with pytest.raises(InputError, match="not a validation report"):
        read_report(bad)
    with pytest.raises(InputError, match="missing.json: file not found"):
        read_report(tmp_path / "missing.json")


def test_detector_angles_follow_the_paper():
    angles = detector_angles_deg()
    assert angles[0] == 6.0 and angles[-1] == 30.0
    steps = np.diff(angles)
    near = angles[:-1][np.abs(angles[:-1] - 7.5) < 4.0]
    assert np.all(np.isclose(steps[: near.size], 0.5))
    assert np.all(np.diff(steps) >= -1e-9)  # intervals only grow away from the specular angle
    assert 7.5 in angles.tolist()


def test_model_luminance_physics():
    gonio = Goniometer()
    theta = np.radians([6.0, 7.5, 12.0, 30.0])
    matte = model_luminance(GlossSample("matte", 0.5, 0.0, 0.1), theta, gonio)
    # a small aperture: E ≈ L A cosθ_l cosθ_i / d², the matte luminance is ρ E / π at every angle
    area = gonio.aperture_m[0] * gonio.aperture_m[1]
    e = gonio.lamp_luminance_cd_m2 * area * math.cos(gonio.incidence_rad) / gonio.lamp_distance_m**2
    assert matte == pytest.approx(np.full(4, 0.5 * e / math.pi), rel=0.01)
    # a near-mirror inside the aperture's image reflects ρ_s of the lamp's luminance at the specular angle
    mirror = model_luminance(GlossSample("mirror", 0.0, 0.05, 0.005), np.radians([7.5, 20.0]), gonio)
    assert mirror[0] == pytest.approx(0.05 * gonio.lamp_luminance_cd_m2, rel=0.05)
    assert mirror[1] < 1e-6 * mirror[0]
    glossy = model_luminance(GLOSS_SAMPLES[0], np.radians(detector_angles_deg()), gonio)
    assert detector_angles_deg()[int(np.argmax(glossy))] == 7.5


def test_simulated_display_reproduces_the_model(small_reproduction):
    report = small_reproduction
    assert report["kind"] == "gloss_reproduction" and report["angles_deg"][2] == 7.5
    for sample in report["samples"]:
        real, rendered, measured = (np.asarray(sample[k]) for k in ("real", "rendered", "measured"))
        assert not any(sample["out_of_gamut"])
        peak = int(np.argmax(real))
        if sample["alpha"] < 0.05:  # a narrow lobe peaks at the mirror angle (a broad one is flat there)
            assert report["angles_deg"][peak] == 7.5
        # at the peak the renderer matches the model, and the display matches the renderer (calibration error)
        assert rendered[peak] == pytest.approx(real[peak], rel=0.03)
        assert measured[peak] == pytest.approx(rendered[peak], rel=0.03)
        assert sample["peak_ratio_measured_to_real"] == pytest.approx(1.0, abs=0.05)
        # far off specular only the diffuse term is left: ρ_d E / π, on the display too
        assert measured[-1] == pytest.approx(real[-1], rel=0.25)


def test_figure_15_content(small_reproduction, tmp_path, figure_pixels):
    figure = plot_gloss_reproduction(small_reproduction, tmp_path / "fig15.png")
    assert len(figure.pixel_boxes) == 2 and figure.pdf.exists()
    assert figure.legend_labels == ["real (BRDF model)", "rendered target", "simulated (display, measured)"]
    for sample, limits, box in zip(small_reproduction["samples"], figure.limits, figure.pixel_boxes):
        assert limits[0] < 6.0 and limits[1] > 30.0 and limits[2] == 0.0 and limits[3] > max(sample["real"])
        assert figure_pixels.data_pixels(figure.png, box) > 0.005
        for angle, value in zip(small_reproduction["angles_deg"], sample["measured"]):
            assert figure_pixels.marked_near(figure.png, box, limits, angle, value)


def test_saved_curves_replot_and_bad_curves_are_refused(small_reproduction, tmp_path, capsys):
    from surfacedisplay.cli.main import main

    saved = tmp_path / "curves.json"
    saved.write_text(json.dumps(small_reproduction))
    assert main(["analyze", "validation", str(saved), "-o", str(tmp_path / "again")]) == 0
    assert (tmp_path / "again.png").exists() and "GL100" in capsys.readouterr().out
    broken = dict(small_reproduction, samples=[dict(small_reproduction["samples"][0], real=[1.0])])
    saved.write_text(json.dumps(broken))
    assert main(["analyze", "validation", str(saved), "-o", str(tmp_path / "broken")]) == 2
    assert "curves of another length" in capsys.readouterr().err
    assert main(["analyze", "validation", "-o", str(tmp_path / "nothing")]) == 2
    assert "nothing to do" in capsys.readouterr().err
    assert main(["analyze", "validation", "--gloss", "--samples", "GL42", "-o", str(tmp_path / "x")]) == 2
    assert "unknown sample 'GL42'" in capsys.readouterr().err
