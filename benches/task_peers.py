"""Peer comparison of the separation MILP (6.1) solver and Algorithm 4.

Prints, measured in the same run: hrc.solve_separation, highspy (HiGHS directly) and
scipy.optimize.milp (HiGHS through scipy) on the same random instances at k = 5, 10, 15, 20,
with the ratios; and Algorithm 4 on the complete desktop-assembly demonstration set.
Budgets: k = 10 <= 5 us, k = 20 <= 50 us through Python; Algorithm 4 on the desktop <= 1 ms.

    python benches/task_peers.py [--repeats N]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import hrc


def best_time(fn, repeats: int, inner: int) -> float:
    """Best of ``repeats`` mean times of ``inner`` calls (s)."""
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        best = min(best, (time.perf_counter() - t) / inner)
    return best


def scipy_solve(t1, t2, t_o):
    from scipy.optimize import Bounds, LinearConstraint, milp

    k = len(t1)
    c = np.zeros(k + 1)
    c[-1] = 1.0
    a = np.zeros((2, k + 1))
    a[0, :k], a[0, -1] = t1, -1.0
    a[1, :k], a[1, -1] = -t2, -1.0
    ub = np.array([-t_o, -t2.sum()])
    integrality = np.ones(k + 1)
    integrality[-1] = 0
    hi = np.ones(k + 1)
    hi[-1] = np.inf
    return milp(c, constraints=LinearConstraint(a, -np.inf, ub), bounds=Bounds(np.zeros(k + 1), hi),
                integrality=integrality, options={"mip_rel_gap": 0.0})


def highspy_solver(t1, t2, t_o):
    import highspy

    k = len(t1)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("mip_rel_gap", 0.0)
    inf = highspy.kHighsInf
    for _ in range(k):
        h.addVar(0.0, 1.0)
    h.addVar(0.0, inf)
    h.changeColsIntegrality(k, np.arange(k, dtype=np.int32), np.array([highspy.HighsVarType.kInteger] * k))
    h.changeColCost(k, 1.0)
    idx = np.arange(k + 1, dtype=np.int32)
    h.addRow(-inf, -t_o, k + 1, idx, np.append(t1, -1.0))
    h.addRow(-inf, -float(t2.sum()), k + 1, idx, np.append(-t2, -1.0))

    def run():
        h.clearSolver()
        h.run()
        return h.getInfo().objective_function_value

    return run


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    print(f"{'k':>3} {'hrc (us)':>10} {'highspy (us)':>13} {'scipy.milp (us)':>16} {'highspy/hrc':>12} {'scipy/hrc':>10}")
    for k in (5, 10, 15, 20):
        t1 = rng.uniform(0.5, 5.0, k)
        t2 = rng.uniform(0.5, 5.0, k)
        t_o = 1.0
        l1, l2 = t1.tolist(), t2.tolist()
        ours = best_time(lambda: hrc.solve_separation(l1, l2, t_o), args.repeats, 2000)
        try:
            run = highspy_solver(t1, t2, t_o)
            peer_h = best_time(run, args.repeats, 20)
        except ImportError:
            peer_h = float("nan")
        try:
            peer_s = best_time(lambda: scipy_solve(t1, t2, t_o), args.repeats, 10)
        except ImportError:
            peer_s = float("nan")
        print(f"{k:>3} {ours * 1e6:>10.2f} {peer_h * 1e6:>13.1f} {peer_s * 1e6:>16.1f} "
              f"{peer_h / ours:>12.0f} {peer_s / ours:>10.0f}")
    from hrc.planning.tasks import demonstrations, desktop_model

    truth = desktop_model()
    demos = demonstrations(truth)
    alg = best_time(lambda: hrc.TaskModel.from_demonstrations(demos, objects=truth.actions), args.repeats, 200)
    print(f"Algorithm 4 on the desktop assembly ({len(demos)} demonstrations of 9 actions): "
          f"{alg * 1e3:.3f} ms (budget 1 ms)")


if __name__ == "__main__":
    main()
