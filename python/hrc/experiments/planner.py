"""`hrc reproduce planner`: Table 6.2 (task completion time, three scenarios x incompleteness
0/30/50 % x four planners) and Fig. 6.8 (percentage of conflicting robot actions), with the
six simulated subjects of :mod:`hrc.sim.task_subjects`.

Protocol (§6.6.5): for every scenario and level, each subject performs the task ``reps`` times
with every planner; every repetition draws a new random removal of the level's share of the
complete demonstration set, and all planners of that repetition use the same retained set and
the same random stream (paired trials). M3 uses the ground-truth model (it does not rely on
demonstrations), so its numbers do not depend on the level up to the subjects' randomness.
"""

from __future__ import annotations

from typing import Any, Optional

import numpy as np

from hrc.experiments.framework import Context, Outcome, markdown_table, verdict
from hrc.planning.baselines import (
    AnticipatoryPolicy,
    OursPolicy,
    RandomPolicy,
    ShortestTimePolicy,
    durations_of,
)
from hrc.planning.task_model import TaskModel
from hrc.planning.tasks import ROBOT_FORBIDDEN, SCENARIOS, demonstrations
from hrc.sim.task_subjects import RobotPolicy, make_subjects, run_trial

PLANNERS = ("ours", "random", "anticipatory", "shortest_time")
LEVELS = ("0", "30", "50")

PAPER_TIME: dict[str, dict[str, dict[str, Optional[float]]]] = {  # None: not reported
    "desktop_assembly": {
        "0": {"ours": 8.3, "random": 12.6, "anticipatory": 10.0, "shortest_time": 8.5},
        "30": {"ours": 7.5, "random": 15.0, "anticipatory": 13.4, "shortest_time": None},
        "50": {"ours": 8.1, "random": 15.9, "anticipatory": 15.8, "shortest_time": None},
    },
    "book_shelving_1": {
        "0": {"ours": 16.6, "random": 23.7, "anticipatory": 18.9, "shortest_time": 15.5},
        "30": {"ours": 15.7, "random": 25.2, "anticipatory": 21.7, "shortest_time": None},
        "50": {"ours": 17.5, "random": 28.1, "anticipatory": 27.5, "shortest_time": None},
    },
    "book_shelving_2": {
        "0": {"ours": 13.2, "random": 20.6, "anticipatory": 17.7, "shortest_time": 14.1},
        "30": {"ours": 14.5, "random": 27.4, "anticipatory": 25.3, "shortest_time": None},
        "50": {"ours": 15.1, "random": 28.0, "anticipatory": 27.4, "shortest_time": None},
    },
}
PAPER_CONFLICTS = {"ours": 2.7, "random": 15.0, "anticipatory": 8.1, "shortest_time": 6.2}


def paired_p(a: list[float], b: list[float]) -> float:
    """Two-sided paired t-test p-value (the book's test, footnote of §6.6.8)."""
    from scipy.stats import ttest_rel

    if np.allclose(a, b):
        return 1.0
    return float(ttest_rel(a, b).pvalue)


