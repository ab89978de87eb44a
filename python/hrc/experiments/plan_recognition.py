"""``hrc reproduce plan-recognition``: robustness of OE-DTW plan inference (ch. 3).

Part 1, Fig. 3.6 (§3.3.5, H2): per-frame trajectory-type labels of the desktop-assembly task are
corrupted at the book's true-positive rates (screwing 83.4 %, fetching 64.2 %, receiving 59.1 %,
taping 84.2 %) shifted by δ; objects are perfect; 15 trials per plan (six plans). Plan
recognition runs every frame; an estimate is correct when it is one of the plans consistent
with the actions so far (§3.3.3). We also report the action accuracy before and after the
posterior action correction of §3.2.4.

Part 2, Table 3.2 (the simulated subjects and the full recognition pipeline) comes from
:mod:`hrc.experiments.pr_subjects` when that module is present.

``measured`` keys: ``pr_accuracy_by_delta`` {δ: fraction}, ``tt_accuracy_by_delta``,
``action_accuracy_by_delta`` {δ: {"observed", "corrected"}}, and those of part 2.
"""

from __future__ import annotations

import importlib.util
from typing import Any

import numpy as np

import hrc
from hrc._types import StepPatternName
from hrc.experiments.framework import Context, Outcome, markdown_table, verdict
from hrc.sim import action_sequences, desktop_task

DELTAS = (0, -5, -10, -15, -20, -30, -40, -45)
PAPER_CLAIM = 0.85  # plan recognition accuracy "remains higher than 85 %" at δ = -30
PAPER_TT = 0.30  # ... where the trajectory types are right "about 30 %" of the time


def _run_delta(delta: int, trials_per_plan: int, beta: float, step: StepPatternName, rng, frame_rate, duration):
    rates = action_sequences.shifted_rates(delta)
    library = hrc.PlanLibrary(desktop_task.plan_library_dict())
    recognizer = hrc.PlanRecognizer(library, beta=beta, step_pattern=step)
    per_trial, pr_hits, tt_hits, obs_hits, corr_hits, frames = [], 0, 0, 0, 0, 0
    for plan in desktop_task.plans():
        for _ in range(trials_per_plan):
            trial = action_sequences.simulate_trial(
                plan, rates, rng, frame_rate=frame_rate, duration_s=duration
            )
            recognizer.reset()
            hits = 0
            for k, label in enumerate(trial.observed_labels.tolist()):
                recognizer.update(label)
                best = recognizer.best(1)[0][0]
                ok = best in trial.consistent_plans(k)
                hits += ok
                corr_hits += recognizer.corrected_action() == trial.true_labels[k]
            n = len(trial.observed_labels)
            per_trial.append(hits / n)
            pr_hits += hits
            frames += n
            tt_hits += sum(a == b for a, b in zip(trial.true_types, trial.observed_types))
            obs_hits += int(np.sum(trial.observed_labels == trial.true_labels))
    return {
        "pr": pr_hits / frames,
        "pr_trials": per_trial,
        "tt": tt_hits / frames,
        "observed": obs_hits / frames,
        "corrected": corr_hits / frames,
        "rates": rates,
    }


def _posterior_trace(beta: float, step: StepPatternName, rng, frame_rate, duration):
    """One trial at δ = -30 whose plan changes after the first action (§3.4)."""
    rates = action_sequences.shifted_rates(-30)
    start = action_sequences.simulate_trial("cpu_fan>system_fan>cables", rates, rng,
                                            frame_rate=frame_rate, duration_s=duration)
    switched = action_sequences.simulate_trial("cables>cpu_fan>system_fan", rates, rng,
                                               frame_rate=frame_rate, duration_s=duration)
    # The person fetches the CPU fan (H1), then changes to taping the cables first.
    first = start.observed_labels[start.action_index == 0]
    labels = np.concatenate([first, switched.observed_labels])
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(desktop_task.plan_library_dict()), beta=beta,
                             step_pattern=step)
    names = rec.library.names
    trace = np.array([[rec.update(int(a))[n] for n in names] for a in labels])
    return names, trace, len(first)


