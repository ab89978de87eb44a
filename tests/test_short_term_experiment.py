"""`hrc reproduce short-term --quick`: the results.json contract of issue 3."""

from __future__ import annotations

import json
import math

import pytest

pytest.importorskip("torch")
pytest.importorskip("matplotlib")


def test_quick_run_writes_the_contract(tmp_path, monkeypatch, real_data):
    from hrc.experiments import run_experiment

    monkeypatch.setenv("HRC_REAL_DATA", str(real_data))
    run_experiment("short-term", tmp_path, seed=0, quick=True)
    res = json.loads((tmp_path / "short-term" / "results.json").read_text())
    msee = res["measured"]["msee_cm2"]
    cov = res["measured"]["coverage95"]
    for kind in ("TI", "TV", "CMU"):
        assert set(msee[kind]) == {"rls_paa", "identifier", "rls_paa_no_adapt", "identifier_no_adapt"}
        for v in msee[kind].values():
            assert v is not None and math.isfinite(v) and v > 0
        assert 0.0 <= cov[kind] <= 1.0
    report = (tmp_path / "short-term" / "report.md").read_text()
    assert "Table 4.2" in report and ("Met" in report or "Missed" in report)
    assert (tmp_path / "short-term" / "fig4_3_parameters.png").exists()
    assert (tmp_path / "short-term" / "fig4_4_errors.png").exists()
