"""hrc.prediction.LongTermPredictor (Algorithm 3), the adapter, the baselines, the simulated
data and the real-data reader."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hrc
from hrc.prediction import LongTermPredictor, dtw_duration, min_jerk, vector_field
from hrc.prediction.long_term import FutureAction
from hrc.sim import reaching

RATE = reaching.RATE


@pytest.fixture(scope="module")
def trials():
    rng = np.random.default_rng(7)
    return reaching.reaching_trials(rng, reaching.LAYOUT["home"], reaching.LAYOUT["cpu_fan"], 20, noise=0.0)


def test_a_trial_is_consistent(trials):
    tr = trials[0]
    # The noise-free path ends at the goal (closed-form displacement) and its speed crossing
    # below the end threshold (5 % of the peak speed, measured here on a fine grid) is the
    # duration; the speed stays below it afterwards.
    assert np.linalg.norm(tr.x_true[-1] - tr.goal) < 2e-3
    grid = np.linspace(0.0, 5.0, 50001)
    speed = np.linalg.norm(tr.model.evaluate(grid), axis=1)
    thr = reaching.END_FRACTION * speed.max()
    assert reaching.end_threshold(tr.model) == pytest.approx(thr, rel=1e-3)
    s = np.linalg.norm(tr.model.evaluate(np.array([tr.duration - 2e-3, tr.duration + 2e-3])), axis=1)
    assert s[0] >= thr > s[1]
    assert np.all(speed[grid > tr.duration + 2e-3] < thr)


def test_exact_model_with_goal_predicts_the_rest_of_the_trial(trials):
    """With the trial's own generating model and its goal, the prediction made half-way is the
    true future path (up to the adaptation's drift on noise-free samples)."""
    # The paper's end rule (0.1 mm/s, the predictor's default), so the hand is at rest at its end.
    tr = reaching.simulate_action(np.random.default_rng(7), reaching.LAYOUT["home"], reaching.LAYOUT["cpu_fan"], noise=0.0, threshold=reaching.THRESHOLD)
    pred = LongTermPredictor(tr.model, tr.goal, dt=1.0 / RATE)
    half = len(tr.t) // 2
    for t, x in zip(tr.t[: half + 1], tr.x[: half + 1]):
        traj, tf = pred.step(t, x)
    assert traj.ndim == 2 and traj.shape[1] == 3
    assert abs(tf - tr.duration) / tr.duration < 0.05
    assert np.linalg.norm(traj[-1] - tr.goal) < 5e-3
    times = pred.last.times
    future = tr.t > tr.t[half]
    est = np.array([np.interp(tr.t[future], times, traj[:, a], right=traj[-1, a]) for a in range(3)]).T
    assert np.linalg.norm(est - tr.x_true[future], axis=1).mean() < 5e-3


def test_goal_update_reaches_a_moved_goal(trials):
    """Task context: the goal-aware update (5.8-5.13) bends the offline model to a goal 5 cm
    away; without it (ours w/o context) the predicted end stays where the model ends."""
    tr = trials[1]
    goal = tr.goal + np.array([0.05, -0.03, 0.0])
    with_goal = LongTermPredictor(tr.model, goal, dt=1.0 / RATE)
    without = LongTermPredictor(tr.model, None, dt=1.0 / RATE)
    k = len(tr.t) // 3
    for t, x in zip(tr.t[: k + 1], tr.x[: k + 1]):
        a, _ = with_goal.step(t, x)
        b, _ = without.step(t, x)
    assert np.linalg.norm(a[-1] - goal) < 0.5 * np.linalg.norm(b[-1] - goal)


def test_future_actions_are_chained(trials):
    tr = trials[2]
    nxt = reaching.simulate_action(np.random.default_rng(1), tr.goal, tr.goal + [0.0, 0.2, 0.1], noise=0.0)
    pred = LongTermPredictor(tr.model, tr.goal, future=[(nxt.model, nxt.goal)], dt=1.0 / RATE)
    for t, x in zip(tr.t[:5], tr.x[:5]):
        traj, tf = pred.step(t, x)
    finals = pred.last.action_final_times
    assert len(finals) == 2 and finals[1] > finals[0] == tf
    assert np.all(np.diff(pred.last.times) > 0)
    assert np.linalg.norm(traj[-1] - nxt.goal) < 0.02


def test_future_action_settings_override_the_predictor(trials):
    """A future action ends by its own threshold: the unadapted future model's duration is its
    own stable crossing, computed here independently on a 1 ms grid."""
    tr = trials[2]
    nxt = reaching.simulate_action(np.random.default_rng(1), tr.goal, tr.goal + [0.0, 0.2, 0.1], noise=0.0, speed=0.7)
    thr = reaching.end_threshold(nxt.model)
    # No goal for the future action: its goal update would bend the model towards wherever the
    # current action's prediction ends (the test is about the end rule, not the goal).
    pred = LongTermPredictor(tr.model, tr.goal, future=[FutureAction(nxt.model, None, {"threshold": thr})], dt=1.0 / RATE)
    pred.step(tr.t[0], tr.x[0])
    finals = pred.last.action_final_times
    assert finals[1] - finals[0] == pytest.approx(reaching.final_time(nxt.model, threshold=thr), abs=2e-3)


def _scaled_trial(model: hrc.SigmaLognormal, c: float, rng: np.random.Generator, frac: float = 0.05):
    """A trial that is ``model`` time-scaled by ``c`` (beta = (c, 0, 1) on every component,
    exactly representable), with 1 mm noise; its end at ``frac`` of its own peak speed."""
    truth = model.adapted(np.tile([c, 0.0, 1.0], (3, 3)))
    T = reaching.final_time(truth, threshold=frac * reaching.peak_speed(truth))
    t = np.arange(int(T * RATE) + 1) / RATE
    x = np.array([truth.displacement(0.0, s) for s in t]) + rng.normal(0, 1e-3, (len(t), 3))
    return truth, T, t, x


@pytest.fixture(scope="module")
def offline(trials):
    from hrc.experiments.long_term import train_model

    return train_model(trials)


def test_sample_update_learns_a_time_scale(trials, offline):
    """Ours without task context (lines 8-11) on a trial 12 % slower than the offline model,
    with the prior learned from the training trials (which vary in speed): the recursive
    update (5.5)-(5.7) must move the duration towards the truth as samples arrive (the literal
    fixed-damping update kept it at the offline model's)."""
    from hrc.prediction.long_term import learn_prior

    rng = np.random.default_rng(3)
    truth, T, t, x = _scaled_trial(offline, 1.12, rng)
    offline_T = reaching.final_time(offline, threshold=0.05 * reaching.peak_speed(offline))
    info = learn_prior(offline, [(tr.t, tr.x) for tr in trials])
    pred = LongTermPredictor(offline, None, adapter={"threshold_fraction": 0.05}, dt=1.0 / RATE, prior_info=info)
    errs = []
    for k, (tk, xk) in enumerate(zip(t, x)):
        _, tf = pred.step(tk, xk)
        errs.append(abs(tf - T) / T)
    first = abs(offline_T - T) / T
    assert first > 0.08
    k60 = int(0.6 * len(t))
    # Not all the way: the offline fit's late components are not the generating strokes, and
    # a learned prior from 20 trials leaves their factors loosely tied to the primary's.
    assert max(errs[k60:]) < 0.85 * first
    assert np.mean(errs[k60:]) < 0.75 * first


def test_velocity_of_a_difference_quotient_belongs_to_the_interval_midpoint(offline):
    """Line 3's (x_k - x_{k-1})/δT is the mean velocity of the last interval: fed a noise-free
    trial of the offline model itself, the adaptation must stay at the identity (oracle: the
    trial's own factors); read at t_k it lags by half a sample and drifts."""
    rng = np.random.default_rng(5)
    _, T, t, x = _scaled_trial(offline, 1.0, rng)
    x = np.array([offline.displacement(0.0, s) for s in t])  # noise-free
    pred = LongTermPredictor(offline, None, adapter={"threshold_fraction": 0.05}, dt=1.0 / RATE)
    lagged = hrc.LognormalAdapter(offline, threshold_fraction=0.05)
    for k, (tk, xk) in enumerate(zip(t, x)):
        _, tf = pred.step(tk, xk)
        if k:
            lagged.step(tk, (xk - x[k - 1]) * RATE)
    ident = np.tile([1.0, 0.0, 1.0], (3, 3))
    assert np.abs(pred.adapter.beta - ident).max() < 0.02
    assert abs(tf - T) / T < 0.01
    assert np.abs(lagged.beta - ident).max() > 2 * np.abs(pred.adapter.beta - ident).max()


def test_recursive_update_matches_the_batch_least_squares(offline):
    """The information-form update is the linearized minimizer of
    Σ_i e_i² + Σ_j λ_j (β_j - β⁰_j)² over the samples so far: its cost must be within 5 % of
    scipy's batch least_squares optimum of the same cost."""
    from scipy.optimize import least_squares

    rng = np.random.default_rng(4)
    _, _, t, x = _scaled_trial(offline, 0.92, rng)
    k = int(0.6 * len(t))
    lam = (1.0, 10.0, 0.1)
    ad = hrc.LognormalAdapter(offline, lam=lam)
    v = np.diff(x[: k + 1], axis=0) * RATE
    for tk, vk in zip(t[1 : k + 1], v):
        ad.update_sample(tk, vk)
    ident = np.tile([1.0, 0.0, 1.0], 3)
    w = np.sqrt(np.tile(lam, 3))

    def res(b):
        B = b.reshape(3, 9)
        r = (offline.adapted(B).evaluate(t[1 : k + 1]) - v).ravel()
        return np.concatenate([r, (w * (B - ident)).ravel()])

    best = least_squares(res, np.tile(ident, 3)).cost
    ours = 0.5 * float(np.sum(res(ad.beta.ravel()) ** 2))
    assert ours <= 1.05 * best + 1e-12


def test_end_at_a_fraction_of_the_adapted_peak(offline):
    """threshold_fraction: the final time is the stable crossing of that fraction of the
    adapted model's own peak speed (oracle: a 1 ms grid in Python)."""
    ad = hrc.LognormalAdapter(offline, threshold_fraction=0.05)
    oracle = reaching.final_time(offline, threshold=0.05 * reaching.peak_speed(offline))
    assert ad.final_time(0.0) == pytest.approx(oracle, abs=2e-3)
    slower = offline.adapted(np.tile([1.2, 0.0, 1.0], (3, 3)))
    ad2 = hrc.LognormalAdapter(slower, threshold_fraction=0.05)
    assert ad2.final_time(0.0) == pytest.approx(reaching.final_time(slower, threshold=0.05 * reaching.peak_speed(slower)), abs=2e-3)


def test_learned_prior_is_symmetric_positive_definite(trials, offline):
    from hrc.prediction.long_term import learn_prior

    info = learn_prior(offline, [(tr.t, tr.x) for tr in trials])
    assert info.shape == (3, 9, 9)
    for a in info:
        assert np.allclose(a, a.T)
        assert np.linalg.eigvalsh(a).min() > 0
    ad = hrc.LognormalAdapter(offline)
    ad.set_prior_info(info)
    with pytest.raises(hrc.HrcError):
        learn_prior(offline, [(trials[0].t, trials[0].x)])


def test_set_prior_info_bad_input(offline):
    ad = hrc.LognormalAdapter(offline)
    good = np.tile(np.eye(9), (3, 1, 1))
    ad.set_prior_info(good)
    with pytest.raises(hrc.HrcError):
        ad.set_prior_info(np.eye(9))  # one axis only
    bad = good.copy()
    bad[1, 0, 1] = 0.5  # not symmetric
    with pytest.raises(hrc.HrcError):
        ad.set_prior_info(bad)
    bad = good.copy()
    bad[2] = -np.eye(9)  # not positive definite
    with pytest.raises(hrc.HrcError):
        ad.set_prior_info(bad)
    bad = good.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(hrc.HrcError):
        ad.set_prior_info(bad)
    with pytest.raises(hrc.HrcError):
        hrc.LognormalAdapter(offline, threshold_fraction=1.5)
    with pytest.raises(hrc.HrcError):
        hrc.LognormalAdapter(offline, forget=0.0)
    with pytest.raises(hrc.HrcError):
        hrc.LognormalAdapter(offline, goal_scale=-1.0)


def test_restart_keeps_beta(offline):
    ad = hrc.LognormalAdapter(offline)
    for tk in (0.2, 0.25, 0.3):
        ad.update_sample(tk, 1.1 * ad.velocity(tk)[0])
    b = ad.beta.copy()
    ad.restart()
    assert np.array_equal(ad.beta, b)
    ad.reset()
    assert np.array_equal(ad.beta, np.tile([1.0, 0.0, 1.0], (3, 3)))


def test_adapter_bad_input():
    m = hrc.SigmaLognormal(np.tile(np.array([[0.1, -0.05, -1.0, 0.3]] * 3), (3, 1, 1)))
    ad = hrc.LognormalAdapter(m)
    with pytest.raises(hrc.HrcError):
        ad.update_sample(0.1, [0.0, np.nan, 0.0])
    with pytest.raises(hrc.HrcError):
        ad.update_goal(0.1, [0.0, 0.0, 0.0], [1.0, 2.0])
    with pytest.raises(hrc.HrcError):
        hrc.LognormalAdapter(m, lam=(0.0, 1.0, 1.0))
    with pytest.raises(hrc.HrcError):
        hrc.LognormalAdapter(hrc.SigmaLognormal(np.array([[0.1, -0.05, -1.0, 0.3]])))


@pytest.mark.parametrize("name", ["iters_goal", "iters_sample"])
def test_adapter_iteration_counts_are_bounded(name):
    # 2**64 saturated to usize::MAX and was accepted: the goal update then iterated for as
    # long as its cost kept falling, on some inputs for ever (a hang of update_goal/step).
    m = hrc.SigmaLognormal(np.tile(np.array([[0.1, -0.05, -1.0, 0.3]] * 3), (3, 1, 1)))
    for n in (1001, 10**6, 2**63, 2**64):
        with pytest.raises(hrc.InvalidArgumentError, match=name):
            hrc.LognormalAdapter(m, **{name: n})
    ad = hrc.LognormalAdapter(m, **{name: 1000})
    assert np.isfinite(ad.step(0.1, [0.01, 0.0, 0.0], [0.1, 0.0, 0.0]))


@pytest.mark.parametrize("name", ["lam", "lam_goal", "gamma", "prior"])
def test_adapter_weights_of_the_wrong_length_are_shape_errors(name):
    # A 2- or 4-tuple was pyo3's ValueError, not an hrc error.
    m = hrc.SigmaLognormal(np.tile(np.array([[0.1, -0.05, -1.0, 0.3]] * 3), (3, 1, 1)))
    for value in ((1.0, 2.0), (1.0, 2.0, 3.0, 4.0), ()):
        with pytest.raises(hrc.ShapeError, match="3 floats"):
            hrc.LognormalAdapter(m, **{name: value})
    # Text was pyo3's TypeError, True inside the tuple read as 1.0.
    with pytest.raises(hrc.ShapeError, match="expected a tuple of 3 floats, got str"):
        hrc.LognormalAdapter(m, **{name: "abc"})
    for bad, element in (((1.0, "2", 3.0), 1), ((True, 2.0, 3.0), 0), ((1.0, 2.0, 3j), 2)):
        with pytest.raises(hrc.ShapeError, match=f"tuple of 3 floats, element {element}: expected one real number"):
            hrc.LognormalAdapter(m, **{name: bad})
    d = [0.01, 0.0, 0.0]
    for same in ([1.0, 2.0, 3.0], (1, 2, np.float64(3.0)), (np.float32(1.0), np.int64(2), 3.0)):
        a, b = hrc.LognormalAdapter(m, **{name: (1.0, 2.0, 3.0)}), hrc.LognormalAdapter(m, **{name: same})
        assert a.step(0.2, d, [0.1, 0.0, 0.0]) == b.step(0.2, d, [0.1, 0.0, 0.0])
        assert np.array_equal(a.beta, b.beta)


def test_predictor_bad_input(trials):
    tr = trials[3]
    pred = LongTermPredictor(tr.model, tr.goal)
    pred.step(0.0, tr.x[0])
    with pytest.raises(hrc.HrcError, match="strictly increasing"):
        pred.step(0.0, tr.x[1])
    with pytest.raises(hrc.HrcError):
        pred.step(0.1, [np.inf, 0.0, 0.0])
    with pytest.raises(hrc.HrcError):
        pred.step(0.1, [0.0, 0.0])
    with pytest.raises(hrc.HrcError, match="goal"):
        LongTermPredictor(tr.model, tr.x[0]).step(0.0, tr.x[0])
    with pytest.raises(hrc.HrcError):
        LongTermPredictor(tr.model, [np.nan, 0.0, 0.0])


@settings(max_examples=30, deadline=None)
@given(
    st.lists(st.tuples(st.floats(0.001, 0.2), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)), min_size=3, max_size=12),
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)),
)
def test_no_nan_from_finite_samples(samples, goal):
    m = hrc.SigmaLognormal(np.array([[[0.2, -0.05, -1.0, 0.3], [0.02, -0.03, -0.5, 0.2], [0.01, -0.04, -0.2, 0.15]]] * 3))
    pred = LongTermPredictor(m, np.array(goal) + 2.0)  # never equal to a sample
    t = 0.0
    for dt, *x in samples:
        t += dt
        traj, tf = pred.step(t, x)
        assert np.all(np.isfinite(traj)) and np.isfinite(tf)


