"""``hrc reproduce system``: Algorithm 1 end to end on the desktop assembly (Fig. 3.5, H1).

A simulated person performs a plan; the robot delivers the tools of the three subtasks under
three policies: no plan recognition (reactive), the true plan given, and ours (online OE-DTW
plan inference with Algorithm 1's decision rule). Perception misclassifies trajectory types
at the book's measured true-positive rates. We compare task completion times with the book's
(Fig. 3.5: 90.0 ± 10.9 s without plan recognition, 64.6 ± 10.6 s with ours, ours 1.2 s slower
than ground truth; a 29.1 % reduction). Beside the book's threshold-sensitivity aside (§3.3.5:
plan recognition results the same from 0.70 down to 0.58) we measure the completion time of ours at
thresholds 0.58, 0.70 and 0.85. In hrc the threshold acts only on the robot's decisions
(:class:`hrc.planning.plan_following.PlanFollower`), not on the recognizer, so the book's
quantity is threshold-independent here by construction; the report says so and judges the
completion time, the quantity we measure.

``measured`` keys: ``completion_time_s`` {"none"|"perfect"|"ours": [mean, std]},
``reduction_pct`` (ours vs none), ``ours_minus_perfect_s``, ``waiting_s`` {scheme: mean},
``switches_per_task`` (ours), ``threshold_sensitivity`` {threshold: [mean, std]}.
"""

from __future__ import annotations

from dataclasses import asdict, replace
from typing import Any

import numpy as np

from hrc.experiments.framework import Context, Outcome, markdown_table, verdict
from hrc.sim import collaboration, desktop_task

PAPER: dict[str, Any] = {
    "completion_time_s": {"none": [90.0, 10.9], "ours": [64.6, 10.6], "perfect": [63.4, None]},
    "reduction_pct": 29.1,
    "ours_minus_perfect_s": 1.2,
    "threshold_note": "plan recognition results unchanged for thresholds from 0.70 down to 0.58",
}


def _batch(plans, trials, scheme, cfg, rng):
    out = [collaboration.run_task(p, scheme, rng, cfg) for p in plans for _ in range(trials)]
    times = np.array([o.completion_s for o in out])
    return times, float(np.mean([o.waiting_s for o in out])), float(np.mean([o.switches for o in out]))


