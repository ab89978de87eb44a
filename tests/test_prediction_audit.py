"""Regression tests of an audit of the prediction baselines and the short-term predictor's
public helpers: DtwDuration (a one-sample template, the duration at the action start,
negative times), VectorField (kernel weights at any bandwidth), min_jerk (t_max honoured, no
numpy warnings), ShortTermPredictor (noise_init, features, windows, past/future) and
IdentifierPredictor (the message and the warning of a diverged prediction).

Each defect has a reproducer checked against an independent oracle (a closed form or a
property) and a valid-input test: ordinary input gives exactly the previous result, computed
here as the previous code computed it.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest

import hrc
from hrc import InvalidArgumentError, NonFiniteError, NumericalError, ShapeError, oedtw
from hrc.prediction import min_jerk
from hrc.prediction.dtw_duration import DtwDuration
from hrc.prediction.vector_field import VectorField


@pytest.fixture(autouse=True)
def _numpy_warnings_are_errors():
    # Every reproducer also asserts that numpy printed nothing (RuntimeWarning included).
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


# ----------------------------------------------------------------------------- DtwDuration
RATE = 30.0
SPEED = 0.3  # m/s of the straight, uniform training reach below


def _uniform_reach(duration=1.0, x0=(0.0, 0.0, 0.0)):
    """A straight reach along x at SPEED for ``duration`` s, sampled at RATE: its template is
    ``x0 + [SPEED τ, 0, 0]`` at template time τ, in closed form."""
    t = np.arange(int(round(duration * RATE)) + 1) / RATE
    return t, np.asarray(x0) + np.c_[SPEED * t, 0 * t, 0 * t]


@pytest.fixture(scope="module")
def dtw():
    return DtwDuration([_uniform_reach()], 1 / RATE)


def test_dtw_refuses_a_template_of_one_sample():
    """A template of one sample (dt over twice the trials' duration) raised IndexError in
    predict (it read self.times[1])."""
    trials = [([0.0, 0.01], np.zeros((2, 3)))]
    with pytest.raises(InvalidArgumentError, match=r"dt: 1 s is too large for the trials' mean duration 0.01 s.*"
                                                   r"would have 1 sample, at least 2 \(dt < 0.02 s\)"):
        DtwDuration(trials, dt=1.0)
    with pytest.raises(InvalidArgumentError, match="too large"):
        DtwDuration(trials, dt=0.0201)  # round(0.01 / 0.0201) + 1 = 1 sample
    # the shortest template, two samples (round(0.01 / 0.0199) + 1 = 2), predicts soundly
    est = DtwDuration(trials, dt=0.0199)
    assert est.template.shape == (2, 3)
    times, pos, T = est.predict([0.0], np.zeros((1, 3)), 0.001)
    assert T == pytest.approx(0.01) and times[-1] == pytest.approx(0.01) and np.all(pos == 0.0)


def test_dtw_at_the_action_start_the_duration_is_the_template_s(dtw):
    """At t = 0 the ratio t_k/τ* was 0: T = 0 and the hand put at the template's end 1/30 s
    after the start. No time has elapsed, so the duration is T_ref and the path the whole
    template from the current position."""
    x0 = np.array([0.1, -0.2, 0.3])
    times, pos, T = dtw.predict([0.0], x0[None], 1 / RATE)
    assert T == dtw.duration == 1.0
    np.testing.assert_allclose(times, np.arange(1, 31) / RATE, atol=1e-12)
    np.testing.assert_allclose(pos, x0 + np.c_[SPEED * times, 0 * times, 0 * times], atol=1e-12)


def test_dtw_a_hand_still_at_the_start_keeps_the_template_s_pace(dtw):
    """Still at the start after 0.1 s the prefix matches the template's start (j* = 0): the
    match was moved to sample 1 (ratio 0.1 / (1/30) = 3, T = 3 s). With no template time
    elapsed the pace is the template's: the rest of the movement takes T_ref from now."""
    x0 = np.array([0.1, -0.2, 0.3])
    t = np.arange(4) / RATE
    assert int(oedtw(np.zeros((4, 3)), dtw.template, step_pattern="symmetric2").end) == 0
    times, pos, T = dtw.predict(t, np.tile(x0, (4, 1)), 1 / RATE)
    assert T == pytest.approx(t[-1] + 1.0, abs=1e-12)
    assert times[-1] == pytest.approx(T, abs=1e-9)
    np.testing.assert_allclose(pos, x0 + np.c_[SPEED * (times - t[-1]), 0 * times, 0 * times], atol=1e-12)


def test_dtw_the_predicted_path_ends_at_the_duration(dtw):
    """Property: the action does not end before now (T >= t_k), and the path ends at T, with
    the template's remaining displacement (T = 0 at t = 0 broke both)."""
    rng = np.random.default_rng(0)
    for scale in (0.7, 1.0, 1.6):
        t, x = _uniform_reach(scale)
        x = x / scale + rng.normal(0.0, 1e-4, x.shape)  # the same reach, at 1/scale of the pace
        for k in (0, 1, 5, len(t) // 2, len(t) - 2):
            times, pos, T = dtw.predict(t[: k + 1], x[: k + 1], 1 / RATE)
            assert T >= t[k] and T - 1 / RATE <= times[-1] <= T + 1e-9
            assert np.all(np.isfinite(pos)) and pos.shape == (len(times), 3)


@pytest.mark.parametrize("t", [[-1.0, -0.5], [-0.1, 0.2], [-1e-9]])
def test_dtw_refuses_negative_times(dtw, t):
    """A negative time gave a negative duration (-15 s for [-1, -0.5])."""
    with pytest.raises(InvalidArgumentError, match=r"t: expected strictly increasing times in \[0, ∞\) s from "
                                                   "the action start"):
        dtw.predict(t, np.zeros((len(t), 3)), 0.05)


@pytest.mark.parametrize("scale", [1e5, 1e200])
def test_dtw_refuses_positions_beyond_the_coordinate_bound(dtw, scale):
    """A position of 1e200 m overflowed the alignment cost (a NumericalError that blamed the
    DTW); 1e5 m was aligned as if it were a reach. Both are measurement errors, refused as
    every other position input refuses them, in predict and in the training trials."""
    t, x = _uniform_reach()
    with pytest.raises(InvalidArgumentError, match=r"x: a coordinate of .* m is beyond 10000 m"):
        dtw.predict(t[:4], x[:4] + scale, 1 / RATE)
    with pytest.raises(InvalidArgumentError, match=r"trials\[0\] x: a coordinate of"):
        DtwDuration([(t, x + scale)], 1 / RATE)


def _old_dtw_predict(est, t, x, dt):
    """DtwDuration.predict as computed before (for a match past the template's start)."""
    res = oedtw(x - x[0], est.template, step_pattern="symmetric2")
    j = max(int(res.end), 1)
    ratio = t[-1] / est.times[j] if est.times[j] > 0 else 1.0
    T = est.duration * ratio
    rest = est.template[j:] - est.template[j] + x[-1]
    rt = t[-1] + (est.times[j:] - est.times[j]) * ratio
    times = np.arange(t[-1] + dt, max(T, t[-1] + dt) + 1e-12, dt)
    return times, np.array([np.interp(times, rt, rest[:, a]) for a in range(3)]).T, T


def test_dtw_valid_input_unchanged(dtw):
    """A prefix past the template's start (t_k > 0, j* > 0) gives the previous estimate, bit
    for bit: for a reach at 2/3 of the template's pace T = 1.5 s, the proportional estimate."""
    t, x = _uniform_reach(1.5)
    x = x / 1.5
    for k in (3, 12, 30):
        times, pos, T = dtw.predict(t[: k + 1], x[: k + 1], 1 / RATE)
        old = _old_dtw_predict(dtw, t[: k + 1], x[: k + 1], 1 / RATE)
        assert T == old[2] and np.array_equal(times, old[0]) and np.array_equal(pos, old[1])
        assert T == pytest.approx(1.5, rel=0.05)
    trials = [(np.linspace(0.0, 1.0, 31), np.c_[np.linspace(0, 1, 31) ** 2, np.zeros(31), np.zeros(31)] * 0.3),
              (np.linspace(0.0, 1.2, 31), np.c_[np.linspace(0, 1, 31), np.zeros(31), np.zeros(31)] * 0.25)]
    est = DtwDuration(trials, 1 / RATE)
    tq, xq = trials[0][0][:12], trials[0][1][:12] * 1.1
    times, pos, T = est.predict(tq.tolist(), xq.tolist(), 1 / RATE)
    old = _old_dtw_predict(est, tq, xq, 1 / RATE)
    assert T == old[2] and np.array_equal(times, old[0]) and np.array_equal(pos, old[1])


# ----------------------------------------------------------------------------- VectorField
def _field_trials():
    t = np.linspace(0.0, 1.0, 31)
    x = np.c_[t, t**2, np.sin(3 * t)] * 0.3
    t2, x2 = t * 1.3, np.c_[t**3, -t, t**2] * 0.2 + 0.05
    return [(t, x, x[-1].copy()), (t2, x2, x2[-1].copy())]


def _field_data(trials):
    """The field's samples, from the definition: positions relative to the goal and the
    finite-difference velocities of the trials."""
    p = np.concatenate([x - g for _, x, g in trials])
    v = np.concatenate([np.gradient(x, t, axis=0) for t, x, _ in trials])
    return p, v


QUERIES = [np.array(q) for q in ([0.01, -0.02, 0.005], [-0.1, 0.05, -0.02], [-0.25, -0.3, 0.1], [0.3, 0.3, 0.3])]


@pytest.mark.parametrize("h", [5e-324, 1e-300, 1e-200, 1e-150, 1e-12])
def test_vector_field_tiny_bandwidth_is_the_nearest_sample(h):
    """h = 1e-200 divided by zero (h**2 = 0) with numpy's warnings and gave a zero field; the
    limit h -> 0 of the kernel average is the nearest training sample's velocity (the mean
    of the nearest, where several are equally near: both trials end at their goal, 0)."""
    trials = _field_trials()
    p, v = _field_data(trials)
    vf = VectorField(trials, bandwidth=h)
    unique = 0
    for q in QUERIES + [p[7] + 1e-3, np.zeros(3)]:
        d = ((p - q) ** 2).sum(axis=1)
        nearest = d == d.min()
        unique += np.count_nonzero(nearest) == 1
        np.testing.assert_allclose(vf.velocity(q), v[nearest].mean(axis=0), rtol=1e-12, atol=0)
    assert unique >= 3


@pytest.mark.parametrize("h", [1e100, 1e150, 1e200, 1e300, np.finfo(float).max])
def test_vector_field_huge_bandwidth_is_the_mean_velocity(h):
    """h = 1e200 raised OverflowError in h**2; the limit h -> inf is the mean of all the
    samples' velocities."""
    trials = _field_trials()
    _, v = _field_data(trials)
    vf = VectorField(trials, bandwidth=h)
    for q in QUERIES + [np.array([1e3, -1e3, 5.0])]:
        np.testing.assert_allclose(vf.velocity(q), v.mean(axis=0), rtol=1e-12, atol=1e-15)


def test_vector_field_far_positions_give_a_finite_field_without_warnings():
    """Positions whose squared distances overflow printed numpy's overflow warning and gave a
    zero field; the field is now an average of the samples' velocities there too."""
    trials = _field_trials()
    _, v = _field_data(trials)
    for h in (0.02, 1e-300, 1e300):
        vf = VectorField(trials, bandwidth=h)
        for q in ([1e200, 0.0, 0.0], [1e300, -1e300, 1e300], [np.finfo(float).max, 0.0, 0.0]):
            got = vf.velocity(q)
            assert np.all(np.isfinite(got))
            assert np.all(got >= v.min(axis=0) - 1e-12) and np.all(got <= v.max(axis=0) + 1e-12)  # a convex combination


def test_vector_field_far_from_the_data_is_the_kernel_average():
    """The documented reading (module notes): where the kernel weights' sum is below 1e-12
    (here over 0.4 m, 20 bandwidths, from every sample) the field was zero; it is the kernel
    average there too (its weights, about 1e-100, are still normal floats here, so the
    definition itself is the oracle), dominated by the nearest samples."""
    trials = _field_trials()
    p, v = _field_data(trials)
    vf = VectorField(trials)  # h = 0.02
    for q in (p.max(axis=0) + 0.25, p.min(axis=0) - 0.25, p.min(axis=0) + [-0.25, 0.0, -0.35]):
        w = np.exp(-0.5 * ((p - q) ** 2).sum(axis=1) / 0.02**2)
        assert 0 < w.sum() < 1e-12  # the old field was zero here
        np.testing.assert_allclose(vf.velocity(q), (w @ v) / w.sum(), rtol=1e-9)


def _old_field(p, v, h, q):
    """VectorField's velocity as computed before (where its weights' sum is above 1e-12)."""
    w = np.exp(-0.5 * ((p - q) ** 2).sum(axis=1) / h**2)
    s = w.sum()
    return (w @ v) / s if s > 1e-12 else np.zeros(3)


def test_vector_field_valid_input_unchanged():
    """At the default bandwidth, near the data, the field and the roll-out are the previous
    ones bit for bit (the closed-form limits above hold to 1e-12 too)."""
    trials = _field_trials()
    p, v = _field_data(trials)
    for h in (0.02, 0.05):
        vf = VectorField(trials, bandwidth=h)
        for q in QUERIES[:3] + [p[3] + 0.01, p[40] - 0.005]:
            assert np.array_equal(vf.velocity(q), _old_field(p, v, h, q))
    vf = VectorField(trials)
    t, x, g = trials[0]
    times, pos, tf = vf.predict(t[:8], x[:8], g, 1 / RATE)
    q, tt, ref = x[7] - g, t[7], []  # the previous roll-out (forward Euler, its stopping rule)
    while tt < t[7] + 4.0:
        u = _old_field(p, v, 0.02, q)
        if np.linalg.norm(u) < vf.threshold or float(u @ q) >= 0.0:
            break
        q = q + u * (1 / RATE)
        tt += 1 / RATE
        ref.append(q + g)
    assert len(ref) > 3 and tf == tt
    assert np.array_equal(pos, np.array(ref)) and len(times) == len(ref)


# ----------------------------------------------------------------------------- min_jerk
GOAL = np.array([0.3, -0.1, 0.05])


def _min_jerk_reach(t_end, duration, k=None):
    """Samples of a minimum-jerk reach of ``duration`` s from 0 to GOAL, observed up to
    ``t_end`` at RATE (or on ``k`` samples)."""
    t = np.linspace(0.0, t_end, k) if k else np.arange(int(round(t_end * RATE)) + 1) / RATE
    return t, min_jerk.shape(t / duration)[:, None] * GOAL


def _sse(t, x, goal, T):
    """The search's objective, in closed form."""
    T = np.atleast_1d(np.asarray(T, dtype=float))
    pred = x[0] + min_jerk.shape(t[None, :] / T[:, None])[..., None] * (goal - x[0])
    return ((pred - x[None]) ** 2).sum(axis=(1, 2))


def test_min_jerk_search_honours_t_max():
    """search_duration(t_max=0.8) returned 1.0 (the true duration): the upper bound was
    widened to max(t_max, 3 t[-1] + 0.1). The objective decreases up to the true duration, so
    within [t[-1], 0.8] its minimum is at 0.8."""
    t, x = _min_jerk_reach(0.3, 1.0, k=7)
    dense = np.linspace(0.3, 0.8, 5001)
    assert np.argmin(_sse(t, x, GOAL, dense)) == len(dense) - 1
    T = min_jerk.search_duration(t, x, GOAL, t_max=0.8)
    assert 0.8 - 1e-4 - 1e-12 <= T <= 0.8
    for t_max in (0.35, 0.5, 0.95, 1.2, 6.0):
        T = min_jerk.search_duration(t, x, GOAL, t_max=t_max)
        assert 0.3 <= T <= t_max
        if t_max > 1.0:
            assert T == pytest.approx(1.0, abs=2e-3)


def test_min_jerk_search_refuses_a_t_max_below_the_range():
    """t_max below the last sample time (the default t_min) was widened into a search up to
    3 t[-1] + 0.1 s; the range [t[-1], t_max) is empty."""
    t, x = _min_jerk_reach(0.3, 1.0, k=7)
    with pytest.raises(InvalidArgumentError, match=r"search range \[0.3, 0.25\) s must be non-empty"):
        min_jerk.search_duration(t, x, GOAL, t_max=0.25)
    assert min_jerk.search_duration(t, x, GOAL, t_max=0.25, t_min=0.1) <= 0.25


def _old_search(t, x, goal, t_max, t_min=None):
    """The previous grid search: the range widened to 3 t[-1] + 0.1 s and the refinement
    unbounded above."""
    t_min = float(t[-1]) if t_min is None else t_min
    grid = np.arange(max(t_min, 0.05), max(t_max, 3.0 * t[-1] + 0.1), 1e-2)
    T0 = grid[int(np.argmin(_sse(t, x, goal, grid)))]
    fine = np.arange(max(T0 - 0.01, t_min, 0.05), T0 + 0.01, 1e-4)
    return float(fine[int(np.argmin(_sse(t, x, goal, fine)))])


def test_min_jerk_valid_input_unchanged():
    """Ordinary searches and every prediction are the previous ones bit for bit: the
    long-term experiment's residual fit (t_max = 3 t[-1], t_min = 0.1, a whole reach), a
    prediction from a long observation (its range still max(6, 3 t[-1] + 0.1) s) and one
    whose search sits at predict's 6 s cap (its refinement still passes it, as before)."""
    t, x = _min_jerk_reach(0.9, 0.9)
    T = min_jerk.search_duration(t, x, x[-1], t_max=3 * t[-1], t_min=0.1)
    assert T == _old_search(t, x, x[-1], 3 * t[-1], 0.1) and T == pytest.approx(0.9, abs=1e-3)
    t, x = _min_jerk_reach(0.5, 0.9, k=16)
    assert min_jerk.search_duration(t, x, GOAL) == _old_search(t, x, GOAL, 6.0)
    for t_end, duration in ((2.5, 3.0), (2 / RATE, 8.0)):
        t, x = _min_jerk_reach(t_end, duration)
        T_old = _old_search(t, x, GOAL, 6.0)
        times, pos, T = min_jerk.predict(t, x, GOAL, 1 / RATE)
        assert T == T_old
        ref = np.arange(t[-1] + 1 / RATE, max(T_old, t[-1] + 1 / RATE) + 1e-12, 1 / RATE)
        assert np.array_equal(times, ref)
        assert np.array_equal(pos, x[0] + min_jerk.shape(ref / T_old)[:, None] * (GOAL - x[0]))
    assert T > 6.0  # the search sat at the cap, and its refinement passed it, as it always did


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 1e200, -1e308, 5e-324, 0.0])
def test_min_jerk_prints_no_warning(value):
    """No min_jerk function prints a RuntimeWarning (the autouse filter makes one an error):
    positions of 1e200 printed numpy's "overflow encountered in square" and returned the
    first grid point, dt = 5e-324 "overflow encountered in scalar divide"."""
    t, x = _min_jerk_reach(0.5, 0.9, k=16)
    try:
        out = min_jerk.shape(np.array([value, 0.5, -value]))  # clamped, or NaN refused
        assert np.all((out >= 0) & (out <= 1))
    except hrc.NonFiniteError:
        assert np.isnan(value)
    for i in (0, 7, -1):
        bad_t, bad_x, bad_g = t.copy(), x.copy(), GOAL.copy()
        bad_t[i], bad_x[i, 1], bad_g[i % 3] = value, value, value
        for args in ((bad_t, x, GOAL), (t, bad_x, GOAL), (t, x, bad_g)):
            for f in (min_jerk.search_duration, lambda *a: min_jerk.predict(*a, 0.02)):
                try:
                    f(*args)
                except hrc.HrcError:
                    pass
    for kw in ({"t_max": value}, {"t_min": value}, {"t_max": value, "t_min": -value}):
        try:
            min_jerk.search_duration(t, x, GOAL, **kw)
        except hrc.HrcError:
            pass
    try:
        min_jerk.predict(t, x, GOAL, abs(value))
    except hrc.HrcError:
        pass


