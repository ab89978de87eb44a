"""`hrc reproduce long-term`: chapter 5, Tables 5.2-5.5, Fig. 5.4 and Fig. 5.5.

- Tables 5.2/5.3 (H1): simple reaching ("reach the CPU fan"), 42 training / 7 test trials;
  duration error (%) and distance error (mm) at progress 10 … 90 % for ours, the vector field
  [15], minimum jerk [46], DTW [60] and ours without task context.
- Table 5.5 / Fig. 5.4 (H3): the CPU-fan model adapted, trial after trial, to "reach the memory".
- Table 5.4 (H2): the computer-assembly task, intent unknown (a goal-direction Bayes filter
  picks the second subtask); errors for the current action and the chained future actions.
- Fig. 5.5 (D2): residuals of minimum-jerk and sigma-lognormal fits of the test trials.
- Extra row: the real reach-to-grasp recordings (kinesis, 45 trials, 5-fold cross-validated), ours vs minimum jerk;
  their end rule is distance-based a priori (how the recordings are segmented, see
  :func:`real_data`), the simulated studies choose theirs by CV.

Metrics (§5.4.4): duration error = |t_f - T| / T; distance error = mean Euclidean distance
between the predicted positions and the observed ones at every later sample of the action.
"""

from __future__ import annotations

from typing import Callable, Optional, Union

import numpy as np

from hrc._core import SigmaLognormal
from hrc.experiments.framework import Context, Outcome, markdown_table, real_data_path, verdict
from hrc.prediction import dtw_duration, min_jerk, vector_field
from hrc.prediction.long_term import DEFAULT_ADAPT, FutureAction, LongTermPredictor, learn_prior
from hrc.sim import reaching
from hrc.sim.reaching import LAYOUT, RATE, Trial

PROGRESS = (10, 30, 40, 50, 60, 70, 80, 85, 90)
METHODS = ("ours", "vector_field", "min_jerk", "dtw", "ours_no_context")
# LM budget of the offline fits: offline, time does not matter, so well past the real-time
# default (SigmaLognormal.fit, ~0.1 ms) to end at the local minimum on noisy profiles.
OFFLINE_FIT_ITER = 300

PAPER_DURATION = {  # Table 5.2 (%), mean
    "ours": [13.6, 3.9, 2.0, 4.0, 1.9, 3.2, 1.7, 1.2, 0.1],
    "vector_field": [25.8, 14.1, 8.7, 8.2, 6.9, 6.7, 10.0, 10.6, 8.4],
    "min_jerk": [25.5, 22.1, 22.4, 21.5, 18.3, 14.4, 10.0, 7.7, 6.1],
    "dtw": [15.3, 10.9, 12.1, 11.7, 10.8, 13.7, 11.5, 14.9, 12.4],
    "ours_no_context": [16.1, 14.1, 12.8, 9.6, 9.9, 6.2, 1.1, 3.9, 2.4],
}
PAPER_DISTANCE = {  # Table 5.3 (mm), mean
    "ours": [16.4, 17.3, 13.0, 12.2, 10.3, 6.3, 5.1, 4.5, 3.2],
    "vector_field": [69.0, 38.9, 27.4, 21.5, 20.2, 22.4, 13.4, 10.4, 7.4],
    "min_jerk": [23.8, 18.0, 17.3, 15.6, 12.8, 9.4, 5.9, 4.3, 3.1],
    "dtw": [42.7, 55.1, 59.5, 60.6, 59.3, 49.9, 43.9, 40.3, 32.7],
    "ours_no_context": [28.1, 28.9, 31.2, 31.5, 29.5, 20.5, 10.1, 5.1, 2.3],
}
PAPER_ASSEMBLY = {  # Table 5.4
    "duration_current_pct": [14.9, 4.9, 4.5, 4.4, 2.3, 2.4, 3.1, 2.2, 1.3],
    "duration_future_pct": [11.2, 10.5, 8.7, 9.2, 10.3, 7.4, 6.9, 13.2, 11.2],
    "distance_current_mm": [19.7, 14.6, 13.0, 13.4, 9.1, 7.3, 6.3, 5.4, 3.6],
    "distance_future_mm": [21.4, 9.4, 12.3, 14.7, 8.5, 10.4, 8.9, 7.7, 12.7],
}
PAPER_NEW_TASK = {  # Table 5.5
    "duration_pct": [15.1, 12.6, 5.4, 5.1, 4.2, 3.5, 3.8, 1.8, 1.2],
    "distance_mm": [19.0, 14.8, 14.2, 13.1, 9.1, 4.3, 3.3, 1.1, 0.6],
}
PAPER_RESIDUALS = {"min_jerk_mm": [1.20, 1.05], "lognormal_mm": [0.52, 0.42]}

# A prediction function: (trial, index k of the current sample) -> (times, positions, t_f).
Predict = Callable[[Trial, int], tuple[np.ndarray, np.ndarray, float]]


# ------------------------------------------------------------------------------- training
def train_model(trials: list[Trial], rate: float = RATE, pad: float = 1.0) -> SigmaLognormal:
    """The offline action model (§5.3.2): 3 lognormals per axis fitted to the mean velocity of
    the training trials.

    Each trial (length ``T_i``, its last sample) is first time-normalized to the mean length
    ``T̄``, ``v_i(s T_i/T̄) T_i/T̄`` (which keeps its displacement), so that averaging trials of
    different speeds does not broaden the mean profile. After ``T̄`` the fit sees ``pad`` s of
    rest. With ``pad`` = 0 it sees nothing there (a recording ends while the hand still moves,
    so zeros are not observations): the fitted tail is the honest one (the simple-reaching
    model then ends within 0.1-0.7 % of the mean training duration at 5 % of its peak), but
    nothing constrains the fit after ``T̄`` and some assembly models grew a spike or a tail
    ending 50-75 % late. The default 1 s of rest keeps every fit sound but pulls the tail down
    (ending 4-6 % early at 5 % of the peak; :func:`end_fraction` calibrates that away). The
    simple-reaching and real-data studies choose ``pad`` ∈ {0, 1} by cross-validation
    (:func:`select_hyper`).
    """
    lengths = np.array([tr.t[-1] for tr in trials])
    t_bar = float(lengths.mean())
    grid = np.arange(0.0, t_bar + pad, 1.0 / rate)
    v = np.zeros((len(trials), len(grid), 3))
    for i, tr in enumerate(trials):
        scale = tr.t[-1] / t_bar
        u = grid * scale
        vel = tr.velocity
        for a in range(3):
            v[i, :, a] = np.interp(u, tr.t, vel[:, a], right=0.0) * scale
    return SigmaLognormal.fit(grid, v.mean(axis=0), n_components=3, max_iter=OFFLINE_FIT_ITER)


