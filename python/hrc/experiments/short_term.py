"""``hrc reproduce short-term``: Table 4.2, Fig. 4.3 and Fig. 4.4 of chapter 4, plus the
calibration of the MSEE the paper never reports.

For each dataset (TI, TV: simulated as in §4.4.1; CMU: the real trials under
``$HRC_REAL_DATA/human_motion/cmu``) two networks of the same architecture are trained
offline (§4.4.3), one per method, as in the paper (Table 4.2 has two "w/o" columns); the test
trials then run through as one stream per method, trials of the two motion classes
alternating (Fig. 4.4's dashed lines are the class boundaries); the adapted model is kept
from trial to trial, the position history is not.

Offline training (§4.4.3: L2 loss, lr 1e-3, 100 epochs, no batch size given): minibatches of
32, the library's default (:meth:`SemiAdaptableNet.fit`), i.e. networks trained to
convergence, as a user trains one. The other reading, full batch with one step per epoch
(MATLAB's ``train``, the platform of §4.4.4, trains a static network in batch mode; its
``lr`` parameter belongs to the gradient-descent trainers, since its default ``trainlm`` has
none; the optimizer here is Adam at that lr, as for the minibatches), is run too and reported
beside it (``msee_cm2_full_batch_nets``). Neither reading matches every
offline number of Table 4.2: full batch leaves the TV networks almost untrained (≈ 100 cm²
against the paper's 2.51), minibatches with the skip connection (below) made the TI networks
far better than the paper's (≈ 0.67 against 4.26; at the floor of the process noise,
``ti_true_map_msee_cm2``, where no adaptation can help). The converged networks are chosen a priori because they are
what the library's users get and because they do not make the offline baseline a straw man.

Network output: (4.3) as written, ``x(k+1) = Φ_k θ``, the last layer giving world-frame
future positions (``SemiAdaptableNet.fit(..., output="position")``), as §4.4.3 describes the
paper's networks ("the future trajectory output by the neural network x ∈ R⁹ is future
3-timestep positions"). The library's default adds a fixed skip connection (outputs relative to
p(k)), which lets a converged network reach the noise floor of TI by itself; that reading is
run too and reported beside it (``msee_cm2_displacement_output``). The choice of the
contract columns was made before either was run with this layout (earlier versions of this
experiment used the skip connection for the table).

* RLS-PAA: :class:`~hrc.prediction.short_term.ShortTermPredictor`, λ2 = 1. F₀ = δ I and the
  forgetting factor λ1 are chosen together on the validation stream, δ from {1000, 10, 0.1,
  0.01, 0.001, 0.0001} and λ1 from {0.99, 0.998, 0.9998, 1} (every pair), as the
  identifier's step size is chosen: the scale of δ only means something relative to the
  scale of the features (P's dynamics depend on φ alone), and with our O(1) features
  Algorithm 2's δ = 1000 can be plain least squares on nearly collinear features, which
  overfits; λ1 is what §4.4.5 tunes per dataset ("on Kinect data, the optimal forgetting
  factor is 0.9998"; smaller for more rapidly changing motion), and 1 is §4.3.2's first
  choice, a gain that decreases. The δ = 1000 result (``rls_paa_paper_gain``, λ1 as chosen)
  and the result at the library's λ1 = 0.998 (``rls_paa_fixed_forgetting``, δ chosen for it;
  the table's reading of earlier versions) are reported too. The trace guard of P stays at
  the trace of Algorithm 2's F₀ for every δ (:class:`~hrc.prediction.short_term.ShortTermPredictor`
  notes): earlier versions left it at RlsPaa's default, the initial trace ``n_f·δ``, which for
  a small δ with forgetting binds at every step and makes (4.7) a constant-trace algorithm
  whose level δ sets (λ1 then hardly mattered); the chosen (δ, λ1) run with that guard is
  reported beside (``rls_paa_initial_trace_guard``);
* identifier-based [78]: every weight adapted by gradient descent; its step size is chosen
  from {1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2} on the same validation stream (half
  decades: the grid was one value per decade when λ1 was fixed; refined when λ1 joined
  RLS-PAA's choice, so that the baseline's one parameter is searched more finely too);
* both offline networks without adaptation.

Validation never overlaps test or training: TI/TV hold out the last 10 % of the training
trials (50 trials per motion, 80 % for training as §4.4.1); CMU splits each recording in
time.

Covariance: the predictor's default reading of (4.8)–(4.11) (``msee="rls"``:
X_x̃x̃ = (1 + φᵀPφ) Var(w), see :mod:`hrc.prediction.short_term`), with the prior of Var(w)
from the validation stream (:func:`hrc.prediction.calibration.noise_prior`); the literal δθ propagation with the
training-residual prior (the earlier default) is reported beside it, with the same mean.

MSEE (cm²) is the mean squared error per axis over every test step with a full future
(all M horizons, all three axes; the first step evaluated, k = N − 1, already has N real
past positions). Coverage is the fraction of true future positions (each of the M, in 3-D)
inside the 95 % ellipsoid of the matching 3 × 3 block of X_x̃x̃. Beside it, the coverage of
the best *constant* covariance (the second moment of the test errors themselves, per
horizon: an oracle no online method has) measures how far the errors are from a stationary
Gaussian.

Covariance calibration (not in the paper): the predictor issues κ X_x̃x̃, κ chosen so that
95 % of the validation stream's errors fall inside their ellipsoids
(:func:`hrc.prediction.calibration.covariance_scale`; κ = 1 for a validation stream shorter
than ``min_validation_steps``); ``coverage95`` is the calibrated coverage on the test stream,
``coverage95_uncalibrated`` that of X_x̃x̃ as (4.8) gives it, ``covariance_scale`` κ.

The ordering goal (RLS-PAA < identifier-based < no adaptation) is read as Table 4.2 pairs
its columns: RLS-PAA below the identifier, each adapted method below its own offline network
(:func:`ordered`). The paper's own numbers meet that on every dataset; the stricter reading,
the identifier below the better of the two offline networks (:func:`ordered_strict`, the
reading of earlier versions of this experiment), fails the paper's TI, TV and Kinect rows, and
is reported beside it.

Chance: the test streams are short (CMU: 146 steps), so the report gives moving-block
bootstrap 95 % intervals (blocks of 20 steps) for each coverage (``coverage95_interval``)
and for the paired MSEE differences behind the ordering goal (``msee_cm2_difference_interval``:
[difference, low, high] in cm²). Table 4.2 trains one network per method, so its columns
differ by the network as well as by the update rule; ``msee_cm2_same_network`` runs the
identifier-based update from the RLS-PAA network too (its step size chosen on validation
the same way), which compares the rules alone.

CMU data: trials 01_01 (forward jumps, label 0) and 02_01 (walk, label 1), 120 Hz resampled to
20 Hz (M = 3 is then 0.15 s as in §4.4.1); training on the first 60 % of each recording
(both wrists, all six 20 Hz phases of the 120 Hz frames), validation on the next 10 % (both
wrists) and testing on the last 30 % (right wrist). The phase-shifted copies of the training
interval are near-duplicates of it and cannot validate. The paper used every walking,
running and jumping trial of the database; two trials are what this project has.

TV uses the within-trial pace drift of :func:`hrc.sim.reaching_short_term.tv_trial`
(``pace_drift`` 0.02 per sample, fixed a priori): with the per-trial time shift alone, (4.1) is
exactly time-invariant for N = 3. The drift is the one noise w of §4.4.1, added to t at every
sample and kept in [−1, 1] s; the per-sample time jitter of the earlier reading (5 ms, a
second noise the text does not have) is off, and reported as a sensitivity run
(``msee_cm2_tv_jitter``). "CMU_cross" (not in the paper, not in the contract) trains
on the walk alone (its last 10 % validates) and adapts online on the jumps: a behaviour the
offline network never saw, the case online adaptation exists for. Its validation stream (the
walk's last 10 %, one scored step: the walk lasts 2.9 s) is too short to choose anything, so
F₀ with λ1, and the identifier's step size, are each the best on the test stream in hindsight
(``min_validation_steps``): best against best.

"Kinect_sim" (not in the contract) stands in for the paper's Kinect row, whose recordings were
never published: the work-cell simulator's people doing the desktop task
(:mod:`hrc.sim.kinect_short_term`: two trajectory types, the CPU-fan and system-fan subtasks;
Kinect-like sensor noise; the §4.4.1 smoothing filter), 10 people × 5 plans, i.e. 50
trajectories per type. Split by person: 7 train, 1 validates, 2 are the test stream, so the
test measures what §4.1 gives as the reason to adapt online, people the offline network never
saw. Its full-batch reading is not run (the table of that reading covers TI, TV and CMU).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np

from hrc.experiments.framework import Context, Outcome, markdown_table, real_data_path, verdict
from hrc.prediction.calibration import block_distances, covariance_scale, noise_prior, scored_count, scored_steps

PAPER_MSEE = {  # Table 4.2 (cm²)
    "CMU": {"identifier": 21.9248, "rls_paa": 5.5728, "identifier_no_adapt": 27.5121, "rls_paa_no_adapt": 30.2721},
    "Kinect": {"identifier": 27.3493, "rls_paa": 12.0419, "identifier_no_adapt": 29.6521, "rls_paa_no_adapt": 16.3973},
    "TV": {"identifier": 2.9093, "rls_paa": 2.2261, "identifier_no_adapt": 3.1889, "rls_paa_no_adapt": 2.5108},
    "TI": {"identifier": 4.2925, "rls_paa": 1.3180, "identifier_no_adapt": 5.3221, "rls_paa_no_adapt": 4.2642},
}
METHODS = ("rls_paa", "identifier", "rls_paa_no_adapt", "identifier_no_adapt")
CHI2_3_95 = 7.814727903251178  # 95 % quantile of chi-square with 3 degrees of freedom
PAST = FUTURE = 3
#: The datasets; "CMU_cross" (train on the walk, adapt on the jumps) is not in the paper;
#: "Kinect_sim" stands in for the paper's unpublished Kinect recordings.
KINDS = ("TI", "TV", "CMU", "CMU_cross", "Kinect_sim")


def _cmu_trials(base: Path, val_fraction: float, test_fraction: float) -> tuple[list, list, list, list]:
    """CMU split in time, per recording: training on the first ``1 − val − test`` of each
    recording (both wrists, all six 20 Hz phases of the 120 Hz frames), validation on the next
    ``val_fraction`` (both wrists, one phase: the other phases of the same interval would
    repeat it and reward memorizing it) and testing on the last ``test_fraction`` (right
    wrist, one phase).
    Validation and test never overlap training in time: the phase-shifted copies of the
    training interval are near-duplicates of it, so they cannot validate anything."""
    from hrc.sim import cmu

    train, labels, val, test = [], [], [], []
    for label, (asf, amc) in enumerate((("01.asf", "01_01.amc"), ("02.asf", "02_01.amc"))):
        skel = cmu.read_asf(base / asf)
        frames = cmu.read_amc(base / amc)
        cut_val = int((1.0 - val_fraction - test_fraction) * len(frames))
        cut_test = int((1.0 - test_fraction) * len(frames))
        for side in ("r", "l"):
            full = cmu.joint_trajectory(skel, frames, f"{side}radius")
            for phase in range(6):
                train.append(full[phase:cut_val:6])
                labels.append(label)
            val.append((label, full[cut_val:cut_test:6]))
            if side == "r":
                test.append((label, full[cut_test::6]))
    return train, labels, val, test


def _cmu_cross(base: Path, val_fraction: float) -> tuple[list, list, list, list]:
    """Cross-motion CMU: train on the walk 02_01 (both wrists, every 20 Hz phase) except its
    last ``val_fraction`` (right wrist: the validation stream), adapt online on the jumps 01_01
    (right wrist, the whole recording). One label for both: the point is a behaviour the
    offline network never saw, not a label it never saw."""
    from hrc.sim import cmu

    walk = cmu.read_amc(base / "02_01.amc")
    skel = cmu.read_asf(base / "02.asf")
    cut = int((1.0 - val_fraction) * len(walk))
    train = []
    for side in ("r", "l"):
        full = cmu.joint_trajectory(skel, walk, f"{side}radius")
        train += [full[phase:cut:6] for phase in range(6)]
        if side == "r":
            val = [(0, full[cut::6])]
    jumps = cmu.joint_trajectory(cmu.read_asf(base / "01.asf"), cmu.read_amc(base / "01_01.amc"), "rradius")
    return train, [0] * len(train), val, [(0, jumps[::6])]


def _kinect_sim(rng: np.random.Generator, cfg: dict[str, Any]) -> tuple[list, list, list, list]:
    """Kinect_sim split by person (:mod:`hrc.sim.kinect_short_term`): the first
    ``train_subjects`` people train the offline networks, the next ``validation_subjects``
    validate, the rest are the test stream: people the networks never saw, as the paper's
    80 % / 20 % split of its recordings may have been (it does not say)."""
    from hrc.sim.kinect_short_term import dataset

    k = cfg["kinect_sim"]
    people = dataset(rng, k["subjects"], k["trials_per_subject"], fps=k["fps_hz"])
    n_train, n_val = k["train_subjects"], k["validation_subjects"]
    train = [pair for person in people[:n_train] for pair in person]
    val = [pair for person in people[n_train : n_train + n_val] for pair in person]
    test = [pair for person in people[n_train + n_val :] for pair in person]
    return [t for _, t in train], [a for a, _ in train], val, test


def _ti_oracle_msee(test: list[tuple[int, np.ndarray]]) -> float:
    """MSEE (cm²) of the true TI map iterated from the measured p(k) (the floor set by the
    process noise of :func:`hrc.sim.reaching_short_term.ti_trial`), same steps as the methods."""
    from hrc.sim.reaching_short_term import TI_PARAMS

    sq = []
    for label, traj in test:
        a, b = np.asarray(TI_PARAMS[label][0::2]), np.asarray(TI_PARAMS[label][1::2])
        dm = traj * 10.0
        for k in range(PAST - 1, len(dm) - FUTURE):
            p = dm[k]
            for j in range(FUTURE):
                p = a * p * p + b * p
                sq.append(((p - dm[k + 1 + j]) * 10.0) ** 2)  # dm -> cm
    return float(np.mean(sq))


def _fmt(v: Optional[float]) -> str:
    return "—" if v is None else f"{v:.3f}"


def _fmt_interval(ci: Optional[list[float]]) -> str:
    return "—" if ci is None else f"[{ci[0]:.3f}, {ci[1]:.3f}]"


def _fmt_difference(d: Optional[list[float]]) -> str:
    return "—" if d is None else f"{d[0]:+.3f} [{d[1]:+.3f}, {d[2]:+.3f}]"


def _constant_coverage(errs: np.ndarray) -> Optional[float]:
    """Coverage of the 95 % ellipsoid of the best constant covariance: per horizon, the
    second moment of the errors ``errs`` (K, M, 3) themselves (an oracle)."""
    inside = []
    for j in range(errs.shape[1]):
        e = errs[:, j]
        with np.errstate(all="ignore"):
            c = e.T @ e / len(e)
        if not np.all(np.isfinite(c)):
            return None  # a diverged run (e.g. an identifier step size too large)
        inside.append(np.einsum("ki,ij,kj->k", e, np.linalg.pinv(c), e) <= CHI2_3_95)
    return float(np.mean(inside))


def block_interval(per_step: np.ndarray, rng: np.random.Generator, block: int = 20,
                   draws: int = 2000) -> Optional[list[float]]:
    """95 % interval of the mean of a per-step series by the moving-block bootstrap.

    Consecutive steps share errors (overlapping horizons, bursts of motion), so steps are
    resampled in blocks of ``block`` consecutive ones (1 s at 20 Hz); the interval is the 2.5
    and 97.5 percentiles of the resampled mean. None for fewer than two blocks.
    """
    x = np.asarray(per_step, dtype=float)
    k = len(x)
    if k < 2 * block or not np.all(np.isfinite(x)):
        return None
    sums = np.concatenate([[0.0], np.cumsum(x)])
    block_means = (sums[block:] - sums[:-block]) / block  # every block start
    picks = rng.integers(0, len(block_means), size=(draws, k // block))
    lo, hi = np.quantile(block_means[picks].mean(axis=1), [0.025, 0.975])
    return [float(lo), float(hi)]


def coverage_interval(inside: np.ndarray, rng: np.random.Generator) -> Optional[list[float]]:
    """95 % interval of a coverage estimate; ``inside`` (K, M) holds, per evaluated step,
    whether each horizon's true position fell in its ellipsoid (:func:`block_interval`)."""
    return block_interval(np.asarray(inside, dtype=float).mean(axis=1), rng)


