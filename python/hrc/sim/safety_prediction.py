"""The chapter-4 predictor in the §4.4.6 safety scenario: trained offline on the work cell's
own hand tracks, adapted online by RLS-PAA, its MSEE the uncertainty the controller inflates.

§4.4.6 runs the system with "prediction via our proposed method". Here that is a
:class:`~hrc.prediction.ShortTermPredictor` over a :class:`~hrc.prediction.SemiAdaptableNet`
trained on perceived right-hand tracks of scenario trials (aggressive thrusts and normal
reaches, drawn from seeds the evaluation never uses), wrapped as the scenario's
:class:`~hrc.sim.safety_scenario.HandPredictor`.

Readings, where the scenario differs from §4.4.1's setting:

* **Rate and horizons.** §4.4.1 predicts M = 3 steps from N = 3 at 20 Hz (0.15 s each). The
  scenario perceives at 50 Hz with 0.1 s latency and needs the hand from the last perceived
  sample through the latency and 0.16 s beyond (``latency_steps + future_steps`` = 13 steps,
  0.26 s). The past window keeps §4.4.1's span in time: N = 8 samples (0.16 s; also the
  history the scenario hands a predictor).
* **Action label.** The robot does not know whether a person is about to reach or to thrust,
  so every track has the one label 0.
* **Choices on held-out tracks** (as ``hrc reproduce short-term`` makes them): F₀ = δ I with δ
  from ``init_gain_grid`` by MSEE, the prior of Var(w) from the offline network's errors
  (:func:`hrc.prediction.calibration.noise_prior`) and the covariance scale κ that puts 95 %
  of the held-out errors inside their ellipsoids
  (:func:`hrc.prediction.calibration.covariance_scale`).
* **Targets.** The network is trained on, and adapts to, perceived (noisy) positions, so its
  covariance includes the tracker's noise: conservative for the true hand.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Optional

import numpy as np

from hrc import InvalidArgumentError, ShapeError
from hrc._arrays import count, finite_setting, instance, real_array, real_number
from hrc.sim.safety_scenario import Scenario, TrialRecord

#: Scored steps below which a validation stream chooses nothing (δ and κ stay at their defaults).
MIN_VALIDATION_STEPS = 50


@dataclass
class LearnedPredictorConfig:
    """How the chapter-4 predictor of the scenario is trained and chosen (SI units).

    Checked when built, not minutes later after the training tracks were simulated.

    Raises
    ------
    hrc.ShapeError
        ``lr``, ``forgetting`` or a gain of ``init_gain_grid`` not one real number.
    hrc.InvalidArgumentError
        ``past``, ``hidden``, ``epochs`` not integers in [1, 10**6] or ``seed`` not an integer
        in [0, 2**63 - 2] (none of them a bool; the network's fit takes seeds below 2**63 and
        the validation tracks use ``seed + 1``: a larger seed failed after the tracks were
        simulated);
        ``lr`` not > 0, ``forgetting`` not in (0, 1]; a trial count pair not two integers
        >= 0 (training: not both 0); ``init_gain_grid`` empty or with a gain not > 0.
    """

    past: int = 8  # N: 0.16 s at 50 Hz, §4.4.1's span
    hidden: int = 40  # n_h (§4.4.3)
    epochs: int = 100  # §4.4.3
    lr: float = 1e-3  # §4.4.3
    forgetting: float = 0.998  # λ1 (Algorithm 2)
    train_trials: tuple[int, int] = (60, 30)  # (aggressive, normal) trials whose tracks train the network
    validation_trials: tuple[int, int] = (20, 10)  # held-out tracks that choose δ, Var(w)'s prior and κ
    init_gain_grid: tuple[float, ...] = (1000.0, 10.0, 0.1, 0.01, 0.001, 0.0001)
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("past", "hidden", "epochs"):
            setattr(self, name, count(getattr(self, name), name, 1, 10**6))
        self.seed = count(self.seed, "seed", 0)
        if self.seed > 2**63 - 2:  # the fit's bound; seed + 1 draws the validation tracks
            raise InvalidArgumentError(f"seed: expected an integer <= 2**63 - 2, got {self.seed}")
        self.lr = finite_setting(self.lr, "lr", "> 0")
        self.forgetting = finite_setting(self.forgetting, "forgetting", "> 0")
        if self.forgetting > 1.0:
            raise InvalidArgumentError(f"forgetting: expected a factor in (0, 1], got {self.forgetting}")
        self.train_trials = _trial_counts(self.train_trials, "train_trials", at_least_one=True)
        self.validation_trials = _trial_counts(self.validation_trials, "validation_trials", at_least_one=False)
        grid = tuple(self.init_gain_grid) if isinstance(self.init_gain_grid, (tuple, list, np.ndarray)) else ()
        if not grid:
            raise InvalidArgumentError(f"init_gain_grid: expected one or more initial gains > 0, got "
                                       f"{self.init_gain_grid!r:.60}")
        self.init_gain_grid = tuple(finite_setting(g, "init_gain_grid", "> 0") for g in grid)


def _trial_counts(v: object, name: str, *, at_least_one: bool) -> tuple[int, int]:
    """(aggressive, normal) trial counts: two integers >= 0 (at least one trial if asked)."""
    pair = tuple(v) if isinstance(v, (tuple, list, np.ndarray)) else ()
    if len(pair) != 2:
        raise InvalidArgumentError(f"{name}: expected (aggressive, normal) trial counts, got {v!r:.60}")
    counts = (count(pair[0], name, 0, 10**6), count(pair[1], name, 0, 10**6))
    if at_least_one and counts == (0, 0):
        raise InvalidArgumentError(f"{name}: expected at least one trial, got (0, 0)")
    return counts


class AdaptiveHandPredictor:
    """A :class:`~hrc.prediction.ShortTermPredictor` behind the scenario's
    ``predict(history, dt)`` interface.

    Each call observes ``history[-1]`` (the newest perceived hand position; the scenario calls
    once per new sample) and returns the predictor's mean (M, 3) and covariance (3M, 3M) of the
    next M positions. ``new_trial()`` forgets the position history, not the adapted model.

    Parameters
    ----------
    predictor
        The chapter-4 predictor; its M must cover what the scenario asks for.
    dt
        The sample period it was trained at (s); a call at another period is an error.

    Raises
    ------
    hrc.InvalidArgumentError
        ``predictor`` without ``step(position, label)`` and ``future``; ``dt`` not a finite
        period > 0.
    hrc.ShapeError
        ``dt`` not one real number (a bool, text, an array).
    """

    def __init__(self, predictor: Any, dt: float) -> None:
        if not (callable(getattr(predictor, "step", None)) and hasattr(predictor, "future")):
            raise InvalidArgumentError(f"predictor: expected a ShortTermPredictor (an object with step(position, "
                                       f"label) and future), got {type(predictor).__name__}")
        self.predictor, self.dt = predictor, finite_setting(dt, "dt", "> 0")

    @property
    def horizon(self) -> int:
        """M, the number of predicted positions."""
        return int(self.predictor.future)

    def new_trial(self) -> None:
        self.predictor.new_trial()

    def predict(self, history: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Observe ``history[-1]`` and predict (see the class).

        Raises
        ------
        hrc.ShapeError
            ``history`` not real numbers (complex, text, ragged or masked values) or not of
            shape (T, 3) with T >= 1; ``dt`` not one real number.
        hrc.InvalidArgumentError
            ``dt`` not the period the predictor was trained at; the predictor's own errors
            for ``history[-1]`` (not finite, beyond ``MAX_COORDINATE``).
        """
        dt = real_number(dt, "dt")
        if not abs(dt - self.dt) <= 1e-9 * self.dt:  # NaN too
            raise InvalidArgumentError(f"dt: this predictor was trained at {self.dt} s per sample, called with {dt} s")
        h = real_array(history, "history")
        if h.ndim != 2 or h.shape[1] != 3 or len(h) == 0:
            raise ShapeError(f"history: expected shape (T, 3) with T >= 1 (hand positions, m), got {h.shape}")
        return self.predictor.step(h[-1], 0.0)


