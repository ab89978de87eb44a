"""``hrc reproduce system``: Algorithm 1 end to end on the desktop assembly (Fig. 3.5, H1).

A simulated person performs a plan; the robot delivers the tools of the three subtasks under
three policies: no plan recognition (reactive), the true plan given, and ours (online OE-DTW
plan inference with Algorithm 1's decision rule). Perception misclassifies trajectory types
at the book's measured true-positive rates. We compare task completion times with the book's
(Fig. 3.5: 90.0 ± 10.9 s without plan recognition, 64.6 ± 10.6 s with ours, ours 1.2 s slower
than ground truth; a 29.1 % reduction) and check the threshold sensitivity the book reports
(same results from 0.70 down to 0.58).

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
            "Threshold sensitivity (mean ± std completion time, s): "
            + ", ".join(f"{k}: {v[0]:.1f} ± {v[1]:.1f}" for k, v in sens.items())
            + ".",
        ]
    )
    config = {"trials_per_plan": trials, "cell": asdict(cfg), "human_duration_s": collaboration.HUMAN_DURATION_S}
    return Outcome(paper=PAPER, measured=measured, config=config, report=report)