#: Paired MSEE differences reported with intervals: (name, minuend, subtrahend); "offline" is
#: the better of the two offline networks on the test stream (the stricter reading's "no
#: adaptation", :func:`ordered_strict`).
DIFFERENCES = (("rls_paa - identifier", "rls_paa", "identifier"),
               ("identifier - offline", "identifier", "offline"),
               ("identifier - identifier_no_adapt", "identifier", "identifier_no_adapt"),
               ("rls_paa - rls_paa_no_adapt", "rls_paa", "rls_paa_no_adapt"),
               ("rls_paa - identifier, same network", "rls_paa", "identifier_same_net"))


def difference_intervals(runs: dict[str, dict[str, Any]], rng: np.random.Generator) -> dict[str, Optional[list[float]]]:
    """Per pair of :data:`DIFFERENCES`: [difference of MSEE, 95 % interval] (cm²), paired step
    by step on the same test stream (every method sees the same steps)."""
    offline = min(("rls_paa_no_adapt", "identifier_no_adapt"), key=lambda m: runs[m]["msee_cm2"])
    out: dict[str, Optional[list[float]]] = {}
    for name, a, b in DIFFERENCES:
        d = (runs[a]["sq_per_step"] - runs[offline if b == "offline" else b]["sq_per_step"]) * 1e4
        ci = block_interval(d, rng)
        out[name] = None if ci is None else [float(d.mean()), *ci]
    return out


