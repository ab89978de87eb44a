"""RLS-PAA (eqs. 4.3–4.7) and MSEE propagation (4.8)–(4.11) against plain dense numpy."""

from __future__ import annotations

import numpy as np
import pytest

import hrc


def dense_rls(phis, targets, n_f, n_out, lam1, lam2, delta, theta0, max_trace):
    """(4.6)–(4.7) written plainly with the full Φ = I ⊗ φᵀ and F ((n_out·n_f)²)."""
    n = n_f * n_out
    F = delta * np.eye(n)
    theta = theta0.ravel().copy()
    for phi, x in zip(phis, targets):
        Phi = np.kron(np.eye(n_out), phi[None, :])  # (n_out, n)
        e = x - Phi @ theta
        S = lam1 * np.eye(n_out) + lam2 * Phi @ F @ Phi.T
        theta = theta + F @ Phi.T @ np.linalg.solve(S, e)
        F = (F - lam2 * F @ Phi.T @ np.linalg.solve(S, Phi @ F)) / lam1
        tr = np.trace(F) / n_out  # tr P
        if tr > max_trace:
            F *= max_trace / tr
    return theta.reshape(n_out, n_f), F


@pytest.mark.parametrize("lam1,lam2", [(1.0, 1.0), (0.95, 1.0), (0.998, 1.0), (0.9, 1.7)])
def test_structured_equals_dense(lam1, lam2):
    rng = np.random.default_rng(1)
    n_f, n_out, steps = 6, 4, 300
    theta0 = rng.normal(size=(n_out, n_f))
    truth = rng.normal(size=(n_out, n_f))
    phis = rng.normal(size=(steps, n_f))
    phis[:, -1] = 1.0
    targets = phis @ truth.T + 0.1 * rng.normal(size=(steps, n_out))
    rls = hrc.RlsPaa(n_f, n_out, forgetting=lam1, lambda2=lam2, init_gain=100.0, theta0=theta0)
    for phi, x in zip(phis, targets):
        err = rls.update(phi, x)
        assert err.shape == (n_out,)
    theta_d, F_d = dense_rls(phis, targets, n_f, n_out, lam1, lam2, 100.0, theta0, rls.max_trace)
    np.testing.assert_allclose(rls.theta, theta_d, rtol=0, atol=1e-9)
    # F stays I ⊗ P
    np.testing.assert_allclose(np.kron(np.eye(n_out), rls.gain), F_d, rtol=0, atol=1e-9)


def test_trace_guard_matches_dense_under_poor_excitation():
    # one direction excited only: the guard acts, and the dense formula with the same guard agrees
    rng = np.random.default_rng(2)
    n_f, n_out = 5, 3
    phis = np.tile(rng.normal(size=n_f), (200, 1))
    targets = rng.normal(size=(200, n_out))
    rls = hrc.RlsPaa(n_f, n_out, forgetting=0.9, init_gain=10.0)
    for phi, x in zip(phis, targets):
        rls.update(phi, x)
    assert np.trace(rls.gain) == pytest.approx(rls.max_trace, rel=1e-12)
    theta_d, F_d = dense_rls(phis, targets, n_f, n_out, 0.9, 1.0, 10.0, np.zeros((n_out, n_f)), rls.max_trace)
    np.testing.assert_allclose(rls.theta, theta_d, atol=1e-9)
    np.testing.assert_allclose(np.kron(np.eye(n_out), rls.gain), F_d, atol=1e-9)


def test_predict_is_phi_theta():
    rng = np.random.default_rng(3)
    theta = rng.normal(size=(9, 41))
    rls = hrc.RlsPaa(41, 9, theta0=theta)
    phi = rng.normal(size=41)
    np.testing.assert_allclose(rls.predict(phi), theta @ phi, atol=1e-12)
    np.testing.assert_array_equal(rls.theta, theta)
    np.testing.assert_array_equal(rls.gain, 1000.0 * np.eye(41))


