"""QUEST+: Watson's worked example, the questplus package, and an exact posterior."""

from __future__ import annotations

import json

import numpy as np
import pytest

from experiments.staircases import QuestPlus, procedure_from_dict, psychometric
from surfacedisplay.errors import InputError

# Watson (2017), example 1 ("Estimation of contrast threshold {1, 1, 2}"): the
# published trial sequence of contrasts (dB) and answers.
WATSON_CONTRASTS = [-18, -22, -25, -28, -30, -22, -13, -15, -16, -18, -19, -20, -21, -22, -23, -19,
                    -20, -20, -18, -18, -19, -17, -17, -18, -18, -18, -19, -19, -19, -19, -19, -19]
WATSON_ANSWERS = "CCCCIICCCCCCCCICCICCICCCCCCCCCCC"


def watson_procedure(**kwargs):
    return QuestPlus(
        intensities=np.arange(-40, 1),
        parameters=dict(threshold=np.arange(-40, 1), slope=3.5, guess=0.5, lapse=0.02),
        function="weibull_db",
        n_trials=len(WATSON_CONTRASTS),
        **kwargs,
    )


def test_replays_watson_example_1():
    q = watson_procedure(estimate="mode")
    shown = []
    for answer in WATSON_ANSWERS:
        shown.append(q.intensity)
        q.update(answer == "C")
    assert shown == WATSON_CONTRASTS
    assert q.finished
    assert q.estimate("mode")["threshold"] == -20.0


def test_same_stimuli_and_posterior_as_questplus(questplus_class):
    rng = np.random.default_rng(5)
    thresholds = np.arange(-30, 1, 2.0)
    slopes = np.array([2.0, 3.0, 4.0, 5.0])
    lapses = np.array([0.0, 0.02, 0.04])
    ours = QuestPlus(intensities=np.arange(-40, 1, 2.0),
                     parameters=dict(threshold=thresholds, slope=slopes, guess=0.5, lapse=lapses),
                     function="weibull_db", n_trials=40)
    theirs = questplus_class(
        stim_domain=dict(intensity=np.arange(-40, 1, 2.0)),
        param_domain=dict(threshold=thresholds, slope=slopes, lower_asymptote=0.5, lapse_rate=lapses),
        outcome_domain=dict(response=["Correct", "Incorrect"]),
        func="weibull", stim_scale="dB", stim_selection_method="min_entropy",
    )
    true_threshold, true_slope = -14.0, 3.0
    for _ in range(40):
        x = ours.intensity
        assert theirs.next_stim == dict(intensity=x)
        weibull_db = psychometric.FUNCTIONS.get("weibull_db")
        p = float(weibull_db(x, threshold=true_threshold, slope=true_slope, guess=0.5, lapse=0.02))
        correct = bool(rng.random() < p)
        ours.update(correct)
        theirs.update(stim=dict(intensity=x), outcome=dict(response="Correct" if correct else "Incorrect"))
    their_posterior = theirs.posterior.transpose("threshold", "slope", "lower_asymptote", "lapse_rate").values
    np.testing.assert_allclose(ours.posterior, their_posterior.reshape(ours.posterior.shape), rtol=1e-10, atol=1e-15)


def exact_posterior(intensities, answers, thresholds, slopes):
    log_post = np.zeros((thresholds.size, slopes.size))
    for i, t in enumerate(thresholds):
        for j, b in enumerate(slopes):
            for x, a in zip(intensities, answers):
                p = 0.25 + 0.73 / (1.0 + np.exp(-b * (x - t)))
                log_post[i, j] += np.log(p if a else 1.0 - p)
    post = np.exp(log_post - log_post.max())
    return post / post.sum()


def exact_expected_entropy(prior, likelihood_correct):
    out = []
    for lc in likelihood_correct:
        total = 0.0
        for lik in (lc, 1.0 - lc):
            joint = prior * lik
            pk = joint.sum()
            cond = joint / pk
            total += pk * -np.sum(cond[cond > 0] * np.log(cond[cond > 0]))
        out.append(total)
    return np.array(out)


def test_posterior_and_choice_equal_an_exact_computation():
    thresholds = np.linspace(0.0, 1.0, 11)
    slopes = np.array([5.0, 10.0, 20.0])
    xs = np.linspace(-0.2, 1.2, 15)
    q = QuestPlus(intensities=xs, parameters=dict(threshold=thresholds, slope=slopes, guess=0.25, lapse=0.02),
                  function="logistic", n_trials=25)
    rng = np.random.default_rng(1)
    shown, answers = [], []
    for _ in range(25):
        x = q.intensity
        exact = exact_posterior(shown, answers, thresholds, slopes)
        lc = np.array([[[0.25 + 0.73 / (1 + np.exp(-b * (xx - t))) for b in slopes] for t in thresholds] for xx in xs])
        assert x == xs[int(np.argmin(exact_expected_entropy(exact, lc)))]
        a = bool(rng.random() < 0.6)
        q.update(a)
        shown.append(x)
        answers.append(a)
        np.testing.assert_allclose(q.posterior[..., 0, 0], exact_posterior(shown, answers, thresholds, slopes),
                                   rtol=1e-9, atol=1e-14)