def end_fraction(model: SigmaLognormal, trials: list[Trial]) -> float:
    """The end fraction of the peak speed at which ``model`` ends at the training trials' mean
    duration (their labels): ``|v̂(T̄)| / max |v̂|``.

    The generating actions end at ``END_FRACTION`` of their own peak, but a model fitted to
    their mean profile has its own tail (the mean of trials of different timing is flatter, and
    the fit's tail is a lognormal's): read at 5 % of its peak it ended 4-6 % before the mean
    training duration. Calibrating the fraction on the training labels makes the offline model
    reproduce the mean training duration; the adapted model then ends at that fraction of its
    own peak. Clipped to [0.2, 2] × ``END_FRACTION`` (a model whose speed at ``T̄`` is near 0
    or still high is a failed fit, not an end rule).
    """
    t_bar = float(np.mean([tr.duration for tr in trials]))
    v = float(np.linalg.norm(model.evaluate(np.array([t_bar]))[0]))
    f = v / reaching.peak_speed(model)
    return float(np.clip(f, 0.2 * reaching.END_FRACTION, 2.0 * reaching.END_FRACTION))


#: The a-priori distance-based end (:func:`with_end_threshold` with ``distance``): the real
#: recordings are cut where the hand first comes within 3 % of its farthest distance
#: (:func:`hrc.sim.reaching.read_reach_to_grasp`), i.e. at 97 % of it.
DISTANCE_FRACTION = 0.97


def distance_fraction(model: SigmaLognormal, trials: list[Trial]) -> float:
    """The fraction ``q`` of its total displacement that ``model`` has covered at the training
    trials' mean duration (their labels): ``‖D̂(0, T̄)‖ / ‖D̂(0, ∞)‖``, clipped to [0.8, 0.995]
    (the distance analogue of :func:`end_fraction`)."""
    t_bar = float(np.mean([tr.duration for tr in trials]))
    part = np.asarray(model.displacement(0.0, t_bar), dtype=float)
    total = np.asarray(model.displacement(0.0, 60.0), dtype=float)
    q = float(np.linalg.norm(part) / max(float(np.linalg.norm(total)), 1e-12))
    return float(np.clip(q, 0.8, 0.995))


def with_end_threshold(settings: dict, model: SigmaLognormal, trials: Optional[list[Trial]] = None, relative: bool = True, distance: bool = False) -> dict:
    """``settings`` with the end rule of the simulated actions: the speed falls below
    ``END_FRACTION`` (5 %) of the peak speed of the action being predicted, i.e. of the adapted
    model (``threshold_fraction``; see ``END_FRACTION`` for why not the paper's 0.1 mm/s and
    :meth:`hrc.LognormalAdapter.end_threshold` for why the adapted model's peak, not the
    offline model's); with ``trials`` the fraction is calibrated on them (:func:`end_fraction`).
    ``relative`` False: the fixed threshold of that fraction of the offline model's peak (the
    earlier rule).

    ``distance`` True: the end rule of an action segmented by distance (the real recordings):
    ``t_f`` is where the adapted trajectory first covers ``q`` of its total displacement
    (``distance_fraction`` of :class:`hrc.LognormalAdapter`), ``q`` = :data:`DISTANCE_FRACTION`
    (the segmentation's 97 %) or, with ``trials``, calibrated on them
    (:func:`distance_fraction`); ``relative`` is then ignored."""
    frac = reaching.END_FRACTION if trials is None else end_fraction(model, trials)
    thr = frac * reaching.peak_speed(model)
    out = {**settings, "threshold": thr, "threshold_fraction": frac if relative else 0.0}
    if distance:
        q = DISTANCE_FRACTION if trials is None else distance_fraction(model, trials)
        out.update(threshold_fraction=0.0, distance_fraction=q)
    return out


#: Candidates of the goal update's scale ``goal_scale`` (a log grid from 1 to 1e4, bracketing
#: the noise-variance ratio r/σ_p² ≈ 2000 of a 1 mm, 30 Hz sensor, see
#: :class:`hrc.LognormalAdapter`'s ``goal_scale``), of the rest padding of
#: the offline fit (s), of the end fraction (calibrated or ``END_FRACTION``) and of the end
#: rule (relative to the adapted peak, fixed, or distance-based), see :func:`select_hyper`.
GOAL_SCALES = (1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0)
PADS = (0.0, 1.0)
CALIBRATE = (True, False)
RELATIVE = (True, False)
DISTANCE = (False, True)


def select_hyper(train: list[Trial], settings: dict, rate: float = RATE, folds: int = 6, grid: tuple[float, ...] = GOAL_SCALES, pads: tuple[float, ...] = PADS, calibrate: tuple[bool, ...] = CALIBRATE, relative: tuple[bool, ...] = RELATIVE, distance: tuple[bool, ...] = DISTANCE) -> tuple[dict, dict]:
    """The scale ``s`` of ``K`` in the goal update, the rest padding of the offline fit, whether
    to calibrate the end fraction, whether the end is relative to the adapted model's peak and
    whether it is distance-based instead, chosen by ``folds``-fold cross-validation on the
    training trials only (§5.4.3: "hyperparameters are chosen by grid search
    cross-validation").

    For every fold the offline model (:func:`train_model`), its end rule
    (:func:`with_end_threshold`) and the prior (:func:`hrc.prediction.long_term.learn_prior`)
    are learned from the other folds and Algorithm 3 runs through the held-out trials; the
    score of a candidate is the geometric mean of its mean duration error (%) and mean
    distance error (mm) over all progress points and held-out trials (scale-free, so neither
    unit dominates). The calibrated fraction makes the offline model end at the mean training
    duration, but once adapted to one trial the model's tail is that trial's, whose end is at
    ``END_FRACTION`` of its peak; the real recordings do not end by a speed rule at all but at
    97 % of the farthest distance (the distance-based candidates): which matters more is an
    empirical question per data set, so CV decides. Returns the best choice (``goal_scale``,
    ``pad``, ``calibrate``, ``relative``, ``distance``) and every score.
    """
    idx = np.arange(len(train))
    parts = np.array_split(idx, folds)
    # Under the distance rule ``relative`` has no meaning: one candidate (relative False).
    ends = [(r, dd) for dd in distance for r in relative if not (dd and r)]
    keys = [(g, p, c, r, dd) for g in grid for p in pads for c in calibrate for r, dd in ends]
    scores: dict[tuple, tuple[list, list]] = {k: ([], []) for k in keys}
    for part in parts:
        held_set = set(int(i) for i in part)
        rest = [train[i] for i in idx if int(i) not in held_set]
        held = [train[i] for i in part]
        for pad in pads:
            model = train_model(rest, rate=rate, pad=pad)
            info = learn_prior(model, [(t.t, t.x) for t in rest], settings)
            for cal in calibrate:
                for rel, dd in ends:
                    s = with_end_threshold(settings, model, rest if cal else None, rel, dd)
                    for g in grid:
                        sg = {**s, "goal_scale": g}
                        for tr in held:
                            r = run_ours(model, tr, True, sg, rate=rate, prior_info=info)
                            scores[(g, pad, cal, rel, dd)][0].extend(v[0] for v in r.values())
                            scores[(g, pad, cal, rel, dd)][1].extend(v[1] for v in r.values())
    score = {k: float(np.sqrt(np.mean(d) * np.mean(x))) for k, (d, x) in scores.items()}
    g, pad, cal, rel, dd = min(score, key=score.__getitem__)
    best = {"goal_scale": g, "pad": pad, "calibrate": cal, "relative": rel, "distance": dd}
    return best, {f"goal_scale={g:g},pad={p:g},calibrate={c},relative={r},distance={d}": v for (g, p, c, r, d), v in score.items()}