def test_lambda_choices_of_4_3_2():
    rng = np.random.default_rng(4)
    phi = rng.normal(size=3)
    # (1) least squares: after n_f exciting samples the fit is exact (up to the prior)
    truth = rng.normal(size=(2, 3))
    ls = hrc.RlsPaa(3, 2, forgetting=1.0, lambda2=1.0, init_gain=1e8)
    for _ in range(10):
        p = rng.normal(size=3)
        ls.update(p, truth @ p)
    np.testing.assert_allclose(ls.theta, truth, atol=1e-6)
    # (3) constant gain: F never changes, θ moves by gain·Φᵀe (LMS)
    cg = hrc.RlsPaa.constant_gain(3, 2, gain=0.05)
    e = cg.update(phi, [1.0, -1.0])
    np.testing.assert_array_equal(cg.gain, 0.05 * np.eye(3))
    np.testing.assert_allclose(cg.theta, 0.05 * np.outer(e, phi), atol=1e-15)


def test_million_constant_steps_stay_bounded():
    rls = hrc.RlsPaa(41, 9, forgetting=0.998)
    phi = np.zeros(41)
    phi[:5] = 0.3
    phi[-1] = 1.0
    target = np.linspace(-1, 1, 9)
    for _ in range(1_000_000):
        rls.update(phi, target)
    assert np.all(np.isfinite(rls.gain)) and np.all(np.isfinite(rls.theta))
    assert np.trace(rls.gain) <= rls.max_trace * (1 + 1e-12)
    assert np.min(np.linalg.eigvalsh(rls.gain)) > -1e-9
    np.testing.assert_allclose(rls.predict(phi), target, atol=1e-9)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"forgetting": 0.0},
        {"forgetting": 1.5},
        {"forgetting": float("nan")},
        {"lambda2": 0.0},
        {"lambda2": 2.5},
        {"init_gain": 0.0},
        {"init_gain": -1.0},
        {"init_gain": float("inf")},
        {"theta0": np.zeros((2, 2))},
        {"theta0": np.full((3, 4), np.nan)},
    ],
)
def test_bad_construction(kwargs):
    with pytest.raises(hrc.HrcError):
        hrc.RlsPaa(4, 3, **kwargs)


@pytest.mark.parametrize("dims", [(0, 3), (4, 0), (-1, 3), (4, -2)])
def test_bad_dimensions(dims):
    with pytest.raises(hrc.HrcError):
        hrc.RlsPaa(*dims)
    with pytest.raises(hrc.HrcError):
        hrc.MseePropagator(*dims)
    with pytest.raises(hrc.HrcError):
        hrc.RlsPaa.constant_gain(*dims, gain=0.1)


def test_bad_updates_raise_and_leave_state():
    rls = hrc.RlsPaa(4, 3)
    before = rls.theta.copy()
    for phi, x in [
        (np.ones(3), np.ones(3)),
        (np.ones(4), np.ones(2)),
        ([1.0, np.nan, 0, 0], np.ones(3)),
        (np.ones(4), [np.inf, 0, 0]),
        (np.full(4, 1e200), np.ones(3)),
        ("abc", np.ones(3)),
    ]:
        with pytest.raises(hrc.HrcError):
            rls.update(phi, x)
    with pytest.raises(hrc.HrcError):
        rls.predict(np.ones(5))
    assert rls.updates == 0
    np.testing.assert_array_equal(rls.theta, before)
    with pytest.raises(hrc.HrcError):
        hrc.MseePropagator(4, 3, window=0)
    m = hrc.MseePropagator(4, 3)
    with pytest.raises(hrc.HrcError):
        m.propagate(hrc.RlsPaa(5, 3), np.ones(5), np.eye(3))
    with pytest.raises(hrc.HrcError):
        m.propagate(rls, np.ones(4), np.eye(2))