def test_min_jerk_refuses_positions_beyond_the_coordinate_bound():
    t, x = _min_jerk_reach(0.5, 0.9, k=16)
    with pytest.raises(InvalidArgumentError, match=r"x: a coordinate of 1e\+200 m is beyond 10000 m"):
        min_jerk.search_duration(t, x + np.array([1e200, 0, 0]), GOAL)
    with pytest.raises(InvalidArgumentError, match="goal: a coordinate of 2e\\+04 m is beyond 10000 m"):
        min_jerk.predict(t, x, np.array([2e4, 0.0, 0.0]), 0.02)


# ----------------------------------------------------------------------------- short term
torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from hrc.prediction import IdentifierPredictor, SemiAdaptableNet, ShortTermPredictor  # noqa: E402
from hrc.prediction.short_term import windows  # noqa: E402
from _lines import straight_lines as _lines  # noqa: E402




@pytest.fixture(scope="module")
def net():
    """A tiny network (N = M = 3, 4 hidden units, one epoch): the checks do not need a good one."""
    return SemiAdaptableNet.fit(_lines(np.random.default_rng(0), 10, 0.5, steps=10), hidden=4, epochs=1, seed=0)


def _spd(n, seed=0):
    a = np.random.default_rng(seed).normal(size=(n, n)) * 1e-2
    return a @ a.T + 1e-4 * np.eye(n)


