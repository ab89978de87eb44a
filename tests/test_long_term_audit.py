"""Regression tests of the long-term prediction audit (sigma-lognormal fit and adaptation).

Each test checks against an independent oracle: the known parameters of a noise-free
profile, a dense-grid evaluation of the speed, the definition of a shape, or a property
(scale equivariance).
"""

from __future__ import annotations

import numpy as np
import pytest

import hrc
from hrc.prediction.long_term import MAX_POINTS, LongTermPredictor, fit_beta

P = np.array([[0.3, -0.1, -1.2, 0.3], [0.05, -0.05, -0.6, 0.2], [-0.03, -0.1, -0.105, 0.15]])
T46 = np.linspace(0, 1.4, 46)


def _sorted(params):
    return params[np.argsort(params[:, 1] + np.exp(params[:, 2]))]


# ------------------------------------------------------------------ 1. scale-equivariant fit


@pytest.mark.parametrize("scale", [1e-10, 1e-8, 1e-6, 1e-3, 1.0, 1e3, 1e10, 1e100, 1e150, 1e153])
def test_noise_free_profile_is_recovered_at_any_velocity_scale(scale):
    # Oracle: the known parameters. The absolute ridge 1e-12 of the LM steps over-damped
    # profiles of 1e-6..1e-8 m/s (relative cost 2e-5 / 9e-3, D/s off by 40 %), and JᵀJ
    # overflowed at 1e153 (the fit stayed 33x above its optimum).
    v = hrc.SigmaLognormal(P).evaluate(T46) * scale
    f = hrc.SigmaLognormal.fit(T46, v, max_iter=300)
    assert f.cost <= 1e-18 * float(np.sum((v / scale) ** 2)) * scale**2
    got = _sorted(f.params)
    np.testing.assert_allclose(got[:, 0] / scale, _sorted(P)[:, 0], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(got[:, 1:], _sorted(P)[:, 1:], rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("scale", [1e-8, 2.0**-20, 1e-3, 7.0, 2.0**30, 1e40])
def test_fit_is_scale_equivariant_in_the_velocity(scale):
    # Property: fit(c v) = c fit(v) in D, the shapes and the cost relative to c² (noisy data,
    # so the optimum is not the truth). Powers of two scale exactly: bit for bit there.
    rng = np.random.default_rng(3)
    v = hrc.SigmaLognormal(P).evaluate(T46) + 0.01 * rng.standard_normal(T46.size)
    ref = hrc.SigmaLognormal.fit(T46, v)
    f = hrc.SigmaLognormal.fit(T46, v * scale)
    if np.log2(scale) == np.round(np.log2(scale)):
        np.testing.assert_array_equal(f.params[:, 0] / scale, ref.params[:, 0])
        np.testing.assert_array_equal(f.params[:, 1:], ref.params[:, 1:])
    np.testing.assert_allclose(f.params[:, 0] / scale, ref.params[:, 0], rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(f.params[:, 1:], ref.params[:, 1:], rtol=1e-5, atol=1e-7)
    assert f.cost / scale**2 == pytest.approx(ref.cost, rel=1e-6)
    np.testing.assert_allclose(f.initial[:, 0::4] / scale, ref.initial[:, 0::4], rtol=1e-9)


# ------------------------------------------------------------------ 2. the end of the action


def _dense_last_above(model, thr, t_end=10.0, n=400_001):
    ts = np.linspace(0.0, t_end, n)
    sp = np.linalg.norm(model.evaluate(ts), axis=1)
    return ts[sp >= thr].max(), t_end / (n - 1)


def _late_stroke_model(late):
    tiny = [[1e-9, -0.1, -1.2, 0.3], [1e-9, -0.1, -1.2, 0.3]]
    return hrc.SigmaLognormal(np.array([[[0.3, -0.1, -1.2, 0.3], late], tiny, tiny]))


@pytest.mark.parametrize("thr", [1e-4, 1e-2, 0.5])
@pytest.mark.parametrize("late", [[0.01, 2.9, np.log(0.02), 0.1], [-0.004, 4.0, np.log(0.01), 0.12]])
def test_final_time_finds_a_late_narrow_stroke(thr, late):
    # Oracle: a 25 µs grid. The backward scan stepped over the 2 ms corrective stroke and
    # ended the action at the main stroke's end (0.606 s instead of 2.927 s).
    m = _late_stroke_model(late)
    ref, h = _dense_last_above(m, thr)
    assert ref > 2.9
    ad = hrc.LognormalAdapter(m, threshold=thr)
    tf = ad.final_time(0.0)
    assert abs(tf - ref) <= h + 2e-5
    speed = lambda t: np.linalg.norm(ad.velocity(np.atleast_1d(t)), axis=1)  # noqa: E731
    assert np.all(speed(np.linspace(tf, tf + 5.0, 50_001)) < thr)
    # The goal update's recomputed end uses the same search (no goal iteration: the same model).
    g = hrc.LognormalAdapter(m, threshold=thr, iters_goal=0)
    assert g.update_goal(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]) == tf
    # From a current time within the burst the end is the burst's end.
    assert abs(ad.final_time(ref - 5e-4) - ref) <= h + 2e-5


@pytest.mark.parametrize("beta", [None, (1.2, 0.05, 0.9), (0.25, 0.0, 1.0), (4.0, -0.1, 1.3)])
@pytest.mark.parametrize("thr", [1e-4, 1e-2])
def test_final_time_of_ordinary_models_matches_a_dense_grid(beta, thr):
    # Ordinary (fitted-like) models: the end is the last grid time above the threshold.
    m = hrc.SigmaLognormal(np.stack([P, P * [0.5, 1, 1, 1], P * [-1, 1, 1, 1]]))
    if beta is not None:
        m = m.adapted(np.tile(beta, (3, 3)))
    ref, h = _dense_last_above(m, thr, t_end=40.0, n=800_001)
    tf = hrc.LognormalAdapter(m, threshold=thr, horizon=50.0).final_time(0.0)
    assert abs(tf - ref) <= h + 2e-5


# ------------------------------------------------------------------ 3. beta's shape


def test_adapted_requires_the_documented_beta_shape():
    m3 = hrc.SigmaLognormal(np.stack([P, P, P]))
    B = np.array([[1.1, 0.02, 1.0] * 3, [1.0, 0.01, 1.0] * 3, [1.0, 0.03, 1.0] * 3])
    # Oracle: eqs. (5.2)-(5.4) per axis row.
    a = m3.adapted(B).params
    for k in range(3):
        np.testing.assert_allclose(a[k], hrc.SigmaLognormal(P).adapted(B[k]).params)
    for bad in (B.T.copy(), B.ravel(), B[None], B[:, :6]):
        with pytest.raises(hrc.ShapeError, match=r"\(3, 9\)"):
            m3.adapted(bad)
    s = hrc.SigmaLognormal(P)
    assert s.adapted(np.ones(9)).params.shape == (3, 4)
    for bad in (np.ones((3, 3)), np.ones((1, 9)), np.ones((9, 1))):
        with pytest.raises(hrc.ShapeError, match=r"\(9,\)"):
            s.adapted(bad)
    one = hrc.SigmaLognormal(P[None])  # a (1, N, 4) model takes (1, 3N)
    assert one.adapted(np.ones((1, 9))).params.shape == (1, 3, 4)
    with pytest.raises(hrc.ShapeError, match=r"\(1, 9\)"):
        one.adapted(np.ones(9))


# ------------------------------------------------------------------ 4. iters_sample = 0


def test_zero_sample_iterations_run_no_update():
    # Algorithm 3's loop of lines 8-10 runs iters_sample times: none at 0 (it ran one).
    m3 = hrc.SigmaLognormal(np.stack([P, P, P]))
    ident = np.tile([1.0, 0.0, 1.0], (3, 3))
    ad = hrc.LognormalAdapter(m3, iters_sample=0)
    tf0 = ad.final_time(0.3)
    for t in (0.1, 0.2, 0.3):
        ad.update_sample(t, [1.0, 1.0, 1.0])
    np.testing.assert_array_equal(ad.beta, ident)
    assert ad.final_time(0.3) == tf0
    one = hrc.LognormalAdapter(m3, iters_sample=1)
    one.update_sample(0.3, [1.0, 1.0, 1.0])
    assert np.abs(one.beta - ident).max() > 1e-3
    # The goal update alone still adapts (from the identity and diag(lam)).
    g = hrc.LognormalAdapter(m3, iters_sample=0)
    d = m3.displacement(0.3, 20.0) * 1.3
    g.update_goal(0.3, ad.velocity(0.3)[0], d)
    assert np.abs(g.beta - ident).max() > 1e-3
    with pytest.raises(hrc.InvalidArgumentError):
        hrc.LognormalAdapter(m3, iters_sample=1001)


# ------------------------------------------------------------------ 5. long trajectories


def test_a_trajectory_beyond_max_points_is_sampled_uniformly_to_its_end():
    # A slow action (t_f = 10 s, the horizon) at dt = 1 ms needs 10 000 points: it was cut at
    # 4000 points (4 s) and then jumped to t_f (one point 6 s later).
    Ps = P.copy()
    Ps[:, 2] += np.log(8.0)
    m3 = hrc.SigmaLognormal(np.stack([Ps, Ps, Ps]))
    p = LongTermPredictor(m3, None, dt=1e-3)
    traj, tf = p.step(0.0, [0.0, 0.0, 0.0])
    tt = p.last.times
    assert len(tt) == MAX_POINTS == len(traj)
    assert tt[-1] == tf
    gaps = np.diff(np.r_[0.0, tt])
    np.testing.assert_allclose(gaps, tf / MAX_POINTS, rtol=1e-9)
    # Oracle: the closed-form displacement at those times.
    np.testing.assert_allclose(traj, p.adapter.displacement(0.0, tt), rtol=1e-12, atol=1e-15)
    # Below the cap the spacing is dt, the last point at t_f.
    q = LongTermPredictor(m3, None, dt=5e-3)
    traj, tf = q.step(0.0, [0.0, 0.0, 0.0])
    tq = q.last.times
    assert len(tq) == int(np.ceil(tf / 5e-3)) <= MAX_POINTS and tq[-1] == tf
    np.testing.assert_allclose(np.diff(tq[:-1]), 5e-3, rtol=1e-9)


def test_future_actions_beyond_max_points_are_sampled_uniformly():
    Ps = P.copy()
    Ps[:, 2] += np.log(8.0)
    slow = hrc.SigmaLognormal(np.stack([Ps, Ps, Ps]))
    fast = hrc.SigmaLognormal(np.stack([P, P, P]))
    p = LongTermPredictor(fast, None, dt=1e-3, future=[(slow, None)])
    p.step(0.0, [0.0, 0.0, 0.0])
    t0, t1 = p.last.action_final_times
    fut = p.last.times[p.last.times > t0]
    assert len(fut) == MAX_POINTS and fut[-1] == t1
    np.testing.assert_allclose(np.diff(np.r_[t0, fut]), (t1 - t0) / MAX_POINTS, rtol=1e-6)


# ------------------------------------------------------------------ 6. error messages, from_internal


def test_fit_beta_names_the_model():
    one_axis = hrc.SigmaLognormal(P)
    t = np.linspace(0, 1, 5)
    x = np.zeros((5, 3))
    with pytest.raises(hrc.InvalidArgumentError, match="model: expected a three-axis") as e:
        fit_beta(one_axis, t, x)
    assert "settings" not in str(e.value)
    with pytest.raises(hrc.InvalidArgumentError, match="model: expected a three-axis"):
        fit_beta("model", t, x)
    # The model is checked before the samples.
    with pytest.raises(hrc.InvalidArgumentError, match="model"):
        fit_beta(one_axis, t, np.zeros((5, 2)))


def test_from_internal_takes_one_axis_of_the_fit():
    # The documented shape: (4N,) internal parameters, e.g. one row of `initial`.
    v = hrc.SigmaLognormal(np.stack([P, P * [2, 1, 1, 1]])).evaluate(T46)
    f = hrc.SigmaLognormal.fit(T46, v)
    assert f.initial.shape == (2, 12)
    for row in f.initial:
        p = hrc.SigmaLognormal.from_internal(row).reshape(-1, 4)
        # Oracle: the internal parameters' definition (D, t0, mu + ln sigma, ln sigma).
        np.testing.assert_allclose(p[:, 3], np.exp(row[3::4]))
        np.testing.assert_allclose(p[:, 2], row[2::4] - row[3::4])
        np.testing.assert_array_equal(p[:, :2], row.reshape(-1, 4)[:, :2])
    with pytest.raises(hrc.ShapeError):
        hrc.SigmaLognormal.from_internal(f.initial)
    assert "(4N,)" in hrc.SigmaLognormal.from_internal.__doc__