def test_min_jerk_search_recovers_the_duration():
    t = np.linspace(0, 0.5, 16)
    g = np.array([0.3, -0.1, 0.05])
    x = min_jerk.shape(t / 0.9)[:, None] * g
    assert min_jerk.search_duration(t, x, g) == pytest.approx(0.9, abs=2e-3)


def test_dtw_duration_on_a_time_scaled_template(trials):
    ref = [(tr.t, tr.x_true) for tr in trials[:5]]
    est = dtw_duration.DtwDuration(ref, 1.0 / RATE)
    tr = trials[5]
    k = len(tr.t) // 2
    _, pos, T = est.predict(tr.t[: k + 1], tr.x_true[: k + 1], 1.0 / RATE)
    assert 0.5 * tr.duration < T < 2.0 * tr.duration
    assert pos.shape[1] == 3


def test_vector_field_moves_towards_the_goal(trials):
    vf = vector_field.VectorField([(tr.t, tr.x_true, tr.goal) for tr in trials[:10]])
    tr = trials[10]
    k = len(tr.t) // 4
    _, pos, _ = vf.predict(tr.t[: k + 1], tr.x_true[: k + 1], tr.goal, 1.0 / RATE)
    assert np.linalg.norm(pos[-1] - tr.goal) < np.linalg.norm(tr.x_true[k] - tr.goal)


