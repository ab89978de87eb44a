"""Peer comparison of the offline fit and the online step, measured in the same run.

Offline fit of 3 lognormal components to 46 noisy samples: hrc (multi-start bounded LM in
Rust) against scipy.optimize.least_squares with method "lm" (unbounded, analytic Jacobian)
and "trf" (bounded by the same box, analytic Jacobian), both from hrc's first peak-based start.
Prints each time, the final costs and the ratio. Run: ``python benches/lognormal_peers.py``.
"""

from __future__ import annotations

import time

import numpy as np
from scipy import optimize

import hrc
from hrc.prediction import LongTermPredictor

PARAMS = np.array([[0.30, -0.05, -1.0, 0.28], [0.04, -0.03, -0.45, 0.18], [0.01, -0.04, -0.2, 0.14]])


def residual_and_jac(t, v):
    def model(q):
        D, t0, w, s = q.reshape(-1, 4).T
        sigma, mu = np.exp(s), w - s
        x = t[:, None] - t0[None, :]
        safe = np.where(x > 0, x, 1.0)
        z = (np.log(safe) - mu) / sigma
        lam = np.where(x > 0, np.exp(-0.5 * z**2) / (sigma * np.sqrt(2 * np.pi) * safe), 0.0)
        return lam, z, safe, sigma, D

    def fun(q):
        lam, *_ , D = model(q)
        return lam @ D - v

    def jac(q):
        lam, z, x, sigma, D = model(q)
        dl = D * lam
        dD = lam
        dt0 = dl * (1 + z / sigma) / x
        dmu = dl * z / sigma
        dsig = dl * (z**2 - 1) / sigma
        J = np.empty((len(t), q.size))
        J[:, 0::4], J[:, 1::4], J[:, 2::4], J[:, 3::4] = dD, dt0, dmu, sigma * dsig - dmu
        return J

    return fun, jac


def best_time(fn, repeat: int) -> float:
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def main() -> None:
    np.seterr(all="ignore")  # scipy's unbounded lm wanders into sigma -> 0 (the spike failure)
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.4, 46)
    v = hrc.SigmaLognormal(PARAMS).evaluate(t) + rng.normal(0, 0.01, 46)
    lo, hi = hrc.SigmaLognormal.fit_bounds(t, v, 3)
    span = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    q0 = hrc.SigmaLognormal.initial_guesses(t, v, 3, [0.3])[0]
    q0 = np.minimum(np.maximum(q0, lo + 1e-9 * span), hi - 1e-9 * span)
    fun, jac = residual_and_jac(t, v)

    print("offline fit, 3 components, 46 samples")
    rows = []
    for starts in (1, 3):
        fit = hrc.SigmaLognormal.fit(t, v, n_starts=starts)
        rows.append((f"hrc fit ({starts} peak start(s) + greedy)", best_time(lambda: hrc.SigmaLognormal.fit(t, v, n_starts=starts), 20), fit.cost))
    r_lm = optimize.least_squares(fun, q0, jac=jac, method="lm")
    rows.append(("scipy least_squares lm (unbounded)", best_time(lambda: optimize.least_squares(fun, q0, jac=jac, method="lm"), 5), float(np.sum(r_lm.fun**2))))
    r_trf = optimize.least_squares(fun, q0, jac=jac, bounds=(lo, hi), method="trf")
    rows.append(("scipy least_squares trf (bounded)", best_time(lambda: optimize.least_squares(fun, q0, jac=jac, bounds=(lo, hi), method="trf"), 5), float(np.sum(r_trf.fun**2))))
    base = rows[0][1]
    for name, sec, cost in rows:
        print(f"  {name:42s} {sec * 1e6:10.1f} us   cost {cost:.6g}   time / hrc(1 start) {sec / base:6.2f}")

    print("online step (Algorithm 3 lines 1-22 through the Python API; lines 8-15 in Rust)")
    model = hrc.SigmaLognormal(np.stack([PARAMS, PARAMS * [1.2, 1, 1, 1], PARAMS * [-0.3, 1, 1, 1]]))
    goal = model.displacement(-1.0, 10.0)
    tt = np.arange(40) / 30.0
    xs = np.array([model.displacement(-1.0, s) for s in tt]) + rng.normal(0, 1e-3, (40, 3))

    def run_trial():
        p = LongTermPredictor(model, goal, dt=1 / 30)
        for s, x in zip(tt, xs):
            p.step(s, x)

    per_step = best_time(run_trial, 3) / len(tt)
    ad = hrc.LognormalAdapter(model)

    def core_steps():
        ad.reset()
        for k in range(1, len(tt)):
            ad.step(tt[k], (xs[k] - xs[k - 1]) * 30.0, goal - xs[k])

    core = best_time(core_steps, 3) / (len(tt) - 1)
    print(f"  lines 8-15 (LognormalAdapter.step)            {core * 1e6:10.1f} us per sample")
    print(f"  full LongTermPredictor.step (incl. lines 16-22) {per_step * 1e6:8.1f} us per sample")


if __name__ == "__main__":
    main()