@pytest.mark.parametrize("bad, error, match", [
    (-np.eye(9), InvalidArgumentError, r"noise init: expected a positive semi-definite covariance, got an eigenvalue of -1"),
    (np.diag([1e-4] * 8 + [-1e-6]), InvalidArgumentError, "noise init: expected a positive semi-definite"),
    (np.triu(np.full((9, 9), 1e-4)), InvalidArgumentError, r"noise init: expected a symmetric covariance, got A\[0, 1\]"),
    (np.full((9, 9), np.nan), NonFiniteError, "noise init must be finite, found NaN"),
    (np.diag([np.inf] + [1e-4] * 8), NonFiniteError, "noise init must be finite, found inf"),
    (-1e-4, InvalidArgumentError, r"noise init/floor: need init >= 0 .* got -0.0001"),
    (np.nan, InvalidArgumentError, "noise init/floor: need init >= 0 .* got NaN"),
    (np.inf, InvalidArgumentError, "noise init/floor: need init >= 0 .* got inf"),
])
def test_noise_init_must_be_a_covariance(net, bad, error, match):
    """noise_init = −I was accepted with its eigenvalues floored (the covariance shrank 10⁴×),
    though the docstring says InvalidArgumentError for a negative noise_init (the
    estimator's check, hrc.NoiseEstimator)."""
    with pytest.raises(error, match=match):
        ShortTermPredictor(net, noise_init=bad)