def test_real_reach_to_grasp_reader(real_data):
    path = real_data / "human_motion" / "kinesis_reach_to_grasp" / "rtgData.txt"
    trials = reaching.read_reach_to_grasp(path)
    assert len(trials) == 45
    rates = [1.0 / np.median(np.diff(tr.t)) for tr in trials]
    assert 75 < np.median(rates) < 95
    for tr in trials:
        assert np.all(np.diff(tr.t) > 0)
        assert np.all(np.abs(tr.x) < 2.0)  # metres, not millimetres
        assert np.linalg.norm(tr.x[-1] - tr.x[0]) > 0.02


def test_reader_missing_file(tmp_path):
    with pytest.raises(hrc.HrcError):
        reaching.read_reach_to_grasp(tmp_path / "nope.txt")


def test_distance_end_is_where_the_trajectory_covers_the_fraction(trials):
    # Oracle: a fine scan of the adapter's own closed-form displacement from the action start.
    model = trials[0].model
    q = 0.97
    ad = hrc.LognormalAdapter(model, distance_fraction=q)
    grid = np.linspace(0.0, 5.0, 50001)
    cover = np.linalg.norm(ad.displacement(0.0, grid), axis=1)
    total = np.linalg.norm(ad.displacement(0.0, np.array([60.0]))[0])
    expect = grid[np.nonzero(cover >= q * total)[0][0]]
    assert ad.final_time(0.0) == pytest.approx(expect, abs=2e-4)
    # Under the goal update the goal sits at t_f: the trajectory reaches it there.
    pred = LongTermPredictor(model, trials[0].goal, adapter={"distance_fraction": q, "threshold": 0.01}, dt=1 / RATE)
    for t, x in zip(trials[0].t[:10], trials[0].x[:10]):
        pred.step(t, x)
    assert np.linalg.norm(pred.last.positions[len(pred.last.times[pred.last.times <= pred.last.final_time]) - 1] - trials[0].goal) < 0.02
    for bad in (1.0, -0.1, float("nan")):
        with pytest.raises(ValueError):
            hrc.LognormalAdapter(model, distance_fraction=bad)


