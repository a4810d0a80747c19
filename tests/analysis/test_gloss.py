"""Gloss: probit PSEs against the engine's fit, known curves recovered, Thurstone scale, figures, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.special import ndtr
from synthetic import GlossTruth, write_gloss_sessions, write_paired_comparison_sessions

from analysis import gloss
from analysis.gloss import (
    GlossSettings,
    analyse_matching,
    analyse_pairs,
    detect_design,
    plot_matching,
    plot_pairs,
    thurstone_case_v,
)
from analysis.loader import load_trials
from analysis.probit import bootstrap_probit, fit_probit
from analysis.script import run_script
from surfacedisplay.errors import InputError

FAST = GlossSettings(n_resamples=400)


def test_probit_fit_equals_the_engines_norm_cdf_fit():
    from experiments.staircases.estimates import fit_psychometric

    rng = np.random.default_rng(0)
    for seed in range(4):
        x = np.repeat(np.linspace(30.0, 70.0, 9), 6)
        y = (rng.random(x.size) < ndtr((x - 50.0 - seed) / 6.0)).astype(float)
        engine = fit_psychometric(x, y, "norm_cdf", fixed={"guess": 0.0, "lapse": 0.0})
        pse, sigma = fit_probit(x, y)
        assert pse == pytest.approx(engine.parameters["mean"], abs=1e-5)
        assert sigma == pytest.approx(engine.parameters["sd"], rel=1e-5)


def test_probit_batches_and_separation():
    x = np.array([1.0, 2.0, 3.0, 4.0])
    pse, sigma = fit_probit(np.stack([x, x]), np.array([[0, 0, 1, 1], [0, 1, 0, 1.0]]))
    assert pse[0] == pytest.approx(2.5, abs=0.05) and sigma[0] < 0.1  # separated: the gap's midpoint, steep
    assert np.isfinite(pse[1]) and sigma[1] > 0.5
    with pytest.raises(InputError, match="two different levels"):
        fit_probit(np.ones(4), np.array([0, 1, 0, 1.0]))
    fit = bootstrap_probit(np.repeat([40.0, 50.0, 60.0], 20), np.tile([0.0, 1.0], 30), n_resamples=200)
    assert fit["pse_low"] <= fit["pse"] <= fit["pse_high"]


def test_known_pses_and_curve_are_recovered(gloss_data):
    folder, truth = gloss_data
    result = analyse_matching(load_trials(folder), FAST)
    pses = result.pses.set_index(["subject", "reference_gu"])
    covered = [pses.loc[key, "pse_low"] <= value <= pses.loc[key, "pse_high"] for key, value in truth.items()]
    assert len(covered) == 30 and np.mean(covered) >= 0.8
    for pooled in result.pooled:
        true_mean = np.mean([v for (s, g), v in truth.items() if g == pooled["reference_gu"]])
        assert pooled["pse_low"] <= true_mean <= pooled["pse_high"], pooled
    curve = result.curve
    assert curve["beta_ci"][0] <= 0.8 <= curve["beta_ci"][1]
    assert curve["k_ci"][0] <= 100.0 ** 0.2 <= curve["k_ci"][1]
    assert curve["pooled_means_monotone"]


def _curve_data(tmp_path, exponent, seed):
    truth = GlossTruth(references_gu=(15.0, 45.0, 80.0), perceived=lambda g: 100.0 * (g / 100.0) ** exponent,
                       subjects=4, repeats=6)
    write_gloss_sessions(tmp_path, truth, seed=seed)
    return analyse_matching(load_trials(tmp_path), FAST).curve


def test_compression_is_found_and_its_absence_too(tmp_path):
    identity = _curve_data(tmp_path / "identity", 1.0, seed=21)
    assert identity["beta_ci"][0] <= 1.0 <= identity["beta_ci"][1]
    compressive = _curve_data(tmp_path / "compressive", 0.6, seed=22)
    assert compressive["beta_ci"][1] < 1.0
    assert compressive["beta_ci"][0] <= 0.6 <= compressive["beta_ci"][1]


def test_isotonic_curve_is_monotone(gloss_data):
    result = analyse_matching(load_trials(gloss_data[0]), GlossSettings(curve="isotonic", n_resamples=100))
    values = result.curve["isotonic"]["pse"]
    assert np.all(np.diff(values) >= 0) and "beta" not in result.curve


def test_matching_figure_content(gloss_data, tmp_path, figure_pixels):
    result = analyse_matching(load_trials(gloss_data[0]), FAST)
    figure = plot_matching(result, str(tmp_path / "gloss.png"))
    x0, x1, y0, y1 = figure.limits[0]
    assert x0 == 0.0 and x1 >= 90.0 and y0 <= 0.0 and y1 >= max(p["pse_high"] for p in result.pooled)
    assert any(label.startswith("pooled PSE") and "n=6 subjects" in label for label in figure.legend_labels)
    assert any(label.startswith("power law") for label in figure.legend_labels)
    assert figure_pixels.data_pixels(figure.png, figure.pixel_boxes[0]) > 0.01
    for pooled in result.pooled:
        assert figure_pixels.marked_near(figure.png, figure.pixel_boxes[0], figure.limits[0],
                                         pooled["reference_gu"], pooled["pse"])


def test_thurstone_recovers_a_scale_from_exact_proportions():
    scale = np.array([0.0, 0.4, 1.1, 1.5, 2.3])
    n = 1e6
    counts = n * ndtr(scale[:, None] - scale[None, :])
    np.fill_diagonal(counts, 0.0)
    assert thurstone_case_v(counts) == pytest.approx(scale, abs=1e-3)
    disconnected = np.zeros((4, 4))
    disconnected[0, 1] = disconnected[1, 0] = disconnected[2, 3] = 3
    with pytest.raises(InputError, match="do not connect"):
        thurstone_case_v(disconnected)


def _paired_trials(truth, subjects, repeats, seed):
    """Paired-comparison trials as the loader returns them (built in memory: the store is tested elsewhere)."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    names = list(truth)
    rows = []
    for s in range(subjects):
        for _ in range(repeats):
            for i, a in enumerate(names):
                for b in names[i + 1:]:
                    chosen = a if rng.random() < ndtr(truth[a] - truth[b]) else b
                    rows.append({"subject": f"P{s}", "extra.first": a, "extra.second": b, "value": chosen})
    frame = pd.DataFrame(rows)
    frame.attrs["source"] = f"synthetic seed {seed}"
    return frame


