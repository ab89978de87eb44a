"""Peer comparison of the offline fit and the online step, measured in the same run.

Offline fit of 3 lognormal components to 46 noisy samples: hrc (raced multi-start bounded LM
with variable projection, in Rust) against scipy.optimize.least_squares with method "lm"
(unbounded, analytic Jacobian) and "trf" (bounded by hrc's own box, ``fit_bounds``, analytic
Jacobian), both from hrc's first peak-based start (sigma = 0.3). Prints each time (best of
repeats), the final costs and the ratios; then the same on a seeded batch of random human-like
noisy 3-lognormal profiles: the fraction where ours <= trf * (1 + 1e-6), the median / worst
cost ratio, the spike-failure rate (a component narrower than two sample intervals) of ours,
trf and lm, and the median times. Run: ``python benches/lognormal_peers.py [--batch N]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy import optimize

import hrc
from hrc.prediction import LongTermPredictor
from hrc.sim.reaching import noisy_axis_profile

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
        lam, *_, D = model(q)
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


def best_time(fn, repeat: int, rounds: int = 7) -> float:
    """The smallest mean over ``rounds`` of ``repeat`` calls (best of repeats: a shared
    machine's load only ever adds time)."""
    best = np.inf
    for _ in range(rounds):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def peer_start(t, v):
    """hrc's bounds and first peak-based start (nudged inside the box, as trf requires)."""
    lo, hi = hrc.SigmaLognormal.fit_bounds(t, v, 3)
    q0 = hrc.SigmaLognormal.initial_guesses(t, v, 3, [0.3])[0]
    span = hi - lo
    return lo, hi, np.minimum(np.maximum(q0, lo + 1e-9 * span), hi - 1e-9 * span)


def spike(q: np.ndarray, t: np.ndarray) -> bool:
    """A component narrower than two sample intervals (width sigma e^mu = e^w < 2 dt)."""
    return bool(np.any(np.asarray(q).reshape(-1, 4)[:, 2] < np.log(2 * (t[1] - t[0])) - 1e-9))


def bench_profile() -> None:
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.4, 46)
    v = hrc.SigmaLognormal(PARAMS).evaluate(t) + rng.normal(0, 0.01, 46)
    lo, hi, q0 = peer_start(t, v)
    fun, jac = residual_and_jac(t, v)

    print("offline fit, 3 components, 46 samples (bench profile)")
    rows = []
    for label, kw in [("default budget", {}), ("max_iter=300", {"max_iter": 300})]:
        fit = hrc.SigmaLognormal.fit(t, v, **kw)
        rows.append((f"hrc fit ({label})", best_time(lambda kw=kw: hrc.SigmaLognormal.fit(t, v, **kw), 1, 3000), fit.cost))
    r_lm = optimize.least_squares(fun, q0, jac=jac, method="lm")
    rows.append(("scipy least_squares lm (unbounded)", best_time(lambda: optimize.least_squares(fun, q0, jac=jac, method="lm"), 1, 30), float(np.sum(r_lm.fun**2))))
    r_trf = optimize.least_squares(fun, q0, jac=jac, bounds=(lo, hi), method="trf")
    trf_cost = float(np.sum(r_trf.fun**2))
    rows.append(("scipy least_squares trf (same bounds)", best_time(lambda: optimize.least_squares(fun, q0, jac=jac, bounds=(lo, hi), method="trf"), 1, 10), trf_cost))
    base = rows[0][1]
    for name, sec, cost in rows:
        print(f"  {name:40s} {sec * 1e6:10.1f} us   cost {cost:.8g}   cost/trf {cost / trf_cost:8.5f}   time/hrc {sec / base:7.2f}")


def batch(n: int, seed: int = 1) -> None:
    rng = np.random.default_rng(seed)
    rows = []
    for _ in range(n):
        t, v = noisy_axis_profile(rng)
        lo, hi, q0 = peer_start(t, v)
        fun, jac = residual_and_jac(t, v)
        a = time.perf_counter()
        fit = hrc.SigmaLognormal.fit(t, v)
        b = time.perf_counter()
        fit300 = hrc.SigmaLognormal.fit(t, v, max_iter=300)
        c = time.perf_counter()
        rt = optimize.least_squares(fun, q0, jac=jac, bounds=(lo, hi), method="trf")
        d = time.perf_counter()
        rl = optimize.least_squares(fun, q0, jac=jac, method="lm")
        e = time.perf_counter()
        qo = hrc.SigmaLognormal.fit(t, v).params
        qo = np.column_stack([qo[:, 0], qo[:, 1], qo[:, 2] + np.log(qo[:, 3]), np.log(qo[:, 3])])
        rows.append((fit.cost, fit300.cost, np.sum(rt.fun**2), np.sum(rl.fun**2), b - a, c - b, d - c, e - d, spike(qo, t), spike(rt.x, t), spike(rl.x, t)))
    a = np.array(rows, dtype=float)
    print(f"batch: {n} random human-like noisy 3-lognormal profiles of 46 samples (seed {seed}); trf and lm from hrc's first start, trf with hrc's bounds")
    for col, label, tcol in [(0, "hrc fit (default budget)", 4), (1, "hrc fit (max_iter=300)", 5)]:
        ratio = a[:, col] / a[:, 2]
        print(
            f"  {label:26s} ours <= trf(1+1e-6): {np.mean(ratio <= 1 + 1e-6):5.1%}   cost/trf median {np.median(ratio):.4f}"
            f"  p90 {np.quantile(ratio, 0.9):.4f}  worst {ratio.max():.4f}  best {ratio.min():.4f}   ours <= lm: {np.mean(a[:, col] <= a[:, 3] * (1 + 1e-6)):5.1%}"
            f"   median time {np.median(a[:, tcol]) * 1e6:8.1f} us"
        )
    print(f"  scipy trf (bounded)        median time {np.median(a[:, 6]) * 1e6:8.1f} us   ({np.median(a[:, 6] / a[:, 4]):.0f}x hrc default)")
    print(f"  scipy lm (unbounded)       median time {np.median(a[:, 7]) * 1e6:8.1f} us   ({np.median(a[:, 7] / a[:, 4]):.0f}x hrc default)")
    print(f"  spike failures (a component < 2 sample intervals wide): hrc {a[:, 8].mean():.1%}, trf {a[:, 9].mean():.1%}, lm {a[:, 10].mean():.1%}")


def online() -> None:
    rng = np.random.default_rng(0)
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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--batch", type=int, default=200, help="random profiles (0: skip)")
    args = ap.parse_args()
    np.seterr(all="ignore")  # scipy's unbounded lm wanders into sigma -> 0 (the spike failure)
    bench_profile()
    if args.batch:
        batch(args.batch)
    online()


if __name__ == "__main__":
    main()