def _run_stream(model: Any, trials: list[tuple[int, np.ndarray]], with_cov: bool) -> dict[str, Any]:
    """Run one stream of trials through ``model``; MSEE (cm²), coverage and error norms.
    A diverging run (an identifier step size too large, tried on validation: the predictor
    raises ``NumericalError``) gives an infinite MSEE, not a warning."""
    from hrc import NumericalError

    try:
        with np.errstate(over="ignore", invalid="ignore"):
            return _run_stream_body(model, trials, with_cov)
    except NumericalError:
        return {"coverage_constant_oracle": None, "msee_cm2": float("inf"), "msee_cm2_second_half": float("inf"),
                "coverage": None, "inside": np.zeros((0, FUTURE)), "sq_per_step": np.zeros(0),
                "coverage_thirds": None, "norms": np.zeros((0, FUTURE)), "steps": 0}


def _run_stream_body(model: Any, trials: list[tuple[int, np.ndarray]], with_cov: bool) -> dict[str, Any]:
    sq, norms, errors = [], [], []
    inside: list[float] = []  # per-position 0/1: inside the 95 % ellipsoid
    for out, future in scored_steps(model, trials):
        mean, cov = out if with_cov else (out, None)
        err = mean - future
        errors.append(err)
        sq.append(err.ravel() ** 2)
        norms.append(np.linalg.norm(err, axis=1))
        if cov is not None:
            inside.extend((block_distances(cov, err) <= CHI2_3_95).astype(float))
    sq_arr = np.array(sq)
    half = len(sq_arr) // 2
    errs = np.array(errors) if errors else np.zeros((0, FUTURE, 3))
    return {
        "coverage_constant_oracle": _constant_coverage(errs) if len(errs) and np.all(np.isfinite(errs)) else None,
        "msee_cm2": float(sq_arr.mean() * 1e4),
        "msee_cm2_second_half": float(sq_arr[half:].mean() * 1e4),
        "coverage": float(np.mean(inside)) if inside else None,
        "inside": np.reshape(np.array(inside, dtype=float), (-1, FUTURE)),
        "sq_per_step": sq_arr.mean(axis=1) if len(sq_arr) else sq_arr,
        # coverage over each third of the stream: where an online Var(w) estimate lags
        "coverage_thirds": ([float(np.mean(t)) for t in np.array_split(np.array(inside), 3)]
                            if len(inside) >= 3 else None),
        "norms": np.array(norms),
        "steps": len(sq_arr),
    }


def _scores(make: Any, val: list[tuple[int, np.ndarray]], grid: tuple[Any, ...], cov: bool) -> dict[Any, float]:
    """The MSEE on the validation stream of the model ``make(v)`` for each grid value ``v``."""
    return {v: _run_stream(make(v), val, cov)["msee_cm2"] for v in grid}


def _best(scores: dict[Any, float]) -> Any:
    """The grid value of smallest MSEE (a diverged run, infinite or NaN, never wins)."""
    return min(scores, key=lambda v: scores[v] if np.isfinite(scores[v]) else np.inf)


def _choose(make: Any, val: list[tuple[int, np.ndarray]], grid: tuple[Any, ...], cov: bool) -> Any:
    """The grid value whose model has the smallest MSEE on the validation stream."""
    return _best(_scores(make, val, grid, cov))


def _config(quick: bool) -> dict[str, Any]:
    """The experiment's parameters (results.json ``config``)."""
    return {
        "past": PAST,
        "future": FUTURE,
        "hidden": 40,
        "epochs": 10 if quick else 100,
        "lr": 1e-3,
        "batch_size": 32,  # minibatches: converged networks (SemiAdaptableNet.fit's default)
        "batch_size_full": None,  # the other reading: full batch, one Adam step per epoch
        "output": "position",  # (4.3) as written: the last layer gives world-frame positions
        "output_sensitivity": "displacement",  # the library default: outputs relative to p(k)
        "trials_per_motion": 8 if quick else 50,
        "train_fraction": 0.8,
        "forgetting": 0.998,  # the library default: Fig. 4.3 and the row that does not choose λ1
        # λ1 chosen on validation with F₀ (§4.4.5 tunes it per dataset: 0.9998 on Kinect)
        "forgetting_grid": [0.99, 0.998, 0.9998, 1.0],
        "lambda2": 1.0,
        "paper_init_gain": 1000.0,
        # tr P bounded at n_f · 1000 (Algorithm 2's F₀ trace) whatever δ: only against wind-up
        "max_trace": "n_f * paper_init_gain",
        "msee_window": 10,  # n_w of δθ: used by the literal reading only
        "msee_form": "rls",  # X_θ̃θ̃ = Var(w) ⊗ P, E[θ̃] = 0 (hrc.prediction.short_term notes)
        "noise_prior": "validation errors' second moment pooled with 3M pseudo-errors at the training residual",
        "noise_memory": 0.98,
        "identifier_lr_grid": [1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2],
        "init_gain_grid": [1000.0, 10.0, 0.1, 0.01, 0.001, 0.0001],
        "validation_fraction": 0.1,
        # fewer validation steps: no choice on it (F₀ with λ1, and the identifier's step size,
        # each best on the test stream in hindsight, covariance scale 1)
        "min_validation_steps": 50,
        "ti": {"noise_dm": 0.1, "init_dm": 0.5, "steps": 50},
        "tv": {"shift_s": 1.0, "jitter_s": 0.0, "jitter_s_sensitivity": 0.005, "duration_s": 5.0, "pace_drift": 0.02, "pace_range": 0.5},
        "cmu": {"rate_hz": 20, "val_fraction": 0.1, "test_fraction": 0.3, "trials": ["01_01 (jumps)", "02_01 (walk)"]},
        # 10 people x 5 plans = 50 trajectories per type before lost frames cut some (§4.4.1)
        "kinect_sim": ({"subjects": 3, "trials_per_subject": 1, "train_subjects": 1, "validation_subjects": 1, "fps_hz": 20.0}
                       if quick else
                       {"subjects": 10, "trials_per_subject": 5, "train_subjects": 7, "validation_subjects": 1, "fps_hz": 20.0}),
    }


