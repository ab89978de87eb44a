"""A simulated person doing the desktop-assembly task, seen by a Kinect-like sensor (ch. 3).

The Kinect recordings of §3.3 are not public, so plan recognition is trained and tested on this
simulator. A trial is one plan of :mod:`hrc.sim.desktop_task` done by one :class:`Subject`;
every frame carries what the perception module of Fig. 1.2 gives the recognizer (21 finger
keypoints in the image, the 3D right-hand position, the objects' interaction points) and the
ground truth the subject would label (the action being done, hence its trajectory type and
object).

Motion per trajectory type:

- *fetching*: a sigma-lognormal reach [Plamondon 1995] to the object in the part area, a grasp,
  and a second lognormal stroke carrying it to its mount on the case;
- *receiving*: a lognormal reach to the robot's hand-over point with the palm turning up and a
  grasp;
- *screwing*: a short move to the part, then a small rotational oscillation of the wrist
  (pronation/supination with a screwdriver) at the part;
- *taping*: circles of the hand around the cable bundle (taping the cables) or small circles with
  snipping fingers at the tape's end (cutting the tape).

Each action also holds, at a subject-dependent rate, *random or transition movements* that
belong to no type (pauses, fidgeting, detours to a random place on the table): the footnote of
§3.3.5 names them as what pulled the online trajectory-type accuracy down. They keep the label
of the action they interrupt, as a subject's own labelling would.

Sensor model (Kinect v2 colour + body tracking, OpenPose-like hand keypoints): hand-position
noise white plus a slowly drifting bias (millimetres), keypoint pixel noise, rare keypoint
outliers, integer pixel coordinates (the book's w in N^42), and short bursts of lost hand
(NaN keypoints and position).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from hrc._arrays import finite_setting, generator, instance, real_array, real_number

from hrc.sim.desktop_task import HUMAN_ACTIONS, OBJECTS, TRAJECTORY_TYPES, plans
from hrc.sim.hand import keypoints_world, rotation_rpy
from hrc.sim.workcell import WorkCell, default_workcell

#: Motion kinds of a frame (for analysis; the label is always the action's).
KIND_TYPE, KIND_TRANSITION, KIND_RANDOM = 0, 1, 2


#: Largest log-time spread ``sigma`` and log-time delay ``|mu|`` of a lognormal stroke (a
#: human stroke's sigma is 0.1-0.5, its mu a few units; a sigma of 1e200 overflowed sigma**2).
MAX_SIGMA, MAX_ABS_MU = 10.0, 100.0


def _stroke(t: Any, mu: Any, sigma: Any, distance: Any = 1.0) -> tuple[np.ndarray, float, float, float]:
    """The arguments of :func:`lognormal_displacement` and :func:`lognormal_speed`, checked."""
    from hrc import InvalidArgumentError, NonFiniteError

    a = real_array(t, "t")
    if not np.isfinite(a).all():
        raise NonFiniteError("t: expected finite times after the stroke's onset (s)")
    v = [real_number(x, what) for x, what in ((mu, "mu"), (sigma, "sigma"), (distance, "distance"))]
    if not all(math.isfinite(x) for x in v):
        raise InvalidArgumentError(f"mu, sigma, distance must be finite, got {v[0]}, {v[1]}, {v[2]}")
    if not v[1] > 0:
        raise InvalidArgumentError(f"sigma: expected a positive log-time spread, got {v[1]}")
    if v[1] > MAX_SIGMA:
        raise InvalidArgumentError(f"sigma: expected a log-time spread of at most {MAX_SIGMA:g}, got {v[1]}")
    if not abs(v[0]) <= MAX_ABS_MU:
        raise InvalidArgumentError(f"mu: expected a log-time delay in [-{MAX_ABS_MU:g}, {MAX_ABS_MU:g}], got {v[0]}")
    return a, v[0], v[1], v[2]


def lognormal_displacement(t: npt.ArrayLike, mu: float, sigma: float) -> np.ndarray:
    """Fraction of the stroke done at time ``t`` after onset: the lognormal CDF.

    The speed of a sigma-lognormal stroke is |v(t)| = D / (sigma sqrt(2 pi) t)
    exp(-(ln t - mu)^2 / (2 sigma^2)) (eq. 5.1 with t0 = 0); its integral is
    D Phi((ln t - mu) / sigma).

    Raises
    ------
    hrc.ShapeError
        ``t`` not real numbers (complex, text, ragged or masked values), ``mu`` or ``sigma``
        not one real number.
    hrc.NonFiniteError
        A time that is not finite (NaN read as before the onset: 0).
    hrc.InvalidArgumentError
        ``mu`` or ``sigma`` not finite, ``sigma`` not in (0, MAX_SIGMA], ``|mu|`` above
        MAX_ABS_MU.
    """
    t, mu, sigma, _ = _stroke(t, mu, sigma)
    out = np.zeros_like(t)
    pos = t > 0
    z = (np.log(t[pos]) - mu) / (sigma * math.sqrt(2.0))
    # otypes: without it, vectorize refuses an empty z (every t <= 0, or no t at all)
    out[pos] = 0.5 * (1.0 + np.vectorize(math.erf, otypes=[float])(z))
    return out


def lognormal_speed(t: npt.ArrayLike, distance: float, mu: float, sigma: float) -> np.ndarray:
    """Speed profile |v(t)| of a sigma-lognormal stroke of length ``distance`` (m/s).

    Raises
    ------
    hrc.HrcError
        As :func:`lognormal_displacement`, and for a ``distance`` that is not one finite real
        number.
    """
    t, mu, sigma, distance = _stroke(t, mu, sigma, distance)
    out = np.zeros_like(t)
    pos = t > 0
    tp = t[pos]
    out[pos] = (
        distance
        / (sigma * math.sqrt(2.0 * math.pi) * tp)
        * np.exp(-((np.log(tp) - mu) ** 2) / (2.0 * sigma**2))
    )
    return out


@dataclass(frozen=True)
class Subject:
    """How one simulated person moves (all parameters differ between subjects).

    Attributes
    ----------
    name
        Label for reports.
    tempo
        Duration scale of every movement (> 1 slower).
    sigma
        Log-time spread of the lognormal strokes (0.2-0.4 for adults' reaches).
    curvature
        Sideways bulge of a reach as a fraction of its length (signed).
    lift
        Peak height a reach rises above the straight line (m).
    screw_amplitude, screw_frequency
        Wrist oscillation while screwing (rad, Hz).
    tape_radius, tape_frequency
        Circle radius and rate of the taping hand (m, Hz).
    hand_scale
        Hand size relative to the model hand.
    distraction
        Expected number of random/transition episodes per action.
    distraction_duration
        Mean duration of such an episode (s).
    position_noise
        Std of the white noise on the measured hand position (m per axis).
    keypoint_noise
        Std of the keypoint pixel noise (px).
    dropout
        Probability per frame that a burst of lost-hand frames starts.
    """

    name: str
    tempo: float = 1.0
    sigma: float = 0.3
    curvature: float = 0.08
    lift: float = 0.06
    screw_amplitude: float = 0.6
    screw_frequency: float = 1.5
    tape_radius: float = 0.05
    tape_frequency: float = 1.0
    hand_scale: float = 1.0
    distraction: float = 0.8
    distraction_duration: float = 1.3
    position_noise: float = 0.004
    keypoint_noise: float = 2.0
    dropout: float = 0.004

    def __post_init__(self) -> None:
        """Checks a hand-built subject as :func:`sample_subject` draws one: each parameter a
        finite number on its side of zero (a negative tempo failed as "math domain error", a
        negative noise as numpy's "scale < 0", a dropout of 2 ran as if it were 1).

        Raises
        ------
        hrc.InvalidArgumentError
            ``name`` not a str; a parameter not finite or outside its range.
        hrc.ShapeError
            A parameter that is not one real number (a bool, text).
        """
        _check_name(self.name)
        for what, bound in _SUBJECT_BOUNDS.items():
            # frozen: store the checked float (a numpy scalar or an int given) in place
            object.__setattr__(self, what, finite_setting(getattr(self, what), f"Subject.{what}", bound))


# The range of each Subject parameter (None: any finite number, e.g. a signed curvature).
_SUBJECT_BOUNDS = {
    "tempo": "> 0", "sigma": "> 0", "curvature": None, "lift": None, "screw_amplitude": ">= 0",
    "screw_frequency": ">= 0", "tape_radius": ">= 0", "tape_frequency": ">= 0", "hand_scale": "> 0",
    "distraction": ">= 0", "distraction_duration": "> 0", "position_noise": ">= 0",
    "keypoint_noise": ">= 0", "dropout": "in [0, 1]",
}


def _check_name(name: Any) -> None:
    """Raise ``hrc.InvalidArgumentError`` unless the subject's ``name`` is a str."""
    if not isinstance(name, str):
        from hrc import InvalidArgumentError

        raise InvalidArgumentError(f"name: expected a str (the subject's label), got {type(name).__name__}")


def sample_subject(rng: np.random.Generator, name: str = "subject") -> Subject:
    """Draw a subject from the population the experiments use (documented ranges).

    Every parameter is uniform on its range. ``distraction`` (random or transition episodes
    per action) is drawn from [0.5, 1.0]: the §3.3.5 footnote says every experiment had "a
    lot of random or transition movements", and Table 3.2's best subject is at 87.9 % TT,
    i.e. no subject was nearly free of them; the earlier range [0.2, 1.0] let a subject make
    one episode every five actions (in our runs such subjects reached 88-91 % TT). The
    episodes of a trial stay random (Poisson, see ``maybe_distract``), so subjects with the
    same rate still differ from trial to trial.

    Raises
    ------
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator, ``name`` not a str.
    """
    generator(rng)
    _check_name(name)
    return Subject(
        name=name,
        tempo=float(rng.uniform(0.8, 1.25)),
        sigma=float(rng.uniform(0.2, 0.4)),
        curvature=float(rng.uniform(0.03, 0.15) * rng.choice([-1.0, 1.0])),
        lift=float(rng.uniform(0.03, 0.10)),
        screw_amplitude=float(rng.uniform(0.4, 0.8)),
        screw_frequency=float(rng.uniform(1.0, 2.0)),
        tape_radius=float(rng.uniform(0.035, 0.06)),
        tape_frequency=float(rng.uniform(0.7, 1.3)),
        hand_scale=float(rng.uniform(0.9, 1.1)),
        distraction=float(rng.uniform(0.5, 1.0)),
        distraction_duration=float(rng.uniform(0.8, 1.8)),
        position_noise=float(rng.uniform(0.003, 0.006)),
        keypoint_noise=float(rng.uniform(1.5, 3.0)),
        dropout=float(rng.uniform(0.001, 0.006)),
    )


@dataclass
class Trial:
    """One simulated trial: what the sensor saw and what the subject did, per frame.

    Attributes
    ----------
    plan
        The plan done.
    actions
        Its action ids (H1-H9) in order.
    t
        (T,) time stamps (s).
    keypoints
        (T, 21, 2) measured keypoints in the image (integer-valued pixels; NaN when lost).
    hand
        (T, 3) measured right-hand position in the world frame (m; NaN when lost).
    objects
        (T, n_o, 3) interaction points of :data:`OBJECTS` (m).
    step
        (T,) index into ``actions`` of the action being done.
    kind
        (T,) KIND_TYPE, KIND_TRANSITION or KIND_RANDOM.
    true_hand
        (T, 3) noise-free hand position (m).
    """

    plan: str
    actions: tuple[str, ...]
    t: np.ndarray
    keypoints: np.ndarray
    hand: np.ndarray
    objects: np.ndarray
    step: np.ndarray
    kind: np.ndarray
    true_hand: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def type_index(self) -> np.ndarray:
        """(T,) true trajectory-type index (into :data:`TRAJECTORY_TYPES`)."""
        lut = np.array(
            [TRAJECTORY_TYPES.index(HUMAN_ACTIONS[a].trajectory_type) for a in self.actions]
        )
        return lut[self.step]

    @property
    def object_index(self) -> np.ndarray:
        """(T,) true object index (into :data:`OBJECTS`)."""
        lut = np.array([OBJECTS.index(HUMAN_ACTIONS[a].obj) for a in self.actions])
        return lut[self.step]

    @property
    def valid(self) -> np.ndarray:
        """(T,) frames where the sensor saw the hand."""
        return np.isfinite(self.hand).all(axis=1) & np.isfinite(self.keypoints).all(axis=(1, 2))

    def training_pair(self) -> tuple[np.ndarray, np.ndarray]:
        """The LSTM's inputs and targets of this trial: features (T', 45) of the frames where
        the hand was seen (:func:`hrc.recognition.sequence_features`) and their true
        trajectory-type indices (T',)."""
        from hrc.recognition import sequence_features

        features, valid = sequence_features(self.keypoints, self.hand, self.t)
        return features, self.type_index[valid]

    def action_onsets(self, speed_threshold: float = 0.05) -> np.ndarray:
        """(n_actions,) frame at which each action's own movement visibly begins.

        An action's frames may open with rest or random movements (the trial's opening rest,
        the §3.3.5 footnote's movements of no type): they carry the action's label but show
        nothing of it. The onset is the first frame after the last random frame that precedes
        the action's first frame of its own motion (KIND_TYPE) at which the noise-free hand
        moves faster than ``speed_threshold`` (m/s): the start of the reach (or of the move to
        the part or the cables) that begins the action.

        Raises
        ------
        hrc.ShapeError
            ``speed_threshold`` not one real number (a bool, text, an array).
        hrc.InvalidArgumentError
            ``speed_threshold`` not finite or negative.
        """
        speed_threshold = finite_setting(speed_threshold, "speed_threshold", ">= 0")
        dt = float(self.t[1] - self.t[0]) if len(self) > 1 else 1.0
        speed = np.r_[0.0, np.linalg.norm(np.diff(self.true_hand, axis=0), axis=1) / dt]
        out = np.zeros(len(self.actions), dtype=int)
        for i in range(len(self.actions)):
            idx = np.flatnonzero(self.step == i)
            if len(idx) == 0:  # cannot happen for a simulated trial; keep the order sane
                out[i] = out[i - 1] if i else 0
                continue
            typed = np.flatnonzero(self.kind[idx] == KIND_TYPE)
            first = typed[0] if len(typed) else len(idx) - 1
            rnd = np.flatnonzero(self.kind[idx[:first]] == KIND_RANDOM)
            start = rnd[-1] + 1 if len(rnd) else 0
            moving = np.flatnonzero(speed[idx[start:]] > speed_threshold)
            out[i] = int(idx[start + (moving[0] if len(moving) else 0)])
        return out

    def begun(self) -> np.ndarray:
        """(T,) number of actions the subject has visibly begun at each frame.

        Action i counts from its :meth:`action_onsets` frame on; before the first onset it is
        0 (nothing done yet).
        """
        on = self.action_onsets()
        k = np.arange(len(self))
        return (k[:, None] >= on[None, :]).sum(axis=1)

    def plan_labels(self, reading: str = "visible") -> list[frozenset[str]]:
        """Per frame, the set of plans a labeller counts as correct (§3.3.3).

        §3.3.3 (dissertation line 511): "plan recognition takes place at every time step, and
        there might be multiple plan labels in the early phase. As long as the estimate is one
        of the labels, it is regarded as correct." The labels of a frame are the plans of the
        library whose action sequence begins with what the subject has done so far:

        - ``"visible"``: the actions *visibly begun* (:meth:`begun`): before the movement that
          begins a subtask (the opening rest, random movements ahead of its first action) the
          subject is not yet committed to it, so every plan consistent with the earlier
          actions is a label (all six before the first reach of the trial);
        - ``"step"``: the actions up to and including the one the frame belongs to (its
          leading rest and random movements already carry its label).

        Built from the ground-truth action sequence and the plan library only (never from an
        estimate).

        Raises
        ------
        hrc.UnknownNameError
            Unknown ``reading`` (or not a str: an array was numpy's ambiguous truth value).
        """
        from hrc import UnknownNameError
        from hrc.sim.desktop_task import consistent_plans

        if not isinstance(reading, str):
            raise UnknownNameError(f"reading: expected 'visible' or 'step' (a str), got {type(reading).__name__}")
        if reading == "visible":
            done = self.begun()
        elif reading == "step":
            done = self.step + 1
        else:
            raise UnknownNameError(f"unknown reading '{reading}'; expected 'visible' or 'step'")
        table = [frozenset(consistent_plans(self.actions[:i])) for i in
                 range(len(self.actions) + 1)]
        return [table[int(i)] for i in done]


@dataclass
class _Track:
    """Noise-free per-frame motion being built."""

    dt: float
    pos: list = field(default_factory=list)
    roll: list = field(default_factory=list)
    pitch: list = field(default_factory=list)
    yaw: list = field(default_factory=list)
    grip: list = field(default_factory=list)
    step: list = field(default_factory=list)
    kind: list = field(default_factory=list)
    objects: list = field(default_factory=list)

    def add(self, pos, roll, pitch, yaw, grip, step, kind, objects) -> None:
        n = pos.shape[0]
        self.pos.append(pos)
        for lst, v in ((self.roll, roll), (self.pitch, pitch), (self.yaw, yaw), (self.grip, grip)):
            lst.append(np.broadcast_to(np.asarray(v, float), (n,)).copy())
        self.step.append(np.full(n, step))
        self.kind.append(np.full(n, kind))
        self.objects.append(np.broadcast_to(objects, (n,) + objects.shape).copy())

    @property
    def last(self) -> tuple[np.ndarray, float, float, float, float]:
        return (self.pos[-1][-1], self.roll[-1][-1], self.pitch[-1][-1], self.yaw[-1][-1],
                self.grip[-1][-1])


class _Simulator:
    def __init__(self, subject: Subject, cell: WorkCell, rng: np.random.Generator, fps: float):
        self.s = subject
        self.cell = cell
        self.rng = rng
        self.track = _Track(dt=1.0 / fps)
        self.acted: dict[str, bool] = {}
        self.delivered: dict[str, bool] = {}
        self.step_index = 0

    # ---------------------------------------------------------------- helpers
    def n(self, seconds: float) -> int:
        return max(2, int(round(seconds / self.track.dt)))

    def objects_now(self) -> np.ndarray:
        return self.cell.object_positions(self.acted, self.delivered)

    def _blend(self, a: float, b: float, n: int) -> np.ndarray:
        x = np.linspace(0.0, 1.0, n)
        return a + (b - a) * (3 * x**2 - 2 * x**3)

    def reach(self, target: np.ndarray, kind: int, *, roll=None, pitch=None, grip=None,
              jitter: float = 0.01) -> None:
        """A sigma-lognormal stroke from the current hand position to ``target``."""
        s, rng = self.s, self.rng
        p0, r0, pi0, y0, g0 = self.track.last
        target = np.asarray(target, float) + rng.normal(0.0, jitter, 3)
        d = target - p0
        dist = float(np.linalg.norm(d))
        # Fitts-like duration: longer strokes take longer; the subject's tempo scales all.
        duration = s.tempo * (0.45 + 0.9 * math.sqrt(max(dist, 1e-3))) * rng.uniform(0.9, 1.1)
        n = self.n(duration)
        t = np.arange(1, n + 1) * self.track.dt
        sigma = s.sigma * rng.uniform(0.9, 1.1)
        mu = math.log(duration) - 2.5 * sigma  # the stroke is ~99 % done by the end
        frac = lognormal_displacement(t, mu, sigma)
        frac = frac / frac[-1]
        horiz = np.array([-d[1], d[0], 0.0])
        hn = np.linalg.norm(horiz)
        side = horiz / hn if hn > 1e-9 else np.zeros(3)
        bump = np.sin(np.pi * frac)[:, None]
        pos = p0 + frac[:, None] * d + bump * (s.curvature * dist * side + s.lift * min(1.0, dist / 0.3) * np.array([0, 0, 1.0]))
        heading = math.atan2(d[1], d[0]) if dist > 0.05 else y0
        # Unwrap the heading change to the short way round.
        dy = (heading - y0 + math.pi) % (2 * math.pi) - math.pi
        yaw = y0 + dy * np.clip(frac * 1.5, 0, 1)
        roll_t = r0 if roll is None else r0 + (roll - r0) * frac
        pitch_t = pi0 if pitch is None else pi0 + (pitch - pi0) * frac
        if grip is None:
            grip_t = g0 + (0.15 - g0) * np.clip(frac * 2, 0, 1)  # the hand opens on the way
        else:
            grip_t = g0 + (grip - g0) * frac
        self.track.add(pos, roll_t, pitch_t, yaw, grip_t, self.step_index, kind,
                       self.objects_now())

    def hold(self, seconds: float, kind: int, *, grip=None, tremor: float = 0.002) -> None:
        p0, r0, pi0, y0, g0 = self.track.last
        n = self.n(seconds)
        pos = p0 + np.cumsum(self.rng.normal(0, tremor / 3, (n, 3)), axis=0)
        g = np.full(n, g0) if grip is None else self._blend(g0, grip, n)
        self.track.add(pos, r0, pi0, y0, g, self.step_index, kind, self.objects_now())

    # ---------------------------------------------------------------- no-type movements
    def random_episode(self) -> None:
        """A movement that belongs to no trajectory type (§3.3.5 footnote)."""
        rng, s = self.rng, self.s
        seconds = float(rng.gamma(4.0, s.distraction_duration / 4.0))
        choice = rng.choice(3, p=[0.35, 0.35, 0.30])
        p0, r0, pi0, y0, g0 = self.track.last
        if choice == 0:  # idle: still hand, fingers fidgeting
            n = self.n(seconds)
            pos = p0 + np.cumsum(rng.normal(0, 0.001, (n, 3)), axis=0)
            g = np.clip(g0 + 0.2 * np.sin(np.linspace(0, rng.uniform(2, 8), n)), 0, 1)
            self.track.add(pos, r0, pi0, y0, g, self.step_index, KIND_RANDOM,
                           self.objects_now())
        elif choice == 1:  # fidgeting: smooth random wandering of hand and wrist
            n = self.n(seconds)
            tt = np.arange(n) * self.track.dt
            off = np.zeros((n, 3))
            rollw = np.zeros(n)
            for _ in range(3):
                f = rng.uniform(0.3, 1.2)
                ph = rng.uniform(0, 2 * np.pi, 3)
                amp = rng.uniform(0.01, 0.04, 3)
                off += amp * (np.sin(2 * np.pi * f * tt[:, None] + ph) - np.sin(ph))
                rollw += rng.uniform(0.05, 0.3) * np.sin(2 * np.pi * f * tt + ph[0])
            g = np.clip(g0 + 0.15 * np.sin(2 * np.pi * rng.uniform(0.2, 1) * tt), 0, 1)
            self.track.add(p0 + off, r0 + rollw, pi0, y0, g, self.step_index, KIND_RANDOM,
                           self.objects_now())
        else:  # a detour: reach to a random place on the table and come back
            target = np.array([rng.uniform(0.0, 0.6), rng.uniform(-0.4, 0.4),
                               rng.uniform(0.05, 0.25)])
            self.reach(target, KIND_RANDOM, grip=float(rng.uniform(0.2, 0.6)))
            self.hold(rng.uniform(0.1, 0.5), KIND_RANDOM)
            self.reach(p0, KIND_RANDOM, grip=g0)

    def maybe_distract(self) -> None:
        for _ in range(self.rng.poisson(self.s.distraction / 2.0)):
            self.random_episode()

    # ---------------------------------------------------------------- trajectory types
    def fetching(self, obj: str) -> None:
        self.reach(self.cell.pickup[obj], KIND_TYPE, roll=0.0, pitch=0.6)
        self.hold(self.rng.uniform(0.25, 0.5), KIND_TYPE, grip=0.75)
        self.acted[obj] = True
        self.reach(self.cell.work[obj] + np.array([0, 0, 0.04]), KIND_TYPE, pitch=0.3, grip=0.75)
        self.hold(self.rng.uniform(0.2, 0.4), KIND_TYPE, grip=0.3)

    def receiving(self, tool: str) -> None:
        self.delivered[tool] = True
        self.reach(self.cell.handover, KIND_TYPE, roll=1.3, pitch=-0.1, grip=0.1)
        self.hold(self.rng.uniform(0.3, 0.6), KIND_TYPE, grip=0.7)
        self.delivered[tool] = False
        self.acted[tool] = True

    def screwing(self, obj: str) -> None:
        s, rng = self.s, self.rng
        base = self.cell.work[obj] + np.array([0.0, 0.0, 0.10])  # hand above the screw
        self.reach(base, KIND_TRANSITION, roll=0.2, pitch=1.0, grip=0.85)
        for _ in range(rng.integers(2, 4)):  # a few screws, a short regrip between them
            seconds = s.tempo * rng.uniform(1.2, 2.0)
            n = self.n(seconds)
            tt = np.arange(n) * self.track.dt
            f = s.screw_frequency * rng.uniform(0.9, 1.1)
            p0, r0, pi0, y0, g0 = self.track.last
            roll = r0 + s.screw_amplitude * np.sin(2 * np.pi * f * tt)
            wob = 0.006 * np.stack([np.sin(2 * np.pi * f * tt), np.cos(2 * np.pi * f * tt) - 1,
                                    -0.5 * np.abs(np.sin(np.pi * f * tt))], axis=1)
            push = np.linspace(0, -0.01, n)[:, None] * np.array([0, 0, 1.0])
            self.track.add(p0 + wob + push, roll, pi0, y0,
                           np.clip(g0 + 0.05 * np.sin(2 * np.pi * f * tt), 0, 1),
                           self.step_index, KIND_TYPE, self.objects_now())
            self.hold(rng.uniform(0.1, 0.3), KIND_TYPE)

    def taping(self, obj: str) -> None:
        s, rng = self.s, self.rng
        centre = self.cell.work[obj]
        axis = self.cell.cable_axis / np.linalg.norm(self.cell.cable_axis)
        e1 = np.cross(axis, [0.0, 0.0, 1.0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        cutting = obj == "tape"
        r = s.tape_radius * (0.6 if cutting else 1.0) * rng.uniform(0.9, 1.1)
        self.reach(centre + r * e1, KIND_TRANSITION, roll=0.6, pitch=0.3, grip=0.5)
        seconds = s.tempo * (rng.uniform(1.5, 2.5) if cutting else rng.uniform(3.0, 4.5))
        n = self.n(seconds)
        tt = np.arange(n) * self.track.dt
        f = s.tape_frequency * rng.uniform(0.9, 1.1) * (1.3 if cutting else 1.0)
        phi = 2 * np.pi * f * tt
        pos = centre + r * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2)
        pos = pos + np.linspace(0, 0.03, n)[:, None] * axis  # the tape advances along the bundle
        _, r0, pi0, y0, g0 = self.track.last
        grip = 0.5 + (0.3 * np.sin(2 * np.pi * 2.2 * tt) if cutting else 0.05 * np.sin(phi))
        self.track.add(pos, r0 + 0.3 * np.sin(phi), pi0, y0, grip, self.step_index,
                       KIND_TYPE, self.objects_now())

    def act(self, action_id: str) -> None:
        a = HUMAN_ACTIONS[action_id]
        self.maybe_distract()
        getattr(self, a.trajectory_type)(a.obj)
        self.maybe_distract()


def _sensor(trial_pos, rotation, grip, subject: Subject, cell: WorkCell,
            rng: np.random.Generator, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Kinect-like measurements of the hand position and the 2D keypoints."""
    n = trial_pos.shape[0]
    # Hand joint: white noise plus a slow bias (first-order drift, ~1 s correlation).
    a = math.exp(-dt / 1.0)
    bias = np.zeros((n, 3))
    drive = rng.normal(0.0, subject.position_noise * math.sqrt(1 - a * a), (n, 3))
    for k in range(1, n):
        bias[k] = a * bias[k - 1] + drive[k]
    hand = trial_pos + bias + rng.normal(0.0, subject.position_noise, (n, 3))
    kp3 = keypoints_world(trial_pos, rotation, grip, subject.hand_scale)
    kp = cell.camera.project(kp3)
    kp = kp + rng.normal(0.0, subject.keypoint_noise, kp.shape)
    outlier = rng.random(kp.shape[:2]) < 0.005
    kp[outlier] += rng.normal(0.0, 25.0, (int(outlier.sum()), 2))
    kp = np.round(kp)
    # Lost hand: short bursts where neither the keypoints nor the hand joint are reported.
    lost = np.zeros(n, dtype=bool)
    for first in np.flatnonzero(rng.random(n) < subject.dropout):
        lost[first : first + int(rng.integers(2, 9))] = True
    lost[0] = False
    hand[lost] = np.nan
    kp[lost] = np.nan
    return hand, kp


def check_fps(fps: Any) -> float:
    """``fps`` as a float: a frame rate in [20, 30] Hz, a Kinect's body-tracking rate.

    Raises
    ------
    hrc.ShapeError
        ``fps`` not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``fps`` outside [20, 30] (or NaN).
    """
    from hrc import InvalidArgumentError

    v = finite_setting(fps, "fps")
    if not (20.0 <= v <= 30.0):
        raise InvalidArgumentError(f"fps must lie in [20, 30] Hz (a Kinect's rate), got {v}")
    return v


def simulate_trial(
    plan: str,
    subject: Subject,
    rng: np.random.Generator,
    *,
    cell: WorkCell | None = None,
    fps: float = 30.0,
) -> Trial:
    """Simulate ``subject`` doing ``plan`` once.

    Parameters
    ----------
    plan
        A plan name of :func:`hrc.sim.desktop_task.plans`.
    subject
        The person.
    rng
        Random stream (the whole trial is a function of it).
    cell
        Work-cell layout (default: :func:`default_workcell`).
    fps
        Frame rate, 20-30 Hz as a Kinect's body tracking.

    Raises
    ------
    hrc.UnknownNameError
        Unknown plan (or not a str).
    hrc.ShapeError
        ``fps`` not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``fps`` outside [20, 30]; ``subject`` not a :class:`Subject`, ``rng`` not a numpy
        Generator, ``cell`` not a :class:`~hrc.sim.workcell.WorkCell` (or None).
    """
    from hrc import UnknownNameError

    table = plans()
    if not isinstance(plan, str) or plan not in table:
        raise UnknownNameError(f"plan: unknown plan {plan!r}; expected one of: " + ", ".join(table))
    instance(subject, Subject, "subject", "an hrc.sim.human.Subject")
    generator(rng)
    instance(cell, WorkCell, "cell", "an hrc.sim.workcell.WorkCell", optional=True)
    fps = check_fps(fps)
    cell = cell or default_workcell()
    sim = _Simulator(subject, cell, rng, fps)
    sim.track.add(cell.rest[None, :], 0.0, 0.2, 0.0, 0.3, 0, KIND_TRANSITION,
                  sim.objects_now())
    sim.hold(rng.uniform(0.3, 0.8), KIND_TRANSITION)
    actions = table[plan]
    for i, a in enumerate(actions):
        sim.step_index = i
        sim.act(a)
    sim.reach(cell.rest, KIND_TRANSITION, roll=0.0, pitch=0.2, grip=0.3)
    tr = sim.track
    pos = np.concatenate(tr.pos)
    rot = rotation_rpy(np.concatenate(tr.roll), np.concatenate(tr.pitch), np.concatenate(tr.yaw))
    grip = np.concatenate(tr.grip)
    hand, kp = _sensor(pos, rot, grip, subject, cell, rng, tr.dt)
    n = pos.shape[0]
    return Trial(
        plan=plan,
        actions=actions,
        t=np.arange(n) * tr.dt,
        keypoints=kp,
        hand=hand,
        objects=np.concatenate(tr.objects),
        step=np.concatenate(tr.step),
        kind=np.concatenate(tr.kind),
        true_hand=pos,
    )