def test_thurstone_intervals_cover_the_true_scale():
    truth = {"10": 0.0, "30": 0.6, "50": 1.3, "70": 1.7, "90": 2.6}
    true = np.array(list(truth.values()))
    covered, estimates = [], []
    for seed in range(12):
        result = analyse_pairs(_paired_trials(truth, 10, 4, 300 + seed), GlossSettings(n_resamples=200, seed=seed))
        assert result.names == list(truth) and result.n_subjects == 10 and result.n_trials == 400
        covered.append((result.low - 1e-9 <= true) & (true <= result.high + 1e-9))
        estimates.append(result.scale)
    coverage = np.mean(np.asarray(covered)[:, 1:])  # the first stimulus is the anchor, 0 by construction
    assert coverage >= 0.8, coverage
    estimates = np.asarray(estimates)
    error_of_mean = estimates.std(axis=0, ddof=1) / np.sqrt(len(estimates))
    assert np.all(np.abs(estimates.mean(axis=0) - true) <= 3 * error_of_mean + 1e-9)


def test_thurstone_figure_and_no_effect(tmp_path, figure_pixels):
    truth = {"10": 0.0, "30": 0.6, "50": 1.3, "70": 1.7, "90": 2.6}
    write_paired_comparison_sessions(tmp_path / "pairs", truth, subjects=10, repeats=4, seed=4)
    result = analyse_pairs(load_trials(tmp_path / "pairs"), FAST)
    figure = plot_pairs(result, str(tmp_path / "pairs.png"))
    assert figure.limits[0][0] < 10 and figure.limits[0][1] > 90 and figure.limits[0][3] >= result.high.max()
    assert any("over 10 subjects" in label for label in figure.legend_labels)
    assert figure_pixels.data_pixels(figure.png, figure.pixel_boxes[0]) > 0.005
    for name, value in zip(result.names, result.scale):
        assert figure_pixels.marked_near(figure.png, figure.pixel_boxes[0], figure.limits[0], float(name), value)
    flat = {k: 0.0 for k in truth}
    write_paired_comparison_sessions(tmp_path / "flat", flat, subjects=10, repeats=4, seed=5)
    null = analyse_pairs(load_trials(tmp_path / "flat"), FAST)
    assert np.all(null.low < 0.15) and null.scale.max() < 0.6
    assert thurstone_case_v(np.ones((5, 5)) - np.eye(5)) == pytest.approx(np.zeros(5), abs=1e-6)