def cv_grid(quick: bool) -> dict:
    """:func:`select_hyper`'s candidates: the full grid, or for ``--quick`` (a smoke run, not
    a result) 3 folds, two goal scales and neither the padding nor the calibration candidates,
    about a twentieth of the work."""
    return {"folds": 3, "grid": (30.0, 3000.0), "pads": (0.0,), "calibrate": (False,)} if quick else {}


def goal_scale_from_trials(trials: list[Trial], goal: Optional[np.ndarray] = None, rate: float = RATE, noise: float = reaching.NOISE) -> float:
    """The goal scale ``s ≈ r/σ_g²`` (see :class:`hrc.LognormalAdapter`'s ``goal_scale``) of an
    action whose given goal is a nominal target (a part's position), not the position where the
    action ends: ``σ_g²`` is the mean squared per-axis miss ``goal - x_end`` of the training
    trials' last observed positions (sensor noise included), ``r = 2 noise² rate²`` the
    variance of a difference-quotient velocity sample. In the simple-reaching study the goal
    is the end position itself (σ_g = the 1 mm sensor noise, s ≈ 2000, where CV chooses s);
    the assembly's parts lie 1.5-8 mm past where their actions end (the speed falls to 5 % of
    its peak short of the part), s ≈ 30-800: the simple-reaching s made the assembly's reach
    end late by 12-14 % at 10-50 % progress. Clipped to [1, 1e4], the CV grid's range.
    ``goal`` None: each trial's own ``goal`` (a per-trial target, as in :func:`goal_noise`)."""
    miss = np.array([(tr.goal if goal is None else goal) - tr.x[-1] for tr in trials])
    r = 2.0 * noise**2 * rate**2
    return float(np.clip(r / max(float(np.mean(miss**2)), 1e-12), GOAL_SCALES[0], GOAL_SCALES[-1]))


def _destination(action: str) -> str:
    """The layout point an assembly action named ``reach_/obtain_/install_<part>`` moves to."""
    kind, part = action.split("_", 1)
    return {"reach": part, "obtain": f"case_{part}", "install": f"case_{part}+"}[kind]


def progress_indices(trial: Trial, rate: float = RATE) -> dict[int, int]:
    """Sample index at each progress point (the last sample at or before p·T)."""
    return {p: max(1, min(len(trial.t) - 1, int(np.floor(p / 100 * trial.duration * rate + 1e-9)))) for p in PROGRESS}


def errors(trial: Trial, k: int, times: np.ndarray, pos: np.ndarray, tf: float) -> tuple[float, float]:
    """(duration error %, distance error mm) of one prediction made at sample ``k``."""
    dur = abs(tf - trial.duration) / trial.duration * 100.0
    fut = np.arange(k + 1, len(trial.t))
    if len(fut) == 0 or len(times) == 0:
        return dur, 0.0
    order = np.argsort(times)
    tt, pp = times[order], pos[order]
    pred = np.array([np.interp(trial.t[fut], tt, pp[:, a], left=pp[0, a], right=pp[-1, a]) for a in range(3)]).T
    return dur, float(np.linalg.norm(pred - trial.x[fut], axis=1).mean() * 1000.0)


# ------------------------------------------------------------------------------- methods
def run_ours(model: SigmaLognormal, trial: Trial, goal: bool, settings: dict, predictor: Optional[LongTermPredictor] = None, rate: float = RATE, prior_info: Optional[np.ndarray] = None) -> dict[int, tuple[float, float]]:
    """Run Algorithm 3 through a trial; errors at each progress point."""
    if predictor is None:
        predictor = LongTermPredictor(model, trial.goal if goal else None, adapter=settings, dt=1.0 / rate, prior_info=prior_info)
    marks = {k: p for p, k in progress_indices(trial, rate).items()}
    out = {}
    for k, (t, x) in enumerate(zip(trial.t, trial.x)):
        _, tf = predictor.step(t, x)
        if k in marks:
            last = predictor.last
            assert last is not None  # set by every step that returns
            out[marks[k]] = errors(trial, k, last.times, last.positions, tf)
    return out


def run_baseline(predict: Predict, trial: Trial) -> dict[int, tuple[float, float]]:
    out = {}
    for p, k in progress_indices(trial).items():
        times, pos, tf = predict(trial, k)
        out[p] = errors(trial, k, times, pos, tf)
    return out


def table(results: list[dict[int, tuple[float, float]]], which: int) -> dict[str, float]:
    return {str(p): float(np.mean([r[p][which] for r in results])) for p in PROGRESS}


def table_std(results: list[dict[int, tuple[float, float]]], which: int) -> dict[str, float]:
    return {str(p): float(np.std([r[p][which] for r in results])) for p in PROGRESS}


# ------------------------------------------------------------------------------- studies
def simple_reaching(ctx: Context, settings: dict, n_train: int, n_test: int) -> tuple[dict, dict, dict, list[Trial], SigmaLognormal, dict]:
    """H1. Returns the tables, the test trials, the offline model and ``tuning``: the adapter
    settings used (with the cross-validated ``goal_scale``), the CV scores and the prior."""
    rng = ctx.rng(1)
    trials = reaching.reaching_trials(rng, LAYOUT["home"], LAYOUT["cpu_fan"], n_train + n_test)
    train, test = trials[:n_train], trials[n_train:]
    best, cv = select_hyper(train, settings, **cv_grid(ctx.quick))
    model = train_model(train, pad=best["pad"])
    settings = with_end_threshold({**settings, "goal_scale": best["goal_scale"]}, model, train if best["calibrate"] else None, best["relative"], best["distance"])
    info = learn_prior(model, [(t.t, t.x) for t in train], settings)
    tuning = {"settings": settings, **best, "cv_scores": cv, "prior_info": info, "train": train}
    dt = 1.0 / RATE
    # The field's stop speed follows the same end rule as ours (5 % of the model's peak speed).
    vf = vector_field.VectorField([(t.t, t.x, t.goal) for t in train], threshold=settings["threshold"])
    dtwm = dtw_duration.DtwDuration([(t.t, t.x) for t in train], dt)
    preds: dict[str, Callable[[Trial], dict]] = {
        "ours": lambda tr: run_ours(model, tr, True, settings, prior_info=info),
        "ours_no_context": lambda tr: run_ours(model, tr, False, settings, prior_info=info),
        "min_jerk": lambda tr: run_baseline(lambda T, k: min_jerk.predict(T.t[: k + 1], T.x[: k + 1], T.goal, dt), tr),
        "dtw": lambda tr: run_baseline(lambda T, k: dtwm.predict(T.t[: k + 1], T.x[: k + 1], dt), tr),
        "vector_field": lambda tr: run_baseline(lambda T, k: vf.predict(T.t[: k + 1], T.x[: k + 1], T.goal, dt), tr),
    }
    dur, dist, std = {}, {}, {}
    for i, m in enumerate(METHODS):
        res = [preds[m](tr) for tr in test]
        dur[m] = table(res, 0)
        dist[m] = table(res, 1)
        std[m] = {"duration": table_std(res, 0), "distance": table_std(res, 1)}
        ctx.progress(0.1 + 0.4 * (i + 1) / len(METHODS))
    return dur, dist, std, test, model, tuning