def test_noise_init_shape_and_tolerances(net):
    with pytest.raises(ShapeError, match=r"noise_init: expected one variance or a \(9, 9\) covariance"):
        ShortTermPredictor(net, noise_init=np.eye(8))
    with pytest.raises(ShapeError, match="noise_init"):
        ShortTermPredictor(net, noise_init=np.ones(9))
    a = _spd(9)
    bump = np.zeros((9, 9))
    bump[0, 1] = 1e-8 * np.abs(a).max()  # beyond the 1e-9 relative tolerance
    with pytest.raises(InvalidArgumentError, match="symmetric"):
        ShortTermPredictor(net, noise_init=a + bump)
    bump[0, 1] = 1e-10 * np.abs(a).max()  # within it
    ShortTermPredictor(net, noise_init=a + bump)
    eig, vec = np.linalg.eigh(a)
    eig[0] = -1e-10 * eig.max()  # an eigenvalue just below 0, within the tolerance
    ShortTermPredictor(net, noise_init=(vec * eig) @ vec.T)
    v = np.random.default_rng(1).normal(size=9) * 1e-2
    ShortTermPredictor(net, noise_init=np.outer(v, v))  # semi-definite (rank one)
    ShortTermPredictor(net, noise_init=np.zeros((9, 9)))
    ShortTermPredictor(net, noise_init=0.0)