def dense_msee(phis, rls_kw, n_f, n_out, window, noise):
    """(4.10)–(4.11) with dense Φ and K = F_{k+1}Φᵀ, δθ the mean of the last n_w changes."""
    n = n_f * n_out
    rls = hrc.RlsPaa(n_f, n_out, **rls_kw)
    X = np.zeros((n, n))
    E = np.zeros(n)
    hist = []
    rng = np.random.default_rng(7)
    preds = []
    for phi in phis:
        F = np.kron(np.eye(n_out), rls.gain)
        Phi = np.kron(np.eye(n_out), phi[None, :])
        S = rls_kw.get("forgetting", 0.998) * np.eye(n_out) + Phi @ F @ Phi.T
        K = F @ Phi.T @ np.linalg.inv(S)
        old = rls.theta.ravel().copy()
        rls.update(phi, rng.normal(size=n_out))
        hist.append(rls.theta.ravel() - old)
        d = np.mean(hist[-window:], axis=0)
        Xx = Phi @ X @ Phi.T + noise
        E_new = (np.eye(n) - K @ Phi) @ E + d
        X = (X - K @ Phi @ X - X @ Phi.T @ K.T + K @ Xx @ K.T
             + np.outer(E_new, d) + np.outer(d, E_new) - np.outer(d, d))
        E = E_new
        preds.append(Phi @ X @ Phi.T + noise)
    return X, E, preds