def run(ctx: Context) -> Outcome:
    trials = 2 if ctx.quick else 8
    cfg = collaboration.CellConfig(frame_rate=15.0 if ctx.quick else 30.0)
    plans = list(desktop_task.plans())
    measured: dict = {"completion_time_s": {}, "waiting_s": {}, "threshold_sensitivity": {}}
    times = {}
    for i, scheme in enumerate(collaboration.SCHEMES):
        # The same stream per scheme: every policy meets the same people and durations draws.
        t, wait, switches = _batch(plans, trials, scheme, cfg, ctx.rng(10))
        times[scheme] = t
        measured["completion_time_s"][scheme] = [float(t.mean()), float(t.std())]
        measured["waiting_s"][scheme] = wait
        if scheme == "ours":
            measured["switches_per_task"] = switches
        ctx.progress(0.6 * (i + 1) / 3)
    for j, threshold in enumerate((0.58, 0.70, 0.85)):
        t, _, _ = _batch(plans, trials, "ours", replace(cfg, threshold=threshold), ctx.rng(10))
        measured["threshold_sensitivity"][f"{threshold:.2f}"] = [float(t.mean()), float(t.std())]
        ctx.progress(0.6 + 0.4 * (j + 1) / 3)
    none_m, ours_m, perf_m = (measured["completion_time_s"][s][0] for s in ("none", "ours", "perfect"))
    measured["reduction_pct"] = 100.0 * (none_m - ours_m) / none_m
    measured["ours_minus_perfect_s"] = ours_m - perf_m
    ct = measured["completion_time_s"]
    rows = [
        ["no plan recognition (PR = 0)", *ct["none"], *PAPER["completion_time_s"]["none"]],
        ["ground-truth plan (PR = 1)", *ct["perfect"], *PAPER["completion_time_s"]["perfect"]],
        ["ours (PR = 2)", *ct["ours"], *PAPER["completion_time_s"]["ours"]],
    ]
    sens = measured["threshold_sensitivity"]
    # The book's aside compares 0.70 (its default) with 0.58. Standard error of the difference of
    # the two mean completion times (per-trial std / sqrt(n), independent-samples bound); the
    # times count as the same if they differ by at most two of it (about 95 %).
    n_runs = len(plans) * trials
    lo, hi = sens["0.58"], sens["0.70"]
    diff = lo[0] - hi[0]
    se_diff = float(np.hypot(lo[1], hi[1]) / np.sqrt(n_runs))
    same_time = abs(diff) <= 2.0 * se_diff
    report = "\n".join(
        [
            "## Fig. 3.5: task completion time with and without plan recognition (H1)",
            "",
            f"{len(plans)} plans × {trials} trials per policy; frames at {cfg.frame_rate:g} Hz; "
            f"tool delivery {cfg.deliver_s[0]:g}-{cfg.deliver_s[1]:g} s; threshold {cfg.threshold}.",
            "The simulated person's durations are ours (see `hrc.sim.collaboration`), so absolute",
            "times are not comparable with the book's; the ordering and the relative gain are.",
            "",
            markdown_table(["policy", "mean (s)", "std (s)", "paper mean (s)", "paper std (s)"], rows, digits=1),
            "",
            f"Reduction of completion time by plan recognition: {measured['reduction_pct']:.1f} % "
            f"(paper {PAPER['reduction_pct']} %); ours − ground truth: "
            f"{measured['ours_minus_perfect_s']:.1f} s (paper {PAPER['ours_minus_perfect_s']} s). "
            f"Waiting of the person per task: "
            + ", ".join(f"{k} {v:.1f} s" for k, v in measured["waiting_s"].items())
            + f"; robot switches per task (ours): {measured.get('switches_per_task', 0):.2f}.",
            "",
            verdict(ours_m < none_m, "plan recognition shortens the task (ours faster than reactive)."),
            verdict(
                measured["ours_minus_perfect_s"] < 0.1 * perf_m,
                "ours within 10 % of the ground-truth plan.",
            ),
            "",
            "## Threshold sensitivity of Algorithm 1 (§3.3.5, aside)",
            "",
            "Paper: the plan recognition results remained the same when the threshold was dropped "
            "from 0.70 to 0.58 (measured offline on the recorded experiment data).",
            "",
            "Measured, ours (mean ± std completion time over "
            f"{n_runs} runs, s): "
            + ", ".join(f"{k}: {v[0]:.1f} ± {v[1]:.1f}" for k, v in sens.items())
            + ".",
            "",
            "In hrc the threshold is a parameter of the robot's decision rule only "
            "(`PlanFollower`: act on the most likely plan when P(g1 | a) > threshold); the plan "
            "recognizer (`PlanRecognizer`, built from the plan library and beta) never sees it. "
            "For the same perceived actions its posterior, and so the plan recognition result, is "
            "the same at every threshold by construction: the book's claim holds trivially and "
            "is not tested by this run. What the threshold changes is when the robot acts, and so "
            f"the completion time: {diff:+.1f} s from 0.70 to 0.58 (standard error of the "
            f"difference {se_diff:.2f} s).",
            "",
            verdict(
                same_time,
                f"completion time of ours the same at thresholds 0.70 and 0.58, i.e. within two "
                f"standard errors of the difference ({hi[0]:.1f} s vs {lo[0]:.1f} s, "
                f"{diff:+.1f} s, 2 SE = {2.0 * se_diff:.2f} s); this is the robot-side quantity, "
                "not the book's plan recognition results, which are not comparable.",
            ),
        ]
    )
    config = {"trials_per_plan": trials, "cell": asdict(cfg), "human_duration_s": collaboration.HUMAN_DURATION_S}
    return Outcome(paper=PAPER, measured=measured, config=config, report=report)
