"""The long-term experiment's results.json contract (a quick run)."""

from __future__ import annotations

import json

import pytest

from hrc.experiments import long_term as lt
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
    noisy = res["measured"]["goal_noise"]
    for key in ("duration_error_pct", "distance_error_mm"):
        assert set(noisy[key]) == set(lt.GOAL_METHODS)
        assert all(set(noisy[key][m]) == {str(p) for p in PROGRESS} for m in lt.GOAL_METHODS)
    assert lt.GOAL_SCALES[0] <= noisy["goal_scale"] <= lt.GOAL_SCALES[-1]
    report = (tmp_path / "long-term" / "report.md").read_text()
    assert "Table 5.2" in report and ("**Met**" in report or "**Missed**" in report)


def test_calibrated_distance_end_reproduces_the_mean_training_duration():
    # The calibrated q (distance analogue of the end-fraction calibration) makes the offline
    # model's distance-based end fall at the training trials' mean duration; the a-priori rule
    # is the recordings' segmentation fraction.
    import numpy as np

    import hrc
    from hrc.sim import reaching

    rng = np.random.default_rng(3)
    train = reaching.reaching_trials(rng, reaching.LAYOUT["home"], reaching.LAYOUT["cpu_fan"], 12)
    model = lt.train_model(train, pad=0.0)
    s = lt.with_end_threshold(dict(lt.DEFAULT_ADAPT), model, train, relative=True, distance=True)
    q = s["distance_fraction"]
    assert s["threshold_fraction"] == 0.0 and 0.8 < q < 0.995  # not clipped here
    t_bar = float(np.mean([tr.duration for tr in train]))
    tf = hrc.LognormalAdapter(model, distance_fraction=q).final_time(0.0)
    assert abs(tf - t_bar) < 2e-3
    a_priori = lt.with_end_threshold(dict(lt.DEFAULT_ADAPT), model, None, relative=False, distance=True)
    assert a_priori["distance_fraction"] == lt.DISTANCE_FRACTION


def test_goal_scale_from_trials_is_the_noise_variance_ratio():
    # Oracle: trials whose last positions miss the goal by known offsets give
    # s = (2 noise² rate²) / mean(offset²), clipped to the CV grid's range.
    import numpy as np

    from hrc.experiments.long_term import GOAL_SCALES, goal_scale_from_trials
    from hrc.sim.reaching import Trial

    goal = np.array([0.3, 0.1, 0.05])
    offsets = np.array([[0.004, -0.002, 0.0], [-0.006, 0.001, 0.003]])
    trials = [Trial(t=np.array([0.0, 1.0]), x=np.array([goal * 0.0, goal + o]), x_true=None, start=goal * 0.0, goal=goal, duration=1.0, model=None)  # type: ignore[arg-type]
              for o in offsets]
    expect = 2 * 1e-3**2 * 30.0**2 / np.mean(offsets**2)
    assert goal_scale_from_trials(trials, goal, rate=30.0, noise=1e-3) == pytest.approx(expect)
    exact = [Trial(t=tr.t, x=np.array([tr.x[0], goal]), x_true=None, start=tr.start, goal=goal, duration=1.0, model=None) for tr in trials]  # type: ignore[arg-type]
    assert goal_scale_from_trials(exact, goal) == GOAL_SCALES[-1]


def _row(values):
    return {str(p): v for p, v in zip(PROGRESS, values)}


def _paper_assembly_as_ours():
    return {k: _row(v) for k, v in lt.PAPER_ASSEMBLY.items()}


def test_h2_verdicts_judge_the_paper_s_own_table_as_it_describes_it():
    """The paper's Table 5.4 meets every H2 claim §5.4.5 makes of it; each claim fails when one
    value beyond its bound is put in the right place (and only then)."""
    lines = lt._h2_verdicts(_paper_assembly_as_ours())
    assert len(lines) == 4 and all(line.startswith("- **Met**") for line in lines), lines
    for key, index, value, claim in [("duration_current_pct", 2, 5.1, 0), ("distance_current_mm", 5, 10.5, 1),
                                     ("duration_future_pct", 8, 14.5, 2), ("distance_future_mm", 0, 25.0, 3)]:
        asm = _paper_assembly_as_ours()
        asm[key][str(PROGRESS[index])] = value
        verdicts = lt._h2_verdicts(asm)
        assert [v.startswith("- **Missed**") for v in verdicts] == [i == claim for i in range(4)], (key, verdicts)
    # a value at 10 % or 30 % progress is before the "after 30 %" claims
    asm = _paper_assembly_as_ours()
    asm["duration_current_pct"]["30"] = 20.0
    assert lt._h2_verdicts(asm)[0].startswith("- **Met**")


def test_h3_verdicts_judge_the_paper_s_table_and_the_trial_drop():
    new = {"duration_pct": _row(lt.PAPER_NEW_TASK["duration_pct"]), "distance_mm": _row(lt.PAPER_NEW_TASK["distance_mm"])}
    falling = [[40.0] * 9] + [[10.0] * 9] * 6
    lines = lt._h3_verdicts(new, falling)
    assert len(lines) == 5 and all(line.startswith("- **Met**") for line in lines), lines
    # a later trial no better than the first: the drop after the first trial is missed
    rising = [[10.0] * 9, [12.0] * 9] + [[5.0] * 9] * 5
    assert [v.startswith("- **Missed**") for v in lt._h3_verdicts(new, rising)] == [False] * 4 + [True]
    new["distance_mm"]["10"] = 20.5
    assert [v.startswith("- **Missed**") for v in lt._h3_verdicts(new, falling)] == [False, False, True, False, False]