#: Standard deviation (m, per axis) of the goal error in the goal-noise study: the target
#: known to about half a centimetre (an object's position from perception), fixed a priori.
GOAL_NOISE = 0.005
#: The methods the goal-noise study reruns: those given the goal (the others do not use it).
GOAL_METHODS = ("ours", "vector_field", "min_jerk")


def goal_noise(ctx: Context, train: list[Trial], test: list[Trial], model: SigmaLognormal, settings: dict,
               prior_info: np.ndarray, sigma: float = GOAL_NOISE) -> dict:
    """Simple reaching with an imperfect goal (not in the paper). In H1 the goal given to the
    predictors is where the trial ends; here every trial's goal, training and test, is that
    point displaced by N(0, sigma² I), as an object located by perception would be. Ours takes
    the goal scale ``r/σ_g²`` from the training trials' misses (:func:`goal_scale_from_trials`,
    as the assembly does), everything else as chosen by the CV of H1; the vector field learns
    its field relative to the displaced goals; minimum jerk ends at the displaced goal.
    Returns {"duration_error_pct" | "distance_error_mm": {method: {progress: value}}, "goal_scale"}."""
    import dataclasses

    rng = ctx.rng(6)
    shift = lambda trs: [dataclasses.replace(tr, goal=tr.goal + rng.normal(0.0, sigma, 3)) for tr in trs]
    train_g, test_g = shift(train), shift(test)
    scale = goal_scale_from_trials(train_g)
    ours = {**settings, "goal_scale": scale}
    dt = 1.0 / RATE
    vf = vector_field.VectorField([(t.t, t.x, t.goal) for t in train_g], threshold=settings["threshold"])
    preds: dict[str, Callable[[Trial], dict]] = {
        "ours": lambda tr: run_ours(model, tr, True, ours, prior_info=prior_info),
        "vector_field": lambda tr: run_baseline(lambda T, k: vf.predict(T.t[: k + 1], T.x[: k + 1], T.goal, dt), tr),
        "min_jerk": lambda tr: run_baseline(lambda T, k: min_jerk.predict(T.t[: k + 1], T.x[: k + 1], T.goal, dt), tr),
    }
    out: dict = {"duration_error_pct": {}, "distance_error_mm": {}, "goal_scale": scale, "sigma_m": sigma}
    for m in GOAL_METHODS:
        res = [preds[m](tr) for tr in test_g]
        out["duration_error_pct"][m] = table(res, 0)
        out["distance_error_mm"][m] = table(res, 1)
    return out


def new_task(ctx: Context, model: SigmaLognormal, settings: dict, n_test: int, prior_info: Optional[np.ndarray] = None) -> tuple[dict, list[list[float]]]:
    """H3: adapt the CPU-fan model through consecutive "reach the memory" trials (beta kept;
    the samples' curvature restarts with every trial, :meth:`LongTermPredictor.reset`).
    ``settings`` carry the CPU-fan end fraction; ``prior_info`` None starts from diag(lam)."""
    rng = ctx.rng(2)
    trials = reaching.reaching_trials(rng, LAYOUT["home"], LAYOUT["memory"], n_test)
    settings = {**with_end_threshold(settings, model), **{k: settings[k] for k in ("threshold", "threshold_fraction") if k in settings}}
    pred = LongTermPredictor(model, trials[0].goal, adapter=settings, dt=1.0 / RATE, prior_info=prior_info)
    res, per_trial = [], []
    for tr in trials:
        pred.goal = tr.goal
        pred.reset(None, keep_adaptation=True)
        r = run_ours(model, tr, True, settings, predictor=pred)
        res.append(r)
        per_trial.append([r[p][1] for p in PROGRESS])
    return {"duration_pct": table(res, 0), "distance_mm": table(res, 1)}, per_trial


def assembly(ctx: Context, settings: dict, n_train: int, n_test: int) -> dict:
    """H2: the computer-assembly task with the second subtask unknown.

    Models of all nine actions are trained on ``n_train`` simulated runs of the two plans. At
    each progress point of the second subtask's reach, a Bayes filter over the two candidate
    parts (likelihood ``exp(κ cos θ)`` of the angle between the observed velocity and the
    direction to each part, κ = 4, speeds below 5 cm/s ignored) chooses the current goal; the
    predictor chains the chosen subtask's obtain and install actions (Algorithm 3, lines 19-22).
    Each action's goal is its part's nominal position, so its goal scale comes from its
    training trials (:func:`goal_scale_from_trials`), not from the simple-reaching CV.
    """
    rng = ctx.rng(3)
    plans = list(reaching.ASSEMBLY_PLANS)
    runs = [reaching.simulate_assembly(rng, plans[i % 2]) for i in range(n_train + n_test)]
    train, test = runs[:n_train], runs[n_train:]
    by_action: dict[str, list[Trial]] = {}
    for run in train:
        for name, tr in run:
            by_action.setdefault(name, []).append(tr)
    models = {name: train_model(trs) for name, trs in by_action.items()}
    priors = {name: learn_prior(models[name], [(t.t, t.x) for t in trs], settings) for name, trs in by_action.items()}
    scales = {name: goal_scale_from_trials(trs, reaching.target(_destination(name))) for name, trs in by_action.items()}
    cand = ["memory", "system_fan"]
    cur_d, cur_x, fut_d, fut_x = [], [], [], []
    for run in test:
        reach = run[3][1]
        true_part = run[3][0].removeprefix("reach_")
        futures_true = [tr for _, tr in run[4:6]]
        logp = np.zeros(2)
        marks = {k: p for p, k in progress_indices(reach).items()}
        # Every action ends by its own model's threshold (5 % of that model's peak speed) and
        # weighs its goal by how well the part's position marks the action's end.
        end = {n: {"threshold": reaching.end_threshold(models[n]), "threshold_fraction": end_fraction(models[n], by_action[n]),
                   "goal_scale": scales[n]} for n in (f"{a}_{c}" for a in ("reach", "obtain", "install") for c in cand)}
        preds = {c: LongTermPredictor(
            models[f"reach_{c}"], reaching.target(c), adapter={**settings, **end[f"reach_{c}"]}, dt=1.0 / RATE,
            prior_info=priors[f"reach_{c}"],
            future=[FutureAction(models[f"obtain_{c}"], reaching.target(f"case_{c}"), end[f"obtain_{c}"], priors[f"obtain_{c}"]),
                    FutureAction(models[f"install_{c}"], reaching.target(f"case_{c}+"), end[f"install_{c}"], priors[f"install_{c}"])]) for c in cand}
        rc, rx, fd, fx = {}, {}, {}, {}
        for k, (t, x) in enumerate(zip(reach.t, reach.x)):
            if k > 0:
                v = (x - reach.x[k - 1]) * RATE
                if np.linalg.norm(v) > 0.05:
                    for i, c in enumerate(cand):
                        dvec = reaching.target(c) - x
                        cos = v @ dvec / (np.linalg.norm(v) * np.linalg.norm(dvec) + 1e-12)
                        logp[i] += 4.0 * cos
            for c in cand:  # every candidate's predictor follows the hand; `last` is read below
                preds[c].step(t, x)
            if k in marks:
                c = cand[int(np.argmax(logp))]
                last = preds[c].last
                assert last is not None  # every predictor has taken this sample
                p = marks[k]
                n_cur = int(np.searchsorted(last.times, last.action_final_times[0], side="right"))
                rc[p], rx[p] = errors(reach, k, last.times[:n_cur], last.positions[:n_cur], last.final_time)
                # Future actions: their predicted durations and paths against the true ones.
                t_end = reach.duration
                errs_d, errs_x = [], []
                t_start = last.action_final_times[0]
                for j, ftr in enumerate(futures_true):
                    t_fin = last.action_final_times[j + 1]
                    pred_dur = t_fin - t_start
                    errs_d.append(abs(pred_dur - ftr.duration) / ftr.duration * 100)
                    sel = (last.times > t_start) & (last.times <= t_fin + 1e-9)
                    tt, pp = last.times[sel] - t_start, last.positions[sel]
                    if len(tt) == 0:
                        tt, pp = np.array([0.0]), last.positions[-1:]
                    pr = np.array([np.interp(ftr.t, tt, pp[:, a], left=pp[0, a], right=pp[-1, a]) for a in range(3)]).T
                    errs_x.append(float(np.linalg.norm(pr - ftr.x, axis=1).mean() * 1000))
                    t_start, t_end = t_fin, t_end + ftr.duration
                fd[p], fx[p] = float(np.mean(errs_d)), float(np.mean(errs_x))
        cur_d.append(rc)
        cur_x.append(rx)
        fut_d.append(fd)
        fut_x.append(fx)
        _ = true_part
    mean = lambda rs: {str(p): float(np.mean([r[p] for r in rs])) for p in PROGRESS}  # noqa: E731
    return {
        "duration_current_pct": mean(cur_d),
        "duration_future_pct": mean(fut_d),
        "distance_current_mm": mean(cur_x),
        "distance_future_mm": mean(fut_x),
    }


