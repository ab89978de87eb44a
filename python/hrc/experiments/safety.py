"""§4.4.6: does trajectory prediction feeding the safety controller keep the human safe?

Two tests in simulation (:mod:`hrc.sim.safety_scenario`), each run with and without
prediction on the *same* simulated humans (paired trials, common random numbers):

1. aggressive trials — the human thrusts the hand at the working robot's end effector;
   collision counts beside the paper's 0/100 (with prediction) and 64/100 (without);
2. normal collaborative trials — minimum human-robot distance per trial, mean ± std beside the
   paper's 36.0 ± 2 cm (with) and 34.9 ± 3 cm (without), with a paired t-test as in the book.

The prediction here is the scenario's constant-velocity stand-in with a growing covariance, not
the chapter-4 RLS-PAA predictor (same interface; the lead can swap it in).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from hrc.experiments.framework import Context, Outcome, markdown_table, verdict
from hrc.safety import lrmate200id7l
from hrc.sim.safety_scenario import Scenario, ScenarioConfig

PAPER = {
    "collisions": {"trials": 100, "with_prediction": 0, "without_prediction": 64},
    "min_distance_cm": {"with_prediction": [36.0, 2.0], "without_prediction": [34.9, 3.0]},
    "normal_trials": 72,
}


def _run_trials(scenario: Scenario, ctx: Context, n: int, *, aggressive: bool, stream: int, progress: tuple[float, float]):
    out = {True: [], False: []}
    for i in range(n):
        for pred in (True, False):
            rng = np.random.default_rng(np.random.SeedSequence([ctx.seed, stream, i]))
            out[pred].append(scenario.trial(rng, aggressive=aggressive, use_prediction=pred))
        ctx.progress(progress[0] + (progress[1] - progress[0]) * (i + 1) / n)
    return out


def run(ctx: Context) -> Outcome:
    n_aggr = 20 if ctx.quick else 100
    n_norm = 10 if ctx.quick else 72
    cfg = ScenarioConfig()
    scenario = Scenario(lrmate200id7l(), cfg)

    aggr = _run_trials(scenario, ctx, n_aggr, aggressive=True, stream=1, progress=(0.0, 0.5))
    norm = _run_trials(scenario, ctx, n_norm, aggressive=False, stream=2, progress=(0.5, 0.95))
    # The same normal trials with the safety controller off: what the geometry alone gives.
    free = []
    for i in range(n_norm):
        rng = np.random.default_rng(np.random.SeedSequence([ctx.seed, 2, i]))
        free.append(scenario.trial(rng, aggressive=False, use_prediction=False, use_safety=False))
    ctx.progress(1.0)
    free_cm = np.array([r.min_distance for r in free]) * 100.0
    free_stats = [float(free_cm.mean()), float(free_cm.std(ddof=1)) if n_norm > 1 else 0.0]

    coll = {p: sum(r.collided for r in aggr[p]) for p in (True, False)}
    dmin = {p: np.array([r.min_distance for r in norm[p]]) * 100.0 for p in (True, False)}
    stats = {p: [float(dmin[p].mean()), float(dmin[p].std(ddof=1)) if len(dmin[p]) > 1 else 0.0] for p in (True, False)}
    skel = {p: np.array([r.min_skeleton_distance for r in norm[p]]) * 100.0 for p in (True, False)}
    skel_stats = {p: [float(skel[p].mean()), float(skel[p].std(ddof=1)) if len(skel[p]) > 1 else 0.0] for p in (True, False)}
    normal_collisions = {p: sum(r.collided for r in norm[p]) for p in (True, False)}
    aggr_min = {p: np.array([r.min_distance for r in aggr[p]]) * 100.0 for p in (True, False)}

    p_value = None
    try:
        from scipy import stats as sps

        if n_norm > 1:
            p_value = float(sps.ttest_rel(dmin[True], dmin[False]).pvalue)
    except ImportError:
        pass

    measured = {
        "collisions": {"trials": n_aggr, "with_prediction": coll[True], "without_prediction": coll[False]},
        "min_distance_cm": {"with_prediction": stats[True], "without_prediction": stats[False]},
        "min_skeleton_distance_cm": {"with_prediction": skel_stats[True], "without_prediction": skel_stats[False]},
        "min_distance_cm_safety_off": free_stats,
        "normal_trials": n_norm,
        "normal_collisions": {"with_prediction": normal_collisions[True], "without_prediction": normal_collisions[False]},
        "paired_t_test_p": p_value,
        "aggressive_min_distance_cm": {
            "with_prediction": [float(aggr_min[True].mean()), float(aggr_min[True].std(ddof=1))],
            "without_prediction": [float(aggr_min[False].mean()), float(aggr_min[False].std(ddof=1))],
        },
    }

    figures = []
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(1, 2, figsize=(10, 3.6))
        ax[0].bar(["with prediction", "without"], [coll[True], coll[False]], color=["tab:blue", "tab:red"])
        ax[0].set_ylabel(f"collisions / {n_aggr}")
        ax[0].set_title("aggressive trials")
        bins = np.linspace(min(dmin[True].min(), dmin[False].min()) - 1, max(dmin[True].max(), dmin[False].max()) + 1, 20)
        ax[1].hist(dmin[True], bins=bins, alpha=0.6, label="with prediction")
        ax[1].hist(dmin[False], bins=bins, alpha=0.6, label="without")
        ax[1].set_xlabel("minimum human-robot distance (cm)")
        ax[1].set_title("normal collaborative trials")
        ax[1].legend()
        figures.append(ctx.save_figure(fig, "safety"))
    except ImportError:
        pass

    rows = [
        ["collisions, aggressive, with prediction", f"{PAPER['collisions']['with_prediction']}/100", f"{coll[True]}/{n_aggr}"],
        ["collisions, aggressive, without prediction", f"{PAPER['collisions']['without_prediction']}/100", f"{coll[False]}/{n_aggr}"],
        ["min distance (cm), normal, with prediction", "36.0 ± 2", f"{stats[True][0]:.1f} ± {stats[True][1]:.1f}"],
        ["min distance (cm), normal, without prediction", "34.9 ± 3", f"{stats[False][0]:.1f} ± {stats[False][1]:.1f}"],
        ["min distance (cm), normal, safety controller off", "—", f"{free_stats[0]:.1f} ± {free_stats[1]:.1f}"],
        [
            "min distance (cm), normal, from the skeleton, with / without",
            "— (measure not stated)",
            f"{skel_stats[True][0]:.1f} ± {skel_stats[True][1]:.1f} / {skel_stats[False][0]:.1f} ± {skel_stats[False][1]:.1f}",
        ],
        ["paired t-test p (normal trials)", "> 0.05", "—" if p_value is None else f"{p_value:.3g}"],
    ]
    rate_with, rate_without = coll[True] / n_aggr, coll[False] / n_aggr
    goals = [
        verdict(coll[True] == 0, f"no collision with prediction (paper 0/100; measured {coll[True]}/{n_aggr})"),
        verdict(
            rate_without > rate_with,
            f"prediction lowers the collision rate (paper 0% vs 64%; measured {100 * rate_with:.0f}% vs {100 * rate_without:.0f}%)",
        ),
        verdict(
            abs(rate_without - 0.64) <= 0.15,
            f"collision rate without prediction near the paper's 64% (±15 points; measured {100 * rate_without:.0f}%)",
        ),
        verdict(
            normal_collisions[True] == 0 and normal_collisions[False] == 0,
            f"no collision in normal trials (measured {normal_collisions[True]} with, {normal_collisions[False]} without)",
        ),
        verdict(
            abs(stats[True][0] - 36.0) <= 4.0 and abs(stats[False][0] - 34.9) <= 4.0,
            f"normal-trial minimum distances within 4 cm of the paper's 36.0 / 34.9 cm "
            f"(measured {stats[True][0]:.1f} / {stats[False][0]:.1f} cm)",
        ),
        verdict(stats[True][0] >= stats[False][0], "the minimum distance is larger with prediction than without (as in the paper)"),
    ]
    if p_value is not None:
        goals.append(
            verdict(p_value > 0.05, f"the normal-trial difference is not significant, as in the paper (p > 0.05; measured p = {p_value:.3g})")
        )
    report = f"""