def _figures(ctx: Context, measured: dict[str, Any], trace) -> list[str]:
    from hrc._extras import require

    plt = require("matplotlib.pyplot")
    files = []
    fig, ax = plt.subplots(figsize=(6, 4))
    xs = list(DELTAS)
    ax.plot(xs, [100 * measured["pr_accuracy_by_delta"][str(d)] for d in xs], "o-", label="PR (ours)")
    ax.plot(xs, [100 * measured["tt_accuracy_by_delta"][str(d)] for d in xs], "s--", label="MC (trajectory type)")
    ax.plot(xs, [100 * measured["action_accuracy_by_delta"][str(d)]["corrected"] for d in xs], "^:",
            label="action after posterior correction")
    ax.axhline(100 * PAPER_CLAIM, color="grey", lw=0.8)
    ax.annotate("paper: PR > 85 % at δ = -30", (-30, 100 * PAPER_CLAIM), textcoords="offset points",
                xytext=(-70, 6), fontsize=8, color="grey")
    ax.set_xlabel("δ (%) added to each true-positive rate")
    ax.set_ylabel("accuracy (%)")
    ax.set_title("Fig. 3.6 again: plan recognition vs trajectory-type accuracy")
    ax.set_ylim(0, 102)
    ax.invert_xaxis()
    ax.legend(loc="lower left", fontsize=8)
    files.append(ctx.save_figure(fig, "fig3_6_pr_vs_delta"))
    names, probs, switch = trace
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for g, name in enumerate(names):
        ax.plot(np.arange(len(probs)) / 30.0, probs[:, g], label=name, lw=1.2)
    ax.axvline(switch / 30.0, color="k", ls=":", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("P(plan | actions)")
    ax.set_title("Change of plan (§3.4) at δ = -30: the posterior switches")
    ax.legend(fontsize=7, ncol=2)
    files.append(ctx.save_figure(fig, "posterior_change_of_plan"))
    return files


def _table_3_2(ctx: Context):
    if importlib.util.find_spec("hrc.experiments.pr_subjects") is None:
        return None
    from hrc.experiments import pr_subjects

    return pr_subjects.table_3_2(ctx)


def run(ctx: Context) -> Outcome:
    trials_per_plan = 5 if ctx.quick else 15
    beta, frame_rate, duration = 20.0, 30.0, (1.0, 3.0)
    step: StepPatternName = "symmetric2"
    rng = ctx.rng(0)
    measured: dict[str, Any] = {
        "pr_accuracy_by_delta": {},
        "tt_accuracy_by_delta": {},
        "action_accuracy_by_delta": {},
        "pr_accuracy_std_by_delta": {},
    }
    rates_used = {}
    for i, delta in enumerate(DELTAS):
        res = _run_delta(delta, trials_per_plan, beta, step, rng, frame_rate, duration)
        key = str(delta)
        measured["pr_accuracy_by_delta"][key] = res["pr"]
        measured["pr_accuracy_std_by_delta"][key] = float(np.std(res["pr_trials"]))
        measured["tt_accuracy_by_delta"][key] = res["tt"]
        measured["action_accuracy_by_delta"][key] = {"observed": res["observed"], "corrected": res["corrected"]}
        rates_used[key] = res["rates"]
        ctx.progress(0.5 * (i + 1) / len(DELTAS))
    trace = _posterior_trace(beta, step, ctx.rng(1), frame_rate, duration)
    paper: dict[str, Any] = {
        "true_positive_rates": action_sequences.BOOK_TRUE_POSITIVE_RATES,
        "pr_accuracy_at_minus30_above": PAPER_CLAIM,
        "note": "Fig. 3.6 gives a curve; the text states PR > 85 % at δ = -30 where the "
        "trajectory types are right about 30 % of the time.",
    }
    config: dict[str, Any] = {
        "deltas_pct": list(DELTAS),
        "trials_per_plan": trials_per_plan,
        "plans": list(desktop_task.plans()),
        "beta": beta,
        "step_pattern": step,
        "frame_rate_hz": frame_rate,
        "action_duration_s": list(duration),
        "misclassification": "uniform over the other three trajectory types, per frame",
        "true_positive_rates_by_delta": rates_used,
    }
    files = _figures(ctx, measured, trace)
    pr30 = measured["pr_accuracy_by_delta"]["-30"]
    tt30 = measured["tt_accuracy_by_delta"]["-30"]
    # The paper's condition is the TT accuracy (about 30 %), not δ itself: also judge the δ whose
    # measured TT accuracy is nearest to it.
    d_tt = min(DELTAS, key=lambda d: abs(measured["tt_accuracy_by_delta"][str(d)] - PAPER_TT))
    pr_tt = measured["pr_accuracy_by_delta"][str(d_tt)]
    tt_tt = measured["tt_accuracy_by_delta"][str(d_tt)]
    rows = [
        [
            d,
            100 * measured["tt_accuracy_by_delta"][str(d)],
            100 * measured["pr_accuracy_by_delta"][str(d)],
            100 * measured["pr_accuracy_std_by_delta"][str(d)],
            100 * measured["action_accuracy_by_delta"][str(d)]["observed"],
            100 * measured["action_accuracy_by_delta"][str(d)]["corrected"],
            "> 85" if d == -30 else "",
        ]
        for d in DELTAS
    ]
    report = [
        "## Fig. 3.6: plan recognition under trajectory-type noise (§3.3.5, H2)",
        "",
        f"{trials_per_plan} trials per plan × 6 plans per δ, per-frame labels at {frame_rate:g} Hz, "
        f"actions of {duration[0]:g}-{duration[1]:g} s, objects perfect; OE-DTW {step}, β = {beta:g}.",
        "",
        markdown_table(
            ["δ (%)", "TT acc. (%)", "PR acc. (%)", "PR std over trials", "action acc. observed (%)",
             "action acc. corrected (%)", "paper PR (%)"],
            rows,
            digits=1,
        ),
        "",
        f"Paper: {paper['note']}",
        "",
        verdict(
            pr30 > PAPER_CLAIM,
            f"plan recognition above 85 % at δ = -30 (measured {100 * pr30:.1f} %; trajectory-type "
            f"accuracy there {100 * tt30:.1f} %, paper about {100 * PAPER_TT:.0f} %).",
        ),
        verdict(
            pr_tt > PAPER_CLAIM,
            f"plan recognition above 85 % where the trajectory-type accuracy is nearest the paper's "
            f"{100 * PAPER_TT:.0f} % (δ = {d_tt}: TT {100 * tt_tt:.1f} %, PR {100 * pr_tt:.1f} %).",
        ),
        "",
        f"![Fig. 3.6]({files[0]})",
        "",
        "A change of plan (§3.4): the person starts on the CPU fan, then tapes the cables first;",
        "the posterior moves to the plans that begin with the cables.",
        "",
        f"![posterior]({files[1]})",
    ]
    part2 = _table_3_2(ctx)
    if part2 is not None:
        p2_paper, p2_measured, p2_config, p2_report = part2
        paper.update(p2_paper)
        measured.update(p2_measured)
        config.update(p2_config)
        report += ["", p2_report]
    ctx.progress(1.0)
    return Outcome(paper=paper, measured=measured, config=config, report="\n".join(report))
