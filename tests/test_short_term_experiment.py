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
    assert (tmp_path / "short-term" / "fig4_3_parameters.png").exists()
    assert (tmp_path / "short-term" / "fig4_4_errors.png").exists()