def test_noise_init_valid_input_unchanged(net):
    """A covariance (and a variance) is used as before: the estimator starts from it."""
    a = _spd(9)
    assert np.array_equal(a, a.T)
    for init in (a, a.tolist(), 2e-4, np.float32(3e-4)):
        pred = ShortTermPredictor(net, noise_init=init)
        ref = hrc.NoiseEstimator(9, memory=0.98, init=np.asarray(init, dtype=float) if np.ndim(init) else float(init),
                                 floor=1e-8)
        assert np.array_equal(pred.noise.value, ref.value)


def test_features_check_their_arguments(net):
    """features is public: a wrong window length raised numpy's matmul ValueError, a list
    AttributeError (no ravel), a text action UFuncTypeError, and NaN positions gave NaN
    features silently."""
    pred = ShortTermPredictor(net)
    with pytest.raises(ShapeError, match=r"past: expected 3 positions \(N, 3\), newest first, got shape \(2, 3\)"):
        pred.features(np.zeros((2, 3)), 0.0)
    with pytest.raises(ShapeError, match=r"past: expected a \(T, 3\) array of positions, got shape \(9,\)"):
        pred.features(np.zeros(9), 0.0)
    with pytest.raises(ShapeError, match="action: expected real numbers, got str"):
        pred.features(np.zeros((3, 3)), "a")
    with pytest.raises(ShapeError, match="action: expected a number"):
        pred.features(np.zeros((3, 3)), True)
    with pytest.raises(InvalidArgumentError, match="past: positions must be finite"):
        pred.features(np.full((3, 3), np.nan), 0)
    with pytest.raises(InvalidArgumentError, match="action must be finite"):
        pred.features(np.zeros((3, 3)), np.inf)
    with pytest.raises(ShapeError, match="past: expected real numbers"):
        pred.features([["0", "0", "0"]] * 3, 0)
    listed = pred.features([[0, 0, 0]] * 3, 0.0)  # AttributeError before
    assert np.array_equal(listed, pred.features(np.zeros((3, 3)), 0.0))


