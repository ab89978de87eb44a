"""Table 3.2 again: trajectory-type and plan-recognition accuracy over simulated subjects.

The whole front end of Fig. 3.1 runs frame by frame (:class:`hrc.recognition.Pipeline`) on
eight simulated subjects (:mod:`hrc.sim.human`) doing the six plans once each (six trials per
subject, as Table 3.2). The LSTM is trained beforehand on *other* simulated subjects (the
"Motion Model" database of Fig. 1.2), so every evaluated subject is new to it.

Accuracies are per frame, as §3.3.3 defines them: a trajectory type (or object) is correct
when it equals the one of the action the subject is doing; a plan estimate is correct when it
is one of the labels of the frame, the plans consistent with the actions the subject has
visibly begun (:meth:`hrc.sim.human.Trial.plan_labels`; ``pr_accuracy_step_labels`` keeps
the previous reading, the plans consistent with the action the frame belongs to). Frames where
the hand is lost hold the previous estimate and count like any other.

The plan stage's debouncing values and the DTW step pattern are not the book's; they are
chosen by :func:`calibrate` on validation subjects of the training population, never on the
evaluated subjects.

Called by :mod:`hrc.experiments.plan_recognition` through :func:`table_3_2`.
"""

from __future__ import annotations

import time
from typing import Any, Mapping, Optional, Sequence

import numpy as np
import numpy.typing as npt

from hrc.experiments.framework import Context, markdown_table, verdict

#: Table 3.2 of the dissertation (fractions): (TT mean, TT std, PR mean, PR std) per subject.
PAPER_TABLE_3_2 = [
    (0.853, 0.013, 0.976, 0.003),
    (0.696, 0.150, 0.985, 0.005),
    (0.814, 0.011, 0.974, 0.012),
    (0.879, 0.070, 0.976, 0.011),
    (0.794, 0.065, 0.964, 0.018),
    (0.807, 0.120, 0.979, 0.001),
    (0.848, 0.095, 0.976, 0.006),
    (0.858, 0.088, 0.905, 0.003),
]
PAPER_PEARSON = -0.11
TT_RANGE = (0.696, 0.879)
PR_GOAL = 0.95
#: Per-trial shares of frames aggregated frame-weighted.
FRAME_SHARES = ("pr_wrong_before_onset", "pr_wrong_lag", "pr_wrong_other",
                "frames_all_plans_labels", "frames_multi_labels")


def _run_trial(pipe, trial) -> dict[str, float]:
    """Run the pipeline over one trial; per-frame accuracies and where the PR errors lie.

    ``pr_accuracy`` uses the labels of :meth:`hrc.sim.human.Trial.plan_labels` ("visible":
    the plans consistent with the actions visibly begun, §3.3.3 line 511);
    ``pr_accuracy_step_labels`` the previous reading ("step": consistent with the action the
    frame belongs to, its leading rest and random movements included).
    """
    from hrc.sim.desktop_task import HUMAN_ACTIONS
    from hrc.sim.human import KIND_TYPE

    pipe.reset()
    onsets = trial.action_onsets()
    subtask_onset = {int(onsets[st]): st for st in range(0, len(trial.actions), 3)}
    labels = trial.plan_labels("visible")
    labels_step = trial.plan_labels("step")
    n_plans = len(labels[0]) if labels else 0
    # Wrong plan frames (visible labels): before a new subtask's first movement, from that
    # movement until the first correct estimate (lag), elsewhere.
    before = lag = 0
    lagging = -1  # the subtask step whose lag is being counted
    tt = pr = pr_step = ob = ca = ob_typed = 0
    # Frames of the action's own motion (not a random or transition movement).
    typed = trial.kind == KIND_TYPE
    n = len(trial)
    types, objects = trial.type_index, trial.object_index
    true_label = np.array([HUMAN_ACTIONS[a].label for a in trial.actions])[trial.step]
    est_types = pipe.estimator.types
    est_objects = pipe.estimator.objects
    for k in range(n):
        e = pipe.step(trial.keypoints[k], trial.hand[k], trial.t[k], trial.objects[k])
        if e.trajectory_type is not None:
            tt += est_types.index(e.trajectory_type) == types[k]
            hit = est_objects.index(e.obj) == objects[k]
            ob += hit
            ob_typed += hit and typed[k]
            ca += e.corrected_action == true_label[k]
        st = int(trial.step[k])
        ok = e.plan in labels[k]
        pr += ok
        pr_step += e.plan in labels_step[k]
        if k in subtask_onset:
            lagging = subtask_onset[k]
        if ok:
            lagging = -1
        elif st % 3 == 0 and k < onsets[st]:
            before += 1
        elif lagging == st:
            lag += 1
    n_all = sum(len(lab) == n_plans for lab in labels)
    n_multi = sum(len(lab) > 1 for lab in labels)
    return {"tt_accuracy": tt / n, "pr_accuracy": pr / n, "object_accuracy": ob / n,
            "pr_accuracy_step_labels": pr_step / n,
            "corrected_action_accuracy": ca / n, "frames": n,
            "object_accuracy_typed": ob_typed / max(int(typed.sum()), 1),
            "typed_frames": int(typed.sum()),
            "frames_all_plans_labels": n_all / n, "frames_multi_labels": n_multi / n,
            "pr_wrong_before_onset": before / n, "pr_wrong_lag": lag / n,
            "pr_wrong_other": (n - pr - before - lag) / n}