def residuals(ctx: Context, test: list[Trial]) -> tuple[dict, Optional[str]]:
    """Fig. 5.5 / D2: position residuals of a minimum-jerk and a 3-lognormal fit per test trial."""
    mj, ln = [], []
    res_mj: Optional[np.ndarray] = None  # the first test trial's residuals (mm), for the figure
    res_ln: Optional[np.ndarray] = None
    for i, tr in enumerate(test):
        T = min_jerk.search_duration(tr.t, tr.x, tr.x[-1], t_max=3 * tr.t[-1], t_min=0.1)
        p_mj = tr.x[0] + min_jerk.shape(tr.t / T)[:, None] * (tr.x[-1] - tr.x[0])
        fit = SigmaLognormal.fit(tr.t, tr.velocity, max_iter=OFFLINE_FIT_ITER)
        p_ln = tr.x[0] + np.array([fit.displacement(tr.t[0], s) for s in tr.t])
        r1 = (p_mj - tr.x).ravel() * 1000
        r2 = (p_ln - tr.x).ravel() * 1000
        mj.append(np.abs(r1).mean())
        ln.append(np.abs(r2).mean())
        if i == 0:
            res_mj, res_ln = r1, r2
    assert res_mj is not None and res_ln is not None, "residuals needs at least one test trial"
    out: dict[str, Union[list[float], float]] = {
        "min_jerk_mm": [float(np.mean(mj)), float(np.std(mj))],
        "lognormal_mm": [float(np.mean(ln)), float(np.std(ln))],
    }
    fig_name = None
    try:
        from scipy import stats

        out["normaltest_p_min_jerk"] = float(stats.normaltest(res_mj).pvalue)
        out["normaltest_p_lognormal"] = float(stats.normaltest(res_ln).pvalue)
    except ImportError:
        pass
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(1, 2, figsize=(9, 3.2))
        for ax, r, name in zip(axs, (res_mj, res_ln), ("minimum jerk", "sigma-lognormal")):
            ax.hist(r, bins=25, density=True, alpha=0.7)
            xs = np.linspace(r.min(), r.max(), 200)
            ax.plot(xs, np.exp(-0.5 * ((xs - r.mean()) / r.std()) ** 2) / (r.std() * np.sqrt(2 * np.pi)))
            ax.set_title(f"{name}: mean |r| = {np.abs(r).mean():.2f} mm")
            ax.set_xlabel("residual (mm)")
        fig_name = ctx.save_figure(fig, "fig5_5_residuals")
    except ImportError:
        pass
    return out, fig_name


#: Folds of the real recordings' evaluation: contiguous blocks of 9 trials, each held out once.
REAL_FOLDS = 5


def real_data(settings: dict, folds: int = REAL_FOLDS, quick: bool = False) -> Optional[dict]:
    """The real reach-to-grasp trials, cross-validated: the 45 recordings in ``folds``
    contiguous blocks (recording order), each block the test set of a model, its hyper-
    parameters and prior learned from the other blocks alone (:func:`_real_fold`). One held-out
    set of 7 trials moved the table by several points whenever anything upstream changed
    (a different offline fit, a different CV pick); every trial tested once gives the row a
    spread that can be read: ``ours``/``min_jerk`` pool all trials, ``per_fold`` keeps each
    fold's table and choices.

    None when ``HRC_REAL_DATA`` is unset (the report says the row was not run).

    Raises
    ------
    hrc.FileReadError
        ``HRC_REAL_DATA`` set to a folder that is not there or lacks
        ``human_motion/kinesis_reach_to_grasp/rtgData.txt``
        (:func:`hrc.experiments.framework.real_data_path`).
    """
    path = real_data_path("long-term")
    if path is None:
        return None
    trials = reaching.read_reach_to_grasp(path)
    rate = float(np.median([1.0 / np.median(np.diff(t.t)) for t in trials]))
    # Resample to a uniform rate so that the model's time base matches the samples.
    uni = []
    for tr in trials:
        tt = np.arange(0.0, tr.t[-1] + 1e-9, 1.0 / rate)
        xx = np.array([np.interp(tt, tr.t, tr.x[:, a]) for a in range(3)]).T
        uni.append(Trial(t=tt, x=xx, x_true=xx, start=xx[0], goal=xx[-1], duration=float(tt[-1]), model=None))
    pooled: dict[str, list] = {"ours": [], "min_jerk": []}
    per_fold = []
    for block in np.array_split(np.arange(len(uni)), folds):
        held = set(block.tolist())
        fold, res = _real_fold([tr for i, tr in enumerate(uni) if i not in held], [uni[i] for i in block], settings, rate,
                               cv_grid(quick))
        per_fold.append({"test_trials": [int(block[0]), int(block[-1])], **fold})
        for m in pooled:
            pooled[m] += res[m]
    out: dict = {"trials": len(trials), "rate_hz": rate, "folds": folds, "per_fold": per_fold}
    for m, results in pooled.items():
        out[m] = {"duration_pct": table(results, 0), "distance_mm": table(results, 1),
                  "duration_pct_std": table_std(results, 0), "distance_mm_std": table_std(results, 1)}
    return out