def _three_axis():
    return hrc.SigmaLognormal(np.array([[[0.2, -0.05, -1.0, 0.3], [0.02, -0.03, -0.5, 0.2], [0.01, -0.04, -0.2, 0.15]]] * 3))


def test_refused_prior_info_changes_no_axis():
    """A bad third axis used to leave the first two replaced: the adapter then differed from
    one that never saw the call (the oracle here)."""
    m = _three_axis()
    ad, fresh = hrc.LognormalAdapter(m), hrc.LognormalAdapter(m)
    info = np.tile(50.0 * np.eye(9), (3, 1, 1))
    info[2] = -np.eye(9)
    with pytest.raises(hrc.HrcError, match="positive definite"):
        ad.set_prior_info(info)
    for a in (ad, fresh):
        a.update_sample(0.3, [1.0, 1.0, 1.0])
    assert np.array_equal(ad.beta, fresh.beta)


def test_refused_sample_leaves_the_predictor_unchanged():
    """A sample refused by step (goal at the start, a velocity that overflows) used to store
    its start time or time stamp first; the next samples then gave another prediction than a
    predictor that never saw it (the oracle here)."""
    m = _three_axis()
    goal = np.array([0.3, 0.2, 0.1])
    pred = LongTermPredictor(m, goal, dt=1.0 / RATE)
    with pytest.raises(hrc.HrcError, match="goal"):
        pred.step(5.0, goal)
    assert pred.start_time is None
    fresh = LongTermPredictor(m, goal, dt=1.0 / RATE)
    x0, x1 = np.zeros(3), np.array([0.001, 0.002, 0.0])
    pred.step(0.0, x0)
    fresh.step(0.0, x0)
    with pytest.raises(hrc.NumericalError, match="overflows"):
        pred.step(1e-310, x0 + 1.0)
    a, tf_a = pred.step(1.0 / RATE, x1)
    b, tf_b = fresh.step(1.0 / RATE, x1)
    assert tf_a == tf_b and np.array_equal(a, b)
    assert np.array_equal(pred.adapter.beta, fresh.adapter.beta)


