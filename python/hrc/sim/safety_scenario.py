"""The §4.4.6 safety scenario in simulation: a working LR Mate 200iD/7L and a human beside it.

Two kinds of trial (dissertation §4.4.6):

- *aggressive*: the human thrusts the right hand at the robot's end effector — a
  minimum-jerk reach to where the end effector is at motion onset, aimed 5 cm past it, with a
  peak hand speed drawn in [1.0, 1.6] m/s — holds it there for 0.3 s and retracts to rest;
- *normal*: the human reaches for parts in the shared workspace with minimum-jerk motions at
  ordinary speeds, while the robot works.

The robot's efficiency controller cycles through joint-space waypoints; the safety controller
(SSA, :class:`hrc.SafetyController`) modifies its joint velocity every control period. The
robot perceives the human through a skeleton tracker with latency and noise. Without
prediction the controller sees the last (delayed) skeleton as a static obstacle; with
prediction the hand's future positions (covering the latency and a short horizon) come from a
predictor with the short-term predictor's interface — mean (M, 3) and covariance (3M, 3M) —
and enter as extra capsules inflated by k·sqrt(λ_max) of each position's covariance block.

:class:`ConstantVelocityPredictor` is a simple documented stand-in for the chapter-4
predictor, written here so this scenario runs on its own; any object with the same
``predict(history, dt) -> (mean, covariance)`` method can replace it, such as the chapter-4
RLS-PAA predictor of :mod:`hrc.sim.safety_prediction`. ``predict`` is called once per newly
perceived sample (``history[-1]``), and ``new_trial()``, if the predictor has it, at the start
of each trial with prediction.

A trial counts a collision when the true (undelayed, noise-free) human capsules touch the
robot's collision capsules (signed distance <= 0); as in the paper's setup, contact stops the
robot and ends the trial.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Optional, Protocol

import numpy as np
import numpy.typing as npt

from hrc._arrays import count, finite_position, finite_setting, generator, instance, integer, real_array, real_number
from hrc._core import Capsules, InvalidArgumentError, NonFiniteError, Robot, SafetyController, ShapeError
from hrc.safety.control import predicted_hand_capsules
from hrc.safety.human import HumanModel


# ---------------------------------------------------------------- prediction
class HandPredictor(Protocol):
    """What the scenario needs from a predictor (the chapter-4 interface)."""

    def predict(self, history: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Mean (M, 3) and covariance (3M, 3M) of the next M positions after ``history[-1]``."""
        ...