def test_msee_equals_dense_formula():
    rng = np.random.default_rng(5)
    n_f, n_out, window = 7, 3, 4
    phis = np.maximum(rng.normal(size=(120, n_f)), 0.0)
    phis[:, -1] = 1.0
    noise = np.diag([1e-2, 2e-2, 3e-2])
    kw = {"forgetting": 0.98, "init_gain": 50.0}
    X_d, E_d, preds_d = dense_msee(phis, kw, n_f, n_out, window, noise)
    rls = hrc.RlsPaa(n_f, n_out, **kw)
    m = hrc.MseePropagator(n_f, n_out, window=window)
    r2 = np.random.default_rng(7)
    for k, phi in enumerate(phis):
        rls.update(phi, r2.normal(size=n_out))
        if k % 2:
            m.propagate(rls, phi, noise)
            got = m.prediction_msee(phi, noise)
        else:
            _, nxt = m.propagate_predict(rls, phi, noise, phi)
            got = nxt + noise
        np.testing.assert_allclose(got, preds_d[k], rtol=1e-9, atol=1e-12)
    scale = np.abs(X_d).max()
    np.testing.assert_allclose(m.param_msee, X_d, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(m.param_bias, E_d, rtol=0, atol=1e-9 * max(1.0, np.abs(E_d).max()))
    # X_θ̃θ̃ − E Eᵀ stays positive semidefinite (a second moment about a mean)
    assert np.linalg.eigvalsh(m.param_msee - np.outer(m.param_bias, m.param_bias)).min() > -1e-9 * scale


def test_kronecker_msee_equals_dense_formula():
    # constant Var(w): X_θ̃θ̃ = V ⊗ Q + E Eᵀ exactly, with Q only n_f × n_f
    rng = np.random.default_rng(6)
    n_f, n_out, window = 7, 3, 4
    phis = np.maximum(rng.normal(size=(120, n_f)), 0.0)
    phis[:, -1] = 1.0
    noise = np.array([[1e-2, 3e-3, 0.0], [3e-3, 2e-2, -4e-3], [0.0, -4e-3, 3e-2]])
    kw = {"forgetting": 0.98, "init_gain": 50.0}
    X_d, E_d, preds_d = dense_msee(phis, kw, n_f, n_out, window, noise)
    rls = hrc.RlsPaa(n_f, n_out, **kw)
    m = hrc.KroneckerMsee(n_f, n_out, window=window)
    r2 = np.random.default_rng(7)
    for k, phi in enumerate(phis):
        rls.update(phi, r2.normal(size=n_out))
        phi_next = phis[(k + 1) % len(phis)]
        _, nxt = m.propagate_predict(rls, phi, noise, phi_next)
        np.testing.assert_allclose(m.prediction_msee(phi, noise), preds_d[k], rtol=1e-9, atol=1e-12)
        # the fused next-regressor part is (4.8) for phi_next without Var(w)
        np.testing.assert_allclose(nxt, m.prediction_msee(phi_next, noise) - noise, rtol=1e-9, atol=1e-12)
    scale = np.abs(X_d).max()
    np.testing.assert_allclose(m.param_msee(noise), X_d, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(m.param_bias, E_d, rtol=0, atol=1e-9 * max(1.0, np.abs(E_d).max()))
    assert m.q.shape == (n_f, n_f)
    np.testing.assert_allclose(m.param_msee(noise), np.kron(noise, m.q) + np.outer(E_d, E_d), atol=1e-9 * scale)
    with pytest.raises(hrc.HrcError):
        hrc.KroneckerMsee(n_f, n_out, window=0)
    with pytest.raises(hrc.HrcError):
        m.propagate_predict(rls, phis[0][:-1], noise, phis[0])
    with pytest.raises(hrc.HrcError):
        m.prediction_msee(phis[0], np.eye(2))
    with pytest.raises(hrc.HrcError):
        m.propagate_predict(rls, phis[0], noise * np.nan, phis[0])


def test_noise_estimator_ewma_and_floor():
    est = hrc.NoiseEstimator(3, memory=0.9, init=1e-4, floor=1e-8)
    np.testing.assert_allclose(est.value, 1e-4 * np.eye(3))
    rng = np.random.default_rng(0)
    raw = 1e-4 * np.eye(3)
    for _ in range(50):
        e = rng.normal(size=3) * 0.01
        pp = np.diag(rng.uniform(0, 2e-4, 3))
        raw = 0.9 * raw + 0.1 * (np.outer(e, e) - pp)
        got = est.update(e, pp)
        w, v = np.linalg.eigh(raw)
        np.testing.assert_allclose(got, (v * np.maximum(w, 1e-8)) @ v.T, atol=1e-15)
    for bad in ({"memory": 1.0}, {"memory": 0.0}, {"floor": 0.0}, {"init": -1.0}):
        with pytest.raises(hrc.HrcError):
            hrc.NoiseEstimator(3, **bad)
    with pytest.raises(hrc.HrcError):
        est.update([np.nan, 0, 0])
    with pytest.raises(hrc.HrcError):
        est.update([0, 0, 0], np.eye(2))


def test_import_hrc_does_not_import_torch():
    import subprocess
    import sys

    code = (
        "import sys, hrc, hrc.prediction; assert 'torch' not in sys.modules, 'torch imported'; "
        "assert hrc.RlsPaa and hrc.MseePropagator"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_joseph_form_from_the_gain_prior_is_the_gain():
    """The reading msee="rls" of (4.11): with Δθ zero mean (E[θ̃] = 0) and X_θ̃θ̃(0) =
    Var(w) ⊗ F₀, λ1 = 1, the Joseph form Q' = A Q Aᵀ + g gᵀ (A = I − gφᵀ) is P at every step."""
    rng = np.random.default_rng(5)
    n_f, delta = 5, 3.0
    rls = hrc.RlsPaa(n_f, 2, forgetting=1.0, init_gain=delta)
    q = delta * np.eye(n_f)
    for _ in range(60):
        phi = rng.normal(size=n_f)
        rls.update(phi, rng.normal(size=2))
        g = rls.last_gain_vector
        a = np.eye(n_f) - np.outer(g, phi)
        q = a @ q @ a.T + np.outer(g, g)
        np.testing.assert_allclose(rls.gain, q, rtol=1e-9, atol=1e-12)


def test_predictive_msee_matches_monte_carlo_on_a_linear_gaussian_model():
    """Oracle: θ ~ N(θ₀, V ⊗ δI), x = Φθ + w, w ~ N(0, V). After RLS (λ1 = 1) on a fixed
    regressor sequence, the error of a new prediction has second moment (1 + φᵀPφ) V
    (X_θ̃θ̃ = V ⊗ P in (4.8)); checked against the empirical second moment of many runs."""
    rng = np.random.default_rng(6)
    n_f, n_out, steps, runs, delta = 4, 2, 12, 4000, 0.5
    v = np.array([[1.0, 0.6], [0.6, 2.0]]) * 1e-2
    lv = np.linalg.cholesky(v)
    phis = rng.normal(size=(steps + 1, n_f))
    errs = np.empty((runs, n_out))
    for r in range(runs):
        theta = (lv @ rng.normal(size=(n_out, n_f))) * np.sqrt(delta)  # rows: outputs
        rls = hrc.RlsPaa(n_f, n_out, forgetting=1.0, init_gain=delta)
        for phi in phis[:-1]:
            rls.update(phi, theta @ phi + lv @ rng.normal(size=n_out))
        errs[r] = theta @ phis[-1] + lv @ rng.normal(size=n_out) - rls.predict(phis[-1])
    s = phis[-1] @ rls.gain @ phis[-1]
    predicted = (1.0 + s) * v
    empirical = errs.T @ errs / runs
    # standard error of a second moment from 4000 Gaussian samples: ~2.3 % of the scale
    np.testing.assert_allclose(empirical, predicted, rtol=0.08, atol=0.08 * predicted.max())
    assert s > 0.2  # the parameter part is far above the tolerance: V alone would fail
    # coverage of the 95 % ellipse (χ²(2)) of the predicted MSEE
    m2 = np.einsum("ri,ij,rj->r", errs, np.linalg.inv(predicted), errs)
    assert 0.93 <= np.mean(m2 <= 5.991464547107979) <= 0.97


def test_noise_estimator_matrix_init():
    init = np.array([[2.0, 0.5], [0.5, 1.0]])
    est = hrc.NoiseEstimator(2, memory=0.5, init=init)
    np.testing.assert_allclose(est.value, init, rtol=1e-12)
    np.testing.assert_allclose(est.update([2.0, 0.0]), 0.5 * init + 0.5 * np.diag([4.0, 0.0]), rtol=1e-12)
    np.testing.assert_allclose(hrc.NoiseEstimator(2, init=0.3).value, 0.3 * np.eye(2))
    for bad in (np.eye(3), [[1.0, np.nan], [0.0, 1.0]], "x"):
        with pytest.raises((hrc.HrcError, TypeError)):
            hrc.NoiseEstimator(2, init=bad)


def test_an_overflowing_update_is_an_error_and_changes_nothing():
    rls = hrc.RlsPaa(1, 1)
    rls.update([0.5], [1.0])

    def state():
        return (rls.theta.copy(), rls.gain.copy(), rls.last_gain_vector.copy(), rls.last_dtheta.copy(),
                rls.updates)

    before = state()
    phi = np.sqrt(1e308 / rls.gain[0, 0])  # φᵀPφ = 1e308 is finite, (Pφ)² overflows in (4.7)
    with pytest.raises(hrc.NumericalError):
        rls.update([phi], [0.0])
    after = state()
    for a, b in zip(before, after):
        np.testing.assert_array_equal(a, b)
    rls.update([0.5], [1.0])
    assert np.all(np.isfinite(rls.gain))


def test_lost_definiteness_resets_the_gain_and_keeps_identifying():
    # F₀ = 1e8 I with features of 1e3: λ2 φᵀPφ ≈ 1e16, where rounding breaks (4.7)
    rng = np.random.default_rng(0)
    n_f = 20
    mix, truth = rng.normal(size=(n_f, n_f)), rng.normal(size=n_f)
    rls = hrc.RlsPaa(n_f, 1, forgetting=1.0, init_gain=1e8)
    for _ in range(500):
        phi = 1e3 * rng.normal(size=n_f) @ mix
        rls.update(phi, [phi @ truth])
    assert rls.resets > 0
    np.testing.assert_allclose(rls.theta[0], truth, atol=1e-4)


@pytest.mark.parametrize("make", [
    lambda: hrc.RlsPaa(2**32, 2**32),
    lambda: hrc.RlsPaa(10**6, 1),
    lambda: hrc.MseePropagator(100_000, 9),
    lambda: hrc.MseePropagator(2, 4, window=2**61 + 1),
    lambda: hrc.KroneckerMsee(4, 3, window=10**12),
    lambda: hrc.NoiseEstimator(2**32),
    lambda: hrc.KroneckerMsee(2000, 100).param_msee(np.eye(100)),
])
def test_oversized_dimensions_are_errors_not_aborts(make):
    with pytest.raises(hrc.InvalidArgumentError, match="limit"):
        make()


def test_noise_estimator_dimension_is_bounded_by_its_cubic_update():
    # 16384² values passed the element limit: the constructor's O(n³) projection of 2 GB
    # matrices ran for many minutes in 6+ GB (every update would again).
    for n in (2049, 4097, 2**14):
        with pytest.raises(hrc.InvalidArgumentError, match="limit of 2048"):
            hrc.NoiseEstimator(n)
        with pytest.raises(hrc.InvalidArgumentError, match="limit of 2048"):
            hrc.NoiseEstimator(n, init=0.5)
    assert hrc.NoiseEstimator(64).value.shape == (64, 64)


def test_overflowing_msee_and_noise_steps_are_errors():
    one = hrc.RlsPaa(1, 1)
    kron = hrc.KroneckerMsee(1, 1, window=2)
    one.update([1.0], [1.0])
    kron.propagate_predict(one, [1.0], np.eye(1), [1.0])
    before = kron.prediction_msee([1.0], np.eye(1))
    one.update([1.0], [1e308])  # E[θ̃] ≈ 1e308: (ΦE)² overflows
    with pytest.raises(hrc.NumericalError, match="undone"):
        kron.propagate_predict(one, [1.0], np.eye(1), [1.0])
    np.testing.assert_array_equal(kron.prediction_msee([1.0], np.eye(1)), before)

    rls = hrc.RlsPaa(3, 2, forgetting=0.98)
    blocks = hrc.MseePropagator(3, 2, window=2)
    phi = np.array([1.0, 0.5, 1.0])
    with pytest.raises(hrc.NumericalError):
        for _ in range(5):
            rls.update(phi, [1.0, 2.0])
            blocks.propagate_predict(rls, phi, 1.7e308 * np.eye(2), phi)
    rls.update(phi, [1.0, 2.0])
    with pytest.raises(hrc.NumericalError, match="earlier step"):
        blocks.propagate_predict(rls, phi, np.eye(2), phi)

    noise = hrc.NoiseEstimator(2)
    value = noise.value.copy()
    with pytest.raises(hrc.NumericalError):
        noise.update([1e200, 1e200])
    np.testing.assert_array_equal(noise.value, value)


@pytest.mark.parametrize("phi", [b"abcd", "abcd", bytearray(b"abcd"), np.ones(4) + 1j, np.array(list("1234"))])
def test_non_real_inputs_are_rejected_not_reinterpreted(phi):
    rls = hrc.RlsPaa(4, 1, theta0=np.ones(4))
    with pytest.raises(hrc.ShapeError, match="real numbers"):
        rls.predict(phi)
    with pytest.raises(hrc.ShapeError, match="real numbers"):
        rls.update(phi, [0.0])
    assert rls.updates == 0


def test_overflowing_predictions_and_negative_variances_are_errors():
    with pytest.raises(hrc.NumericalError, match="not finite"):
        hrc.RlsPaa(4, 3, theta0=np.full(12, 1e10)).predict(np.full(4, 1e300))
    for msee in (hrc.KroneckerMsee(4, 3), hrc.MseePropagator(4, 3)):
        with pytest.raises(hrc.InvalidArgumentError, match="non-negative"):
            msee.prediction_msee(np.ones(4), -np.eye(3))
    rls = hrc.RlsPaa(4, 3)
    rls.update(np.ones(4), np.ones(3))
    with pytest.raises(hrc.InvalidArgumentError, match="non-negative"):
        hrc.KroneckerMsee(4, 3).propagate_predict(rls, np.ones(4), -np.eye(3), np.ones(4))
    # a large but finite prior stays finite (its symmetrization must not overflow)
    big = hrc.NoiseEstimator(3, init=1e308)
    assert np.all(np.isfinite(big.value)) and big.value[0, 0] == 1e308


def test_msee_steps_must_follow_one_update_each():
    phi = np.array([1.0, 0.5, 1.0])
    rls = hrc.RlsPaa(3, 2)
    for m in (hrc.MseePropagator(3, 2), hrc.KroneckerMsee(3, 2)):
        rls.update(phi, [1.0, 2.0])
        with pytest.raises(hrc.InvalidArgumentError, match="regressor"):
            m.propagate_predict(rls, phi * 2, np.eye(2), phi)
        m.propagate_predict(rls, phi, np.eye(2), phi)
        with pytest.raises(hrc.InvalidArgumentError, match="one step after every update"):
            m.propagate_predict(rls, phi, np.eye(2), phi)
        other = hrc.RlsPaa(3, 2)
        other.update(phi, [1.0, 2.0])
        other.update(phi, [1.0, 2.0])
        with pytest.raises(hrc.InvalidArgumentError, match="not the one"):
            m.propagate_predict(other, phi, np.eye(2), phi)