#: The debouncing grid searched on the validation subjects (see :func:`calibrate`): full run
#: and quick run.
GRID = {"min_type_probability": (0.0, 0.6, 0.7, 0.8, 0.9), "window_s": (1.0, 1.5),
        "lookahead_s": (0.1, 0.2), "min_object_probability": (0.5,),
        "off_library": ("keep", "drop", "object"), "step_pattern": ("symmetric2", "asymmetric")}
GRID_QUICK = {"min_type_probability": (0.0, 0.8), "window_s": (1.0, 1.5),
              "lookahead_s": (0.1,), "min_object_probability": (0.5,),
              "off_library": ("keep", "drop"), "step_pattern": ("symmetric2", "asymmetric")}


def _record(pipe, trial) -> list[Optional[tuple[int, int, float, float]]]:
    """Per frame, the (m_k, o_k, P(m_k), P(o_k)) estimates of ``pipe`` (None: lost hand)."""
    pipe.reset()
    out: list[Optional[tuple[int, int, float, float]]] = []
    types, objects = pipe.estimator.types, pipe.estimator.objects
    for k in range(len(trial)):
        e = pipe.step(trial.keypoints[k], trial.hand[k], trial.t[k], trial.objects[k])
        if not e.valid:
            out.append(None)
            continue
        m, o = types.index(e.trajectory_type), objects.index(e.obj)
        out.append((m, o, float(e.type_probabilities[m]), float(e.object_probabilities[o])))
    return out


def _replay_pr(pipe, records, labels) -> float:
    """PR accuracy of ``pipe``'s plan stage replayed over recorded estimates."""
    pipe.reset()
    hits = 0
    for rec, lab in zip(records, labels):
        if rec is not None:
            pipe.plan_step(*rec)
        hits += pipe.plan in lab
    return hits / max(len(labels), 1)