## Safety with and without trajectory prediction (§4.4.6)

{markdown_table(["quantity", "paper", "measured"], rows)}

{chr(10).join(goals)}

Aggressive trials: {n_aggr} paired humans thrust the right hand at the robot's end effector
(peak hand speed {cfg.aggressive_speed[0]}-{cfg.aggressive_speed[1]} m/s); normal trials:
{n_norm} paired humans reach for parts beside the working robot for {cfg.normal_duration:.0f} s
(mean hand speed {cfg.normal_speed[0]}-{cfg.normal_speed[1]} m/s). Perception: skeleton at
{1 / cfg.dt:.0f} Hz, {cfg.latency_steps * cfg.dt * 1000:.0f} ms latency, {cfg.noise * 100:.0f} cm
noise. Safety controller: SSA with d_min = {cfg.d_min} m, k_phi = {cfg.k_phi}, eta = {cfg.eta}.
With prediction the controller also sees {cfg.latency_steps + cfg.future_steps} predicted hand
capsules (latency plus {cfg.future_steps * cfg.dt:.2f} s) inflated by {cfg.k_sigma}·sqrt(λ_max);
without it, the last (delayed) skeleton as a static obstacle. A collision is a true contact
(signed distance ≤ 0 between the undelayed human capsules and the robot's capsules), which
stops the robot and ends the trial.

The SSA imposes φ's decrease where φ ≥ 0 and, where φ < 0, keeps the next φ ≤ 0 (the
discrete-time counterpart of the invariance continuous-time SSA gets for free; without it a
pair inside d_min whose φ < 0 only because the arm is retreating gets the approaching
reference back, and the controller chatters into the hand).

