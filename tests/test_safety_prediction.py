"""The chapter-4 predictor inside the §4.4.6 scenario (hrc.sim.safety_prediction) and the
safety experiment's results.json contract."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hrc import HrcError, InvalidArgumentError, ShapeError
from hrc.safety import lrmate200id7l
from hrc.sim.safety_scenario import ConstantVelocityPredictor, Scenario, TrialRecord


class _Recorder:
    """A stateful stand-in predictor that records what the scenario hands it."""

    def __init__(self, horizon: int) -> None:
        self.cv = ConstantVelocityPredictor(horizon=horizon)
        self.calls: list[np.ndarray] = []
        self.trials = 0

    def new_trial(self) -> None:
        self.trials += 1

    def predict(self, history: np.ndarray, dt: float):
        self.calls.append(np.array(history[-1]))
        return self.cv.predict(history, dt)


def test_the_scenario_feeds_every_perceived_sample_once_in_order():
    sc = Scenario(lrmate200id7l())
    rec = _Recorder(sc.cfg.latency_steps + sc.cfg.future_steps)
    sc.predictor = rec
    record = TrialRecord()
    rng = np.random.default_rng(np.random.SeedSequence([5, 2, 0]))
    res = sc.trial(rng, aggressive=False, use_prediction=True, record=record)
    seen = record.perceived
    assert rec.trials == 1
    assert len(seen) == res.steps  # no contact: every step perceived
    # the controller sees the sample latency_steps old: samples 0 .. T-1-latency, each once
    expected = np.array(seen[: res.steps - sc.cfg.latency_steps])
    np.testing.assert_array_equal(np.array(rec.calls), expected)
    # without prediction the predictor is neither told nor asked
    sc.trial(np.random.default_rng(1), aggressive=False, use_prediction=False)
    assert rec.trials == 1 and len(rec.calls) == len(expected)


def test_trial_record_scores_predictions_against_the_true_hand():
    """Closed form: a prediction offset by δ along x with covariance σ² I has error δ and
    squared Mahalanobis distance δ²/σ² at every step; one whose horizon outruns the trial is
    not scored."""
    truth = [np.array([0.1 * k, 0.0, 1.0]) for k in range(10)]
    rec = TrialRecord(truth=truth, perceived=list(truth))
    m, delta, sigma = 4, 0.02, 0.01
    for k0 in (0, 5, 6):  # k0 + m = 4, 9 (< 10: scored), 10 (outruns the trial)
        mean = np.array(truth[k0 + 1 : k0 + 1 + m] + [truth[-1]] * m)[:m] + [delta, 0.0, 0.0]
        rec.predictions.append((k0, mean, sigma**2 * np.eye(3 * m)))
    e, d2 = rec.prediction_errors()
    assert e.shape == (2, m, 3) and d2.shape == (2, m)
    np.testing.assert_allclose(e[..., 0], delta, atol=1e-15)
    np.testing.assert_allclose(e[..., 1:], 0.0, atol=1e-15)
    np.testing.assert_allclose(d2, (delta / sigma) ** 2, rtol=1e-12)
    e0, d0 = TrialRecord(truth=truth).prediction_errors()
    assert e0.shape[0] == 0 and d0.shape[0] == 0


def test_a_stateless_predictor_gives_the_same_trial_as_before_the_cache():
    """Calling the constant-velocity predictor once per new sample (cached in between) is the
    same trial as calling it every step: its output depends on the history alone."""

    class EveryStep(ConstantVelocityPredictor):
        pass

    sc = Scenario(lrmate200id7l())
    rng = lambda: np.random.default_rng(np.random.SeedSequence([5, 1, 3]))  # noqa: E731
    a = sc.trial(rng(), aggressive=True, use_prediction=True)
    sc2 = Scenario(lrmate200id7l(), predictor=EveryStep(horizon=sc.cfg.latency_steps + sc.cfg.future_steps,
                                                        noise=sc.cfg.noise))
    assert sc2.trial(rng(), aggressive=True, use_prediction=True) == a


@pytest.fixture(scope="module")
def trained():
    pytest.importorskip("torch")
    import torch

    from hrc.sim.safety_prediction import LearnedPredictorConfig, train_hand_predictor

    torch.set_num_threads(1)
    sc = Scenario(lrmate200id7l())
    cfg = LearnedPredictorConfig(epochs=8, train_trials=(12, 6), validation_trials=(8, 4), seed=11)
    pred, summary = train_hand_predictor(sc, cfg)
    return sc, pred, summary


@pytest.mark.slow
def test_the_learned_predictor_beats_holding_still_and_is_calibrated_out_of_sample(trained):
    from hrc.prediction.calibration import chi2_3_quantile, horizon_distances
    from hrc.sim.safety_prediction import hand_tracks

    sc, pred, summary = trained
    m = sc.cfg.latency_steps + sc.cfg.future_steps
    assert pred.horizon == m and pred.predictor.past == 8
    assert summary.validation_coverage95 == pytest.approx(0.95, abs=0.01)  # κ's definition
    # fresh tracks from seeds neither training nor validation used
    test = [(0, t) for t in hand_tracks(sc, 99, 8, 4)]
    net = pred.predictor
    hold, errs = [], []
    from hrc.prediction.calibration import scored_steps

    for (mean, _), future in scored_steps(net, test):
        errs.append(np.mean((mean - future) ** 2))
    for _, traj in test:
        for k in range(7, len(traj) - m):
            hold.append(np.mean((traj[k + 1 : k + 1 + m] - traj[k]) ** 2))
    assert np.mean(errs) < 0.5 * np.mean(hold)
    d2 = horizon_distances(net, test)
    coverage = float(np.mean(d2 <= chi2_3_quantile(0.95)))
    assert 0.85 <= coverage <= 0.995, coverage


def test_the_adapter_rejects_what_it_cannot_predict(trained):
    from hrc.sim.safety_prediction import AdaptiveHandPredictor

    sc, pred, _ = trained
    dt = sc.cfg.dt
    with pytest.raises(InvalidArgumentError, match="trained at"):
        pred.predict(np.zeros((3, 3)), 2 * dt)
    with pytest.raises(ShapeError, match=r"\(T, 3\)"):
        pred.predict(np.zeros((3, 2)), dt)
    with pytest.raises(ShapeError):
        pred.predict(np.zeros((0, 3)), dt)
    with pytest.raises(HrcError):
        pred.predict(np.array([[0.0, np.nan, 0.0]]), dt)
    with pytest.raises(InvalidArgumentError, match="dt"):
        AdaptiveHandPredictor(pred.predictor, 0.0)
    mean, cov = pred.predict(np.array([[0.7, 0.0, 0.2]]), dt)
    assert mean.shape == (pred.horizon, 3) and cov.shape == (3 * pred.horizon, 3 * pred.horizon)


@pytest.mark.slow
def test_safety_experiment_contract(tmp_path):
    pytest.importorskip("scipy")
    pytest.importorskip("matplotlib")
    from hrc.experiments import run_experiment

    res = run_experiment("safety", tmp_path, quick=True)
    m = res["measured"]
    arms = {"with_prediction", "with_constant_velocity", "without_prediction"}
    assert set(m["collisions"]) == arms | {"trials"}
    assert all(0 <= m["collisions"][a] <= m["collisions"]["trials"] for a in arms)
    for key in ("min_distance_cm", "min_skeleton_distance_cm", "aggressive_min_distance_cm"):
        assert set(m[key]) == arms
        assert all(len(v) == 2 and v[1] >= 0 for v in m[key].values())
    assert set(m["normal_collisions"]) == arms
    for kind in ("aggressive", "normal"):
        q = m["in_loop_prediction"][kind]
        assert set(q) == {"with_prediction", "with_constant_velocity"}
        for v in q.values():
            assert v["predictions"] > 0 and v["msee_cm2"] > 0 and 0.0 <= v["coverage95"] <= 1.0
            assert len(v["coverage95_by_step"]) == 13
    t = m["predictor_training"]
    assert t["validation_msee_cm2"]["rls_paa"] < t["validation_msee_cm2"]["hold"]
    assert t["covariance_scale"] > 0 and t["init_gain"] > 0
    assert json.loads((tmp_path / "safety" / "results.json").read_text()) == res
    report = (tmp_path / "safety" / "report.md").read_text()
    assert f"{m['collisions']['with_prediction']}/{m['collisions']['trials']}" in report


@pytest.mark.parametrize("kwargs, error, msg", [
    ({"past": 0}, InvalidArgumentError, r"past: expected an integer in \[1, 1000000\], got 0"),
    ({"epochs": 2.5}, InvalidArgumentError, "epochs: expected an integer"),
    ({"lr": -1e-3}, InvalidArgumentError, "lr: expected a finite number > 0"),
    ({"lr": "1e-3"}, ShapeError, "lr: expected"),
    ({"forgetting": 1.5}, InvalidArgumentError, r"forgetting: expected a factor in \(0, 1\]"),
    ({"train_trials": (0, 0)}, InvalidArgumentError, "train_trials: expected at least one trial"),
    ({"validation_trials": 5}, InvalidArgumentError, r"validation_trials: expected \(aggressive, normal\) trial counts"),
    ({"validation_trials": (-1, 2)}, InvalidArgumentError, "validation_trials: expected an integer"),
    ({"init_gain_grid": ()}, InvalidArgumentError, "init_gain_grid: expected one or more initial gains"),
    ({"init_gain_grid": (10.0, 0.0)}, InvalidArgumentError, "init_gain_grid: expected a finite number > 0, got 0.0"),
    ({"seed": -1}, InvalidArgumentError, "seed: expected an integer >= 0, got -1"),
    ({"seed": True}, InvalidArgumentError, "seed: expected an integer >= 0, got bool True"),
])
def test_learned_predictor_config_is_checked_when_built(kwargs, error, msg):
    """train_trials=(0, 0) or an empty gain grid failed only after minutes of simulated
    training tracks (or at min() of an empty dict); the rest inside torch or the predictor."""
    from hrc.sim.safety_prediction import LearnedPredictorConfig

    with pytest.raises(error, match=msg):
        LearnedPredictorConfig(**kwargs)


def test_learned_predictor_config_reads_numpy_and_lists_as_the_defaults():
    from hrc.sim.safety_prediction import LearnedPredictorConfig, train_hand_predictor

    same = LearnedPredictorConfig(past=np.int64(8), lr=np.float64(1e-3), train_trials=[60, 30],
                                  init_gain_grid=[1000, 10, 0.1, 0.01, 0.001, 0.0001], seed=2**40)
    assert same == LearnedPredictorConfig(seed=2**40) and same.train_trials == (60, 30)
    assert all(type(g) is float for g in same.init_gain_grid)
    with pytest.raises(InvalidArgumentError, match="scenario: expected a Scenario, got NoneType"):
        train_hand_predictor(None)
    with pytest.raises(InvalidArgumentError, match="config: expected a LearnedPredictorConfig or None, got dict"):
        train_hand_predictor(Scenario(lrmate200id7l()), {"epochs": 1})