def test_bad_future_goal_and_reset_time_are_refused_up_front():
    """A FutureAction with a NaN goal was accepted and raised only inside step, after the
    current action had taken the sample; reset(start_time=nan) was accepted and every later
    step raised 't must be finite'. Both are refused where they are given, changing nothing."""
    m = _three_axis()
    with pytest.raises(hrc.HrcError, match="future goal"):
        LongTermPredictor(m, [0.3, 0.2, 0.1], future=[FutureAction(m, np.array([np.nan, 0.0, 0.0]))])
    pred = LongTermPredictor(m, [0.3, 0.2, 0.1], start_time=1.0)
    with pytest.raises(hrc.HrcError, match="start_time"):
        pred.reset(start_time=float("nan"))
    assert pred.start_time == 1.0
    _, tf = pred.step(1.0, np.zeros(3))
    assert np.isfinite(tf)


def test_learn_prior_refuses_actions_without_a_velocity():
    """Trials of one sample have no velocity residual: learn_prior returned NaN silently."""
    from hrc.prediction.long_term import fit_beta, learn_prior

    m = _three_axis()
    with pytest.raises(hrc.HrcError, match="T >= 2"):
        learn_prior(m, [(np.array([0.0]), np.zeros((1, 3)))] * 3)
    with pytest.raises(hrc.HrcError, match="strictly increasing"):
        fit_beta(m, np.array([0.0, 0.1, 0.1]), np.zeros((3, 3)))
    with pytest.raises(hrc.HrcError, match="shape"):
        fit_beta(m, np.array([0.0, 0.1, 0.2]), np.zeros((3, 2)))