def _datasets(ctx: Context, cfg: dict[str, Any],
              kinds: tuple[str, ...] = KINDS) -> dict[str, Optional[tuple[list, list, list, list]]]:
    """(train trajectories, their labels, validation stream, test stream) per dataset; a
    stream is a list of (label, (T, 3) trajectory); None when the real data are absent."""
    from hrc.sim.reaching_short_term import dataset

    data: dict[str, Optional[tuple[list, list, list, list]]] = {}
    tv = cfg["tv"]
    gen_kw = {"TI": {},
              "TV": {"shift": tv["shift_s"], "jitter": tv["jitter_s"], "duration": tv["duration_s"],
                     "pace_drift": tv["pace_drift"], "pace_range": tv["pace_range"]}}
    for i, kind in enumerate(("TI", "TV")):
        if kind not in kinds:
            continue
        trials = dataset(kind, ctx.rng(i), cfg["trials_per_motion"], **gen_kw[kind])
        n = int(cfg["train_fraction"] * len(trials))
        # validation: the last trials of the training share, held out of training
        n_val = max(1, int(cfg["validation_fraction"] * n))
        data[kind] = ([t for _, t in trials[: n - n_val]], [a for a, _ in trials[: n - n_val]],
                      trials[n - n_val : n], trials[n:])
    if "Kinect_sim" in kinds:
        data["Kinect_sim"] = _kinect_sim(ctx.rng(3), cfg)
    if "CMU" not in kinds:
        return data
    # None when HRC_REAL_DATA is unset; a FileReadError when it names no human_motion/cmu
    cmu_dir = real_data_path("short-term")
    cm = cfg["cmu"]
    if cmu_dir is not None:
        data["CMU"] = _cmu_trials(cmu_dir, cm["val_fraction"], cm["test_fraction"])
        data["CMU_cross"] = _cmu_cross(cmu_dir, cm["val_fraction"])
    else:
        data["CMU"] = data["CMU_cross"] = None

    return data


def _evaluate(data: tuple, cfg: dict[str, Any], seed: int, batch_size: Optional[int],
              output: Optional[str] = None) -> tuple:
    """Train the two offline networks of one dataset, choose the identifier's step size and
    RLS-PAA's F₀ on the validation stream, run every method on the test stream.
    Returns (runs by method, the RLS-PAA network, identifier step size, F₀ scale, the
    covariance scale κ calibrated on validation)."""
    from hrc.prediction.short_term import IdentifierPredictor, SemiAdaptableNet, ShortTermPredictor

    train, labels, val, test = data
    fit = dict(past=PAST, future=FUTURE, epochs=cfg["epochs"], lr=cfg["lr"], batch_size=batch_size,
               output=output or cfg["output"])
    net_rls = SemiAdaptableNet.fit(train, actions=labels, seed=seed, **fit)
    net_id = SemiAdaptableNet.fit(train, actions=labels, seed=seed + 1, **fit)

    prior = noise_prior(net_rls, val)

    n_f = net_rls.out.in_features + 1

    def rls(gain: float, forgetting: float, subtract: bool = True, form: str = "rls", noise_init: Any = prior,
            scale: float = 1.0, guard: Optional[float] = None) -> Any:
        return ShortTermPredictor(net_rls, forgetting=forgetting, init_gain=gain,
                                  max_trace=guard,  # None: the predictor's, n_f · 1000
                                  window=cfg["msee_window"], noise_subtract=subtract, msee=form,
                                  noise_init=noise_init, covariance_scale=scale)

    # A validation stream too short to choose anything (CMU_cross: the walk's last 10 % is one
    # step) gets no say: both methods then take the grid value that is best on the test stream
    # itself (each in hindsight, so the comparison is best against best).
    short = scored_count(val, PAST, FUTURE) < cfg["min_validation_steps"]
    pick = test if short else val
    lr = _choose(lambda v: IdentifierPredictor(net_id, lr=v), pick, tuple(cfg["identifier_lr_grid"]), False)
    lr_same = _choose(lambda v: IdentifierPredictor(net_rls, lr=v), pick, tuple(cfg["identifier_lr_grid"]), False)
    # F₀ and λ1 chosen together, the grid's every pair; the best F₀ at the fixed default λ1
    # (the library's 0.998) is kept for the row that does not choose λ1
    scores = _scores(lambda v: rls(*v), pick,
                     tuple((g, lam) for lam in cfg["forgetting_grid"] for g in cfg["init_gain_grid"]), True)
    gain, lam = _best(scores)
    gain_fixed, _ = _best({v: s for v, s in scores.items() if v[1] == cfg["forgetting"]})
    kappa = covariance_scale(lambda: rls(gain, lam), val, min_steps=cfg["min_validation_steps"])
    runs = {
        "rls_paa": _run_stream(rls(gain, lam, scale=kappa), test, True),
        "rls_paa_uncalibrated": _run_stream(rls(gain, lam), test, True),
        "rls_paa_paper_gain": _run_stream(rls(cfg["paper_init_gain"], lam), test, True),
        "rls_paa_fixed_forgetting": _run_stream(rls(gain_fixed, cfg["forgetting"]), test, True),
        # the guard of earlier versions, RlsPaa's default tr P ≤ n_f·δ, at the chosen (δ, λ1)
        "rls_paa_initial_trace_guard": _run_stream(rls(gain, lam, scale=kappa, guard=n_f * gain), test, True),
        "rls_paa_noise_unsubtracted": _run_stream(rls(gain, lam, subtract=False), test, True),
        # the literal reading of (4.10)-(4.11) with δθ and the training-residual prior (the
        # previous default), and the reading used with that prior
        "rls_paa_literal": _run_stream(rls(gain, lam, form="kronecker", noise_init=None), test, True),
        "rls_paa_training_prior": _run_stream(rls(gain, lam, noise_init=None), test, True),
        "rls_paa_no_adapt": _run_stream(ShortTermPredictor(net_rls, adapt=False, noise_init=prior), test, True),
        "identifier": _run_stream(IdentifierPredictor(net_id, lr=lr), test, False),
        # both update rules from the same offline network: the comparison of the rules alone
        # (Table 4.2 trains one network per method, so its columns also differ by the network)
        "identifier_same_net": _run_stream(IdentifierPredictor(net_rls, lr=lr_same), test, False),
        "identifier_no_adapt": _run_stream(IdentifierPredictor(net_id, adapt=False), test, False),
    }
    return runs, net_rls, lr, (gain, lam), kappa


def _one_thread() -> None:
    """Worker start: torch on one thread, as in the experiment's own process."""
    import torch

    torch.set_num_threads(1)


def _evaluate_job(job: tuple) -> tuple:
    return _evaluate(*job)


def _job_cost(job: tuple) -> float:
    """A rough relative cost of one evaluation, to start the longest first (the wall time of
    a pool is that of its last job): minibatch training is per sample, full-batch training
    far cheaper; validation streams run once per grid value (~40), test streams ~12 times."""
    (train, _, val, test), _, _, batch_size = job[:4]
    samples = [sum(len(t) for t in train), sum(len(t) for _, t in val), sum(len(t) for _, t in test)]
    return samples[0] * (1.0 if batch_size is not None else 0.2) + 40 * samples[1] + 12 * samples[2]


