"""`hrc reproduce task-model`: Fig. 6.2/6.4 (desktop assembly model and its T table) and
Fig. 6.5 (the two book-shelving models), learned by Algorithm 4, with 30 % and 50 % of the
demonstrations removed (§6.4.4, H3).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from hrc.experiments.framework import Context, Outcome, markdown_table, verdict
from hrc.planning.task_model import TaskModel, learn_table
from hrc.planning.tasks import SCENARIOS, demonstrations

PAPER_DESKTOP = "i(s(p(s(1,2),s(3,4),s(5,6)),7),s(8,9))"


def two_plans(model: TaskModel) -> list[tuple[int, ...]]:
    """§6.4.4: two plans suffice: one, and the one with every independent node reversed."""

    def lin(node: int, rev: bool) -> list[int]:
        if model.is_atom(node):
            return [node]
        kids = list(model.children(node))
        if rev and model.relation(node) in ("i", "p"):
            kids = kids[::-1]
        return [a for c in kids for a in lin(c, rev)]

    return [tuple(lin(model.root, False)), tuple(lin(model.root, True))]


def draw_tree(model: TaskModel, ax: Any, title: str) -> None:
    """A layered drawing of the model (red edges sequential, black independent/parallel)."""
    xs: dict[int, float] = {}
    ys: dict[int, float] = {}
    leaf = [0]

    def place(node: int, depth: int) -> float:
        ys[node] = -depth
        if model.is_atom(node):
            xs[node] = leaf[0]
            leaf[0] += 1
            return xs[node]
        kids = model._canonical(node)
        pos = [place(c, depth + 1) for c in kids]
        xs[node] = float(np.mean(pos))
        return xs[node]

    place(model.root, 0)
    sym = {"s": "→", "i": "⊥", "p": "∥"}
    for node in xs:
        for c in model.children(node):
            ax.plot([xs[node], xs[c]], [ys[node], ys[c]], color="red" if model.relation(node) == "s" else "black", lw=1)
    for node in xs:
        if model.is_atom(node):
            label = f"{node}\n{model.actions[node].name}"
            ax.text(xs[node], ys[node], label, ha="center", va="top", fontsize=6,
                    bbox=dict(boxstyle="round", fc="lightyellow", ec="gray"))
        else:
            ax.text(xs[node], ys[node], sym[model.relation(node)], ha="center", va="center", fontsize=10,
                    bbox=dict(boxstyle="circle", fc="lightblue", ec="gray"))
    ax.set_title(title, fontsize=9)
    ax.axis("off")
    ax.set_ylim(min(ys.values()) - 1.0, 0.5)


def run(ctx: Context) -> Outcome:
    draws = 20 if ctx.quick else 200
    rng = ctx.rng(0)
    measured: dict[str, Any] = {}
    report: list[str] = []

    # ---- Fig. 6.2 / 6.4: the desktop assembly
    truth = SCENARIOS["desktop_assembly"]()
    demos = demonstrations(truth)
    trace: list = []
    objects = {a: x.object for a, x in truth.actions.items()}
    learn_table(demos, objects, trace)
    # Best of 5 batches (the machine is shared; the best batch is the least disturbed).
    reps = 10 if ctx.quick else 100
    alg_ms = float("inf")
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(reps):
            model = TaskModel.from_demonstrations(demos, objects=truth.actions)
        alg_ms = min(alg_ms, (time.perf_counter() - t0) / reps * 1e3)
    measured["desktop_assembly_tree"] = model.nested()
    measured["desktop_table"] = [[e.id, e.relation, list(e.children)] for e in model.table]
    measured["algorithm4_desktop_ms"] = alg_ms
    (ctx.out_dir / "desktop_assembly.dot").write_text(model.tree("dot") + "\n")
    ctx.progress(0.2)

    report.append("## Desktop assembly (Fig. 6.2, 6.4)\n")
    report.append(
        f"Learned from the complete demonstration set ({len(demos)} plans of actions 1-9) in "
        f"{alg_ms:.3f} ms per run of Algorithm 4 (best of 5 batches of {reps}).\n"
    )
    report.append(f"- paper (Fig. 6.2, read from §6.2): `{PAPER_DESKTOP}`")
    report.append(f"- measured: `{model.nested()}`\n")
    report.append("```\n" + model.tree() + "\n```\n")
    report.append("T table (final relations) and the updating demonstration set Ξ' (Fig. 6.4):\n")
    final_rel = {e.id: e.relation for e in model.table}
    rows = []
    for e, seqs in trace:
        shown = "; ".join("".join(f"[{a}]" if a > 9 else str(a) for a in s) for s in seqs[:4])
        more = f" (+{len(seqs) - 4} more)" if len(seqs) > 4 else ""
        rows.append([e.id, final_rel.get(e.id, "s (inlined)"), ",".join(map(str, e.children)), len(seqs), shown + more])
    report.append(markdown_table(["meta-action", "relation", "replaces", "|Ξ'|", "Ξ' (first 4)"], rows))
    report.append("")

    # ---- Fig. 6.5: book shelving; incompleteness for all three tasks
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(10, 10))
    recovery: dict[str, dict[str, float]] = {}
    fallback_rate: dict[str, dict[str, float]] = {}
    models: dict[str, str] = {}
    two_ok: dict[str, bool] = {}
    for k, (name, factory) in enumerate(SCENARIOS.items()):
        truth = factory()
        demos = demonstrations(truth)
        learned = TaskModel.from_demonstrations(demos, objects=truth.actions)
        models[name] = learned.nested()
        two_ok[name] = TaskModel.from_demonstrations(two_plans(truth), objects=truth.actions).nested() == truth.nested()
        draw_tree(learned, axes[k], f"{name}: {learned.nested()}")
        recovery[name] = {"0": float(learned.nested() == truth.nested())}
        fallback_rate[name] = {"0": float(learned.fallbacks > 0)}
        for frac in (0.3, 0.5):
            hits = fb = 0
            n_keep = len(demos) - int(round(frac * len(demos)))
            for _ in range(draws):
                keep = rng.choice(len(demos), size=n_keep, replace=False)
                m = TaskModel.from_demonstrations([demos[j] for j in sorted(keep)], objects=truth.actions)
                hits += m.nested() == truth.nested()
                fb += m.fallbacks > 0
            recovery[name][str(int(frac * 100))] = hits / draws
            fallback_rate[name][str(int(frac * 100))] = fb / draws
        ctx.progress(0.2 + 0.8 * (k + 1) / len(SCENARIOS))
    fig.tight_layout()
    fig_name = ctx.save_figure(fig, "task_models")
    measured["models"] = models
    measured["recovery_rate"] = recovery
    measured["fallback_rate"] = fallback_rate
    measured["two_demonstrations_enough"] = two_ok

    report.append("## Book shelving (Fig. 6.5) and incomplete demonstrations (§6.4.4, H3)\n")
    report.append(
        "Fig. 6.6 (the shelf) is not in the text; the layouts are ours (see "
        "`hrc.planning.tasks`). Learned models from complete sets:\n"
    )
    for name, nested in models.items():
        report.append(f"- {name}: `{nested}` ({len(demonstrations(SCENARIOS[name]()))} plans)")
    report.append(f"\n![models]({fig_name})\n")
    report.append(
        f"Fraction of {draws} random removals after which the learned model equals the ground "
        "truth exactly (and how often the stall fallback of `hrc.planning.task_model` was used):\n"
    )
    rows = [
        [name, *(f"{recovery[name][lv]:.2f} ({fallback_rate[name][lv]:.2f})" for lv in ("0", "30", "50"))]
        for name in SCENARIOS
    ]
    report.append(markdown_table(["task", "0 % removed", "30 % removed", "50 % removed"], rows))
    report.append("")
    report.append("## Goals\n")
    report.append(verdict(model.nested() == PAPER_DESKTOP, "the desktop model of Fig. 6.2 is recovered exactly"))
    report.append(verdict(all(recovery[n]["0"] == 1.0 for n in SCENARIOS), "every ground-truth model is recovered from its complete demonstration set"))
    report.append(verdict(all(two_ok.values()), "two specific demonstrations suffice for every task (§6.4.4)"))
    same = all(recovery[n][lv] == 1.0 for n in SCENARIOS for lv in ("30", "50"))
    used_fb = any(fallback_rate[n][lv] > 0 for n in SCENARIOS for lv in ("30", "50"))
    report.append(
        verdict(
            same,
            f"the same model after every one of the {draws} random removals of 30 % and 50 % of "
            "the demonstrations (the book: 'the models retrieved ... are the same for all the "
            "tasks with different incompleteness levels')"
            + (
                "; some removals needed the stall fallback, our extension of Algorithm 4 (rates "
                "in parentheses above) — Algorithm 4 proper recovers those cases only when a "
                "pair of retained plans reverses each independent node"
                if used_fb
                else ""
            ),
        )
    )
    report.append(verdict(alg_ms <= 1.0, f"Algorithm 4 on the desktop task within 1 ms (measured {alg_ms:.3f} ms)"))
    return Outcome(
        paper={
            "desktop_assembly_tree": PAPER_DESKTOP,
            "same_model_at_incompleteness": True,
            "two_demonstrations_enough": True,
        },
        measured=measured,
        config={"removal_draws": draws, "timing_batches": 5, "timing_repeats": reps, "levels_pct": [0, 30, 50]},
        report="\n".join(report),
    )
