"""The ch. 6 experiments run in quick mode and honour their results.json contract."""

from __future__ import annotations

import json

import pytest

pytest.importorskip("matplotlib")
pytest.importorskip("scipy")

from hrc.experiments import run_experiment  # noqa: E402


def test_task_model_experiment_contract(tmp_path) -> None:
    res = run_experiment("task-model", tmp_path, quick=True)
    assert res["measured"]["desktop_assembly_tree"] == "i(s(p(s(1,2),s(3,4),s(5,6)),7),s(8,9))"
    assert json.loads((tmp_path / "task-model" / "results.json").read_text()) == res
    assert (tmp_path / "task-model" / "task_models.png").exists()


@pytest.mark.slow
def test_planner_experiment_contract(tmp_path) -> None:
    res = run_experiment("planner", tmp_path, quick=True)
    ct = res["measured"]["completion_time_s"]
    assert set(ct) == {"desktop_assembly", "book_shelving_1", "book_shelving_2"}
    for levels in ct.values():
        assert set(levels) == {"0", "30", "50"}
        for row in levels.values():
            assert set(row) == {"ours", "random", "anticipatory", "shortest_time"}
            assert all(v > 0 for v in row.values())
    conf = res["measured"]["conflicts_pct"]
    assert set(conf) == {"ours", "random", "anticipatory", "shortest_time"}
    assert all(0.0 <= v <= 100.0 for v in conf.values())
    report = (tmp_path / "planner" / "report.md").read_text()
    assert "Met" in report or "Missed" in report
    # "within ±5 % of M3" is two-sided: Met exactly when |ours / M3 - 1| <= 5 %, whichever way
    # (a one-sided test called ours 12 % faster "within 5 %")
    lines = [line for line in report.splitlines() if "within ±5 % of M3" in line]
    assert len(lines) == 9
    for line in lines:
        scenario, level = line.split("**: ")[1].split(", ")[0], line.split(", ")[1].split(" %")[0]
        row = ct[scenario][level]
        gap = row["ours"] / row["shortest_time"] - 1.0
        assert line.startswith("- **Met**") == (abs(gap) <= 0.05), (line, gap)
        assert ("faster" in line) == (gap < 0)