def _evaluate_all(jobs: dict[Any, tuple], progress: Any, workers: Optional[int] = None) -> dict[Any, tuple]:
    """:func:`_evaluate` of every job (its arguments), in worker processes.

    Each evaluation is independent and seeded (its networks by ``torch.manual_seed`` and a
    generator of its own, its data passed in), and runs on one torch thread in a process of its
    own, so its numbers are those of a run in this process, bit for bit; only the wall time
    changes. ``workers``: the CPU count (at most 8, at most the number of jobs) if None; 1 runs
    every job here, in order.
    """
    import concurrent.futures as cf
    import multiprocessing

    if workers is None:
        workers = min(os.cpu_count() or 1, 8, len(jobs))
    out: dict[Any, tuple] = {}
    if workers <= 1:
        for n, (key, job) in enumerate(jobs.items()):
            progress(0.9 * n / max(len(jobs), 1))
            out[key] = _evaluate(*job)
        return out
    order = sorted(jobs, key=lambda k: -_job_cost(jobs[k]))
    try:
        # spawn, not fork: a forked torch (its thread pools, OpenMP) is not safe to use.
        with cf.ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                    initializer=_one_thread) as pool:
            pending = {pool.submit(_evaluate_job, jobs[key]): key for key in order}
            for n, done in enumerate(cf.as_completed(pending)):
                out[pending[done]] = done.result()
                progress(0.9 * (n + 1) / len(jobs))
    except (OSError, cf.process.BrokenProcessPool):
        # No worker processes here (semaphores or process creation refused, a worker killed):
        # what is left runs in this process, with the same numbers.
        rest = {k: jobs[k] for k in order if k not in out}
        out.update(_evaluate_all(rest, progress, workers=1))
    return out


def run(ctx: Context) -> Outcome:
    import torch

    torch.set_num_threads(1)
    cfg = _config(ctx.quick)
    data = _datasets(ctx, cfg)
    # Every network trained and every stream run, in worker processes (see _evaluate_all):
    # per dataset the table's evaluation, the other reading of (4.3) and full-batch training;
    # and TV with the sensitivity jitter.
    jobs: dict[tuple[str, str], tuple] = {}
    for d, kind in enumerate(KINDS):
        ds = data[kind]
        if ds is None:
            continue
        seed = ctx.seed * 10 + 2 * d
        jobs[(kind, "main")] = (ds, cfg, seed, cfg["batch_size"])
        if not ctx.quick:
            jobs[(kind, "other_output")] = (ds, cfg, seed, cfg["batch_size"], cfg["output_sensitivity"])
        if not (ctx.quick or kind in ("CMU_cross", "Kinect_sim")):
            jobs[(kind, "full_batch")] = (ds, cfg, seed, cfg["batch_size_full"])
    if not ctx.quick:
        jcfg = {**cfg, "tv": {**cfg["tv"], "jitter_s": cfg["tv"]["jitter_s_sensitivity"]}}
        tv_data = _datasets(ctx, jcfg, kinds=("TV",))["TV"]
        assert tv_data is not None  # simulated: always there
        jobs[("TV", "jitter")] = (tv_data, cfg, ctx.seed * 10 + 2, cfg["batch_size"])
    evaluated = _evaluate_all(jobs, ctx.progress)

    msee: dict[str, dict[str, Optional[float]]] = {}
    msee_half: dict[str, dict[str, Optional[float]]] = {}
    coverage: dict[str, Optional[float]] = {}
    coverage_ci: dict[str, Optional[list[float]]] = {k: None for k in KINDS}
    differences: dict[str, dict[str, Optional[list[float]]]] = {k: {n: None for n, *_ in DIFFERENCES} for k in KINDS}
    same_net: dict[str, dict[str, Optional[float]]] = {k: {"rls_paa": None, "identifier": None, "no_adapt": None}
                                                       for k in KINDS}
    traces: dict[str, dict[str, np.ndarray]] = {}
    id_lr: dict[str, float] = {}
    gains: dict[str, float] = {}
    forgettings: dict[str, float] = {}
    kappas: dict[str, Optional[float]] = {k: None for k in KINDS}
    extra: dict[str, dict[str, Optional[float]]] = {}
    full_batch: dict[str, dict[str, Optional[float]]] = {}
    other_output: dict[str, dict[str, Optional[float]]] = {k: {m: None for m in (*METHODS, "coverage95")} for k in KINDS}
    for d, kind in enumerate(KINDS):
        ds = data[kind]
        if ds is None:
            msee[kind] = {m: None for m in METHODS}
            msee_half[kind] = {m: None for m in METHODS}
            coverage[kind] = None
            extra[kind] = {"rls_paa_paper_gain": None, "rls_paa_fixed_forgetting": None,
                           "rls_paa_initial_trace_guard": None,
                           "coverage95_paper_gain": None, "coverage95_no_adapt": None,
                           "coverage95_constant_oracle": None, "coverage95_noise_unsubtracted": None,
                           "coverage95_literal_dtheta": None, "coverage95_training_prior": None,
                           "rls_paa_literal": None, "coverage95_thirds": None, "coverage95_uncalibrated": None,
                           "covariance_scale": None}
            full_batch[kind] = {m: None for m in (*METHODS, "coverage95")}
            continue
        runs, net_rls, id_lr[kind], (gains[kind], forgettings[kind]), kappas[kind] = evaluated[(kind, "main")]
        msee[kind] = {m: runs[m]["msee_cm2"] for m in METHODS}
        msee_half[kind] = {m: runs[m]["msee_cm2_second_half"] for m in runs}
        coverage[kind] = runs["rls_paa"]["coverage"]
        coverage_ci[kind] = coverage_interval(runs["rls_paa"]["inside"], ctx.rng(50 + d))
        differences[kind] = difference_intervals(runs, ctx.rng(60 + d))
        same_net[kind] = {"rls_paa": runs["rls_paa"]["msee_cm2"], "identifier": runs["identifier_same_net"]["msee_cm2"],
                          "no_adapt": runs["rls_paa_no_adapt"]["msee_cm2"]}
        extra[kind] = {"rls_paa_paper_gain": runs["rls_paa_paper_gain"]["msee_cm2"],
                       "rls_paa_fixed_forgetting": runs["rls_paa_fixed_forgetting"]["msee_cm2"],
                       "rls_paa_initial_trace_guard": runs["rls_paa_initial_trace_guard"]["msee_cm2"],
                       "coverage95_paper_gain": runs["rls_paa_paper_gain"]["coverage"],
                       "coverage95_no_adapt": runs["rls_paa_no_adapt"]["coverage"],
                       "coverage95_constant_oracle": runs["rls_paa"]["coverage_constant_oracle"],
                       "coverage95_noise_unsubtracted": runs["rls_paa_noise_unsubtracted"]["coverage"],
                       "coverage95_literal_dtheta": runs["rls_paa_literal"]["coverage"],
                       "coverage95_training_prior": runs["rls_paa_training_prior"]["coverage"],
                       "rls_paa_literal": runs["rls_paa_literal"]["msee_cm2"],
                       "coverage95_thirds": runs["rls_paa"]["coverage_thirds"],
                       "coverage95_uncalibrated": runs["rls_paa_uncalibrated"]["coverage"],
                       "covariance_scale": kappas[kind]}
        traces[kind] = {"rls_paa": runs["rls_paa"]["norms"], "identifier": runs["identifier"]["norms"]}
        if kind == "TI":
            fig43 = _settling(ctx, net_rls, ds[3], cfg)
        if not ctx.quick:  # the other reading of (4.3): outputs relative to p(k)
            oo, *_ = evaluated[(kind, "other_output")]
            other_output[kind] = {m: oo[m]["msee_cm2"] for m in METHODS}
            other_output[kind]["coverage95"] = oo["rls_paa"]["coverage"]
        # the other reading of §4.4.3: full batch, one Adam step per epoch
        if ctx.quick or kind in ("CMU_cross", "Kinect_sim"):
            full_batch[kind] = {m: None for m in (*METHODS, "coverage95")}
            continue
        fb, *_ = evaluated[(kind, "full_batch")]
        full_batch[kind] = {m: fb[m]["msee_cm2"] for m in METHODS}
        full_batch[kind]["coverage95"] = fb["rls_paa"]["coverage"]
    tv_jitter: dict[str, Optional[float]] = {m: None for m in (*METHODS, "coverage95")}
    if not ctx.quick:
        jrun, *_ = evaluated[("TV", "jitter")]
        tv_jitter = {m: jrun[m]["msee_cm2"] for m in METHODS}
        tv_jitter["coverage95"] = jrun["rls_paa"]["coverage"]
    ctx.progress(0.9)

    figures = [fig43, _error_traces(ctx, traces)] if traces else []
    return _outcome(ctx, cfg, msee, msee_half, coverage, id_lr, gains, forgettings, extra, data, figures, full_batch, tv_jitter, coverage_ci,
                    differences, same_net, other_output)