def test_norm_cdf_matches_questplus(questplus_class):
    means = np.linspace(-2, 2, 9)
    sds = np.array([0.5, 1.0, 2.0])
    xs = np.linspace(-3, 3, 13)
    ours = QuestPlus(intensities=xs, parameters=dict(mean=means, sd=sds, guess=0.0, lapse=0.01),
                     function="norm_cdf", n_trials=15)
    theirs = questplus_class(stim_domain=dict(intensity=xs),
                             param_domain=dict(mean=means, sd=sds, lower_asymptote=0.0, lapse_rate=0.01),
                             outcome_domain=dict(response=["Yes", "No"]), func="norm_cdf", stim_scale="linear")
    answers = [True, False, True, True, False, False, True, True, True, False, True, False, True, True, False]
    for a in answers:
        x = ours.intensity
        assert theirs.next_stim["intensity"] == pytest.approx(x, abs=1e-12)
        ours.update(a)
        theirs.update(stim=dict(intensity=theirs.next_stim["intensity"]), outcome=dict(response="Yes" if a else "No"))
    assert ours.estimate("mean")["mean"] == pytest.approx(theirs.param_estimate["mean"], rel=1e-9)


def test_state_roundtrip_with_random_selection():
    answers = [bool(i % 3) for i in range(30)]
    whole = watson_procedure(stim_selection="min_n_entropy", n_best=4, seed=9)
    part = watson_procedure(stim_selection="min_n_entropy", n_best=4, seed=9)
    for a in answers:
        whole.update(a)
    for a in answers[:11]:
        part.update(a)
    restored = procedure_from_dict(json.loads(json.dumps(part.to_dict())))
    np.testing.assert_array_equal(restored.posterior, part.posterior)
    for a in answers[11:]:
        restored.update(a)
    assert restored.intensities == whole.intensities
    np.testing.assert_array_equal(restored.posterior, whole.posterior)


def test_min_n_entropy_limits_repeats():
    q = watson_procedure(stim_selection="min_n_entropy", n_best=3, max_consecutive_reps=2, seed=2)
    for _ in range(30):
        q.update(True)
    shown = q.intensities
    assert not any(shown[i] == shown[i + 1] == shown[i + 2] for i in range(len(shown) - 2))


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(function="weibul"),
        dict(parameters=dict(threshold=[1.0], slope=1.0, guess=0.5)),
        dict(parameters=dict(threshold=[1.0], slope=1.0, guess=0.5, lapse=0.0, bias=1.0)),
        dict(stim_selection="max_entropy"),
        dict(n_trials=0),
        dict(intensities=[]),
    ],
)
def test_bad_set_up_raises(kwargs):
    base = dict(intensities=[1.0, 2.0], parameters=dict(threshold=[1.0, 2.0], slope=2.0, guess=0.5, lapse=0.0),
                function="weibull")
    base.update(kwargs)
    with pytest.raises(InputError):
        QuestPlus(**base)


def test_did_you_mean_for_function():
    with pytest.raises(InputError, match="did you mean 'weibull'"):
        psychometric.FUNCTIONS.get("weibul")


def test_a_registered_function_drives_quest_plus():
    from experiments.staircases.psychometric import PsychometricFunction, register

    def gumbel(x, threshold, slope, guess, lapse):
        return guess + (1 - guess - lapse) * (1 - np.exp(-np.exp(slope * (x - threshold))))

    register(PsychometricFunction("gumbel_test", ("threshold", "slope", "guess", "lapse"), gumbel, "threshold"))
    with pytest.raises(InputError, match="already registered"):
        register(PsychometricFunction("gumbel_test", ("threshold",), gumbel, "threshold"))
    q = QuestPlus(intensities=np.linspace(-2, 2, 21), parameters=dict(threshold=np.linspace(-1, 1, 11), slope=2.0,
                                                                       guess=0.5, lapse=0.01),
                  function="gumbel_test", n_trials=40)
    rng = np.random.default_rng(4)
    while not q.finished:
        p = float(gumbel(q.intensity, 0.4, 2.0, 0.5, 0.01))
        q.update(rng.random() < p)
    assert abs(q.threshold - 0.4) < 0.35