def test_wrong_answers_and_columns_are_one_line_errors(gloss_data, tmp_path):
    trials = load_trials(gloss_data[0])
    with pytest.raises(InputError, match="no answer in column 'value' equals --test-answer 'second'"):
        analyse_matching(trials, GlossSettings(test_answer="second", n_resamples=50))
    with pytest.raises(InputError, match="no column for the reference's gloss units"):
        analyse_matching(trials.drop(columns=["reference_gu", "stimulus.reference_gu"]), FAST)
    single = trials[trials["extra.test_gu"] == trials["extra.test_gu"].iloc[0]].copy()
    single.attrs.update(trials.attrs)
    with pytest.raises(InputError, match="single level"):
        analyse_matching(single, FAST)


def test_script_and_subcommand(gloss_data, tmp_path, capsys):
    from surfacedisplay.cli.main import main

    assert run_script(gloss, [str(gloss_data[0]), "-o", str(tmp_path / "g.png"), "--resamples", "50"]) == 0
    numbers = json.loads((tmp_path / "g.json").read_text())
    assert numbers["design"] == "match" and len(numbers["pooled"]) == 5
    assert (tmp_path / "g.pdf").exists()
    capsys.readouterr()
    assert main(["analyze", "gloss", str(gloss_data[0]), "-o", str(tmp_path / "h.png"), "--resamples", "50",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["curve"]["kind"] == "power"
    assert main(["analyze", "gloss", str(gloss_data[0]), "-o", str(tmp_path / "h.svg")]) == 2
    assert "give OUT.png" in capsys.readouterr().err


def test_the_gloss_scaling_tasks_columns(gloss_data):
    """extra.test_chosen / test_gu / reference_gu (staircase) and chosen_gu / other_gu (pairs) are understood."""
    trials = load_trials(gloss_data[0])
    ours = analyse_matching(trials, GlossSettings(n_resamples=50))
    task = trials.drop(columns=["value"]).assign(**{"extra.test_chosen": trials["value"] == "test"})
    task.attrs.update(trials.attrs)
    assert detect_design(task, GlossSettings()) == "match"
    theirs = analyse_matching(task, GlossSettings(n_resamples=50))
    assert theirs.pses["pse"].to_numpy() == pytest.approx(ours.pses["pse"].to_numpy())
    truth = {"10": 0.0, "30": 0.6, "50": 1.3, "70": 1.7, "90": 2.6}
    pairs = _paired_trials(truth, 6, 3, seed=9)
    other = [b if c == a else a for a, b, c in zip(pairs["extra.first"], pairs["extra.second"], pairs["value"])]
    shaped = pairs.assign(**{"extra.chosen_gu": pairs["value"].astype(float),
                             "extra.other_gu": [float(o) for o in other]})
    shaped = shaped.drop(columns=["extra.first", "extra.second"]).assign(value=shaped["extra.chosen_gu"])
    shaped.attrs.update(pairs.attrs)
    assert detect_design(shaped, GlossSettings()) == "pairs"
    assert analyse_pairs(shaped, GlossSettings(n_resamples=50)).scale == pytest.approx(
        analyse_pairs(pairs, GlossSettings(n_resamples=50)).scale)


def test_maximum_likelihood_matches_the_engines_least_squares_thurstone():
    from experiments.tasks.scaling import thurstone_case_v as least_squares

    scale = np.array([0.0, 0.3, 0.8, 1.1])
    counts = np.round(60 * ndtr(scale[:, None] - scale[None, :]))
    np.fill_diagonal(counts, 0.0)
    ml = thurstone_case_v(counts)
    ls = least_squares(counts)
    assert ml - ml.mean() == pytest.approx(ls, abs=0.02)
