"""The separation MILP (6.1) solver against scipy.optimize.milp (HiGHS) as the oracle."""

from __future__ import annotations

import numpy as np
import pytest

import hrc

milp_mod = pytest.importorskip("scipy.optimize")


def makespan(t1, t2, t_o, x_h) -> float:
    x = np.asarray(x_h, dtype=bool)
    return max(t_o + float(np.sum(np.asarray(t1)[x])), float(np.sum(np.asarray(t2)[~x])))


def highs_optimum(t1, t2, t_o, forbid_human, forbid_robot) -> float:
    """MILP (6.1) in variables [x_h (k), t]: min t, t1·x_h - t <= -t_o, -t2·x_h - t <= -Σt2."""
    from scipy.optimize import Bounds, LinearConstraint, milp

    k = len(t1)
    c = np.zeros(k + 1)
    c[-1] = 1.0
    a = np.zeros((2, k + 1))
    a[0, :k], a[0, -1] = t1, -1.0
    a[1, :k], a[1, -1] = -np.asarray(t2), -1.0
    ub = np.array([-t_o, -float(np.sum(t2))])
    lo = np.zeros(k + 1)
    hi = np.ones(k + 1)
    hi[-1] = np.inf
    for i in forbid_human:
        hi[i] = 0.0
    for i in forbid_robot:
        lo[i] = 1.0
    integrality = np.ones(k + 1)
    integrality[-1] = 0
    res = milp(
        c,
        constraints=LinearConstraint(a, -np.inf, ub),
        bounds=Bounds(lo, hi),
        integrality=integrality,
        options={"mip_rel_gap": 0.0},
    )
    assert res.success, res.message
    x_h = np.round(res.x[:k]).astype(bool)
    return makespan(t1, t2, t_o, x_h)


def test_matches_highs_on_random_instances() -> None:
    rng = np.random.default_rng(2021)
    for trial in range(200):
        k = int(rng.integers(0, 21))
        t1 = rng.uniform(0.2, 6.0, k)
        t2 = rng.uniform(0.2, 6.0, k)
        if trial % 3 == 0:  # equal durations: partition-like, many ties
            t2 = t1.copy()
        t_o = float(rng.uniform(0.0, 4.0))
        perm = rng.permutation(k)
        nf = int(rng.integers(0, max(1, k // 4) + 1))
        forbid_human = sorted(perm[:nf].tolist())
        forbid_robot = sorted(perm[nf : nf + int(rng.integers(0, max(1, k // 4) + 1))].tolist())
        t, x_h = hrc.solve_separation(
            t1, t2, t_o, forbid_human=forbid_human, forbid_robot=forbid_robot
        )
        assert len(x_h) == k
        assert all(not x_h[i] for i in forbid_human)
        assert all(x_h[i] for i in forbid_robot)
        assert t == pytest.approx(makespan(t1, t2, t_o, x_h), abs=1e-12)
        oracle = highs_optimum(t1, t2, t_o, forbid_human, forbid_robot)
        # Ours is exact: never worse than HiGHS's assignment, and HiGHS (gap 0) never better.
        assert t == pytest.approx(oracle, abs=1e-7), f"trial {trial}, k={k}"


def test_empty_horizon_and_capabilities() -> None:
    assert hrc.solve_separation([], [], 1.5) == (1.5, [])
    t, x_h = hrc.solve_separation([1.0, 1.0], [5.0, 5.0], 0.0, forbid_human=[0])
    assert x_h == [False, True] and t == 5.0


@pytest.mark.parametrize(
    "args, kwargs",
    [
        (([1.0], [1.0, 2.0], 0.0), {}),
        (([float("nan")], [1.0], 0.0), {}),
        (([1.0], [float("inf")], 0.0), {}),
        (([-1.0], [1.0], 0.0), {}),
        (([1.0], [1.0], -0.5), {}),
        (([1.0], [1.0], 0.0), {"forbid_human": [1]}),
        (([1.0], [1.0], 0.0), {"forbid_human": [0], "forbid_robot": [0]}),
        (([1.0], [1.0], 0.0), {"forbid_robot": ["a"]}),
        ((np.ones((2, 2)), np.ones(2), 0.0), {}),
        (([1.0] * 41, [1.0] * 41, 0.0), {}),
    ],
)
def test_bad_input_raises_hrc_error(args, kwargs) -> None:
    with pytest.raises(hrc.HrcError):
        hrc.solve_separation(*args, **kwargs)


@pytest.mark.parametrize("dtype", ["float32", "int64", ">f8", "float64"])
def test_empty_two_dimensional_times_are_refused_whatever_their_dtype(dtype) -> None:
    # A (0, 1) array of a dtype other than float64 was read as shape (0,) (rust-numpy's
    # array-like conversion tries a flat list first) and accepted as an empty horizon.
    with pytest.raises(hrc.ShapeError, match=r"shape \[0, 1\]"):
        hrc.solve_separation(np.zeros((0, 1), dtype=dtype), np.zeros(0), 0.0)
    assert hrc.solve_separation(np.zeros(0, dtype=dtype), np.zeros(0), 0.5) == (0.5, [])
