"""`hrc reproduce short-term --quick`: the results.json contract of issue 3."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest


def test_coverage_interval_matches_the_binomial_on_independent_steps_and_widens_on_runs():
    from hrc.experiments.short_term import coverage_interval

    rng = np.random.default_rng(3)
    n, p = 3000, 0.93
    iid = (rng.random((n, 3)) < p).astype(float)
    lo, hi = coverage_interval(iid, np.random.default_rng(1))
    est = iid.mean()
    assert lo < est < hi
    binomial = 2 * 1.96 * math.sqrt(p * (1 - p) / (3 * n))  # three independent horizons per step
    assert 0.7 * binomial < hi - lo < 1.4 * binomial
    # the same misses clustered into runs of 20 steps: far fewer independent pieces, wider
    runs = np.repeat((rng.random(n // 20) < p).astype(float), 20)[:, None].repeat(3, axis=1)
    rlo, rhi = coverage_interval(runs, np.random.default_rng(1))
    assert rhi - rlo > 2.5 * (hi - lo)
    assert coverage_interval(np.ones((100, 3)), np.random.default_rng(0)) == [1.0, 1.0]
    assert coverage_interval(np.ones((39, 3)), np.random.default_rng(0)) is None


def test_quick_run_writes_the_contract(tmp_path, monkeypatch, real_data):
    pytest.importorskip("torch")
    pytest.importorskip("matplotlib")
    from hrc.experiments import run_experiment

    monkeypatch.setenv("HRC_REAL_DATA", str(real_data))
    run_experiment("short-term", tmp_path, seed=0, quick=True)
    res = json.loads((tmp_path / "short-term" / "results.json").read_text())
    msee = res["measured"]["msee_cm2"]
    cov = res["measured"]["coverage95"]
    for kind in ("TI", "TV", "CMU", "Kinect_sim"):
        assert set(msee[kind]) == {"rls_paa", "identifier", "rls_paa_no_adapt", "identifier_no_adapt"}
        for v in msee[kind].values():
            assert v is not None and math.isfinite(v) and v > 0
        assert 0.0 <= cov[kind] <= 1.0
        lo, hi = res["measured"]["coverage95_interval"][kind]
        assert 0.0 <= lo <= hi <= 1.0
        rls_minus_offline = res["measured"]["msee_cm2_difference_interval"][kind]["rls_paa - rls_paa_no_adapt"]
        est, lo, hi = rls_minus_offline
        assert lo <= est <= hi
        assert est == pytest.approx(msee[kind]["rls_paa"] - msee[kind]["rls_paa_no_adapt"], rel=1e-9, abs=1e-12)
    report = (tmp_path / "short-term" / "report.md").read_text()
    assert "Table 4.2" in report and ("Met" in report or "Missed" in report)
    same = res["measured"]["msee_cm2_same_network"]
    for kind in ("TI", "TV", "CMU", "Kinect_sim"):  # the network spread beside the rule difference
        nets = abs(msee[kind]["rls_paa_no_adapt"] - msee[kind]["identifier_no_adapt"])
        rules = abs(same[kind]["rls_paa"] - same[kind]["identifier"])
        assert f"{kind} {nets:.3f} vs {rules:.3f}" in report
    # the contract columns run (4.3) as written; the skip-connection reading is reported beside them
    assert res["config"]["output"] == "position"
    assert set(res["measured"]["msee_cm2_displacement_output"]) == set(msee)
    assert "The other reading of the output" in report
    # F₀ and λ1 chosen together from their grids; at the library's λ1 the row that keeps λ1
    # fixed is the same run (its δ is the best at that λ1, the mean ignores κ)
    m, cfg = res["measured"], res["config"]
    for kind in ("TI", "TV", "CMU", "Kinect_sim"):
        assert m["forgetting"][kind] in cfg["forgetting_grid"]
        assert m["init_gain"][kind] in cfg["init_gain_grid"]
        assert m["identifier_lr"][kind] in cfg["identifier_lr_grid"]
        fixed = m["paper_gain"][kind]["rls_paa_fixed_forgetting"]
        assert math.isfinite(fixed) and fixed > 0
        if m["forgetting"][kind] == cfg["forgetting"]:
            assert fixed == msee[kind]["rls_paa"]
    assert (tmp_path / "short-term" / "fig4_3_parameters.png").exists()
    assert (tmp_path / "short-term" / "fig4_4_errors.png").exists()


def test_the_ordering_goal_reads_table_4_2_as_the_paper_pairs_it():
    """The goal's reading must hold on the paper's own numbers: Table 4.2 meets "each adapted
    method below its own offline network, RLS-PAA below the identifier" on all four datasets,
    and fails the stricter "identifier below the better offline network" on TI, TV and Kinect."""
    from hrc.experiments.short_term import PAPER_MSEE, ordered, ordered_strict

    assert all(ordered(PAPER_MSEE[k]) for k in PAPER_MSEE)
    assert {k for k in PAPER_MSEE if not ordered_strict(PAPER_MSEE[k])} == {"TI", "TV", "Kinect"}
    base = {"rls_paa": 1.0, "identifier": 2.0, "rls_paa_no_adapt": 3.0, "identifier_no_adapt": 4.0}
    assert ordered(base) and ordered_strict(base)
    assert not ordered({**base, "identifier": 4.5})  # identifier worse than its own offline network
    assert not ordered({**base, "rls_paa": 2.5})  # RLS-PAA behind the identifier
    assert not ordered({**base, "rls_paa_no_adapt": 0.5, "rls_paa": 0.9, "identifier": 2.0})  # RLS-PAA worse than its own
    assert ordered({**base, "rls_paa_no_adapt": 1.5}) and not ordered_strict({**base, "rls_paa_no_adapt": 1.5})
    assert ordered({**base, "rls_paa": None}) is None


def test_a_diverged_grid_value_never_wins_the_validation_choice():
    from hrc.experiments.short_term import _best

    assert _best({(1.0, 0.99): float("nan"), (10.0, 0.99): 3.0, (0.1, 1.0): float("inf"), (1.0, 1.0): 2.5}) == (1.0, 1.0)
    assert _best({1e-2: float("nan"), 1e-5: 7.0}) == 1e-5


def test_evaluations_in_worker_processes_equal_those_run_here(tmp_path, monkeypatch):
    """The experiment runs its evaluations in spawned worker processes (for wall time only):
    every number, array and trained weight must equal the same evaluation run in this
    process, bit for bit."""
    torch = pytest.importorskip("torch")
    from hrc.experiments.framework import Context
    from hrc.experiments.short_term import _config, _datasets, _evaluate_all

    ctx = Context(name="short-term", out_dir=tmp_path, seed=0, quick=True)
    cfg = {**_config(True), "epochs": 2}
    ti = _datasets(ctx, cfg, kinds=("TI",))["TI"]
    jobs = {("TI", s): (ti, cfg, s, cfg["batch_size"]) for s in (0, 2)}
    seen: list[float] = []
    here = _evaluate_all(jobs, seen.append, workers=1)
    there = _evaluate_all(jobs, seen.append, workers=2)
    assert set(here) == set(there) == set(jobs) and seen[-1] == pytest.approx(0.9)
    for key in jobs:
        (runs_a, net_a, *rest_a), (runs_b, net_b, *rest_b) = here[key], there[key]
        assert rest_a == rest_b and set(runs_a) == set(runs_b)
        for method in runs_a:
            for name, value in runs_a[method].items():
                other = runs_b[method][name]
                if isinstance(value, np.ndarray):
                    assert np.array_equal(value, other, equal_nan=True), (key, method, name)
                else:
                    assert value == other or (value != value and other != other), (key, method, name)
        for (na, a), (nb, b) in zip(net_a.state_dict().items(), net_b.state_dict().items()):
            assert na == nb and torch.equal(a, b)
    # Different seeds are different evaluations (the comparison above can fail).
    assert here[("TI", 0)][0]["rls_paa"]["msee_cm2"] != here[("TI", 2)][0]["rls_paa"]["msee_cm2"]
    # Where no worker process can be made, every job runs here instead, with the same numbers.
    import concurrent.futures

    def refused(*args, **kwargs):
        raise PermissionError("sem_open: operation not permitted")

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", refused)
    fallback = _evaluate_all(jobs, seen.append, workers=2)
    assert {k: v[0]["rls_paa"]["msee_cm2"] for k, v in fallback.items()} == \
        {k: v[0]["rls_paa"]["msee_cm2"] for k, v in here.items()}
