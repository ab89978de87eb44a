"""The long-term experiment's results.json contract (a quick run)."""

from __future__ import annotations

import json

from hrc.experiments.framework import run_experiment
from hrc.experiments.long_term import METHODS, PROGRESS


def test_quick_run_writes_the_contract(tmp_path, monkeypatch):
    monkeypatch.delenv("HRC_REAL_DATA", raising=False)
    res = run_experiment("long-term", tmp_path, seed=0, quick=True)
    on_disk = json.loads((tmp_path / "long-term" / "results.json").read_text())
    assert on_disk["measured"] == res["measured"]
    for key in ("duration_error_pct", "distance_error_mm"):
        table = res["measured"][key]
        assert set(table) == set(METHODS)
        for m in METHODS:
            assert set(table[m]) == {str(p) for p in PROGRESS}
            assert all(v is not None and v >= 0 for v in table[m].values())
    report = (tmp_path / "long-term" / "report.md").read_text()
    assert "Table 5.2" in report and ("**Met**" in report or "**Missed**" in report)