@dataclass
class TrainingSummary:
    """What :func:`train_hand_predictor` chose and measured on the held-out tracks."""

    init_gain: float
    covariance_scale: float
    validation_msee_cm2: dict[str, float]  # "rls_paa", "no_adapt", "hold" (last position held)
    validation_coverage95: Optional[float]  # with κ: 95 % by construction when κ was fitted
    train_windows: int
    config: dict[str, Any] = field(default_factory=dict)


def hand_tracks(scenario: Scenario, seed: int, n_aggressive: int, n_normal: int) -> list[np.ndarray]:
    """Perceived right-hand tracks (T, 3) of scenario trials drawn from ``seed``'s own streams
    (the scenario's current predictor in the loop, with prediction on).

    Raises
    ------
    hrc.InvalidArgumentError
        ``scenario`` not a :class:`Scenario`; ``seed`` not an integer >= 0, a trial count not
        an integer in [0, 10**6] (none of them a bool).
    """
    instance(scenario, Scenario, "scenario", "a Scenario")
    seed = count(seed, "seed", 0)
    n_aggressive = count(n_aggressive, "n_aggressive", 0, 10**6)
    n_normal = count(n_normal, "n_normal", 0, 10**6)
    tracks = []
    for aggressive, n, stream in ((True, n_aggressive, 1), (False, n_normal, 2)):
        for i in range(n):
            rng = np.random.default_rng(np.random.SeedSequence([seed, 1000 + stream, i]))
            rec = TrialRecord()
            scenario.trial(rng, aggressive=aggressive, use_prediction=True, record=rec)
            tracks.append(np.array(rec.perceived))
    return tracks