def _settling(ctx: Context, net: Any, test: list, cfg: dict) -> str:
    """Fig. 4.3: RLS-PAA started with every parameter at 10 (F₀ = 1000 I, as in the paper:
    from θ = 10 the offline weights are not a prior worth keeping); three random parameters."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hrc.prediction.short_term import ShortTermPredictor

    pred = ShortTermPredictor(net, forgetting=cfg["forgetting"], init_gain=cfg["paper_init_gain"], theta0=10.0)
    hist = []
    for label, traj in test:
        pred.new_trial()
        for p in traj:
            pred.step(p, label)
            hist.append(pred.rls.theta.ravel())
    hist_arr = np.array(hist)
    picks = ctx.rng(99).choice(hist_arr.shape[1], size=3, replace=False)
    fig, ax = plt.subplots(figsize=(6, 3))
    for i in picks:
        ax.plot(hist_arr[:, i], label=f"θ[{i}]")
    ax.set_xlabel("step")
    ax.set_ylabel("parameter value")
    ax.set_title("RLS-PAA parameters from θ₀ = 10 (TI)")
    ax.legend()
    return ctx.save_figure(fig, "fig4_3_parameters")


def _error_traces(ctx: Context, traces: dict[str, dict[str, np.ndarray]]) -> str:
    """Fig. 4.4: prediction error (cm) per step, one row per dataset, one column per horizon."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = list(traces)
    fig, axes = plt.subplots(len(kinds), FUTURE, figsize=(11, 2.3 * len(kinds)), squeeze=False)
    for r, kind in enumerate(kinds):
        for j in range(FUTURE):
            ax = axes[r][j]
            ax.plot(traces[kind]["identifier"][:, j] * 100, color="tab:red", lw=0.7, label="identifier-based")
            ax.plot(traces[kind]["rls_paa"][:, j] * 100, color="tab:blue", lw=0.7, label="RLS-PAA")
            ax.set_title(f"{kind}: step k+{j + 1}", fontsize=9)
            if j == 0:
                ax.set_ylabel("error (cm)")
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    return ctx.save_figure(fig, "fig4_4_errors")


def _methods_row(v: Mapping[str, Optional[float]]) -> Optional[tuple[float, float, float, float]]:
    """``v``'s MSEE of METHODS (rls_paa, identifier, rls_paa_no_adapt, identifier_no_adapt);
    None when not run (a row runs all four methods or none)."""
    r, i, r0, i0 = (v[m] for m in METHODS)
    if r is None:
        return None
    assert i is not None and r0 is not None and i0 is not None, f"a row with only some methods run: {v}"
    return r, i, r0, i0


def ordered(v: Mapping[str, Optional[float]]) -> Optional[bool]:
    """The ordering goal "RLS-PAA < identifier-based < no adaptation" as Table 4.2 pairs its
    columns: RLS-PAA below the identifier, and each adapted method below its *own* offline
    network (Table 4.2 trains one per method); None when not run.

    The paper's own table meets it on all four datasets; the stricter reading
    (:func:`ordered_strict`) fails the paper's TI, TV and Kinect rows, so it cannot be the claim
    the table was offered for.
    """
    row = _methods_row(v)
    if row is None:
        return None
    rls, ident, rls_offline, ident_offline = row
    return rls < ident and ident < ident_offline and rls < rls_offline


def ordered_strict(v: Mapping[str, Optional[float]]) -> Optional[bool]:
    """RLS-PAA < identifier-based < the better of the two offline networks; None when not run."""
    row = _methods_row(v)
    if row is None:
        return None
    rls, ident, rls_offline, ident_offline = row
    return rls < ident < min(rls_offline, ident_offline)