@pytest.mark.parametrize("dt, t_end", [(0.0, 0.2), (-0.01, 0.2), (float("nan"), 0.2), (1e-12, 0.2), (0.03, 1e15)])
def test_vector_field_refuses_a_step_that_cannot_advance(dt, t_end):
    """dt <= 0, NaN, too many steps for the horizon, or below the resolution of the time
    stamps (1e15 s + 0.03 s == 1e15 s): the Euler loop never ended."""
    t = np.linspace(0.0, 1.0, 31)
    x = np.c_[t, t, t] * 0.3
    vf = vector_field.VectorField([(t, x, x[-1])])
    tq = t[:5] - t[4] + t_end
    with pytest.raises(hrc.InvalidArgumentError, match="dt"):
        vf.predict(tq, x[:5], x[-1], dt)


def test_vector_field_refuses_bad_training_data():
    """bandwidth = 0 made every kernel weight NaN and the field silently zero (a prediction
    that never moves); no trials, a trial of one sample or repeated times raised numpy's
    errors or divided by zero."""
    t = np.linspace(0.0, 1.0, 31)
    x = np.c_[t, t, t] * 0.3
    for kw in ({"bandwidth": 0.0}, {"bandwidth": float("nan")}, {"threshold": -1.0}):
        with pytest.raises(hrc.InvalidArgumentError):
            vector_field.VectorField([(t, x, x[-1])], **kw)
    with pytest.raises(hrc.HrcError):
        vector_field.VectorField([])
    with pytest.raises(hrc.HrcError):
        vector_field.VectorField([(t[:1], x[:1], x[-1])])
    with pytest.raises(hrc.HrcError, match="strictly increasing"):
        vector_field.VectorField([(np.r_[t[:3], t[2:]], np.r_[x[:3], x[2:]], x[-1])])
    # A NaN current position was integrated into a NaN trajectory.
    vf = vector_field.VectorField([(t, x, x[-1])])
    bad = x[:5].copy()
    bad[-1, 0] = np.nan
    with pytest.raises(hrc.NonFiniteError):
        vf.predict(t[:5], bad, x[-1], 1.0 / 30)


