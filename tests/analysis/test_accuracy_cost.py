"""Accuracy against cost: the Pareto front, the accepted JSON shape, the figure."""

from __future__ import annotations

import json

import numpy as np
import pytest

from analysis import accuracy_cost
from analysis.accuracy_cost import (
    COMBINED,
    WORST_CASE,
    Measurement,
    analyse,
    combine_scenes,
    pareto_front,
    parse_records,
    plot,
)
from analysis.script import run_script
from surfacedisplay.errors import InputError


def record(scene, lights, samples, p95, ms, mean=None):
    return {"median_cut_lights": lights, "fis_samples": samples, "scene": scene,
            "mean": p95 / 3 if mean is None else mean, "p95": p95, "ms_per_frame": ms}


def synthetic_bench(seed=0):
    """Error falling and time rising with the sample counts, as a bench would measure."""
    rng = np.random.default_rng(seed)
    out = []
    for scene in ("gloss_sweep", "impasto"):
        for lights in (4, 8, 16, 32, 64):
            for samples in (8, 16, 32, 64):
                error = 2.0 / np.sqrt(lights) + 1.5 / np.sqrt(samples) + rng.normal(0.0, 0.02)
                out.append(record(scene, lights, samples, float(error), 0.05 * lights + 0.08 * samples + 0.3))
    return out


def test_pareto_front_of_known_points():
    points = parse_records([record("s", 1, 1, 3.0, 1.0), record("s", 2, 1, 2.0, 2.0), record("s", 3, 1, 2.5, 3.0),
                            record("s", 4, 1, 1.0, 4.0), record("s", 5, 1, 1.0, 5.0), record("s", 6, 1, 0.5, 9.0)])
    front = pareto_front(points, "p95")
    assert [dict(m.setting)["median_cut_lights"] for m in front] == [1, 2, 4, 6]
    # the front is monotone: faster settings are less accurate
    assert np.all(np.diff([m.ms_per_frame for m in front]) > 0) and np.all(np.diff([m.p95 for m in front]) < 0)
    # an identical point is not dominated by its twin from another scene's panel
    same = [Measurement((("a", 1),), "s", 1.0, 1.0, 1.0), Measurement((("a", 2),), "s", 1.0, 1.0, 1.0)]
    assert len(pareto_front(same)) == 2


def test_every_front_point_is_undominated_and_every_other_point_dominated():
    panels = analyse(parse_records({"results": synthetic_bench()}), "p95", combine="worst")
    assert list(panels) == ["gloss_sweep", "impasto", WORST_CASE]
    for panel in panels.values():
        front = panel["front"]
        for p in panel["points"]:
            beaten = any(q.ms_per_frame <= p.ms_per_frame and q.p95 <= p.p95 and
                         (q.ms_per_frame < p.ms_per_frame or q.p95 < p.p95) for q in panel["points"])
            assert beaten == (p not in front)
    worst = {m.setting: m for m in panels[WORST_CASE]["points"]}
    for m in panels["impasto"]["points"]:
        assert worst[m.setting].p95 >= m.p95 and worst[m.setting].ms_per_frame >= m.ms_per_frame


def test_bad_records_are_named():
    good = record("s", 1, 1, 1.0, 1.0)
    with pytest.raises(InputError, match="record 1 has no field 'ms_per_frame'"):
        parse_records([good, {k: v for k, v in good.items() if k != "ms_per_frame"}], "b.json")
    with pytest.raises(InputError, match="record 0: 'p95' must be a finite non-negative number"):
        parse_records([dict(good, p95=float("nan"))])
    with pytest.raises(InputError, match="records 0 and 1 measure the same setting"):
        parse_records([good, dict(good)])
    with pytest.raises(InputError, match="no records"):
        parse_records({"results": []})
    with pytest.raises(InputError, match="expected the 'bench accuracy --json' object"):
        parse_records({"table": []})
    with pytest.raises(InputError, match="no records"):
        parse_records({"rows": []})
    with pytest.raises(InputError, match=r"rows\[0\] has no field 'gpu_ms_per_frame'"):
        parse_records({"rows": [{"scene": "s", "setting": "x", "delta_e00": {"mean": 1, "p95": 2}}]})


def test_figure_content(tmp_path, figure_pixels):
    panels = analyse(parse_records(synthetic_bench()), "p95")
    assert list(panels) == ["gloss_sweep", "impasto", COMBINED["mean"]]
    figure = plot(panels, tmp_path / "acc.png", "p95")
    assert len(figure.limits) == 3 and figure.legend_labels == ["settings", "Pareto front"]
    for panel, limits, box in zip(panels.values(), figure.limits, figure.pixel_boxes):
        times = [p.ms_per_frame for p in panel["points"]]
        errors = [p.p95 for p in panel["points"]]
        assert limits[0] < min(times) and limits[1] > max(times) and limits[2] == 0 and limits[3] > max(errors)
        assert figure_pixels.data_pixels(figure.png, box) > 0.005
        for p in panel["front"]:
            assert figure_pixels.marked_near(figure.png, box, limits, p.ms_per_frame, p.p95, log_x=True)