def _real_fold(train: list[Trial], test: list[Trial], settings: dict, rate: float, cv: dict) -> tuple[dict, dict]:
    """One fold of :func:`real_data`: (the choices and tables of the fold, the per-trial
    results by method); ``cv`` narrows :func:`select_hyper`'s candidates (:func:`cv_grid`)."""
    # End rule a priori from how these recordings are segmented (read_reach_to_grasp): where
    # the hand first comes within 3 % of its farthest distance, at 11-21 % of the peak speed,
    # so no speed rule is defined: the distance-based end (with_end_threshold ``distance``).
    # CV on the training trials picks q (the segmentation's 0.97 or calibrated on the training
    # durations), the goal scale and the fit padding.
    best, _ = select_hyper(train, settings, rate=rate, relative=(False,), distance=(True,), **cv)
    model = train_model(train, rate=rate, pad=best["pad"])
    s = with_end_threshold({**settings, "goal_scale": best["goal_scale"]}, model, train if best["calibrate"] else None, best["relative"], best["distance"])
    info = learn_prior(model, [(t.t, t.x) for t in train], s)
    res = {"ours": [_run_rate(model, tr, s, rate, info) for tr in test],
           "min_jerk": [_baseline_rate(tr, rate) for tr in test]}
    fold = {"goal_scale": best["goal_scale"], "pad_s": best["pad"], "calibrated": best["calibrate"],
            "distance_fraction": s.get("distance_fraction", 0.0),
            **{m: {"duration_pct": table(r, 0), "distance_mm": table(r, 1)} for m, r in res.items()}}
    return fold, res


def _marks(trial: Trial, rate: float) -> dict[int, int]:
    return {p: max(1, min(len(trial.t) - 1, int(np.floor(p / 100 * trial.duration * rate + 1e-9)))) for p in PROGRESS}


def _run_rate(model: SigmaLognormal, trial: Trial, settings: dict, rate: float, prior_info: Optional[np.ndarray] = None) -> dict:
    pred = LongTermPredictor(model, trial.goal, adapter=settings, dt=1.0 / rate, prior_info=prior_info)
    marks = {k: p for p, k in _marks(trial, rate).items()}
    out = {}
    for k, (t, x) in enumerate(zip(trial.t, trial.x)):
        _, tf = pred.step(t, x)
        if k in marks:
            last = pred.last
            assert last is not None  # set by every step that returns
            out[marks[k]] = errors(trial, k, last.times, last.positions, tf)
    return out


def _baseline_rate(trial: Trial, rate: float) -> dict:
    out = {}
    for p, k in _marks(trial, rate).items():
        times, pos, tf = min_jerk.predict(trial.t[: k + 1], trial.x[: k + 1], trial.goal, 1.0 / rate)
        out[p] = errors(trial, k, times, pos, tf)
    return out


# ------------------------------------------------------------------------------- report
def _below(row: dict, bound: float, after: int) -> tuple[bool, str]:
    """Whether every progress point of ``row`` (keyed by str progress) beyond ``after`` % is
    below ``bound``, and those values as text."""
    vals = [row[str(p)] for p in PROGRESS if p > after]
    return all(v < bound for v in vals), ", ".join(f"{v:.1f}" for v in vals)


def _h2_verdicts(asm: dict) -> list[str]:
    """§5.4.5 H2's claims on Table 5.4: the current action's duration error below 5 % after
    30 % progress and its distance error below 10 mm after 60 %; the future actions' duration
    error within 14 % after 30 %; every distance error below 25 mm (the safety distance)."""
    cur_d, cur_d_txt = _below(asm["duration_current_pct"], 5.0, 30)
    cur_x, cur_x_txt = _below(asm["distance_current_mm"], 10.0, 60)
    fut_d, fut_d_txt = _below(asm["duration_future_pct"], 14.0, 30)
    dist = [asm[k][str(p)] for k in ("distance_current_mm", "distance_future_mm") for p in PROGRESS]
    return [
        verdict(cur_d, f"H2: duration error of the current action below 5 % after 30 % progress (ours: {cur_d_txt})"),
        verdict(cur_x, f"H2: distance error of the current action below 10 mm after 60 % progress (ours: {cur_x_txt})"),
        verdict(fut_d, f"H2: duration error of the future actions within 14 % after 30 % progress (ours: {fut_d_txt})"),
        verdict(max(dist) < 25.0, f"H2: every distance error below 25 mm, current and future actions "
                f"(ours: largest {max(dist):.1f} mm)"),
    ]


def _h3_verdicts(new: dict, per_trial: list[list[float]]) -> list[str]:
    """§5.4.5 H3's claims on Table 5.5 and Fig. 5.4: the duration error below 10 % after 30 %
    progress and below 5 % after 50 %; every distance error within 20 mm, below 10 mm after
    50 %; the error "drops drastically after the first trial" (read: every later trial's mean
    distance error over the progress points below the first trial's)."""
    d10, d10_txt = _below(new["duration_pct"], 10.0, 30)
    d5, d5_txt = _below(new["duration_pct"], 5.0, 50)
    x10, x10_txt = _below(new["distance_mm"], 10.0, 50)
    dist = [new["distance_mm"][str(p)] for p in PROGRESS]
    means = [float(np.mean(t)) for t in per_trial]
    drop = len(means) > 1 and all(m < means[0] for m in means[1:])
    return [
        verdict(d10, f"H3: duration error below 10 % after 30 % progress (ours: {d10_txt})"),
        verdict(d5, f"H3: duration error below 5 % after 50 % progress (ours: {d5_txt})"),
        verdict(max(dist) <= 20.0, f"H3: every distance error within 20 mm (ours: largest {max(dist):.1f} mm)"),
        verdict(x10, f"H3: distance error below 10 mm after 50 % progress (ours: {x10_txt})"),
        verdict(drop, "H3 (Fig. 5.4): every later trial's mean distance error below the first trial's "
                f"(ours, trials 1-{len(means)}: {', '.join(f'{m:.1f}' for m in means)} mm)"),
    ]


def _fig54(ctx: Context, per_trial: list[list[float]]) -> Optional[str]:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, ax = plt.subplots(figsize=(6, 3.5))
    arr = np.array(per_trial)
    for j, p in enumerate(PROGRESS):
        ax.plot(np.arange(1, len(arr) + 1), arr[:, j], marker="o", label=f"{p}%")
    ax.set_xlabel("trial of the new task (reach the memory)")
    ax.set_ylabel("distance error (mm)")
    ax.legend(ncol=3, fontsize=7)
    return ctx.save_figure(fig, "fig5_4_new_task")


def _rows(measured: dict, paper: dict, methods) -> list[list]:
    rows = []
    for m in methods:
        rows.append([f"{m} (ours now)"] + [measured[m][str(p)] for p in PROGRESS])
        rows.append([f"{m} (paper)"] + list(paper[m]))
    return rows