def test_features_valid_input_unchanged(net):
    """φ = [max(0, U s_k), 1] with s_k the network's own input (an independent path: the
    predictor folds the encoding and standardization into one affine map), and the same
    numbers for float and integer labels; step adapts on them as before."""
    pred = ShortTermPredictor(net)
    u = net.numpy_layers()[0]
    rng = np.random.default_rng(3)
    for a in (0.0, 2.0, -1.0):
        past = rng.uniform(-0.5, 0.5, (3, 3))
        s = net.inputs(past[None], a)[0]
        phi = pred.features(past, a)
        np.testing.assert_allclose(phi, np.r_[np.maximum(u @ s, 0.0), 1.0], rtol=1e-12, atol=1e-14)
        assert np.array_equal(phi, pred.features(past, int(a)))
        assert np.array_equal(phi, pred.features(past, np.int64(a)))
    traj = _lines(np.random.default_rng(4), 1, 0.5, steps=12)[0]
    for k, p in enumerate(traj):
        mean, _ = pred.step(p, 0)
    window = traj[[-1, -2, -3]]
    np.testing.assert_allclose(mean.ravel(), pred.rls.theta @ pred.features(window, 0) + np.tile(traj[-1], 3),
                               rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("past, future, match", [
    (0, 3, "past: expected an integer >= 1, got 0"),
    (2.5, 3, r"past: expected an integer >= 1, got 2.5 \(float\)"),
    ("3", 3, r"past: expected an integer >= 1, got '3' \(str\)"),
    (True, 3, "past: expected an integer >= 1, got bool True"),
    (3, -1, "future: expected an integer >= 1, got -1"),
    (3, np.float64(2.0), "future: expected an integer >= 1"),
    (10**20, 3, "past: expected at most"),
])
def test_windows_check_the_counts(past, future, match):
    """windows(traj, 0, 3) raised numpy's 'need at least one array to stack', 2.5 Python's
    TypeError."""
    with pytest.raises(InvalidArgumentError, match=match):
        windows(np.zeros((10, 3)), past, future)


def test_windows_valid_input_unchanged():
    traj = np.arange(30.0).reshape(10, 3) / 100
    for n, m in ((3, 2), (1, 1), (np.int64(4), 5)):
        p, f = windows(traj, n, m)
        ks = range(n - 1, 10 - m)
        assert np.array_equal(p, np.array([[traj[k - i] for i in range(n)] for k in ks]).reshape(len(ks), n, 3))
        assert np.array_equal(f, np.array([[traj[k + 1 + j] for j in range(m)] for k in ks]).reshape(len(ks), m, 3))
    p, f = windows(traj, 8, 3)  # shorter than N + M: no window
    assert p.shape == (0, 8, 3) and f.shape == (0, 3, 3)


@pytest.mark.parametrize("kw, match", [
    ({"past": "3"}, r"past: expected an integer >= 1, got '3' \(str\)"),
    ({"future": 2.5}, r"future: expected an integer >= 1, got 2.5"),
    ({"past": None}, "past: expected an integer >= 1, got None"),
    ({"future": True}, "future: expected an integer >= 1, got bool"),
])
def test_short_term_past_and_future_are_integers_first(net, kw, match):
    """past='3' said "past/future (3, 3) do not match the network's (3, 3)"."""
    with pytest.raises(InvalidArgumentError, match=match):
        ShortTermPredictor(net, **kw)


def test_short_term_past_and_future_valid_input_unchanged(net):
    with pytest.raises(InvalidArgumentError, match=r"past/future \(2, 3\) do not match the network's \(3, 3\)"):
        ShortTermPredictor(net, past=2)
    a, b = ShortTermPredictor(net), ShortTermPredictor(net, past=np.int64(3), future=3)
    for p in _lines(np.random.default_rng(5), 1, 0.5, steps=8)[0]:
        ra, rb = a.step(p, 0), b.step(p, 0)
        assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1])


