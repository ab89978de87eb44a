"""Algorithm 1's decision rule (PlanFollower) and the simulated collaboration cell."""

from __future__ import annotations

import numpy as np
import pytest

import hrc
from hrc.planning.plan_following import PlanFollower
from hrc.sim import collaboration, desktop_task

H = {k: v.label for k, v in desktop_task.HUMAN_ACTIONS.items()}


def follower(threshold: float = 0.7, beta: float = 20.0) -> PlanFollower:
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(desktop_task.plan_library_dict()), beta=beta)
    return PlanFollower(rec, desktop_task.robot_actions_after, threshold=threshold)


def test_the_rule_of_lines_13_to_19_on_every_frame() -> None:
    """Below the threshold the robot acts only when the two best plans agree on its next action."""
    f = follower(threshold=0.99)
    rng = np.random.default_rng(3)
    labels = [a.label for a in desktop_task.HUMAN_ACTIONS.values()]
    acted = waited = 0
    for _ in range(40):
        f.reset()
        for _ in range(4):
            before = list(f.buffer)
            d = f.observe(int(rng.choice(labels)))
            (g1, _), (g2, _) = d.best
            n1 = desktop_task.robot_actions_after(g1, f.recognizer.match_end(g1))[:1]
            n2 = desktop_task.robot_actions_after(g2, f.recognizer.match_end(g2))[:1]
            if n1 == n2:
                assert d.buffer == n1
                acted += 1
            else:
                assert d.buffer == before  # waits: keeps what it had
                waited += 1
    assert acted > 0 and waited > 0


def test_acts_when_the_top_two_plans_agree_on_the_next_robot_action() -> None:
    f = follower(threshold=0.99)  # never prominent: only the agreement rule can act
    for _ in range(5):
        d = f.observe(H["H1"])
    # Both plans that start with the CPU fan need screwdriver A first.
    assert {n for n, _ in d.best} == {"cpu_fan>system_fan>cables", "cpu_fan>cables>system_fan"}
    assert d.buffer == ["R1"] and d.doing == "R1"


def test_follows_a_prominent_plan_and_advances_on_completion() -> None:
    f = follower(threshold=0.5)
    for name in ("H1", "H2", "H3", "H7"):
        for _ in range(8):
            d = f.observe(H[name])
    assert d.best[0][0] == "cpu_fan>cables>system_fan" and d.best[0][1] > 0.5
    # The person is on the cables: scissors next, then screwdriver B (H2 is behind them).
    assert d.buffer == ["R3", "R2"] and d.doing == "R3"
    nxt = f.finished(d.doing)
    assert d.doing not in f.buffer
    assert nxt == (f.buffer[0] if f.buffer else None)


def test_a_change_of_plan_switches_the_robot() -> None:
    f = follower(threshold=0.6)
    switched = []
    for name in ("H1",) * 10 + ("H7", "H8") * 15:
        d = f.observe(H[name])
        if d.switched_from is not None:
            switched.append((d.switched_from, d.doing))
    assert ("R1", "R3") in switched


def test_bad_threshold() -> None:
    with pytest.raises(hrc.InvalidArgumentError, match="threshold"):
        follower(threshold=1.5)


def test_foresight_shortens_the_task_in_the_simulated_cell() -> None:
    """A property of the cell: knowing the plan never makes the person wait longer on average,
    and the reactive robot always makes them wait at every subtask."""
    rng = np.random.default_rng(1)
    cfg = collaboration.CellConfig(frame_rate=10.0)
    res = {s: [collaboration.run_task(p, s, rng, cfg) for p in desktop_task.plans()] for s in collaboration.SCHEMES}
    mean = {s: np.mean([o.completion_s for o in v]) for s, v in res.items()}
    assert mean["perfect"] < mean["none"]
    assert mean["ours"] < mean["none"]
    assert all(o.waiting_s > 0 for o in res["none"])
    assert all(o.completion_s < 200 for v in res.values() for o in v)  # nobody deadlocks


def test_cell_rejects_unknown_names() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(hrc.UnknownNameError):
        collaboration.run_task("nope", "ours", rng)
    with pytest.raises(hrc.UnknownNameError):
        collaboration.run_task("cpu_fan>system_fan>cables", "telepathy", rng)