What sets the normal-trial minimum distance: the geometry, not the controller. The robot's
wrist works 0.4-0.6 m in front of the person's pelvis (about the work cell's hand-over
distance), at the height of the person's head and reaching arm. With the safety
controller off the same trials give {free_stats[0]:.1f} ± {free_stats[1]:.1f} cm, so the SSA
(d_min = {cfg.d_min} m) moves the minimum by only {stats[False][0] - free_stats[0]:.1f} cm
(without prediction) and {stats[True][0] - free_stats[0]:.1f} cm (with). The contract figure is measured between conservative envelopes
(human capsule radii 5-15 cm plus robot capsule radii 4-9 cm); measured from the human's
skeleton segments (what a skeleton tracker reports) to the robot's collision geometry the same
trials give the "from the skeleton" row. The book does not state which distance it measured,
nor its work-cell layout, so neither row is a like-for-like comparison.

Minimum distance in the aggressive trials (cm): with prediction
{measured['aggressive_min_distance_cm']['with_prediction'][0]:.1f} ± {measured['aggressive_min_distance_cm']['with_prediction'][1]:.1f},
without {measured['aggressive_min_distance_cm']['without_prediction'][0]:.1f} ± {measured['aggressive_min_distance_cm']['without_prediction'][1]:.1f}.

Caveats, stated plainly: the prediction is a constant-velocity stand-in (not the chapter-4
RLS-PAA network); the human, the work cell and the distances are simulated, so the absolute
minimum distances depend on where the simulated human stands and what it reaches for, not on
the book's lab; the paper's numbers come from human subjects.

{"![safety](" + figures[0] + ")" if figures else ""}
"""
    config = {
        "aggressive_trials": n_aggr,
        "normal_trials": n_norm,
        "scenario": dataclasses.asdict(cfg),
        "predictor": dataclasses.asdict(scenario.predictor) if dataclasses.is_dataclass(scenario.predictor) else type(scenario.predictor).__name__,
        "robot": "lrmate200id7l (shipped URDF, 7 capsules)",
        "human_model": dataclasses.asdict(scenario.model),
    }
    return Outcome(paper=PAPER, measured=measured, config=config, report=report)
