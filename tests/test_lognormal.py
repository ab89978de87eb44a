"""hrc.SigmaLognormal: closed forms against scipy.stats.lognorm, Jacobians against finite
differences, the offline fit against scipy.optimize.least_squares, bad input, no NaN."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hrc
from hrc.sim.reaching import noisy_axis_profile

stats = pytest.importorskip("scipy.stats")
optimize = pytest.importorskip("scipy.optimize")

PARAMS = np.array([[0.30, -0.05, -1.0, 0.28], [0.04, -0.03, -0.45, 0.18], [0.01, -0.04, -0.2, 0.14]])


def test_velocity_and_displacement_match_scipy_lognorm():
    m = hrc.SigmaLognormal(PARAMS)
    t = np.linspace(-0.2, 2.0, 301)
    ref = sum(D * stats.lognorm.pdf(t, s=s, loc=t0, scale=np.exp(mu)) for D, t0, mu, s in PARAMS)
    np.testing.assert_allclose(m.evaluate(t), ref, rtol=1e-12, atol=1e-14)
    for a, b in [(0.0, 0.5), (-1.0, 3.0), (0.3, 0.31)]:
        ref_d = sum(D * (stats.lognorm.cdf(b, s=s, loc=t0, scale=np.exp(mu)) - stats.lognorm.cdf(a, s=s, loc=t0, scale=np.exp(mu))) for D, t0, mu, s in PARAMS)
        assert m.displacement(a, b) == pytest.approx(ref_d, rel=1e-12, abs=1e-15)


def test_three_axis_model_shapes():
    m = hrc.SigmaLognormal(np.stack([PARAMS, PARAMS * [1, 1, 1, 1], PARAMS * [-1, 1, 1, 1]]))
    assert m.params.shape == (3, 3, 4)
    assert m.evaluate(np.linspace(0, 1, 5)).shape == (5, 3)
    d = m.displacement(0.0, 1.0)
    assert d.shape == (3,) and d[0] == pytest.approx(-d[2])


def test_jacobian_matches_finite_differences():
    m = hrc.SigmaLognormal(PARAMS)
    t = np.linspace(0.05, 1.2, 25)
    J = m.jacobian(t)
    h = 1e-6
    p = PARAMS.ravel()
    for i in range(p.size):
        pp, pm = p.copy(), p.copy()
        pp[i] += h
        pm[i] -= h
        fd = (hrc.SigmaLognormal(pp.reshape(3, 4)).evaluate(t) - hrc.SigmaLognormal(pm.reshape(3, 4)).evaluate(t)) / (2 * h)
        np.testing.assert_allclose(J[:, i], fd, rtol=1e-5, atol=1e-6)


def test_beta_jacobian_matches_finite_differences():
    m = hrc.SigmaLognormal(PARAMS)
    t = np.linspace(0.05, 1.2, 25)
    beta = np.array([1.1, 0.02, 0.9, 0.95, -0.01, 1.2, 1.05, 0.03, 0.8])
    J = m.beta_jacobian(t, beta)
    h = 1e-6
    for i in range(beta.size):
        bp, bm = beta.copy(), beta.copy()
        bp[i] += h
        bm[i] -= h
        fd = (m.adapted(bp).evaluate(t) - m.adapted(bm).evaluate(t)) / (2 * h)
        np.testing.assert_allclose(J[:, i], fd, rtol=1e-5, atol=1e-6)


def test_adaptation_of_eqs_5_2_to_5_4():
    m = hrc.SigmaLognormal(PARAMS)
    beta = np.tile([1.3, 0.05, 0.7], 3)
    a = m.adapted(beta).params
    np.testing.assert_allclose(a[:, 0], 0.7 * PARAMS[:, 0])
    np.testing.assert_allclose(a[:, 1], 1.3 * PARAMS[:, 1] + 0.05)
    np.testing.assert_allclose(a[:, 2], PARAMS[:, 2] + np.log(1.3))
    # Time scaling keeps each component's total displacement times D_s.
    assert m.adapted(beta).displacement(-5, 50) == pytest.approx(0.7 * m.displacement(-5, 50), rel=1e-9)


def _noisy_profile(seed: int, m: int = 46):
    rng = np.random.default_rng(seed)
    p = PARAMS.copy()
    p[:, 0] *= np.exp(rng.normal(0, 0.2, 3))
    p[:, 2] += rng.normal(0, 0.05, 3)
    t = np.linspace(0.0, 1.4, m)
    v = hrc.SigmaLognormal(p).evaluate(t) + rng.normal(0, 0.01, m)
    return t, v


def _internal_residual(t, v):
    def model(q):
        q = q.reshape(-1, 4)
        D, t0, w, s = q.T
        sigma = np.exp(s)
        mu = w - s
        x = t[:, None] - t0[None, :]
        safe = np.where(x > 0, x, 1.0)
        lam = np.where(x > 0, np.exp(-((np.log(safe) - mu) ** 2) / (2 * sigma**2)) / (sigma * np.sqrt(2 * np.pi) * safe), 0.0)
        return lam @ D - v

    return model


def _scipy_trf(t, v, q0):
    lo, hi = hrc.SigmaLognormal.fit_bounds(t, v, 3)
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    q0 = np.minimum(np.maximum(q0, lo + 1e-9 * span), hi - 1e-9 * span)
    ref = optimize.least_squares(_internal_residual(t, v), q0, bounds=(lo, hi), method="trf")
    return float(np.sum(ref.fun**2))


def _internal(params):
    P = np.asarray(params).reshape(-1, 4)
    return np.column_stack([P[:, 0], P[:, 1], P[:, 2] + np.log(P[:, 3]), np.log(P[:, 3])]).ravel()


def _scipy_trf_result(t, v, q0):
    lo, hi = hrc.SigmaLognormal.fit_bounds(t, v, 3)
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    q0 = np.minimum(np.maximum(q0, lo + 1e-9 * span), hi - 1e-9 * span)
    return optimize.least_squares(_internal_residual(t, v), q0, bounds=(lo, hi), method="trf")


def _assert_in_bounds_and_no_spike(fit, t):
    """Must 2: sigma > 0, every t0 before the first sample, no component narrower than two
    sample intervals (the spike that fits one noisy sample)."""
    P = fit.params
    assert np.all(P[:, 3] > 0) and np.all(P[:, 1] < t[0])
    assert np.all(P[:, 3] * np.exp(P[:, 2]) >= 2 * (t[1] - t[0]) * (1 - 1e-9))


def test_converged_fit_is_a_local_minimum_that_scipy_trf_cannot_improve():
    """With a converging budget (max_iter=300) the fit ends at a local minimum: scipy's
    bounded trf started from it (same bounds) lowers the cost by < 1e-4 relative, on at least
    6 of 8 profiles (7 measured), and by < 1 % on every one (measured: at most 0.2 %, a pair of
    opposite components, one amplitude on its bound, on a valley floor so flat that our
    stopping rule ends while trf crawls on). (The default budget, 30 LM iterations for the
    100 us goal, stops earlier still: see the batch test.)"""
    close = 0
    for seed in range(8):
        t, v = _noisy_profile(seed)
        fit = hrc.SigmaLognormal.fit(t, v, n_components=3, max_iter=300)
        ours = float(np.sum((fit.evaluate(t) - v) ** 2))
        assert ours == pytest.approx(fit.cost, rel=1e-9)
        polished = _scipy_trf(t, v, _internal(fit.params))
        assert ours <= polished * 1.01 + 1e-12, (seed, ours, polished)
        close += ours <= polished * (1 + 1e-4) + 1e-12
        _assert_in_bounds_and_no_spike(fit, t)
    assert close >= 6, close


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # scipy's lm wanders into sigma -> 0
def test_fit_against_scipy_trf_and_lm_on_a_batch_of_human_like_profiles():
    """40 seeded random profiles; scipy trf with the fit's own bounds and scipy's unbounded lm,
    both from the fit's first peak-based start (sigma = 0.3), run here.

    The fit is multi-modal (three components on noisy data) and a race of starts under a fixed
    budget cannot beat a single converged run everywhere. Measured on 200 such profiles
    (benches/lognormal_peers.py): with max_iter=300 ours <= trf in 82 %, cost/trf median 0.988,
    worst 1.06 (the runner-up starts continue when the lead converges early); with the default
    budget in 39 %, median 1.004, worst 1.64 (on these 40: 90 %, 0.985, 1.08 and 42.5 %,
    1.002, 1.59). Asserted with margin: converged, ours <= trf(1 + 1e-6) in >= 70 %, median
    <= 0.995, worst <= 1.2; default budget, median <= 1.03, worst <= 3. No fit of ours has a
    spike; scipy's lm ends with one in about 40 % of these fits.
    """
    rng = np.random.default_rng(2024)
    ratios, ratios_fast, lm_spikes = [], [], 0
    for _ in range(40):
        t, v = noisy_axis_profile(rng)
        q0 = hrc.SigmaLognormal.initial_guesses(t, v, 3, [0.3])[0]
        trf = float(np.sum(_scipy_trf_result(t, v, q0).fun ** 2))
        lm = optimize.least_squares(_internal_residual(t, v), q0, method="lm")
        lm_spikes += bool(np.any(lm.x.reshape(-1, 4)[:, 2] < np.log(2 * (t[1] - t[0]))))
        fit = hrc.SigmaLognormal.fit(t, v, max_iter=300)
        fast = hrc.SigmaLognormal.fit(t, v)
        _assert_in_bounds_and_no_spike(fit, t)
        _assert_in_bounds_and_no_spike(fast, t)
        ratios.append(fit.cost / trf)
        ratios_fast.append(fast.cost / trf)
    ratios, ratios_fast = np.array(ratios), np.array(ratios_fast)
    assert np.mean(ratios <= 1 + 1e-6) >= 0.7, ratios
    assert np.median(ratios) <= 0.995 and ratios.max() <= 1.2, ratios
    assert np.median(ratios_fast) <= 1.03 and ratios_fast.max() <= 3.0, ratios_fast
    assert lm_spikes >= 8, lm_spikes  # the failure the bounds exist for


def test_fit_of_three_axes_at_once():
    t, v = _noisy_profile(0)
    V = np.stack([v, -v, 0.5 * v], axis=1)
    fit = hrc.SigmaLognormal.fit(t, V)
    assert fit.params.shape == (3, 3, 4)
    assert fit.evaluate(t).shape == (46, 3)
    scale = float(np.sum(V**2))
    assert fit.cost < 0.05 * scale


@pytest.mark.parametrize(
    "t, v, what",
    [
        (np.array([0.0, 0.1, 0.1, 0.2] + [0.3 + 0.1 * i for i in range(20)]), np.zeros(24), "strictly increasing"),
        (np.linspace(0, 1, 5), np.zeros(5), "too short"),
        (np.linspace(0, 1, 30), np.r_[np.zeros(29), np.nan], "finite"),
        (np.linspace(0, 1, 30), np.r_[np.inf, np.zeros(29)], "finite"),
        (np.r_[np.linspace(0, 1, 29), np.nan], np.zeros(30), "finite"),
        (np.linspace(0, 1, 30), np.zeros(29), "rows"),
        # Finite times more than 1.8e308 apart: the bounds overflowed and a clamp panicked.
        (np.r_[-1e308, np.linspace(-1e307, 1e307, 44), 1e308], np.zeros(46), "span"),
    ],
)
def test_bad_fit_input_raises(t, v, what):
    with pytest.raises(hrc.HrcError, match=what):
        hrc.SigmaLognormal.fit(t, v)


def test_an_overflowing_total_cost_of_a_fit_is_an_error():
    # Each axis's cost is finite (up to ~4e307 for velocities ~4e154, the fit's relative cost
    # about 0.025), their sum is inf. (At 1.34e154 the fit once stopped at its start, whose
    # larger cost overflowed the sum; fitted in its own scale it no longer does.)
    t = 0.01 * np.arange(8)
    v = 4e154 * np.exp(-((np.arange(8) - 4.0) ** 2) / 8)
    with pytest.raises(hrc.NumericalError, match="total cost"):
        hrc.SigmaLognormal.fit(t, np.stack([v, 2 * v, 3 * v], axis=1), n_components=1, n_starts=1, max_iter=1)
    one = hrc.SigmaLognormal.fit(t, v, n_components=1, n_starts=1, max_iter=1)
    assert np.isfinite(one.cost)


def test_bad_model_input_raises():
    with pytest.raises(hrc.HrcError):
        hrc.SigmaLognormal(np.array([[0.1, 0.0, 0.0, -0.2]]))  # sigma <= 0
    with pytest.raises(hrc.HrcError):
        hrc.SigmaLognormal(np.ones((3, 3)))
    with pytest.raises(hrc.HrcError):
        hrc.SigmaLognormal(PARAMS).evaluate([0.1, np.nan])
    with pytest.raises(hrc.HrcError):
        hrc.SigmaLognormal(PARAMS).adapted(np.tile([-1.0, 0.0, 1.0], 3))


finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(finite, st.floats(-5, 5), st.floats(-5, 3), st.floats(0.01, 3)), min_size=1, max_size=4),
    st.lists(st.floats(-10, 10), min_size=1, max_size=20),
)
def test_no_nan_from_finite_models(comps, times):
    m = hrc.SigmaLognormal(np.array(comps))
    assert np.all(np.isfinite(m.evaluate(np.array(times))))
    assert np.isfinite(m.displacement(min(times), max(times)))
    assert np.all(np.isfinite(m.jacobian(np.array(times))))


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-1e3, 1e3, allow_nan=False), min_size=13, max_size=60), st.floats(1e-3, 10))
def test_no_nan_from_fits_of_finite_data(v, dt):
    t = np.arange(len(v)) * dt
    fit = hrc.SigmaLognormal.fit(t, np.array(v))
    assert np.isfinite(fit.cost)
    assert np.all(np.isfinite(fit.params))


@pytest.mark.parametrize(
    "call",
    [
        lambda t, v: hrc.SigmaLognormal.fit(t, v, n_components=2**62),
        lambda t, v: hrc.SigmaLognormal.fit_bounds(t, v, 2**62),
        lambda t, v: hrc.SigmaLognormal.initial_guesses(t, v, 2**62),
        lambda t, v: hrc.SigmaLognormal.fit(t, v, n_starts=2**62),
        lambda t, v: hrc.SigmaLognormal.fit(t, v, n_starts=1001),
        # 32 MB of samples and 10**6 components asked for 32 TB: the process aborted.
        lambda t, v: hrc.SigmaLognormal.fit(np.arange(4 * 10**6 + 1) * 1e-3, np.zeros(4 * 10**6 + 1), n_components=10**6),
    ],
)
def test_impossible_fit_sizes_raise(call):
    """4N overflowing (it wrapped past the length check) and absurd start counts: an error
    naming the argument, not a PanicException from the allocator (nor, at 2**40 starts, an
    aborted process)."""
    t, v = _noisy_profile(0)
    with pytest.raises(hrc.InvalidArgumentError, match="n_components|n_starts"):
        call(t, v)


def test_overflowing_models_raise_instead_of_returning_inf_or_nan():
    """Finite parameters whose velocity overflows: two opposite 1e308 components gave NaN,
    a beta with huge factors an adapted model with infinite parameters, s > 709 an infinite
    sigma (s < -745 a zero one, w - s an infinite mu); each now raises. The same calls on a moderate model still return (oracle: the
    scipy test above)."""
    big = hrc.SigmaLognormal(np.array([[1e308, 0.0, -5.0, 0.1], [-1e308, 0.0, -5.0, 0.1]]))
    with pytest.raises(hrc.NumericalError, match="velocity"):
        big.evaluate([0.006, 0.0067])
    with pytest.raises(hrc.NumericalError):
        big.jacobian([0.006])
    same = hrc.SigmaLognormal(np.array([[1e308, 0.0, -5.0, 0.1], [1e308, 0.0, -5.0, 0.1]]))
    with pytest.raises(hrc.NumericalError, match="displacement"):
        same.displacement(0.0, 1.0)
    m = hrc.SigmaLognormal(np.array([[10.0, -0.05, -1.0, 0.28]]))
    with pytest.raises(hrc.HrcError, match="adapted parameters"):
        m.adapted([1e308, 0.0, 1e308])
    for q in ([1.0, 0.0, 800.0, 800.0], [1.0, 0.0, -800.0, -800.0], [1.0, 0.0, 1e308, -1e308]):
        with pytest.raises(hrc.HrcError, match="lognormal parameters"):
            hrc.SigmaLognormal.from_internal(q)
    assert np.all(np.isfinite(m.adapted([2.0, 0.1, 3.0]).evaluate(np.linspace(0, 2, 9))))


def test_outputs_beyond_the_size_limit_raise():
    """10**5 components' Jacobian at 10**5 times (3 MB and 0.8 MB of input) is 4*10**10
    values: the allocation aborted the process. It is refused, as is evaluate's."""
    m = hrc.SigmaLognormal(np.tile([0.01, -0.05, -1.0, 0.3], (10**5, 1)))
    t = np.linspace(0.0, 1.0, 10**5)
    with pytest.raises(hrc.InvalidArgumentError, match="limit"):
        m.jacobian(t)
    with pytest.raises(hrc.InvalidArgumentError, match="limit"):
        m.beta_jacobian(t, np.tile([1.0, 0.0, 1.0], 10**5))
    wide = hrc.SigmaLognormal(np.tile([0.01, -0.05, -1.0, 0.3], (10**5, 1, 1)))
    with pytest.raises(hrc.InvalidArgumentError, match="limit"):
        wide.evaluate(np.linspace(0.0, 1.0, 3000))
    assert m.jacobian(t[:5]).shape == (5, 4 * 10**5)
