"""Source classification: features, thresholds, hysteresis, and the switch on the live sensor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from surfacedisplay.devices.base import Backoff, poll_until
from surfacedisplay.devices.spectrometer import BoothSpectrometerTwin, SerialBoothSpectrometer
from surfacedisplay.errors import InputError
from surfacedisplay.lab.booth_light import SimulatedBoothLight
from surfacedisplay.lighting.classify import (
    OFF,
    UNKNOWN,
    BoothLightMonitor,
    SourceClassifier,
    Thresholds,
    booth_sensor_spectra,
    spectral_angle_rad,
    uv_of,
)
from surfacedisplay.spectral import datasets, luminance_cd_m2

TIMEOUT_S = 15.0


@pytest.fixture(scope="module")
def references():
    return booth_sensor_spectra()


@pytest.fixture
def classifier(references):
    return SourceClassifier(references)


def scaled(name: str, luminance: float) -> np.ndarray:
    relative = np.asarray(datasets.illuminant(name), dtype=float)
    return relative * (luminance / float(luminance_cd_m2(relative)))


def noisy(spectrum: np.ndarray, sigma: float, rng: np.random.Generator) -> np.ndarray:
    return np.clip(spectrum + rng.normal(0.0, sigma, spectrum.shape), 0.0, None)


def transitions(states: list[str]) -> int:
    return sum(a != b for a, b in zip(states, states[1:]))


def test_booth_references_are_the_three_sources(references):
    assert set(references) == {"A", "D50", "D65"}
    for spectrum in references.values():
        assert spectrum.shape == (81,) and luminance_cd_m2(spectrum) > 100


def test_each_source_and_the_dark_booth_classify(classifier, references):
    for name, spectrum in references.items():
        classifier.reset()
        result = classifier.update(spectrum)
        assert result.source == name and result.raw_source == name and result.changed
        assert result.features.chroma_distance[name] == pytest.approx(0.0, abs=1e-12)
    result = classifier.update(np.zeros(81))
    assert result.source == OFF and result.features.uv is None
    # Level does not matter for the shape features: a dimmer D50 is still D50.
    classifier.reset()
    assert classifier.update(0.3 * references["D50"]).source == "D50"


def test_documented_feature_distances(references):
    uv = {name: uv_of(s) for name, s in references.items()}
    assert np.linalg.norm(uv["D50"] - uv["D65"]) == pytest.approx(0.0228, abs=5e-4)
    assert math.degrees(spectral_angle_rad(references["D50"], references["D65"])) == pytest.approx(12.1, abs=0.2)
    assert math.degrees(spectral_angle_rad(references["A"], references["D50"])) == pytest.approx(30.0, abs=0.2)


@pytest.mark.parametrize("other", ["D55", "D75", "FL11", "FL2", "LED-B3"])
def test_other_sources_are_unknown(classifier, other):
    result = classifier.update(scaled(other, 800.0))
    assert result.source == UNKNOWN and result.raw_source == UNKNOWN


def test_a_mixture_near_d50_in_chromaticity_is_unknown(classifier, references):
    d65 = references["D65"] / luminance_cd_m2(references["D65"])
    a = references["A"] / luminance_cd_m2(references["A"])
    mixture = 800.0 * (0.705 * d65 + 0.295 * a)
    features = classifier.features(mixture)
    assert features.chroma_distance["D50"] < 0.009  # close in chromaticity ...
    assert classifier.update(mixture).source == UNKNOWN  # ... but not D50's spectrum


def test_switch_happens_on_the_first_spectrum_after_it(classifier, references):
    rng = np.random.default_rng(1)
    sigma = 1e-3 * float(references["D65"].mean())
    sequence = ["D65"] * 6 + ["A"] * 6 + [OFF] * 3 + ["D50"] * 4 + ["D65"] * 3
    states = []
    for name in sequence:
        spectrum = np.zeros(81) if name == OFF else references[name]
        states.append(classifier.update(noisy(spectrum, sigma, rng)).source)
    assert states == sequence


def test_noise_at_the_chromaticity_threshold_does_not_flicker(references):
    classifier = SourceClassifier(references)
    rng = np.random.default_rng(7)
    d65 = references["D65"] / luminance_cd_m2(references["D65"])
    d50 = references["D50"] / luminance_cd_m2(references["D50"])
    enter = classifier.thresholds.chroma_enter
    # Find the D65-D50 mix whose distance to D65 sits on the enter threshold.
    weights = np.linspace(0.0, 0.5, 501)
    distances = [np.linalg.norm(uv_of((1 - w) * d65 + w * d50) - classifier.reference_uv["D65"]) for w in weights]
    w_edge = float(np.interp(enter, distances, weights))
    edge = 1000.0 * ((1 - w_edge) * d65 + w_edge * d50)
    sigma = 2e-3 * float(edge.mean())
    results = [classifier.update(noisy(edge, sigma, rng)) for _ in range(200)]
    raw = [r.raw_source for r in results]
    states = [r.source for r in results]
    assert transitions(raw) > 10, "the test must sit on the threshold: raw decisions flicker"
    assert transitions(states) <= 1
    assert states[-1] in ("D65", UNKNOWN)


def test_noise_at_the_off_threshold_does_not_flicker(references):
    classifier = SourceClassifier(references)
    rng = np.random.default_rng(3)
    level = classifier.thresholds.off_enter * classifier.reference_luminance
    dim = scaled("D65", level)
    sigma = 0.05 * float(dim.mean())
    results = [classifier.update(noisy(dim, sigma, rng)) for _ in range(200)]
    assert transitions([r.raw_source for r in results]) > 10
    assert transitions([r.source for r in results]) <= 2  # unknown -> D65 or off, at most once more


def test_thresholds_must_nest():
    with pytest.raises(InputError, match="chroma_enter < chroma_exit"):
        Thresholds(chroma_enter=0.01, chroma_exit=0.005)


def test_reserved_and_dark_references_are_refused(references):
    with pytest.raises(InputError, match="'off'"):
        SourceClassifier({"off": references["A"]})
    with pytest.raises(InputError, match="dark"):
        SourceClassifier({"A": np.zeros(81)})


def test_monitor_switches_on_the_first_sample_after_a_real_switch(references):
    twin = BoothSpectrometerTwin(SimulatedBoothLight(references, "D65"), seed=11)
    driver = SerialBoothSpectrometer(twin.path, period_s=0.05, backoff=Backoff(initial_s=0.01, max_s=0.05))
    monitor = BoothLightMonitor(driver, SourceClassifier(references))
    with twin, driver:

        def wait_for(source: str) -> None:
            assert poll_until(lambda: monitor.state() is not None and monitor.state().source == source, TIMEOUT_S), \
                f"booth never became {source}"

        wait_for("D65")
        for source in ("A", OFF, "D50", "D65"):
            twin.light.switch(source)
            wait_for(source)
            state = monitor.state()
            assert state.changed_at_ns <= state.sample_arrival_ns
        # The monitor switched on exactly the spectrum with which the twin's light changed.
        assert monitor.changes[1:] == [change for change in twin.source_changes[1:]]
        assert [name for _, name in monitor.changes] == ["D65", "A", OFF, "D50", "D65"]


def test_reference_file_round_trip_and_errors(tmp_path, references):
    from surfacedisplay.lighting.classify import load_reference_spectra, save_reference_spectra

    path = tmp_path / "refs.csv"
    save_reference_spectra(path, references)
    loaded = load_reference_spectra(path)
    assert list(loaded) == list(references)
    for name in references:
        np.testing.assert_allclose(loaded[name], references[name], rtol=1e-8)
    path.write_text("wavelength_nm,A\n380,1\n385,x\n", encoding="ascii")
    with pytest.raises(InputError, match="refs.csv:3:1: not numbers"):
        load_reference_spectra(path)
    path.write_text("nm,A\n380,1\n385,1\n", encoding="ascii")
    with pytest.raises(InputError, match="refs.csv:1:1: header"):
        load_reference_spectra(path)
    with pytest.raises(InputError, match="bad source name"):
        save_reference_spectra(path, {"off": references["A"]})