def _best_count(table_: dict) -> int:
    return sum(
        1 for p in PROGRESS if table_["ours"][str(p)] <= min(table_[m][str(p)] for m in METHODS if m != "ours")
    )


def run(ctx: Context) -> Outcome:
    settings = dict(DEFAULT_ADAPT)
    n_train, n_test = 42, 7
    n_assembly_train = 8 if ctx.quick else 42
    ctx.progress(0.05)
    dur, dist, std, test, model, tuning = simple_reaching(ctx, settings, n_train, n_test)
    settings = {**settings, "goal_scale": tuning["settings"]["goal_scale"]}
    # A new target lies outside the CPU-fan trials' variation that the learned prior encodes:
    # H3 starts from the generic diag(lam) curvature instead.
    new, per_trial = new_task(ctx, model, tuning["settings"], n_test, None)
    noisy_goal = goal_noise(ctx, tuning["train"], test, model, tuning["settings"], tuning["prior_info"])
    ctx.progress(0.6)
    asm = assembly(ctx, settings, n_assembly_train, 3 if ctx.quick else n_test)
    ctx.progress(0.85)
    resid, fig55 = residuals(ctx, test)
    real = real_data(settings, quick=ctx.quick)
    fig54 = _fig54(ctx, per_trial)
    ctx.progress(1.0)

    hdr = ["method"] + [f"{p}%" for p in PROGRESS]
    after30 = [str(p) for p in PROGRESS if p > 30]
    after60 = [str(p) for p in PROGRESS if p > 60]
    dur_goal = all(dur["ours"][p] < 5.0 for p in after30)
    dist_goal = all(dist["ours"][p] < 10.0 for p in after60)
    best_d, best_x = _best_count(dur), _best_count(dist)
    lines = [
        "## Simple reaching (H1): Table 5.2, duration error (%)",
        "",
        markdown_table(hdr, _rows(dur, PAPER_DURATION, METHODS), digits=1),
        "",
        "## Simple reaching (H1): Table 5.3, distance error (mm)",
        "",
        markdown_table(hdr, _rows(dist, PAPER_DISTANCE, METHODS), digits=1),
        "",
        "## Goals",
        "",
        verdict(dur_goal, "duration error of ours below 5 % after 30 % progress "
                f"(ours: {', '.join('%.1f' % dur['ours'][p] for p in after30)})"),
        verdict(dist_goal, "distance error of ours below 10 mm after 60 % progress "
                f"(ours: {', '.join('%.1f' % dist['ours'][p] for p in after60)})"),
        verdict(best_d > len(PROGRESS) / 2, f"ours best in duration at most progress points ({best_d} of {len(PROGRESS)})"),
        verdict(best_x > len(PROGRESS) / 2, f"ours best in distance at most progress points ({best_x} of {len(PROGRESS)})"),
        "",
        f"## Simple reaching with an imperfect goal (not in the paper): goal error N(0, ({noisy_goal['sigma_m'] * 1000:g} mm)²) per axis",
        "",
        "H1 gives the predictors the point where each trial ends. Here every trial's goal (training and test) "
        "is displaced at random, as an object located by perception would be; ours weighs the goal by "
        f"s = r/σ_g² from the training trials' misses (s = {noisy_goal['goal_scale']:.3g}), the vector field "
        "learns its field relative to the displaced goals, minimum jerk ends there. DTW and ours without "
        "context do not use the goal (their rows are H1's).",
        "",
        markdown_table(hdr, [[f"{m}, duration %"] + [noisy_goal["duration_error_pct"][m][str(p)] for p in PROGRESS] for m in GOAL_METHODS]
                       + [[f"{m}, distance mm"] + [noisy_goal["distance_error_mm"][m][str(p)] for p in PROGRESS] for m in GOAL_METHODS],
                       digits=1),
        "",
        f"Ours best among all five methods (H1's rows for DTW and ours without context): duration at "
        f"{_best_count({**dur, **noisy_goal['duration_error_pct']})} of {len(PROGRESS)} points, distance at "
        f"{_best_count({**dist, **noisy_goal['distance_error_mm']})} of {len(PROGRESS)}.",
        "",
        "## New target (H3): Table 5.5 and Fig. 5.4",
        "",
        markdown_table(hdr, [
            ["duration % (ours now)"] + [new["duration_pct"][str(p)] for p in PROGRESS],
            ["duration % (paper)"] + PAPER_NEW_TASK["duration_pct"],
            ["distance mm (ours now)"] + [new["distance_mm"][str(p)] for p in PROGRESS],
            ["distance mm (paper)"] + PAPER_NEW_TASK["distance_mm"],
        ], digits=1),
        "",
        f"![Fig. 5.4]({fig54})" if fig54 else "(matplotlib missing: Fig. 5.4 not drawn)",
        "",
        *_h3_verdicts(new, per_trial),
        "",
        "## Computer assembly, intent unknown (H2): Table 5.4",
        "",
        markdown_table(hdr, [
            [f"{k} ({src})"] + vals
            for k in PAPER_ASSEMBLY
            for src, vals in (("ours now", [asm[k][str(p)] for p in PROGRESS]), ("paper", PAPER_ASSEMBLY[k]))
        ], digits=1),
        "",
        *_h2_verdicts(asm),
        "",
        "## Residuals (D2): Fig. 5.5",
        "",
        markdown_table(["model", "mean |residual| mm (now)", "std (now)", "paper"], [
            ["minimum jerk", resid["min_jerk_mm"][0], resid["min_jerk_mm"][1], "1.20 ± 1.05"],
            ["sigma-lognormal", resid["lognormal_mm"][0], resid["lognormal_mm"][1], "0.52 ± 0.42"],
        ], digits=2),
        "",
        verdict(resid["lognormal_mm"][0] < resid["min_jerk_mm"][0], "the sigma-lognormal fits the trials better than minimum jerk"),
        "",
        f"![Fig. 5.5]({fig55})" if fig55 else "",
        "",
        "## Real reach-to-grasp recordings (extra row)",
        "",
    ]
    if real is None:
        lines.append("HRC_REAL_DATA is not set: the real-data row was not run.")
    else:
        lines += [
            f"{real['trials']} trials resampled at {real['rate_hz']:.1f} Hz, cross-validated: {real['folds']} contiguous "
            "blocks of the recordings, each the test set of a model whose offline fit, prior and hyperparameters "
            "(goal scale, fit padding, the distance-based end's fraction q: the segmentation's 97 % or calibrated "
            "on the training durations) are learned from the other blocks alone. Mean over all trials "
            "(± the standard deviation over trials):",
            "",
            markdown_table(hdr, [
                [f"{m} {q}"] + [f"{real[m][key][str(p)]:.1f} ± {real[m][key + '_std'][str(p)]:.1f}" for p in PROGRESS]
                for m in ("ours", "min_jerk")
                for q, key in (("duration %", "duration_pct"), ("distance mm", "distance_mm"))
            ]),
            "",
            "Per fold (ours, duration % at 30 / 60 / 90 %; the fold's choices):",
            "",
            markdown_table(["test trials", "30 %", "60 %", "90 %", "goal scale", "pad (s)", "q"], [
                [f"{f['test_trials'][0]}-{f['test_trials'][1]}", *(f["ours"]["duration_pct"][p] for p in ("30", "60", "90")),
                 f"{f['goal_scale']:g}", f"{f['pad_s']:g}", f"{f['distance_fraction']:.3f}"]
                for f in real["per_fold"]
            ], digits=1),
        ]
    lines += [
        "",
        "## Notes",
        "",
        "- Simulated data come from the same model family (three lognormals per axis) as the "
        "predictor, with trial variability and 1 mm sensor noise at 30 Hz; the real recordings are "
        "the honest check.",
        "- End of an action (deviation from the paper's 0.1 mm/s, documented in "
        "hrc.sim.reaching.END_FRACTION): the stable crossing of the speed below 5 % of the peak "
        "speed, for the ground truth (noise-free generating model, each trial's own peak) and for "
        "the predictor (its adapted model's peak; a fixed threshold was the CV alternative), the "
        "rule the real recordings' onsets are segmented by. "
        "At 1 mm position noise the velocity noise is ~40 mm/s per sample, so a 0.1 mm/s crossing "
        "lies in a tail no data can observe: with it the duration error of ours was 11-12 % at "
        "every progress point (the offline model's tail ended 26 % after the training mean). "
        "The goal of a simulated action is its position at that end. The real recordings are cut "
        "where the hand first comes within 3 % of its farthest distance (at 11-21 % of the peak "
        "speed): their predicted end is distance-based, where the adapted trajectory covers a "
        "fraction q of its total displacement (q = 0.97 or calibrated on the training durations, by "
        "CV); with the speed rule (the CV pick when both rule families competed, by 5 % of the "
        "score) ours ended 10-23 % early on 5 of the 7 trials of the single held-out split used then.",
        "- Our readings of loose equations are documented in crates/hrc_core/src/lognormal/adapt.rs: "
        "(5.5)-(5.7) as the recursive (information-form) LM step on all samples of the action, "
        "damping = the samples' accumulated curvature (the literal fixed damping either random-walks "
        "on the noise or, damped enough, never moves: the old 'ours w/o context' kept the offline "
        "duration at every progress point); the goal update (5.11)-(5.13) with the descent sign, "
        "minimizing s·K plus the samples' term around the sample estimate; the end at a fraction of "
        "the adapted model's own peak speed (the truth ends at 5 % of each trial's own peak).",
        "- Line 3's backward difference (x_k - x_{k-1})/δT is the velocity of the interval's midpoint: "
        "the sample update and J2 compare the model there (read at t_k it lagged by half a sample, "
        "~0.25 m/s while the hand accelerates, six times the velocity noise).",
        "- Why ours lost to the vector field at 60-90 % (diagnosed from per-trial traces of the "
        "predicted t_f): the goal update barely used the goal. Late in a reach the adapted model covered "
        "4-30 mm less (or more) than the known distance to the goal before its own t_f, so it ended early "
        "(or late) by 5-14 % on those trials, and ours ended where ours without context did; the field "
        "integrates from the current offset to the goal and ends when it arrives. Two causes in the goal "
        "update, both fixed in crates/hrc_core/src/lognormal/adapt.rs (readings vii-viii of update_goal): "
        "(1) the goal scale s multiplied J2, the newest noisy velocity sample, as well, so CV could not "
        "weigh the goal as the sensor's precision warrants (s = r/sigma_p^2, about 2000 at 1 mm and 30 Hz) "
        "without counting that sample s times; s now weighs J1 and J3 only, on a grid 1..1e4 (CV picks "
        "1e4 on all three seeds: the simulated goal is the end position itself). (2) The goal-bent beta was "
        "carried into the next sample's least-squares step, which counted the goal once more per sample "
        "by an amount set by how many damped steps happened to be accepted (path dependence: a 1e-6 change "
        "of the end fraction q moved seed 1's duration table by up to 0.72 points); the goal update now starts "
        "afresh from the samples' estimate every sample (the same change moves it by < 0.001 points). The assembly's goals are the parts' nominal positions, which "
        "its actions end 1.5-8 mm short of: its goal scales come from its training trials "
        "(goal_scale_from_trials, about 30-800). What is left is partly irreducible here: a linear oracle "
        "of the duration on the generating strokes' true modes, fitted on the 42 training trials, errs "
        "1.9 / 3.4 / 4.2 % on the test sets of seeds 0 / 1 / 2, about what ours errs at 30-50 %.",
        "- Learned from the training trials only: the prior curvature (covariance of per-trial "
        "factors, hrc.prediction.long_term.learn_prior), and by 6-fold cross-validation the goal "
        "scale s, the fit's rest padding and whether the end fraction is calibrated so that the "
        "offline model ends at the mean training duration (chosen: "
        f"s = {tuning['settings']['goal_scale']:g}, pad = {tuning['pad']:g} s, calibrated = {tuning['calibrate']}, "
        f"end relative to the adapted peak = {tuning['relative']}, distance-based end = {tuning['distance']}"
        f" (q = {tuning['settings'].get('distance_fraction', 0.0):.3f}), threshold {tuning['settings']['threshold'] * 1000:.0f} mm/s "
        f"of the offline model, fraction {tuning['settings']['threshold_fraction'] * 100:.2f} %).",
    ]
    measured = {
        "duration_error_pct": dur,
        "distance_error_mm": dist,
        "std": std,
        "new_task": new,
        "new_task_distance_per_trial_mm": per_trial,
        "assembly": asm,
        "residuals": resid,
        "real_reach_to_grasp": real,
        "goal_noise": noisy_goal,
        "goals": {"duration_below_5pct_after_30": dur_goal, "distance_below_10mm_after_60": dist_goal,
                  "ours_best_duration_points": best_d, "ours_best_distance_points": best_x},
    }
    paper = {
        "duration_error_pct": {m: dict(zip(map(str, PROGRESS), v)) for m, v in PAPER_DURATION.items()},
        "distance_error_mm": {m: dict(zip(map(str, PROGRESS), v)) for m, v in PAPER_DISTANCE.items()},
        "new_task": PAPER_NEW_TASK,
        "assembly": PAPER_ASSEMBLY,
        "residuals": PAPER_RESIDUALS,
    }
    config = {
        "n_train": n_train, "n_test": n_test, "assembly_train_runs": n_assembly_train,
        "rate_hz": RATE, "noise_m": reaching.NOISE, "end_fraction_of_peak_speed": reaching.END_FRACTION,
        "adapt": {k: list(v) if isinstance(v, tuple) else v for k, v in tuning["settings"].items()},
        "offline_fit_pad_s": tuning["pad"],
        "end_fraction_calibrated": tuning["calibrate"],
        "end_relative_to_adapted_peak": tuning["relative"],
        "end_distance_based": tuning["distance"],
        "cv_scores": tuning["cv_scores"],
        "cv_grid": {k: list(v) if isinstance(v, tuple) else v for k, v in cv_grid(ctx.quick).items()} or "full",
        "prior": "learned from the training trials (hrc.prediction.long_term.learn_prior); H3: diag(lam)",
        "progress": list(PROGRESS),
    }
    return Outcome(paper=paper, measured=measured, config=config, report="\n".join(lines))