def calibrate(clf, trials, fps: float, grid: Mapping[str, Sequence[Any]],
              subjects: Optional[npt.ArrayLike] = None
              ) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Choose the plan stage's debouncing on validation subjects of the training population.

    The book feeds the recognizer every frame's action (Algorithm 1); the debouncing
    (``min_type_probability``, ``min_object_probability``, ``off_library``, the ``window``
    majority vote and the ``lookahead`` vote, see :mod:`hrc.recognition.pipeline`) is ours, so
    its values are not the book's; nor does the book name the DTW step pattern ("certain step
    patterns are allowed", §3.2.3): with the 0/1 action distance, symmetric2 charges a missed
    action (a reference action passed over) as much as a wrong one, so it prefers a wrong
    plan that explains a missed action as one substitution; asymmetric passes over reference
    actions cheaply but charges every spurious observed action in full. They are chosen by one rule on ``trials``, simulated
    subjects drawn like the training subjects (never the evaluated ones): the grid point whose
    *worst* validation subject has the highest plan-recognition accuracy (visible labels; the
    goal is stated per subject), ties going to the higher mean, then to the first in grid
    order. The LSTM and the object filter do not depend on these values, so their estimates
    are recorded once per trial and only the plan stage is replayed per grid point.

    Parameters
    ----------
    subjects
        The validation subject of each trial (default: one subject).

    Returns
    -------
    best, table
        The chosen {"min_type_probability", "window_s", "lookahead_s",
        "min_object_probability", "off_library", "step_pattern"} and every grid point with its validation
        accuracy (mean over the trials, and of the worst subject).
    """
    from itertools import product

    from hrc.recognition import Pipeline

    groups = np.zeros(len(trials), dtype=int) if subjects is None else np.asarray(subjects)
    base = Pipeline.desktop_task(clf, fps=fps)
    recorded = [(_record(base, tr), tr.plan_labels("visible")) for tr in trials]
    keys = ("min_type_probability", "window_s", "lookahead_s", "min_object_probability",
            "off_library", "step_pattern")
    table = []
    for values in product(*(grid[k] for k in keys)):
        point = dict(zip(keys, values))
        pipe = _pipeline(clf, fps, point)
        acc = np.array([_replay_pr(pipe, r, lab) for r, lab in recorded])
        worst = min(float(acc[groups == g].mean()) for g in np.unique(groups))
        table.append({**point, "pr_accuracy": float(acc.mean()), "pr_accuracy_worst": worst})
    best = max(table, key=lambda r: (r["pr_accuracy_worst"], r["pr_accuracy"]))
    return {k: best[k] for k in keys}, table


def _pipeline(clf, fps: float, point: Mapping[str, Any], **kwargs):
    from hrc.recognition import Pipeline

    return Pipeline.desktop_task(
        clf, fps=fps, min_type_probability=point["min_type_probability"],
        min_object_probability=point["min_object_probability"],
        off_library=point["off_library"], step_pattern=point["step_pattern"],
        window=max(1, round(point["window_s"] * fps)),
        lookahead_window=max(1, round(point["lookahead_s"] * fps)), **kwargs)


def _normal_mass(interval: tuple[float, float], mean: float, sd: float) -> float:
    """P(a <= X <= b) for X ~ N(mean, sd^2)."""
    import math

    def cdf(x: float) -> float:
        return 0.5 * (1.0 + math.erf((x - mean) / (sd * math.sqrt(2.0))))

    return cdf(interval[1]) - cdf(interval[0])


def _pearson(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Pearson r and its two-sided p-value (scipy when available, else NaN p)."""
    if np.std(x) == 0 or np.std(y) == 0:
        return float("nan"), float("nan")
    try:
        from scipy import stats

        r, p = stats.pearsonr(x, y)
        return float(r), float(p)
    except ImportError:
        return float(np.corrcoef(x, y)[0, 1]), float("nan")