@dataclass
class ConstantVelocityPredictor:
    """Constant-velocity extrapolation with a growing covariance.

    The velocity is the least-squares slope of the last ``window`` observed positions (time
    step ``dt``); position m (m = 1..M) is predicted at τ_m = m·dt after the last sample:
    ``mean_m = p̂ + v̂ τ_m`` with p̂ the fitted position at the last sample. Its covariance is
    isotropic per axis, X = C ⊗ I₃ with

        C_ij = σ_p² + σ_v² τ_i τ_j + q · τ_<² (3 τ_> − τ_<) / 6,

    where σ_p², σ_v² are the least-squares variances of the fitted position and slope under
    measurement noise σ (``noise``), and the last term is the covariance of a position driven by
    white acceleration noise of spectral density q (``accel_psd``, m²/s³) — the unmodelled
    human acceleration (τ_< = min(τ_i, τ_j), τ_> = max). X therefore grows with the horizon.
    """

    horizon: int = 8
    window: int = 4
    noise: float = 0.01
    accel_psd: float = 1.0

    def __post_init__(self) -> None:
        # window = 0 read the whole history (h[-0:]); negative noise or accel_psd a covariance
        # that is not one.
        self.horizon = integer(self.horizon, "horizon", 1)
        self.window = integer(self.window, "window", 1)
        for name in ("noise", "accel_psd"):
            v = real_number(getattr(self, name), name)
            if not (np.isfinite(v) and v >= 0):
                raise InvalidArgumentError(f"{name}: expected a finite value >= 0, got {v}")
            setattr(self, name, v)

    def predict(self, history: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Mean (M, 3) and covariance (3M, 3M) of the next M positions after ``history[-1]``.

        Raises
        ------
        hrc.ShapeError
            ``history`` not real numbers (complex, text, ragged or masked values) or not of
            shape (T, 3) with T >= 1; ``dt`` not one real number.
        hrc.NonFiniteError
            A position of the last ``window`` that is not finite.
        hrc.InvalidArgumentError
            ``dt`` not a positive finite time.
        """
        dt = real_number(dt, "dt")
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidArgumentError(f"dt: expected a positive finite sample period (s), got {dt}")
        h = real_array(history, "history")
        if h.ndim != 2 or h.shape[1] != 3 or len(h) == 0:
            raise ShapeError(f"history: expected shape (T, 3) with T >= 1 (hand positions, m), got {h.shape}")
        h = h[-self.window:]
        if not np.isfinite(h).all():
            raise NonFiniteError("history: the last window of positions must be finite")
        n = len(h)
        t = (np.arange(n) - (n - 1)) * dt  # last sample at t = 0
        if n >= 2:
            tc = t - t.mean()
            sxx = float(tc @ tc)
            v = (tc @ (h - h.mean(axis=0))) / sxx
            p = h.mean(axis=0) - v * t.mean()
            var_v = self.noise**2 / sxx
            var_p = self.noise**2 * (1.0 / n + t.mean() ** 2 / sxx)
        else:
            v, p = np.zeros(3), h[-1].copy()
            var_v, var_p = 1.0, self.noise**2
        tau = dt * np.arange(1, self.horizon + 1)
        mean = p[None] + tau[:, None] * v[None]
        lo = np.minimum.outer(tau, tau)
        hi = np.maximum.outer(tau, tau)
        c = var_p + var_v * np.outer(tau, tau) + self.accel_psd * lo**2 * (3 * hi - lo) / 6.0
        return mean, np.kron(c, np.eye(3))


# ---------------------------------------------------------------- the human
@dataclass
class SimulatedHuman:
    """A standing human facing the robot (−x), right arm driven by a hand target.

    The torso may lean toward an out-of-reach target by up to ``lean`` metres; the elbow comes
    from two-link inverse kinematics with the elbow bent downward.

    Raises
    ------
    hrc.ShapeError
        ``base`` or ``offset`` not 3 real numbers (complex, text, ragged or masked values,
        another shape), a length not one real number.
    hrc.NonFiniteError
        ``base`` or ``offset`` not finite.
    hrc.InvalidArgumentError
        A limb length not > 0, ``lean`` negative (or either not finite).
    """

    base: np.ndarray  # pelvis position (m) in the robot base frame
    upper_arm: float = 0.30
    forearm: float = 0.27  # elbow to hand tip
    lean: float = 0.2
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))  # current torso lean

    def __post_init__(self) -> None:
        for name in ("base", "offset"):
            setattr(self, name, finite_position(getattr(self, name), name).copy())
        for name in ("upper_arm", "forearm"):
            setattr(self, name, finite_setting(getattr(self, name), name, "> 0"))
        self.lean = finite_setting(self.lean, "lean", ">= 0")

    def shoulders(self) -> tuple[np.ndarray, np.ndarray]:
        c = self.base + self.offset
        return c + [0.0, -0.2, 0.42], c + [0.0, 0.2, 0.42]

    def rest_hand(self) -> np.ndarray:
        return self.shoulders()[1] + [-0.15, 0.05, -0.45]

    def reach_hand(self, target: np.ndarray) -> np.ndarray:
        """Lean toward ``target`` as needed and return the reachable hand position."""
        reach = 0.98 * (self.upper_arm + self.forearm)
        s = self.shoulders()[1] - self.offset
        d = target - s
        dist = np.linalg.norm(d)
        need = max(0.0, dist - reach)
        horiz = np.array([d[0], d[1], 0.0])
        hn = np.linalg.norm(horiz)
        self.offset = (horiz / hn * min(need, self.lean)) if hn > 1e-9 else np.zeros(3)
        s = self.shoulders()[1]
        d = target - s
        dist = np.linalg.norm(d)
        return target if dist <= reach else s + d / dist * reach

    def joints(self, hand: np.ndarray) -> dict[str, np.ndarray]:
        """Skeleton joints with the right hand tip at ``hand`` (within reach)."""
        sl, sr = self.shoulders()
        c = self.base + self.offset
        d = hand - sr
        dist = max(float(np.linalg.norm(d)), 1e-6)
        a, b = self.upper_arm, self.forearm
        dist = min(dist, a + b - 1e-6)
        # Elbow on the circle of the two-link solution, bent toward "down".
        x = (a * a - b * b + dist * dist) / (2 * dist)
        r = np.sqrt(max(a * a - x * x, 0.0))
        u = d / np.linalg.norm(d)
        down = np.array([0.0, 0.0, -1.0])
        down = down - u * (down @ u)
        dn = np.linalg.norm(down)
        down = down / dn if dn > 1e-9 else np.array([0.0, 1.0, 0.0])
        elbow_r = sr + u * x + down * r
        wrist_r = elbow_r + (hand - elbow_r) * ((b - 0.09) / b)
        left_hand = sl + [-0.15, -0.05, -0.45]
        elbow_l = sl + [-0.05, -0.03, -0.28]
        return {
            "pelvis": c.copy(),
            "neck": c + [0.0, 0.0, 0.45],
            "head": c + [0.0, 0.0, 0.70],
            "shoulder_left": sl,
            "elbow_left": elbow_l,
            "wrist_left": elbow_l + (left_hand - elbow_l) * (0.18 / np.linalg.norm(left_hand - elbow_l)),
            "hand_left": left_hand,
            "shoulder_right": sr,
            "elbow_right": elbow_r,
            "wrist_right": wrist_r,
            "hand_right": hand.copy(),
        }


def minimum_jerk(p0: np.ndarray, p1: np.ndarray, s: float) -> np.ndarray:
    """Minimum-jerk interpolation at phase s in [0, 1] (clamped to it) from ``p0`` to ``p1``.

    Raises
    ------
    hrc.ShapeError
        ``p0`` or ``p1`` not real numbers (complex, text, ragged or masked values) or not an
        array of coordinates (a scalar, None), the two of different shapes; ``s`` not one real
        number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``s`` not finite.
    hrc.NonFiniteError
        ``p0`` or ``p1`` not finite, or their difference overflowing.
    """
    # the per-step path of a trial: float arrays and a float pass with a few type tests
    if type(p0) is not np.ndarray or p0.dtype.char != "d" or not p0.ndim:
        p0 = real_array(p0, "p0")
        if not p0.ndim:  # also None, which numpy reads as NaN
            raise ShapeError(f"p0: expected a position (one or more coordinates), got shape {p0.shape}")
    if type(p1) is not np.ndarray or p1.dtype.char != "d" or not p1.ndim:
        p1 = real_array(p1, "p1")
        if not p1.ndim:
            raise ShapeError(f"p1: expected a position (one or more coordinates), got shape {p1.shape}")
    if p0.shape != p1.shape:
        raise ShapeError(f"p0, p1: expected two positions of the same shape, got {p0.shape} and {p1.shape}")
    if type(s) is not float or not math.isfinite(s):
        s = finite_setting(s, "s")
    s = min(max(s, 0.0), 1.0)
    out = p0 + (p1 - p0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
    # A non-finite p0 or p1 makes out non-finite, and then its sum; for a position the sum of
    # the list is the cheap test (a sum that overflows is looked at element by element).
    small = out.ndim == 1 and len(out) <= 8
    if not (small and math.isfinite(sum(out.tolist()))) and not np.isfinite(out).all():
        bad = next((n for n, p in (("p0", p0), ("p1", p1)) if not np.isfinite(p).all()), None)
        raise NonFiniteError(f"{bad}: expected finite positions" if bad else
                             "p0, p1: their difference overflows; expected positions of a moderate size")
    return out


# ---------------------------------------------------------------- the scenario
#: Most steps of ``dt`` in a trial (its duration), a hold or one reach of the hand
#: (:class:`ScenarioConfig` refuses more).
MAX_TRIAL_STEPS = 10**6
#: Farthest the simulated hand thrusts (m), bounding the steps of an aggressive reach.
MAX_REACH_M = 3.0


@dataclass
class ScenarioConfig:
    """Every parameter of a trial (SI units).

    Raises
    ------
    hrc.ShapeError
        A setting that is not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        A setting not finite or out of its range (a period, speed, gain, duration or ``eta``
        not > 0; ``noise``, ``k_sigma``, ``d_min``, ``k_phi`` or ``aggressive_hold``
        negative), a step count not an integer (``latency_steps`` >= 0, ``future_steps`` >= 1;
        not a bool) or a speed range not two speeds 0 < low <= high; a trial, a hold or a
        reach leg of more than :data:`MAX_TRIAL_STEPS` steps of ``dt`` (``dt=1e-300`` never
        returned; the defaults give 300).
    """

    dt: float = 0.02  # control and perception period
    latency_steps: int = 5  # perception latency (0.1 s)
    noise: float = 0.01  # skeleton noise std (m)
    future_steps: int = 8  # predicted steps beyond the present (0.16 s)
    k_sigma: float = 2.0  # inflation k in k·sqrt(λ_max)
    d_min: float = 0.15
    k_phi: float = 0.3
    # Required decrease rate of phi (m^2/s). The largest phi the scenario meets is about
    # d_min^2 + k_phi * 1.6 m/s ~ 0.5 m^2; eta = 1 brings it back to 0 within ~0.5 s.
    # (With a small eta, a phi well above 0 only has to shrink slowly, so the approach rate
    # may stay negative for a long time.)
    eta: float = 1.0
    nominal_speed: float = 1.2  # cap on the efficiency controller's joint speeds (rad/s)
    gain: float = 3.0  # proportional gain toward the waypoint (1/s)
    aggressive_duration: float = 2.0
    aggressive_speed: tuple[float, float] = (1.0, 1.6)
    aggressive_hold: float = 0.3  # the hand stays at the target this long, then retracts
    normal_duration: float = 6.0
    normal_speed: tuple[float, float] = (0.3, 0.6)

    def __post_init__(self) -> None:
        for name in ("dt", "eta", "nominal_speed", "gain", "aggressive_duration", "normal_duration"):
            setattr(self, name, finite_setting(getattr(self, name), name, "> 0"))
        for name in ("noise", "k_sigma", "d_min", "k_phi", "aggressive_hold"):
            setattr(self, name, finite_setting(getattr(self, name), name, ">= 0"))
        self.latency_steps = count(self.latency_steps, "latency_steps", 0, 10**6)
        self.future_steps = count(self.future_steps, "future_steps", 1, 10**6)
        self.aggressive_speed = _speed_range(self.aggressive_speed, "aggressive_speed")
        self.normal_speed = _speed_range(self.normal_speed, "normal_speed")
        # A trial steps every dt for its duration; a hold, a normal leg (~0.6 m) and the
        # aggressive thrust (under MAX_REACH_M) take their own steps: bound them all.
        for what, span in (("aggressive_duration", self.aggressive_duration),
                           ("normal_duration", self.normal_duration),
                           ("aggressive_hold", self.aggressive_hold),
                           ("normal_speed", 1.875 * 0.6 / self.normal_speed[0]),
                           ("aggressive_speed", 1.875 * MAX_REACH_M / self.aggressive_speed[0])):
            if not span / self.dt <= MAX_TRIAL_STEPS:
                raise InvalidArgumentError(f"dt, {what}: {span / self.dt:.3g} steps of dt = {self.dt:g} s; expected "
                                           f"at most {MAX_TRIAL_STEPS}")


def _speed_range(v: object, name: str) -> tuple[float, float]:
    """Two speeds (m/s) 0 < low <= high, from which a trial draws its hand speed."""
    pair = tuple(v) if isinstance(v, (tuple, list, np.ndarray)) else ()
    if len(pair) != 2:
        raise InvalidArgumentError(f"{name}: expected two speeds (low, high) in m/s, got {v!r:.60}")
    lo, hi = finite_setting(pair[0], name, "> 0"), finite_setting(pair[1], name, "> 0")
    if lo > hi:
        raise InvalidArgumentError(f"{name}: expected low <= high, got ({lo}, {hi})")
    return (lo, hi)


WAYPOINTS = np.array(
    [
        [0.5, 0.5, -0.3, 0.0, -0.9, 0.0],
        [0.0, 0.6, 0.0, 0.0, -1.3, 0.0],
        [-0.5, 0.6, -0.1, 0.0, -1.2, 0.0],
        [0.0, 0.3, -0.5, 0.0, -0.5, 0.0],
    ]
)


@dataclass
class TrialResult:
    """One trial's outcome.

    ``min_distance`` is the contract measure: signed distance between the true human capsules
    (conservative envelopes, 5-15 cm radii) and the robot's collision capsules.
    ``min_skeleton_distance`` is the same minimum measured from the human's skeleton segments
    (the capsules' axes, i.e. the bones a skeleton tracker reports) to the robot's collision
    geometry: the envelope's padding is not counted. The book does not say which of these its
    "minimum distance between a human subject and the robot" is; both are reported.
    """

    collided: bool
    min_distance: float  # m, true human capsules vs robot over the trial
    steps: int
    min_skeleton_distance: float = float("inf")  # m, true skeleton segments vs robot


@dataclass
class TrialRecord:
    """What a trial saw, step by step (filled by :meth:`Scenario.trial`).

    ``truth`` and ``perceived`` hold the right hand's true and perceived (noisy, undelayed)
    positions, one per step; ``predictions`` holds (k0, mean (M, 3), covariance (3M, 3M)) per
    prediction, made from the perceived sample k0, its row m predicting step k0 + 1 + m.
    """

    truth: list = field(default_factory=list)
    perceived: list = field(default_factory=list)
    predictions: list = field(default_factory=list)

    def prediction_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Errors of the predictions against the *true* hand: (K, M, 3) errors and (K, M)
        squared Mahalanobis distances in each position's 3 × 3 covariance block, over the K
        predictions whose M steps all happened in the trial."""
        from hrc.prediction.calibration import block_distances

        errs, d2 = [], []
        for k0, mean, cov in self.predictions:
            m = len(mean)
            if k0 + m >= len(self.truth):
                continue
            errs.append(mean - np.asarray(self.truth[k0 + 1 : k0 + 1 + m]))
            d2.append(block_distances(cov, errs[-1]))
        if not errs:
            return np.zeros((0, 0, 3)), np.zeros((0, 0))
        return np.array(errs), np.array(d2)


class Scenario:
    """Runs trials of the §4.4.6 scenario for one robot."""

    def __init__(self, robot: Robot, config: Optional[ScenarioConfig] = None, predictor: Optional[HandPredictor] = None):
        instance(robot, Robot, "robot")
        instance(config, ScenarioConfig, "config", "a ScenarioConfig", optional=True)
        if predictor is not None and not callable(getattr(predictor, "predict", None)):
            raise InvalidArgumentError(f"predictor: expected an object with predict(history, dt) (a "
                                       f"HandPredictor) or None, got {type(predictor).__name__}")
        self.robot = robot
        self.cfg = config or ScenarioConfig()
        c = self.cfg
        self.model = HumanModel()
        self.predictor = predictor or ConstantVelocityPredictor(
            horizon=c.latency_steps + c.future_steps, noise=c.noise
        )
        self.ssa = SafetyController(robot, d_min=c.d_min, k_phi=c.k_phi, eta=c.eta, dt=c.dt)
        self._prediction: Optional[tuple] = None  # (index of the sample it was made from, mean, cov)
        self._record: Optional[TrialRecord] = None
        self.vmax = robot.limits["velocity"]

    # The efficiency controller: a P controller toward the current waypoint.
    def _u_ref(self, q: np.ndarray, goal: int) -> tuple[np.ndarray, int]:
        err = WAYPOINTS[goal] - q
        if np.max(np.abs(err)) < 0.03:
            goal = (goal + 1) % len(WAYPOINTS)
            err = WAYPOINTS[goal] - q
        u = self.cfg.gain * err
        top = np.max(np.abs(u))
        if top > self.cfg.nominal_speed:
            u *= self.cfg.nominal_speed / top
        return u, goal

    def _perceived(self, obs: list[dict], use_prediction: bool) -> tuple[Capsules, np.ndarray, np.ndarray]:
        """What the controller sees: capsules and their end-point velocities."""
        c = self.cfg
        seen = obs[-1 - c.latency_steps] if len(obs) > c.latency_steps else obs[0]
        caps = self.model.capsules(seen)
        n = len(caps)
        v0, v1 = np.zeros((n, 3)), np.zeros((n, 3))
        if not use_prediction:
            return caps, v0, v1
        k0 = max(0, len(obs) - 1 - c.latency_steps)
        if self._prediction is None or self._prediction[0] != k0:
            # Once per newly perceived sample: a stateful predictor (the chapter-4 one, which
            # adapts on each measurement) must see every sample exactly once.
            hist = np.array([o["hand_right"] for o in obs[max(0, k0 - 7): k0 + 1]])
            self._prediction = (k0, *self.predictor.predict(hist, c.dt))
            if self._record is not None:
                self._record.predictions.append(self._prediction)
        _, mean, cov = self._prediction
        return predicted_hand_capsules(caps, "forearm_right", mean, cov, k=c.k_sigma, dt=c.dt, velocity0=v0, velocity1=v1)

    def trial(self, rng: np.random.Generator, *, aggressive: bool, use_prediction: bool, use_safety: bool = True,
              record: Optional["TrialRecord"] = None) -> TrialResult:
        """One trial. The same ``rng`` state gives the same human with and without prediction.

        ``use_safety=False`` applies the efficiency command (clamped to the velocity limits)
        unmodified: the baseline that shows what the scenario's geometry alone gives.
        ``record`` (a fresh :class:`TrialRecord`) receives the right hand's true and perceived
        positions and every prediction made. With prediction, a predictor that has
        ``new_trial()`` is told the trial starts.
        """
        rng = generator(rng)
        c = self.cfg
        self._prediction = None
        self._record = record
        if use_prediction and hasattr(self.predictor, "new_trial"):
            self.predictor.new_trial()
        human = SimulatedHuman(base=np.array([rng.uniform(1.0, 1.1), rng.uniform(-0.1, 0.1), -0.2]))
        q = WAYPOINTS[int(rng.integers(len(WAYPOINTS)))].copy() + rng.normal(scale=0.05, size=6)
        goal = int(rng.integers(len(WAYPOINTS)))
        dq = np.zeros(6)
        hand = human.rest_hand()
        noise_rng = np.random.default_rng(rng.integers(2**63))
        duration = c.aggressive_duration if aggressive else c.normal_duration
        steps = int(round(duration / c.dt))
        if aggressive:
            peak = rng.uniform(*c.aggressive_speed)
            start = int(rng.integers(5, 25))  # the hand sets off after 0.1-0.5 s
            thrust_steps, thrust_to, retract_from = 1, hand.copy(), hand.copy()
        # Normal trials: legs (first step, end step, from, to); None is the rest position.
        plan: list[tuple[int, int, Optional[npt.NDArray[np.float64]], Optional[npt.NDArray[np.float64]]]] = []
        if not aggressive:
            # Reaches to parts in the shared area and back to rest.
            t0 = int(rng.integers(5, 30))
            while t0 < steps:
                target = np.array([rng.uniform(0.72, 0.85), rng.uniform(-0.35, 0.35), rng.uniform(0.0, 0.25)])
                speed = rng.uniform(*c.normal_speed)
                for a, b in ((None, target), (target, None)):
                    # Minimum-jerk peak speed is 1.875 x the mean speed over a ~0.6 m leg.
                    dur = max(int(round(1.875 * 0.6 / speed / c.dt)), 5)
                    plan.append((t0, t0 + dur, a, b))
                    t0 += dur + int(rng.integers(5, 20))
        obs: list[dict] = []
        min_d = min_skel = np.inf
        leg_start = hand.copy()
        for k in range(steps):
            # True human motion.
            if aggressive:
                if k == start:
                    # Aim at the end effector as it is at onset, 5 cm past it (to hit it).
                    ee = self.robot.fk(q)["flange"][:3, 3]
                    leg_start = hand.copy()
                    d = ee - hand
                    thrust_to = ee + d / max(np.linalg.norm(d), 1e-9) * 0.05
                    # Minimum-jerk peak speed = 1.875 x distance / duration.
                    thrust_steps = max(int(round(1.875 * np.linalg.norm(thrust_to - hand) / peak / c.dt)), 3)
                hold = int(round(c.aggressive_hold / c.dt))
                if start <= k < start + thrust_steps + hold:
                    s_phase = min((k - start + 1) / thrust_steps, 1.0)
                    hand = human.reach_hand(minimum_jerk(leg_start, thrust_to, s_phase))
                elif k >= start + thrust_steps + hold:
                    # Retract to rest, at the same pace.
                    if k == start + thrust_steps + hold:
                        retract_from = hand.copy()
                    s_phase = (k - start - thrust_steps - hold + 1) / thrust_steps
                    hand = human.reach_hand(minimum_jerk(retract_from, human.rest_hand(), s_phase))
            else:
                for k0, k1, p_from, p_to in plan:
                    if k0 <= k < k1:
                        if k == k0:
                            leg_start = hand.copy()
                        tgt = human.rest_hand() if p_to is None else p_to
                        hand = human.reach_hand(minimum_jerk(leg_start, tgt, (k - k0 + 1) / (k1 - k0)))
                        break
            truth = human.joints(hand)
            true_caps = self.model.capsules(truth)
            res = self.robot.distance(q, true_caps)
            d_true = res.min
            min_d = min(min_d, d_true)
            # Capsule distance + its radius = distance from its axis segment.
            min_skel = min(min_skel, float((res.matrix + true_caps.radius[None, :]).min()))
            if d_true <= 0.0:
                return TrialResult(True, min_d, k, min_skel)
            obs.append({j: p + noise_rng.normal(scale=c.noise, size=3) for j, p in truth.items()})
            if record is not None:
                record.truth.append(truth["hand_right"])
                record.perceived.append(obs[-1]["hand_right"])
            caps, v0, v1 = self._perceived(obs, use_prediction)
            u_ref, goal = self._u_ref(q, goal)
            if use_safety:
                u, _ = self.ssa.step(q, dq, u_ref, caps, v0, v1)
            else:
                u = np.clip(u_ref, -self.vmax, self.vmax)
            q = np.clip(q + u * c.dt, self.robot.limits["lower"], self.robot.limits["upper"])
            dq = u
        return TrialResult(False, float(min_d), steps, float(min_skel))