def test_min_jerk_refuses_bad_samples():
    """No samples raised IndexError and a NaN position returned a duration silently."""
    g = np.array([0.3, -0.1, 0.05])
    with pytest.raises(hrc.HrcError):
        min_jerk.search_duration(np.array([]), np.zeros((0, 3)), g)
    t = np.linspace(0, 0.5, 16)
    x = min_jerk.shape(t / 0.9)[:, None] * g
    bad = x.copy()
    bad[3, 0] = np.nan
    with pytest.raises(hrc.NonFiniteError):
        min_jerk.search_duration(t, bad, g)
    with pytest.raises(hrc.HrcError):
        min_jerk.search_duration(t, x[:, :2], g)
    with pytest.raises(hrc.InvalidArgumentError):
        min_jerk.predict(t, x, g, 0.0)
    # An empty search range (argmin of nothing: numpy's ValueError) and a huge one.
    with pytest.raises(hrc.InvalidArgumentError, match="range"):
        min_jerk.search_duration(t, x, g, t_max=1.0, t_min=5.0)
    with pytest.raises(hrc.InvalidArgumentError, match="range"):
        min_jerk.search_duration(t, x, g, t_max=1e12)


def test_final_time_at_huge_time_stamps_ends():
    """A model in absolute time (t0 = 1e16 s, where one ulp is 2 s and the 1 ms backward scan
    stood still): final_time and step hung with the GIL held. They now end inside
    [t, t + horizon] at a time whose speed is below the threshold."""
    m = hrc.SigmaLognormal(np.array([[[0.3, 1e16, -1.0, 0.3]]] * 3))
    for kw in ({}, {"distance_fraction": 0.9}):
        ad = hrc.LognormalAdapter(m, **kw)
        for t in (1e16, 1e16 + 2.0, 1e16 + 4.0):
            for tf in (ad.final_time(t), ad.step(t, [0.1, 0.1, 0.1], [0.1, 0.1, 0.1])):
                assert t <= tf <= t + 10.0
                assert np.linalg.norm(ad.velocity(tf)[0]) < 1e-4 or kw