def test_script_writes_fronts(tmp_path, capsys):

    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps(synthetic_bench()))
    out = tmp_path / "out" / "acc.png"
    assert run_script(accuracy_cost, [str(bench), "-o", str(out), "--metric", "mean", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["metric"] == "mean" and set(printed["panels"]) == {"gloss_sweep", "impasto", COMBINED["mean"]}
    assert (tmp_path / "out" / "acc.pdf").exists() and "| # | setting |" in (tmp_path / "out" / "acc.md").read_text()
    bench.write_text("[")
    assert run_script(accuracy_cost, [str(bench), "-o", str(tmp_path / "x.png")]) == 2
    assert "JSON syntax error" in capsys.readouterr().err


def bench_rows():
    """Rows shaped as ``surfacedisplay bench accuracy --json`` writes them."""
    settings = {  # label: (knobs, mean ΔE per scene, relative time)
        "default": ({"channels": 6, "median_cut_lights": 32}, (0.30, 0.50), 1.00),
        "lights 8": ({"channels": 6, "median_cut_lights": 8}, (0.60, 0.90), 0.70),
        "lights 128": ({"channels": 6, "median_cut_lights": 128}, (0.25, 0.45), 2.50),
        "C3": ({"channels": 3, "median_cut_lights": 32}, (0.90, 1.20), 0.95),
        "C9": ({"channels": 9, "median_cut_lights": 32}, (0.28, 0.40), 1.05),
    }
    rows = []
    for label, (knobs, errors, relative) in settings.items():
        for scene, error in zip(("colorchecker", "gloss_sweep"), errors):
            rows.append({"scene": scene, "setting": label, "knobs": knobs, "pixels": [60, 40],
                         "delta_e00": {"mean": error, "p95": 2 * error, "max": 3 * error},
                         "gpu_ms_per_frame": 4.0 * relative, "default_ms_per_frame_same_run": 4.0,
                         "time_relative_to_default": relative, "time_pixels": [512, 512]})
    return {"benchmark": "accuracy", "rows": rows, "summary": [], "pareto_front": []}


def test_the_bench_accuracy_json(tmp_path):
    points = parse_records(bench_rows())
    assert len(points) == 10 and {p.label for p in points} == {"default", "lights 8", "lights 128", "C3", "C9"}
    panels = analyse(points, "mean", "relative", "mean")
    combined = panels[COMBINED["mean"]]
    by_label = {p.label: p for p in combined["points"]}
    assert by_label["default"].mean == pytest.approx(0.40) and by_label["C9"].relative_time == pytest.approx(1.05)
    # mean over scenes: C3 (1.05 at 0.95x) is beaten by lights 8 (0.75 at 0.70x), lights 128 (0.35 at 2.5x) by C9
    assert [p.label for p in combined["front"]] == ["lights 8", "default", "C9"]
    front = pareto_front(combine_scenes(points, "mean"), "mean", "ms")
    assert [p.label for p in front] == ["lights 8", "default", "C9"]
    worst = {p.label: p for p in combine_scenes(points, "worst")}
    assert worst["default"].mean == pytest.approx(0.50) and worst["default"].p95 == pytest.approx(1.0)
    flat = parse_records(synthetic_bench())
    with pytest.raises(InputError, match="no time relative to the default"):
        analyse(flat, "mean", "relative")

    bench = tmp_path / "bench.json"
    bench.write_text(json.dumps(bench_rows()))
    assert run_script(accuracy_cost, [str(bench), "-o", str(tmp_path / "acc.png"), "--time", "relative"]) == 0
    fronts = json.loads((tmp_path / "acc.json").read_text())
    assert fronts["time"] == "relative"
    assert [r["label"] for r in fronts["panels"][COMBINED["mean"]]["front"]] == ["lights 8", "default", "C9"]


def test_errors_over_decades_get_a_log_axis(tmp_path, figure_pixels):
    data = bench_rows()
    data["rows"].append(dict(data["rows"][0], setting="FIS only", knobs={"specular": "fis"},
                             delta_e00={"mean": 14.0, "p95": 30.0, "max": 40.0}, time_relative_to_default=0.4,
                             gpu_ms_per_frame=1.6))
    panels = analyse(parse_records(data), "mean", "relative")
    figure = plot(panels, tmp_path / "log.png", "mean", "relative")
    limits, box = figure.limits[0], figure.pixel_boxes[0]
    assert 0.0 < limits[2] < 0.3 and limits[3] > 14.0
    for p in panels["colorchecker"]["points"]:
        assert figure_pixels.marked_near(figure.png, box, limits, p.relative_time, p.mean, log_x=True, log_y=True)