def run(ctx: Context) -> Outcome:
    reps = 2 if ctx.quick else 20
    episodes = 150 if ctx.quick else 400
    t_conflict = 1.0
    times: dict[str, dict[str, dict[str, list[float]]]] = {}
    conflicts = {p: 0 for p in PLANNERS}
    robot_actions = {p: 0 for p in PLANNERS}
    per_scenario_conf: dict[str, dict[str, list[int]]] = {}
    models_seen: dict[str, dict[str, set[str]]] = {}
    n_groups = len(SCENARIOS) * len(LEVELS)
    g = 0
    for s_idx, (name, factory) in enumerate(SCENARIOS.items()):
        truth = factory()
        demos_all = demonstrations(truth)
        cap = set(truth.actions) - ROBOT_FORBIDDEN[name]
        subjects = make_subjects(truth, ctx.rng(100 + s_idx))
        times[name] = {}
        per_scenario_conf[name] = {p: [0, 0] for p in PLANNERS}
        models_seen[name] = {}
        m3 = ShortestTimePolicy(truth, cap)
        for lv in LEVELS:
            rng = ctx.rng(1000 * (s_idx + 1) + int(lv))
            res: dict[str, list[float]] = {p: [] for p in PLANNERS}
            models_seen[name][lv] = set()
            for rep in range(reps):
                n_keep = len(demos_all) - int(round(int(lv) / 100 * len(demos_all)))
                keep = sorted(rng.choice(len(demos_all), size=n_keep, replace=False).tolist())
                demos = [demos_all[k] for k in keep]
                model = TaskModel.from_demonstrations(demos, objects=truth.actions)
                models_seen[name][lv].add(model.nested())
                policies: dict[str, RobotPolicy] = {
                    "ours": OursPolicy(model, cap),
                    "random": RandomPolicy(demos, cap),
                    "anticipatory": AnticipatoryPolicy(
                        demos, durations_of(truth), cap, episodes=episodes, seed=int(rng.integers(2**31))
                    ),
                    "shortest_time": m3,
                }
                for k, subject in enumerate(subjects):
                    seed = int(rng.integers(2**31))
                    for p in PLANNERS:
                        r = run_trial(
                            truth, subject, policies[p], np.random.default_rng(seed),
                            robot_capability=cap, t_conflict=t_conflict,
                        )
                        res[p].append(r.completion_time)
                        conflicts[p] += r.conflicts
                        robot_actions[p] += r.robot_actions
                        per_scenario_conf[name][p][0] += r.conflicts
                        per_scenario_conf[name][p][1] += r.robot_actions
            times[name][lv] = res
            g += 1
            ctx.progress(g / n_groups)

    mean_time = {n: {lv: {p: float(np.mean(times[n][lv][p])) for p in PLANNERS} for lv in LEVELS} for n in SCENARIOS}
    conf_pct = {p: 100.0 * conflicts[p] / max(1, robot_actions[p]) for p in PLANNERS}
    conf_scen = {
        n: {p: 100.0 * c / max(1, r) for p, (c, r) in per_scenario_conf[n].items()} for n in SCENARIOS
    }

    # ---- report
    lines: list[str] = []
    lines.append(
        f"Six simulated subjects x {reps} repetitions per group (each with a new random removal "
        f"of demonstrations); conflict penalty {t_conflict} s; M2 trained with {episodes} "
        "Q-learning episodes per demonstration set. Completion times in seconds; "
        "paper / measured.\n"
    )
    lines.append("## Table 6.2: average task completion time (s)\n")
    rows = []
    for n in SCENARIOS:
        for lv in LEVELS:
            row: list[Any] = [n, f"{lv} %"]
            for p in PLANNERS:
                pv = PAPER_TIME[n][lv][p]
                row.append(f"{'—' if pv is None else pv} / {mean_time[n][lv][p]:.2f}")
            rows.append(row)
    lines.append(markdown_table(["scenario", "incompleteness", "ours", "M1 random", "M2 anticipatory", "M3 shortest time"], rows))
    lines.append("")
    lines.append("Paired t-tests of ours against each baseline (p-values), all levels pooled:\n")
    prow = []
    p_vs_m3: dict[str, float] = {}
    for n in SCENARIOS:
        ours = [x for lv in LEVELS for x in times[n][lv]["ours"]]
        cells: list[Any] = [n]
        for p in PLANNERS[1:]:
            other = [x for lv in LEVELS for x in times[n][lv][p]]
            pv = paired_p(ours, other)
            if p == "shortest_time":
                p_vs_m3[n] = pv
            cells.append(f"{pv:.2g}")
        prow.append(cells)
    lines.append(markdown_table(["scenario", "vs M1", "vs M2", "vs M3"], prow))
    lines.append("")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.6), sharey=False)
    width = 0.2
    for ax, n in zip(axes, SCENARIOS):
        for j, p in enumerate(PLANNERS):
            ys = [mean_time[n][lv][p] for lv in LEVELS]
            ax.bar(np.arange(3) + (j - 1.5) * width, ys, width, label=p)
        ax.set_xticks(np.arange(3), [f"{lv} %" for lv in LEVELS])
        ax.set_title(n)
        ax.set_ylabel("completion time (s)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    f1 = ctx.save_figure(fig, "table_6_2_completion_time")
    fig, ax = plt.subplots(figsize=(5, 3.4))
    ax.bar(range(4), [conf_pct[p] for p in PLANNERS], color=["tab:blue", "tab:orange", "tab:green", "tab:red"], label="measured")
    ax.plot(range(4), [PAPER_CONFLICTS[p] for p in PLANNERS], "k_", ms=30, mew=2, label="paper")
    ax.set_xticks(range(4), ["ours", "M1", "M2", "M3"])
    ax.set_ylabel("conflicting robot actions (%)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    f2 = ctx.save_figure(fig, "fig_6_8_conflicts")
    lines.append(f"![completion time]({f1})\n")
    lines.append("## Fig. 6.8: percentage of robot actions in conflict with the human\n")
    crow = [[p, PAPER_CONFLICTS[p], conf_pct[p], *(conf_scen[n][p] for n in SCENARIOS)] for p in PLANNERS]
    lines.append(markdown_table(["planner", "paper (%)", "measured, all (%)", *SCENARIOS], crow, digits=1))
    lines.append(f"\n![conflicts]({f2})\n")
    lines.append("Learned models per level (Algorithm 4 on the retained demonstrations):\n")
    for n in SCENARIOS:
        for lv in LEVELS:
            lines.append(f"- {n}, {lv} %: {', '.join(f'`{m}`' for m in sorted(models_seen[n][lv]))}")
    lines.append("")

    # ---- goals
    lines.append("## Goals\n")
    all_ok = True
    for n in SCENARIOS:
        for lv in LEVELS:
            t = mean_time[n][lv]
            gap = t["ours"] / t["shortest_time"] - 1.0  # signed: < 0 when ours is faster
            within = abs(gap) <= 0.05
            faster = t["ours"] < t["random"] and t["ours"] < t["anticipatory"]
            all_ok &= within and faster
            lines.append(
                verdict(
                    within,
                    f"{n}, {lv} %: ours within ±5 % of M3 (ours {100 * abs(gap):.1f} % "
                    f"{'faster' if gap < 0 else 'slower'} than M3: {t['ours']:.2f} s vs "
                    f"{t['shortest_time']:.2f} s)",
                )
            )
            lines.append(
                verdict(
                    faster,
                    f"{n}, {lv} %: ours faster than M1 and M2 ({t['ours']:.2f} s vs {t['random']:.2f} s and "
                    f"{t['anticipatory']:.2f} s)",
                )
            )
    for n in SCENARIOS:
        pv = p_vs_m3[n]
        ours_mean = float(np.mean([mean_time[n][lv]["ours"] for lv in LEVELS]))
        m3_mean = float(np.mean([mean_time[n][lv]["shortest_time"] for lv in LEVELS]))
        side = "faster" if ours_mean < m3_mean else "slower"
        lines.append(
            verdict(
                pv > 0.1,
                f"{n}: no significant difference between ours and M3, all levels pooled "
                f"(paper §6.6.8 H1: p > 0.1; measured paired t-test p = {pv:.2g}"
                + (
                    f": not reproduced, ours is significantly {side} than M3)"
                    if pv <= 0.1
                    else ")"
                ),
            )
        )
    fewest = min(PLANNERS, key=lambda p: conf_pct[p]) == "ours"
    lines.append(
        verdict(
            fewest,
            "ours has the fewest conflicts (" + ", ".join(f"{p} {conf_pct[p]:.1f} %" for p in PLANNERS) + ")",
        )
    )
    fewest_each = all(min(PLANNERS, key=lambda p: conf_scen[n][p]) == "ours" for n in SCENARIOS)
    lines.append(verdict(fewest_each, "ours has the fewest conflicts in every scenario"))
    lines.append(verdict(all_ok, "all completion-time goals in every scenario and level"))
    lines.append(
        "\nThe absolute times are not comparable with the book's: its subjects dragged objects "
        "with a mouse and their durations are not published; ours follow the nominal times of "
        "`hrc.planning.tasks`. The comparison between planners is the result."
    )

    return Outcome(
        paper={"completion_time_s": PAPER_TIME, "conflicts_pct": PAPER_CONFLICTS},
        measured={
            "completion_time_s": mean_time,
            "conflicts_pct": conf_pct,
            "conflicts_pct_by_scenario": conf_scen,
            "trials_per_group": reps * 6,
        },
        config={
            "subjects": 6,
            "repetitions": reps,
            "levels_pct": [0, 30, 50],
            "t_conflict_s": t_conflict,
            "m2_episodes": episodes,
            "robot_forbidden": {k: sorted(v) for k, v in ROBOT_FORBIDDEN.items()},
        },
        report="\n".join(lines),
    )