def _msee_cm2(predictor: Any, stream: list) -> float:
    from hrc.prediction.calibration import scored_steps

    sq = [np.mean((mean - future) ** 2) for (mean, _), future in scored_steps(predictor, stream)]
    return float(np.mean(sq) * 1e4) if sq else float("nan")


def _hold_msee_cm2(stream: list, past: int, future: int) -> float:
    """The last position held (the prediction of no motion): the floor any predictor must beat."""
    sq = [np.mean((traj[k + 1 : k + 1 + future] - traj[k]) ** 2)
          for _, traj in stream for k in range(past - 1, len(traj) - future)]
    return float(np.mean(sq) * 1e4) if sq else float("nan")


def train_hand_predictor(scenario: Scenario, config: Optional[LearnedPredictorConfig] = None
                         ) -> tuple[AdaptiveHandPredictor, TrainingSummary]:
    """Train the chapter-4 predictor for ``scenario`` (module notes).

    The training and validation tracks come from trials run by ``scenario`` with the predictor
    it has at call time, on seed streams (``1000 + kind``) that the safety experiment's
    evaluation never draws. Returns the predictor (not yet installed in ``scenario``) and what
    was chosen.

    Raises
    ------
    hrc.InvalidArgumentError
        ``scenario`` not a :class:`Scenario`, ``config`` not a :class:`LearnedPredictorConfig`.
    """
    from hrc.prediction.calibration import (chi2_3_quantile, covariance_scale, horizon_distances, noise_prior,
                                            scored_count)
    from hrc.prediction.short_term import SemiAdaptableNet, ShortTermPredictor

    instance(scenario, Scenario, "scenario", "a Scenario")
    instance(config, LearnedPredictorConfig, "config", "a LearnedPredictorConfig", optional=True)
    cfg = config or LearnedPredictorConfig()
    sc = scenario.cfg
    future = sc.latency_steps + sc.future_steps
    train = hand_tracks(scenario, cfg.seed, *cfg.train_trials)
    val = [(0, t) for t in hand_tracks(scenario, cfg.seed + 1, *cfg.validation_trials)]
    net = SemiAdaptableNet.fit(train, past=cfg.past, future=future, hidden=cfg.hidden,
                               epochs=cfg.epochs, lr=cfg.lr, seed=cfg.seed)
    prior = noise_prior(net, val)

    def make(gain: float, scale: float = 1.0, adapt: bool = True) -> Any:
        return ShortTermPredictor(net, past=cfg.past, future=future, forgetting=cfg.forgetting,
                                  init_gain=gain, noise_init=prior, covariance_scale=scale, adapt=adapt)

    steps = scored_count(val, cfg.past, future)
    scores = {g: _msee_cm2(make(g), val) for g in cfg.init_gain_grid}
    gain = (min(scores, key=lambda g: scores[g] if np.isfinite(scores[g]) else np.inf)
            if steps >= MIN_VALIDATION_STEPS else 1000.0)
    kappa = covariance_scale(lambda: make(gain), val, min_steps=MIN_VALIDATION_STEPS)
    d2 = horizon_distances(make(gain, kappa), val)
    coverage = float(np.mean(d2 <= chi2_3_quantile(0.95))) if d2.size else None
    summary = TrainingSummary(
        init_gain=float(gain),
        covariance_scale=float(kappa),
        validation_msee_cm2={"rls_paa": scores[gain] if gain in scores else _msee_cm2(make(gain), val),
                             "no_adapt": _msee_cm2(make(gain, adapt=False), val),
                             "hold": _hold_msee_cm2(val, cfg.past, future)},
        validation_coverage95=coverage,
        train_windows=scored_count([(0, t) for t in train], cfg.past, future),
        config={**asdict(cfg), "future": future},
    )
    return AdaptiveHandPredictor(make(gain, kappa), sc.dt), summary