def table_3_2(ctx: Context) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any], str]:
    """Rerun Table 3.2 on simulated subjects.

    Returns
    -------
    paper, measured, config, report_markdown
        ``measured`` holds ``subjects`` (list of {"tt_accuracy", "pr_accuracy",
        "object_accuracy", ...} fractions, means over each subject's six trials) and
        ``pearson`` (subject-level Pearson r between TT and PR accuracy).
    """
    from hrc._extras import require

    torch = require("torch")
    from hrc.recognition import Pipeline, TrajectoryTypeClassifier
    from hrc.sim.desktop_task import TRAJECTORY_TYPES, plans
    from hrc.sim.human import sample_subject, simulate_trial

    torch.set_num_threads(1)
    quick = ctx.quick
    n_train_subjects = 3 if quick else 12
    epochs = 8 if quick else 15
    n_subjects = 8
    fps = 20.0 if quick else 30.0  # a Kinect's body tracking runs at 20-30 Hz
    plan_names = list(plans())
    start = time.perf_counter()

    # ---- training data: other simulated subjects, each doing every plan once
    rng_train = ctx.rng(301)
    xs, ys = [], []
    for i in range(n_train_subjects):
        subject = sample_subject(rng_train, f"train{i}")
        for p in plan_names:
            f, y = simulate_trial(p, subject, rng_train, fps=fps).training_pair()
            xs.append(f)
            ys.append(y)
    clf = TrajectoryTypeClassifier(TRAJECTORY_TYPES, seed=ctx.seed)
    history = clf.fit(xs, ys, epochs=epochs, batch_size=10, lr=0.01)
    train_seconds = time.perf_counter() - start

    # ---- debouncing chosen on validation subjects of the training population
    rng_val = ctx.rng(303)
    n_val = 3 if quick else 8
    val_trials = []
    for i in range(n_val):
        subject = sample_subject(rng_val, f"validation{i}")
        val_trials += [simulate_trial(p, subject, rng_val, fps=fps) for p in plan_names]
    chosen, cal_table = calibrate(clf, val_trials, fps, GRID_QUICK if quick else GRID,
                                  subjects=np.repeat(np.arange(n_val), len(plan_names)))
    cal_seconds = time.perf_counter() - start - train_seconds
    ctx.progress(0.3)

    # ---- evaluation: eight new subjects x six trials
    pipe = _pipeline(clf, fps, chosen)
    # The literal reading of Algorithm 1 (every frame's action to the recognizer), full run only.
    literal = None if quick else Pipeline.desktop_task(clf, fps=fps, plan_input="frames")
    rng_test = ctx.rng(302)
    per_subject, per_trial = [], []
    pr_literal: list[float] = []
    pipe_seconds = 0.0
    for s in range(n_subjects):
        subject = sample_subject(rng_test, f"subject{s + 1}")
        trials = []
        for p in rng_test.permutation(plan_names):
            trial = simulate_trial(str(p), subject, rng_test, fps=fps)
            t0 = time.perf_counter()
            r: dict[str, Any] = _run_trial(pipe, trial)  # with the plan's name added below
            pipe_seconds += time.perf_counter() - t0
            r["plan"] = str(p)
            trials.append(r)
            if literal is not None:
                pr_literal.append(_run_trial(literal, trial)["pr_accuracy"])
        per_trial.append(trials)
        keys = ("tt_accuracy", "pr_accuracy", "object_accuracy", "corrected_action_accuracy",
                "pr_accuracy_step_labels")
        row: dict[str, Any] = {k: float(np.mean([t[k] for t in trials])) for k in keys}
        row.update({k.replace("accuracy", "std"): float(np.std([t[k] for t in trials]))
                    for k in keys[:3] + keys[4:]})
        nf = sum(t["frames"] for t in trials)
        for k in FRAME_SHARES:
            row[k] = float(sum(t[k] * t["frames"] for t in trials) / nf)
        row["distraction"] = subject.distraction
        per_subject.append(row)
        ctx.progress(0.3 + 0.6 * (s + 1) / n_subjects)
    eval_seconds = time.perf_counter() - start - train_seconds - cal_seconds
    frames = sum(t["frames"] for trials in per_trial for t in trials)
    # Where the wrong plan frames lie, as fractions of all frames (frame-weighted).
    wrong = {k: sum(t[k] * t["frames"] for trials in per_trial for t in trials) / frames
             for k in FRAME_SHARES}

    tt = np.array([r["tt_accuracy"] for r in per_subject])
    pr = np.array([r["pr_accuracy"] for r in per_subject])
    ob = np.array([r["object_accuracy"] for r in per_subject])
    pr_step = np.array([r["pr_accuracy_step_labels"] for r in per_subject])
    r_subj, p_subj = _pearson(tt, pr)
    tt_trials = np.array([t["tt_accuracy"] for trials in per_trial for t in trials])
    pr_trials = np.array([t["pr_accuracy"] for trials in per_trial for t in trials])
    r_trial, p_trial = _pearson(tt_trials, pr_trials)

    paper: dict[str, Any] = {
        "subjects": [{"tt_accuracy": a, "tt_std": b, "pr_accuracy": c, "pr_std": d}
                     for a, b, c, d in PAPER_TABLE_3_2],
        "pearson": PAPER_PEARSON,
        "tt_range": list(TT_RANGE),
        "pr_range": [0.905, 0.985],
    }
    measured: dict[str, Any] = {
        "subjects": per_subject,
        "pearson": r_subj,
        "pearson_p": p_subj,
        "pearson_trials": r_trial,
        "pearson_trials_p": p_trial,
        "object_accuracy": float(ob.mean()),
        "object_accuracy_typed": float(
            sum(t["object_accuracy_typed"] * t["typed_frames"] for tr in per_trial for t in tr)
            / max(sum(t["typed_frames"] for tr in per_trial for t in tr), 1)),
        "tt_accuracy_mean": float(tt.mean()),
        "tt_accuracy_sd_subjects": float(tt.std(ddof=1)),
        "pr_accuracy_mean": float(pr.mean()),
        "pr_accuracy_step_labels_mean": float(np.mean(pr_step)),
        "pr_accuracy_worst_trial": float(min(t["pr_accuracy"] for tr in per_trial for t in tr)),
        "lstm_training_loss": history,
        "frames_evaluated": frames,
        "seconds_training": round(train_seconds, 2),
        "seconds_pipeline": round(eval_seconds, 2),
        "seconds_calibration": round(cal_seconds, 2),
        "pipeline_us_per_frame": 1e6 * pipe_seconds / max(frames, 1),
        "pr_accuracy_frames_input": float(np.mean(pr_literal)) if pr_literal else None,
        **wrong,
    }
    config: dict[str, Any] = {
        "subjects": n_subjects,
        "trials_per_subject": len(plan_names),
        "fps": fps,
        "training_subjects": n_train_subjects,
        "training_sequences": len(xs),
        "lstm": {"hidden": clf.hidden, "input": clf.input_size, "epochs": epochs,
                 "batch_size": 10, "lr": 0.01, "solver": "adam"},
        "quick_note": ("quick mode trains on 3 subjects x 6 trials for 8 epochs (the book: "
                       "15 epochs) and runs at 20 Hz; the full run uses 12 subjects x 6 "
                       "trials, 15 epochs, 30 Hz")
        if quick else "full run: 12 training subjects x 6 trials, 15 epochs, 30 Hz",
        "target_estimator": {"beta": pipe.estimator.beta, "sigma": pipe.estimator.sigma,
                             "values": pipe.estimator.values, "rule": "persist",
                             "v_ref": pipe.estimator.v_ref, "d_ref": pipe.estimator.d_ref,
                             "tau": pipe.estimator.tau},
        "plan_recognizer": {"beta": pipe.recognizer.beta, "input": pipe.plan_input,
                            "window": pipe.window, "majority": 0.6,
                            "lookahead_window": pipe.lookahead_window,
                            "lookahead_majority": 0.7, "step_pattern": chosen["step_pattern"],
                            "min_type_probability": pipe.min_type_probability,
                            "min_object_probability": pipe.min_object_probability,
                            "off_library": pipe.off_library},
        "calibration": {"rule": "highest PR accuracy (visible labels) of the worst validation "
                                "subject (training population, stream 303), then highest "
                                "mean, then grid order",
                        "validation_subjects": n_val, "grid": GRID_QUICK if quick else GRID,
                        "chosen": chosen, "seconds": round(cal_seconds, 2),
                        "validation": next(r for r in cal_table if all(
                            r[k] == v for k, v in chosen.items()))},
        "subject_population": "hrc.sim.human.sample_subject (distraction 0.5-1.0 "
                              "episodes per action)",
    }

    worst = int(np.argmin(pr))
    trial_pr = [(t["pr_accuracy"], i, t["plan"]) for i, tr in enumerate(per_trial) for t in tr]
    worst_trial = min(trial_pr)
    tt_ok = all(TT_RANGE[0] <= v <= TT_RANGE[1] for v in tt)
    pr_ok = all(v >= PR_GOAL for v in pr)
    paper_tt = np.array([row[0] for row in PAPER_TABLE_3_2])
    p_in_range = _normal_mass(TT_RANGE, float(paper_tt.mean()),
                              float(paper_tt.std(ddof=1))) ** n_subjects
    rows = []
    for i, r in enumerate(per_subject):
        pa = PAPER_TABLE_3_2[i]
        rows.append([
            f"Subject {i + 1} (6 trials)",
            f"{100 * pa[0]:.1f} ± {100 * pa[1]:.1f}",
            f"{100 * r['tt_accuracy']:.1f} ± {100 * r['tt_std']:.1f}",
            f"{100 * pa[2]:.1f} ± {100 * pa[3]:.1f}",
            f"{100 * r['pr_accuracy']:.1f} ± {100 * r['pr_std']:.1f}",
            f"{100 * r['pr_accuracy_step_labels']:.1f} ± {100 * r['pr_std_step_labels']:.1f}",
            f"{100 * r['object_accuracy']:.1f}",
        ])
    ch = chosen
    report = "\n\n".join([
        "## Table 3.2 on simulated subjects",
        "Eight simulated subjects (hrc.sim.human) × six trials (each plan once), the whole "
        f"front end run frame by frame at {fps:.0f} Hz: keypoints → LSTM trajectory type → "
        "Bayes target object → action → OE-DTW plan. The LSTM was trained on "
        f"{n_train_subjects} *other* simulated subjects × 6 trials for {epochs} epochs"
        + (" (quick mode; the book trains 15)." if quick else "."),
        markdown_table(
            ["Subject", "TT paper (%)", "TT ours (%)", "PR paper (%)", "PR ours (%)",
             "PR ours, step labels (%)", "object ours (%)"],
            rows,
        ),
        "**Plan labels.** §3.3.3 (line 511): \"plan recognition takes place at every time "
        "step, and there might be multiple plan labels in the early phase. As long as the "
        "estimate is one of the labels, it is regarded as correct.\" The labels of a frame "
        "(`Trial.plan_labels('visible')`, from the true action sequence and the plan library "
        "only) are the plans whose action sequence begins with the actions the subject has "
        "*visibly begun*: an action begins with the movement that starts it, so the opening "
        "rest and the random movements ahead of a subtask's first action do not yet commit "
        "the subject to that subtask. All six plans are labels on "
        f"{100 * wrong['frames_all_plans_labels']:.1f} % of the frames (before the trial's "
        f"first reach), two or more on {100 * wrong['frames_multi_labels']:.1f} % (mostly the "
        "first subtask, which two plans share). The column \"step labels\" is the previous "
        "reading (the plans consistent with the action the frame belongs to, its leading rest "
        f"and random movements included): mean {100 * pr_step.mean():.1f} % against "
        f"{100 * pr.mean():.1f} %.",
        "**Debouncing, chosen on validation subjects.** The book feeds the recognizer every "
        "frame's action; we vote (`plan_input='segments'`), and the vote's values are ours, so "
        f"they were chosen by one rule on {n_val} validation subjects drawn like the training "
        "subjects (never the evaluated ones): the grid point whose worst validation subject "
        "has the highest PR accuracy. Chosen: a frame votes only when the LSTM gives its type "
        f"≥ {ch['min_type_probability']:.2f} and the filter its object ≥ "
        f"{ch['min_object_probability']:.2f}; actions no plan holds: "
        f"'{ch['off_library']}'; majority window {ch['window_s']:.1f} s, lookahead "
        f"{ch['lookahead_s']:.1f} s; DTW step pattern {ch['step_pattern']} (validation: mean "
        f"{100 * config['calibration']['validation']['pr_accuracy']:.1f} %, worst subject "
        f"{100 * config['calibration']['validation']['pr_accuracy_worst']:.1f} %).",
        f"Pearson correlation between TT and PR accuracy over the subjects: paper "
        f"{PAPER_PEARSON:+.2f}, ours {r_subj:+.2f} (p = {p_subj:.2g}); over the 48 trials "
        f"{r_trial:+.2f} (p = {p_trial:.2g}). Object-estimation accuracy {100 * ob.mean():.1f} % "
        f"over all frames, {100 * measured['object_accuracy_typed']:.1f} % over the frames of "
        "the actions' own motion (random and transition movements keep the label of their "
        "action; a random one says nothing of its object).",
        f"TT over the subjects: paper {100 * paper_tt.mean():.1f} ± {100 * paper_tt.std(ddof=1):.1f} %, "
        f"ours {100 * tt.mean():.1f} ± {100 * tt.std(ddof=1):.1f} %. Eight subjects drawn from a "
        "normal population with the paper's own mean and spread would all fall within the "
        f"paper's range with probability {100 * p_in_range:.0f} % only.",
        verdict(tt_ok, f"trajectory-type accuracy of every subject within the paper's range "
                       f"{100 * TT_RANGE[0]:.1f}-{100 * TT_RANGE[1]:.1f} % (ours "
                       f"{100 * tt.min():.1f}-{100 * tt.max():.1f} %)"),
        verdict(pr_ok, f"plan-recognition accuracy ≥ {100 * PR_GOAL:.0f} % for every subject "
                       f"(ours {100 * pr.min():.1f}-{100 * pr.max():.1f} %, paper 90.5-98.5 %)"),
        "The trajectory-type errors come mostly from the random and transition movements the "
        "simulated subjects make (the §3.3.5 footnote). Where the plan estimate is wrong, as "
        "shares of all frames: "
        f"{100 * wrong['pr_wrong_before_onset']:.1f} % before the movement that begins a new "
        "subtask, "
        f"{100 * wrong['pr_wrong_lag']:.1f} % from that movement's onset until the first "
        "correct estimate (the LSTM and the object filter need a few tenths of a second of "
        "the reach, then the lookahead vote), and "
        f"{100 * wrong['pr_wrong_other']:.1f} % elsewhere (a spurious or a missed action that "
        "the OE-DTW distance explains better by a wrong plan). "
        f"The worst trial (subject {worst_trial[1] + 1}, plan {worst_trial[2]}) scores "
        f"{100 * worst_trial[0]:.1f} %"
        + (f"; the goal is missed through subject {worst + 1} (PR {100 * pr[worst]:.1f} %)."
           if not pr_ok else "."),
    ] + ([f"Feeding the recognizer every frame's action instead (the literal action "
          f"trajectory of Algorithm 1, `plan_input='frames'`) gives a mean PR accuracy of "
          f"{100 * np.mean(pr_literal):.1f} % on the same trials."] if pr_literal else []))
    return paper, measured, config, report