def test_adapter_of_too_many_components_is_refused():
    """10**5 components per axis (a 10 MB model) asked for a dense 720 GB curvature and
    aborted the process; more than 100 are refused."""
    big = hrc.SigmaLognormal(np.tile([0.01, -0.05, -1.0, 0.3], (3, 10**5, 1)))
    with pytest.raises(hrc.InvalidArgumentError, match="components"):
        hrc.LognormalAdapter(big)
    with pytest.raises(hrc.InvalidArgumentError, match="components"):
        LongTermPredictor(big)


def test_step_whose_future_prediction_overflows_changes_nothing():
    """A future model whose trajectory overflows raised NumericalError after the current
    adapter had taken the sample (and the start time and last sample were stored): the next
    samples then differed from a predictor that never saw the call (the oracle here)."""
    m = _three_axis()
    huge = hrc.SigmaLognormal(np.array([[[1e308, -0.05, -1.0, 0.3], [1e308, -0.03, -0.5, 0.2], [1e308, -0.04, -0.2, 0.15]]] * 3))
    goal = np.array([0.3, 0.2, 0.1])
    x0, x1 = np.zeros(3), np.array([0.001, 0.002, 0.0])
    for future_goal in (None, goal + 1.0):
        pred = LongTermPredictor(m, goal, future=[(huge, future_goal)], dt=1.0 / RATE)
        fresh = LongTermPredictor(m, goal, dt=1.0 / RATE)
        with pytest.raises(hrc.NumericalError, match="overflows"):
            pred.step(0.0, x0)
        assert pred.start_time is None and pred.last is None
        assert np.array_equal(pred.adapter.beta, fresh.adapter.beta)
        pred.future, pred._future_adapters = [], []  # drop the bad future: now it must agree
        for t, x in ((0.0, x0), (1.0 / RATE, x1)):
            a, tf_a = pred.step(t, x)
            b, tf_b = fresh.step(t, x)
            assert tf_a == tf_b and np.array_equal(a, b)
        assert np.array_equal(pred.adapter.beta, fresh.adapter.beta)


def test_adapter_copy_is_independent():
    import copy

    m = _three_axis()
    ad = hrc.LognormalAdapter(m)
    ad.update_sample(0.3, [1.0, 1.0, 1.0])
    for c in (ad.copy(), copy.copy(ad), copy.deepcopy(ad)):
        assert np.array_equal(c.beta, ad.beta)
        c.update_sample(0.4, [2.0, 2.0, 2.0])
        assert not np.array_equal(c.beta, ad.beta)
    # The copy carries the whole state (curvature too): the same next sample gives the same beta.
    c = ad.copy()
    for a in (ad, c):
        a.update_sample(0.5, [0.5, 0.5, 0.5])
    assert np.array_equal(c.beta, ad.beta)


def test_a_position_buffer_refilled_in_place_gives_the_same_predictions():
    """A caller that reuses one array per frame (refilled in place) must get what fresh arrays
    give. The predictor kept the caller's float64 array as its last sample, so the next
    velocity (x - x_prev)/dt was 0 at every step; the goal and a FutureAction's goal were the
    caller's arrays too."""
    rng = np.random.default_rng(3)
    tr = reaching.simulate_action(rng, reaching.LAYOUT["home"], reaching.LAYOUT["cpu_fan"], noise=0.0)
    nxt = reaching.simulate_action(rng, reaching.LAYOUT["cpu_fan"], reaching.LAYOUT["home"], noise=0.0)

    def run(reuse: bool):
        goal, nxt_goal = np.array(tr.goal, dtype=float), np.array(nxt.goal, dtype=float)
        future = FutureAction(nxt.model, nxt_goal)
        pred = LongTermPredictor(tr.model, goal, future=[future], dt=1.0 / RATE)
        if reuse:  # the caller's arrays moved after construction: must not reach the predictor
            goal[:] = 0.0
            future.goal[:] = 0.0
        buf = np.empty(3)
        out = []
        for t, x in list(zip(tr.t, tr.x))[:20]:
            if reuse:
                buf[:] = x
                traj, tf = pred.step(t, buf)
            else:
                traj, tf = pred.step(t, np.array(x))
            out.append((traj.copy(), tf))
        return out

    fresh, reused = run(False), run(True)
    for (a, ta), (b, tb) in zip(fresh, reused):
        np.testing.assert_array_equal(a, b)
        assert ta == tb