def test_identifier_non_finite_output_names_lr_and_prints_no_warning(net):
    """A prediction of +inf and −inf printed numpy's "invalid value encountered in reduce"
    (a sum as the finiteness test) and blamed "an initial gain or noise prior near the float
    limit", RLS settings the identifier does not have."""
    broken = copy.deepcopy(net)
    with torch.no_grad():
        broken.out.bias[:] = torch.tensor([np.inf, -np.inf, 0.0] * 3, dtype=broken.out.bias.dtype)
    pred = IdentifierPredictor(broken, lr=0.01)
    # before any update the weights as given are the cause, not lr
    with pytest.raises(NumericalError, match="identifier-based predictor: the network's predicted positions are not "
                                             r"finite \(no update yet"):
        pred.step([0.1, 0.2, 0.3], 0)
    with pytest.raises(NumericalError, match="no update yet"):  # not "failed at an earlier step": the
        pred.step([0.1, 0.2, 0.3], 0)  # step changed nothing, so the predictor is not failed


def test_a_diverging_identifier_names_lr_and_prints_no_warning(net):
    """A step size far too large: for this network and stream an update takes the weights
    to ±inf at the 22nd sample, so the prediction is +inf and −inf. The error named "an
    initial gain or noise prior near the float limit" after numpy's "invalid value
    encountered in reduce"; it names lr, and numpy prints nothing."""
    traj = _lines(np.random.default_rng(12), 1, 0.5, steps=40)[0]
    pred = IdentifierPredictor(net, lr=1e9)
    with pytest.raises(NumericalError, match=r"identifier-based adaptation: the predicted positions are no longer "
                                             r"finite \(the weights diverged: the step size lr = 1e\+09 is likely too "
                                             "large"):
        for p in traj:
            pred.step(p, 0)
    with pytest.raises(NumericalError, match="earlier step"):
        pred.step(traj[-1], 0)


def test_identifier_valid_input_unchanged(net):
    """An ordinary step size adapts and predicts as before: the prediction is the adapted
    network's output (its own forward pass)."""
    pred = IdentifierPredictor(net, lr=0.01)
    traj = _lines(np.random.default_rng(7), 1, 0.5, steps=10)[0]
    for k, p in enumerate(traj):
        mean = pred.step(p, 0)
    past = traj[[-1, -2, -3]]
    with torch.no_grad():
        d = pred.net(torch.from_numpy(pred.net.inputs(past, 0.0))).numpy() * pred.scale + pred.offset
    assert np.array_equal(mean, traj[-1] + d.reshape(3, 3))