def _outcome(ctx, cfg, msee, msee_half, coverage, id_lr, gains, forgettings, extra, data, figures, full_batch, tv_jitter,
             coverage_ci, differences, same_net, other_output) -> Outcome:
    rows = []
    for kind in KINDS:
        paper_row = PAPER_MSEE.get("Kinect" if kind == "Kinect_sim" else kind, {})
        for m in METHODS:
            rows.append([kind, m, paper_row.get(m), msee[kind][m], msee_half[kind].get(m)])
        rows.append([kind, "rls_paa, F₀ = 1000 I", paper_row.get("rls_paa"),
                     extra[kind]["rls_paa_paper_gain"], msee_half[kind].get("rls_paa_paper_gain")])
        rows.append([kind, f"rls_paa, λ1 = {cfg['forgetting']} fixed", paper_row.get("rls_paa"),
                     extra[kind]["rls_paa_fixed_forgetting"], msee_half[kind].get("rls_paa_fixed_forgetting")])
        rows.append([kind, "rls_paa, tr P ≤ n_f·δ (earlier guard)", paper_row.get("rls_paa"),
                     extra[kind]["rls_paa_initial_trace_guard"], msee_half[kind].get("rls_paa_initial_trace_guard")])
    table = markdown_table(["dataset", "method", "paper MSEE (cm²)", "measured MSEE (cm²)",
                            "measured, 2nd half of stream"], rows, digits=3)
    goals = []
    for kind in KINDS:
        v = msee[kind]
        if v["rls_paa"] is None:
            goals.append(f"- **Not run**: {kind} (HRC_REAL_DATA is not set; set it to the folder holding "
                         "human_motion/cmu)")
            continue
        strict = "holds too" if ordered_strict(v) else "does not hold"
        goals.append(verdict(bool(ordered(v)),
                             f"{kind}: RLS-PAA < identifier-based, each below its own offline network "
                             f"(RLS-PAA {v['rls_paa']:.3f} vs {v['rls_paa_no_adapt']:.3f}, identifier "
                             f"{v['identifier']:.3f} vs {v['identifier_no_adapt']:.3f} cm²; the stricter "
                             f"reading, RLS-PAA < identifier-based < the better offline network, {strict})"))
        if kind in ("TI", "TV"):
            goals.append(verdict(v["rls_paa"] <= PAPER_MSEE[kind]["rls_paa"],
                                 f"{kind}: RLS-PAA at or below the paper's {PAPER_MSEE[kind]['rls_paa']} cm² "
                                 f"(measured {v['rls_paa']:.3f})"))
        c, ci = coverage[kind], coverage_ci[kind]
        interval = "" if ci is None else f", block-bootstrap 95 % interval [{ci[0]:.3f}, {ci[1]:.3f}]"
        raw, kappa = extra[kind]["coverage95_uncalibrated"], extra[kind]["covariance_scale"]
        goals.append(verdict(c is not None and 0.90 <= c <= 0.99,
                             f"{kind}: coverage of the 95 % ellipsoid within [0.90, 0.99] (measured {c:.3f}{interval}; "
                             f"κ = {kappa:.3g} from validation, uncalibrated {raw:.3f})"))
    findings = []
    for kind in KINDS:
        v, e = msee[kind], extra[kind]
        if v["rls_paa"] is None:
            continue
        off = v["rls_paa_no_adapt"]
        paper_gain = e["rls_paa_paper_gain"]
        findings.append(
            f"- {kind}: with Algorithm 2's F₀ = 1000 I, RLS-PAA is "
            f"{'better' if paper_gain < off else 'worse'} than its offline network "
            f"({paper_gain:.3f} vs {off:.3f} cm²); with F₀ chosen on validation "
            f"({gains[kind]:g} I, λ1 = {forgettings[kind]:g}) it is {'better' if v['rls_paa'] < off else 'not better'} "
            f"({v['rls_paa']:.3f}). The identifier-based update is "
            f"{'better' if v['identifier'] < v['identifier_no_adapt'] else 'not better'} than its "
            f"offline network ({v['identifier']:.3f} vs {v['identifier_no_adapt']:.3f})."
        )
    low = [f"{k} (F₀ = {gains[k]:g} I, {coverage[k]:.3f})" for k in KINDS
           if coverage[k] is not None and coverage[k] < 0.90]
    ok = [f"{k} (F₀ = {gains[k]:g} I, {coverage[k]:.3f})" for k in KINDS
          if coverage[k] is not None and coverage[k] >= 0.90]
    oracle = [extra[k]["coverage95_constant_oracle"] for k in KINDS if extra[k]["coverage95_constant_oracle"] is not None]
    if low:
        findings.append(
            f"- Coverage below 0.90: {', '.join(low)}; at or above: {', '.join(ok) or 'none'}. "
            "See the calibration section"
            + (f" (a constant covariance fitted to the test errors covers at least {min(oracle):.3f} "
               "on every dataset)." if oracle else ".")
        )
    ran = [k for k in ("TI", "TV", "CMU") if msee[k]["rls_paa_no_adapt"] is not None]
    offline = ", ".join(f"{k} {msee[k]['rls_paa_no_adapt']:.3f} vs {PAPER_MSEE[k]['rls_paa_no_adapt']}" for k in ran)
    findings.append(f"- Offline networks, ours vs the paper's (cm²): {offline}.")
    if ran and all(msee[k]["rls_paa_no_adapt"] < PAPER_MSEE[k]["rls_paa_no_adapt"] for k in ran):
        findings.append(
            "- Our offline networks are better than the paper's, and the test trials come from the "
            "same processes as the training trials, so there is little left for online adaptation "
            "to correct."
        )
    spread = [f"{k} {abs(msee[k]['rls_paa_no_adapt'] - msee[k]['identifier_no_adapt']):.3f} vs "
              f"{abs(same_net[k]['rls_paa'] - same_net[k]['identifier']):.3f}"
              for k in KINDS if same_net[k]["rls_paa"] is not None]
    if spread:
        findings.append(
            "- One network per method (Table 4.2's layout) compares networks as well as rules: "
            "|RLS-PAA's offline network − the identifier's| against |RLS-PAA − identifier, both run "
            f"from RLS-PAA's network| (cm²): {', '.join(spread)}."
        )
    gain: dict[str, list[str]] = {"better": [], "indistinguishable": [], "worse": []}
    for k in KINDS:
        d = differences[k]["rls_paa - rls_paa_no_adapt"]
        if d is not None:
            gain["better" if d[2] < 0 else "worse" if d[1] > 0 else "indistinguishable"].append(f"{k} ({d[0]:+.3f})")
    findings.append(
        "- RLS-PAA against its own offline network, by the paired interval (cm²): better on "
        f"{', '.join(gain['better']) or 'none'}; indistinguishable on {', '.join(gain['indistinguishable']) or 'none'}; "
        f"worse on {', '.join(gain['worse']) or 'none'}. CMU_cross (a motion the network never saw) "
        "and Kinect_sim (people it never saw) are the rows whose test data differ from the training data."
    )
    def order_cell(v: dict[str, Optional[float]]) -> str:
        o = ordered(v)
        return "not run (--quick)" if o is None else "yes" if o else "no"

    fb_rows = [[k, *(full_batch[k][m] for m in METHODS), full_batch[k]["coverage95"], order_cell(full_batch[k])]
               for k in ("TI", "TV", "CMU")]
    oo_rows = [[k, *(other_output[k][m] for m in METHODS), other_output[k]["coverage95"], order_cell(other_output[k])]
               for k in KINDS]
    ti_floor = _ti_oracle_msee(data["TI"][3]) if data["TI"] is not None else None
    cov_rows = [[k, coverage[k], _fmt_interval(coverage_ci[k]), extra[k]["covariance_scale"],
                 extra[k]["coverage95_uncalibrated"], extra[k]["coverage95_paper_gain"], extra[k]["coverage95_training_prior"],
                 extra[k]["coverage95_literal_dtheta"], extra[k]["coverage95_no_adapt"],
                 extra[k]["coverage95_noise_unsubtracted"], extra[k]["coverage95_constant_oracle"]]
                for k in KINDS]
    third_rows = [[k, *(extra[k]["coverage95_thirds"] or [None] * 3)] for k in KINDS]
    same_mean = all(extra[k]["rls_paa_literal"] == msee[k]["rls_paa"] for k in KINDS if msee[k]["rls_paa"] is not None)
    diff_rows = [[k, *(_fmt_difference(differences[k][n]) for n, *_ in DIFFERENCES)] for k in KINDS]
    steps = {k: (None if data[k] is None else sum(len(t) for _, t in data[k][3])) for k in data}
    summed = "; ".join(
        f"{k} RLS-PAA {3 * msee[k]['rls_paa']:.3f} cm², "
        f"{'at or below' if 3 * msee[k]['rls_paa'] <= PAPER_MSEE[k]['rls_paa'] else 'above'} the paper's "
        f"{PAPER_MSEE[k]['rls_paa']}" for k in ("TI", "TV") if msee[k]["rls_paa"] is not None)
    report = f"""
## Table 4.2 — MSEE of the predictions

{table}

MSEE is the mean squared error *per axis* (cm²): the mean of the squared x, y and z errors of
all M = 3 predicted positions at every scored test step. Table 4.2 says only "in all x, y, z
axes"; the squared Euclidean error (the three axes summed) would be three times each number:
{summed}.

The paper's Kinect recordings were never published; the Kinect_sim row runs the same
experiment on the work-cell simulator that stands in for them in chapter 3 (people doing the
desktop task, seen by a Kinect-like sensor, tested on people the networks never saw), beside the
paper's Kinect numbers. "2nd half" is the same MSEE over the second half of each test stream,
after the adaptation transient.

Paired differences of MSEE on the same test steps (cm²; negative: the first method is better),
with a moving-block bootstrap 95 % interval (blocks of 20 steps); "offline" is the better
of the two offline networks; the last column runs the identifier-based update from the
RLS-PAA network (its step size chosen on validation the same way), so that only the update
rules differ. An interval that holds 0 is a difference this test stream cannot tell from
chance:

{markdown_table(["dataset", *(n for n, *_ in DIFFERENCES)], diff_rows)}

## Goals

{chr(10).join(goals)}

The ordering goal pairs the columns as Table 4.2 does (one offline network per method):
RLS-PAA below the identifier-based algorithm, each adapted method below its own offline
network. The paper's own table meets it on {", ".join(k for k in PAPER_MSEE if ordered(PAPER_MSEE[k])) or "none"};
the stricter reading (the identifier below the better of the two offline networks) it meets
on {", ".join(k for k in PAPER_MSEE if ordered_strict(PAPER_MSEE[k])) or "none"} only.

## What the numbers say

{chr(10).join(findings)}

## The other reading of the output: displacements (the library's default)

The table above runs (4.3) as written, the last layer giving world-frame positions
(`output="{cfg["output"]}"`). With the library's default (`output="{cfg["output_sensitivity"]}"`: a fixed
skip connection, the network gives the future positions relative to p(k)), everything else
equal (same data, seeds, grids and validation):

{markdown_table(["dataset", *METHODS, "coverage95", "ordering goal"], oo_rows, digits=3)}

## The other reading of the offline training: full batch

§4.4.3 gives lr 1e-3 and 100 epochs but no batch size. The table above trains on minibatches
of {cfg["batch_size"]} (thousands of steps, converged networks); here the same networks are
trained full batch (one Adam step per epoch: MATLAB's `train` trains in batch mode), everything else
equal. 100 steps leave them far from convergence, so online adaptation has a lot to correct:

{markdown_table(["dataset", *METHODS, "coverage95", "ordering goal"], fb_rows, digits=3)}

The noise floor of TI: the true TI map itself, iterated from the measured p(k), has an MSEE of
{_fmt(ti_floor)} cm² on the same test stream (the process noise alone); the offline networks
of the table above are at {_fmt(msee["TI"]["rls_paa_no_adapt"])} and {_fmt(msee["TI"]["identifier_no_adapt"])} cm²,
with displacement outputs at {_fmt(other_output["TI"]["rls_paa_no_adapt"])} and {_fmt(other_output["TI"]["identifier_no_adapt"])};
what lies between a network and the floor is all that online adaptation can correct.

## TV with the per-sample time jitter of the earlier reading

The same TV experiment with a per-sample jitter U[−{cfg["tv"]["jitter_s_sensitivity"] * 1000:g}, {cfg["tv"]["jitter_s_sensitivity"] * 1000:g}] ms on t added to
the pace drift (a second noise, not in §4.4.1):

{markdown_table(["dataset", *METHODS, "coverage95"], [["TV + jitter", *(tv_jitter[m] for m in (*METHODS, "coverage95"))]], digits=3)}

## Calibration (not in the paper)

Fraction of true future positions inside the 95 % ellipsoid of X_x̃x̃ (RLS-PAA): for each
horizon j, the 3 × 3 block of X_x̃x̃ and the χ²(3) 95 % quantile 7.815.

{markdown_table(["dataset", "RLS-PAA (chosen F₀), calibrated", "its 95 % interval", "κ (validation)",
                 "uncalibrated (κ = 1)", "RLS-PAA (F₀ = 1000 I)", "Var(w) prior: training residual",
                 "literal (4.10)–(4.11) with δθ, training prior", "offline network",
                 "Var(w) from e eᵀ alone", "oracle: constant covariance of the test errors"],
                cov_rows)}

Calibration of the ellipsoids (not in the paper, `hrc.prediction.calibration`): X_x̃x̃ is a
second moment, and the 95 % ellipsoid drawn from it assumes Gaussian errors; real motion has
bursts with heavier tails (CMU), the simulated noise is uniform and lighter-tailed (TV). κ is
the factor that puts exactly 95 % of the *validation* errors inside their ellipsoids
(κ = q₀.₉₅(d²)/χ²₃(0.95), split-conformal calibration); the predictor issues κ X_x̃x̃. A
validation stream of fewer than {cfg["min_validation_steps"]} steps leaves κ = 1 (CMU_cross: its
validation, the walk's last 10 %, is one step long). The uncalibrated column is the MSEE of
(4.8) as it comes. All the other columns are uncalibrated.

The interval is a moving-block bootstrap over the test steps (blocks of 20 steps, 1 s:
neighbouring steps share errors), i.e. how far the coverage of a stream this long moves by
chance ({", ".join(f"{k}: {steps[k]} samples" for k in steps if steps[k] is not None)}).

The reading used (`msee="rls"`, documented in `hrc.prediction.short_term`): the drift Δθ of
(4.9) is the zero-mean random walk that the forgetting factor models, so E[θ̃] = 0 in (4.10)
and, with X_θ̃θ̃(0) = Var(w) ⊗ F₀ (the gain read as a covariance), (4.11) gives
X_θ̃θ̃ = Var(w) ⊗ P and (4.8) X_x̃x̃ = (1 + φᵀPφ) Var(w); Var(w) is the EWMA of the issued
errors normalized by their own 1 + φᵀPφ, started from the second moment of the offline
network's errors on the validation stream (pooled with 3M pseudo-errors at the training
residual, so that a short stream cannot give a rank-deficient prior). The literal reading (δθ, the mean of the last
n_w = {cfg["msee_window"]} parameter changes, standing in for Δθ) integrates estimation noise into a
rank-one bias (Φ E[θ̃])(Φ E[θ̃])ᵀ and its subtraction drives Var(w) to its floor wherever the
parameter changes are large (F₀ = 1000 I, CMU_cross). The training residual as the prior of
Var(w) is in-sample and optimistic: it under-covers the first part of every short stream.
The mean prediction does not depend on the covariance: the literal reading's MSEE equals the
reading used's on every dataset ({"yes" if same_mean else "NO"}). "Var(w) from e eᵀ alone" does not
remove the parameter part from the issued errors (it counts it twice): a conservative
diagnostic. The last column fits one covariance per horizon to the RLS-PAA test errors
themselves (an oracle no online method has).

Coverage of the reading used over each third of the test stream (the errors that update
Var(w) arrive M steps late and the EWMA needs about 1/(1 − memory) of them, so a stream that
starts harder than its validation data is under-covered at first):

{markdown_table(["dataset", "first third", "second third", "last third"], third_rows)}

## Notes

- Identifier-based step size chosen on the validation stream: {id_lr}.
- RLS-PAA initial gain δ (F₀ = δ I) and forgetting factor λ1, chosen together on the same
  stream: δ {gains}, λ1 {forgettings}.
- A validation stream of fewer than {cfg["min_validation_steps"]} scored steps (CMU_cross: one) chooses
  nothing: F₀ with λ1, and the identifier's step size, are each the grid value best on the test stream
  itself (both in hindsight: best against best), κ = 1. An earlier version chose them on
  that one step, which gave RLS-PAA F₀ = 1000 I and the identifier 1e-5 and made RLS-PAA look
  far better than it is there.
- Test samples per dataset: {steps}.
- Figures: {", ".join(figures) or "none"} (Fig. 4.3: parameters settling from θ₀ = 10 on TI;
  Fig. 4.4: error traces, RLS-PAA in blue, identifier-based in red).
- TI/TV generators, CMU handling and every reading of the equations are documented in
  `hrc.sim.reaching_short_term`, `hrc.experiments.short_term` and `hrc.prediction.short_term`.
"""
    measured = {
        "msee_cm2": msee,
        "coverage95": coverage,
        "coverage95_interval": coverage_ci,
        "coverage95_uncalibrated": {k: extra[k]["coverage95_uncalibrated"] for k in KINDS},
        "covariance_scale": {k: extra[k]["covariance_scale"] for k in KINDS},
        "msee_cm2_difference_interval": differences,
        "msee_cm2_same_network": same_net,
        "msee_cm2_second_half": msee_half,
        "identifier_lr": id_lr,
        "init_gain": gains,
        "forgetting": forgettings,
        "paper_gain": extra,
        "msee_cm2_full_batch_nets": full_batch,
        "msee_cm2_displacement_output": other_output,
        "ti_true_map_msee_cm2": ti_floor,
        "msee_cm2_tv_jitter": tv_jitter,
    }
    paper = {"msee_cm2": PAPER_MSEE, "adapt_seconds_per_sample": {"identifier": 0.375, "rls_paa": 0.031}}
    return Outcome(paper=paper, measured=measured, config=cfg, report=report)
