"""Simulated reaching motions for chapter 5, and the real reach-to-grasp recordings.

A simulated action moves the hand from a start to a goal with a three-lognormal velocity per
axis (eq. 5.1): a primary stroke carrying most of the displacement and two later, smaller
corrective strokes, their timing shared across axes up to a small jitter. Trial-to-trial
variability: start and goal (±1 cm), stroke timing, speed and the split of the displacement;
sensor noise: Gaussian on every position sample. The ground-truth end of an action is the
stable zero crossing of its noise-free speed at 5 % of its peak speed ([END_FRACTION], the
reading of §5.4.5 documented there), the rule the predictor applies to its adapted model's
peak (``threshold_fraction`` of :class:`hrc.LognormalAdapter`).

The computer-assembly task (§5.4.1): subtasks "CPU fan", then "memory" or "system fan" (two
plans), each done by reach (hand to part), obtain (part to the computer case), install (a short
motion at the mounting point).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np
import numpy.typing as npt

from hrc._arrays import MAX_COORDINATE, check_magnitude, count, finite_position, generator, integer, setting
from hrc._core import (
    FileReadError,
    HrcError,
    InvalidArgumentError,
    SigmaLognormal,
    UnknownNameError,
)

#: Part and case positions of the work cell (m), §5.4.1.
LAYOUT: dict[str, np.ndarray] = {
    "home": np.array([0.00, -0.30, 0.10]),
    "cpu_fan": np.array([0.35, 0.10, 0.05]),
    "memory": np.array([-0.30, 0.15, 0.05]),
    "system_fan": np.array([0.10, 0.40, 0.08]),
    "case_cpu_fan": np.array([0.05, 0.05, 0.20]),
    "case_memory": np.array([-0.05, 0.08, 0.22]),
    "case_system_fan": np.array([0.00, 0.15, 0.25]),
}

#: Sample rate of the simulated sensor (Hz; a Kinect body stream, §5.5 D3).
RATE = 30.0
#: Standard deviation of the sensor noise per axis (m).
NOISE = 1e-3
#: Stable-zero-crossing threshold (m/s) of the paper, §5.4.5 (kept for reference).
THRESHOLD = 1e-4
#: An action ends when its speed falls below this fraction of its peak speed for good.
#: Reading of §5.4.5's 0.1 mm/s: at 1 mm sensor noise the finite-difference velocity noise is
#: ~40 mm/s per sample (~6 mm/s even in the 42-trial mean), so a 0.1 mm/s crossing lies in a
#: tail no data can observe: it is set by the model's extrapolated tail alone (the offline fit
#: put it 26 % after the training mean). 5 % of the peak is the rule the real reach-to-grasp
#: recordings' onsets are segmented by; truth (each trial's own peak) and prediction (the
#: adapted model's peak) both use it.
END_FRACTION = 0.05

#: Longest span (s) of the 1 ms grids of :func:`peak_speed` and :func:`final_time` (a reach
#: lasts about a second; 600 s is 6·10^5 grid points).
MAX_T_MAX = 600.0
#: Highest sensor rate (Hz) :func:`simulate_action` samples at.
MAX_RATE = 10_000.0
#: Most samples of one :func:`noisy_axis_profile` (a fitting benchmark uses tens).
MAX_PROFILE_SAMPLES = 10**6


def _number(v: object, what: str, *, positive: bool, unit: str) -> float:
    """A setting: one finite real number (not a bool, text or an array), > 0 or >= 0."""
    f = setting(v, what)
    if not (np.isfinite(f) and (f > 0 if positive else f >= 0)):
        raise InvalidArgumentError(f"{what}: expected a finite number {'> 0' if positive else '>= 0'} ({unit}), got {f}")
    return f


def _three_axis(model: object) -> SigmaLognormal:
    if not isinstance(model, SigmaLognormal) or model.n_axes != 3:
        raise HrcError(f"model: expected a three-axis hrc.SigmaLognormal, got {type(model).__name__}"
                       + (f" of {model.n_axes} axes" if isinstance(model, SigmaLognormal) else ""))
    return model


def _t_max(t_max: object) -> float:
    t = _number(t_max, "t_max", positive=True, unit="s")
    if t > MAX_T_MAX:
        raise InvalidArgumentError(f"t_max: expected at most {MAX_T_MAX:g} s (a 1 ms grid), got {t}")
    return t


def _point(x: npt.ArrayLike, what: str) -> np.ndarray:
    """A position (3,) m as float64: real, finite, within MAX_COORDINATE."""
    a = finite_position(x, what)
    check_magnitude(a, MAX_COORDINATE, what, "m")
    return a


def peak_speed(model: SigmaLognormal, t_max: float = 10.0) -> float:
    """The largest speed of a three-axis ``model`` on a 1 ms grid over [0, ``t_max``) (m/s).

    Raises
    ------
    hrc.HrcError
        ``model`` not a three-axis :class:`hrc.SigmaLognormal`.
    hrc.ShapeError, hrc.InvalidArgumentError
        ``t_max`` not one real number (a bool, text, an array), or not in (0, MAX_T_MAX] s.
    """
    model, t_max = _three_axis(model), _t_max(t_max)
    grid = np.arange(0.0, t_max, 1e-3)
    return float(np.linalg.norm(model.evaluate(grid), axis=1).max())


def end_threshold(model: SigmaLognormal) -> float:
    """The speed (m/s) below which an action of ``model`` has ended: ``END_FRACTION`` × peak.

    Raises
    ------
    hrc.HrcError
        ``model`` not a three-axis :class:`hrc.SigmaLognormal`.
    """
    return END_FRACTION * peak_speed(model)


@dataclass
class Trial:
    """One observed action: times (T,) from the action start, positions (T, 3)."""

    t: np.ndarray
    x: np.ndarray
    x_true: np.ndarray
    start: np.ndarray
    goal: np.ndarray
    duration: float
    model: Optional[SigmaLognormal]  # the generating model; None for a recorded trial

    @property
    def velocity(self) -> np.ndarray:
        """Finite-difference velocity (T, 3) of the observed positions (central, one-sided ends)."""
        return np.gradient(self.x, self.t, axis=0)


def _stroke_params(rng: np.random.Generator, d: np.ndarray, speed: float) -> np.ndarray:
    """(3, 3, 4) parameters: axis × stroke × (D, t0, mu, sigma) for displacement ``d``.

    Three strokes that all begin just before the action's t = 0 (so the model is exactly
    representable by a fit whose t0 precede the first sample) and peak at about 0.32, 0.60 and
    0.85 s (divided by ``speed``) carrying about 86 %, 11 % and 3 % of the displacement.
    """
    frac = np.array([0.86, 0.11, 0.03]) + rng.normal(0, [0.03, 0.02, 0.01])
    frac = np.clip(frac, 0.01, None)
    frac /= frac.sum()
    mode = np.array([0.32, 0.60, 0.85]) / speed * np.exp(rng.normal(0, [0.04, 0.05, 0.05]))
    sigma = np.array([0.28, 0.18, 0.14]) * np.exp(rng.normal(0, 0.06, 3))
    p = np.zeros((3, 3, 4))
    for a in range(3):
        t0 = -0.02 - np.abs(rng.normal(0, 0.01, 3))
        m = mode * np.exp(rng.normal(0, 0.01, 3))  # small per-axis timing jitter
        p[a, :, 0] = d[a] * frac
        p[a, :, 1] = t0
        p[a, :, 2] = np.log(m - t0) + sigma**2  # the mode of t - t0 is exp(mu - sigma^2)
        p[a, :, 3] = sigma
    return p


def noisy_axis_profile(rng: np.random.Generator, m: int = 46) -> tuple[np.ndarray, np.ndarray]:
    """One axis of a human-like reach for fitting benchmarks and tests: (t (m,) s, v (m,) m/s).

    Three strokes carrying about 86 / 11 / 3 % of a random displacement (0.05-0.5 m, either
    sign), a corrective stroke of opposite sign in 30 % of profiles, peaks near 0.32 / 0.60 /
    0.85 s at a random speed, sigma about 0.28 / 0.18 / 0.14, t0 just before the first sample;
    ``m`` samples over 1.4 s with Gaussian noise of 1-5 % of the peak speed.

    Raises
    ------
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator; ``m`` not an integer in [2, MAX_PROFILE_SAMPLES] (a
        bool, 2.5; 0 samples failed in numpy's max, 10**29 in its allocation).
    """
    rng = generator(rng)
    m = count(m, "m", 2, MAX_PROFILE_SAMPLES)
    s = np.exp(rng.normal(0, 0.15))
    d = rng.choice([-1, 1]) * rng.uniform(0.05, 0.5)
    frac = np.clip(np.array([0.86, 0.11, 0.03]) + rng.normal(0, [0.03, 0.02, 0.01]), 0.01, None)
    frac /= frac.sum()
    if rng.random() < 0.3:
        frac[1 + rng.integers(2)] *= -1
    mode = np.array([0.32, 0.60, 0.85]) / s * np.exp(rng.normal(0, 0.05, 3))
    sig = np.array([0.28, 0.18, 0.14]) * np.exp(rng.normal(0, 0.1, 3))
    t0 = -0.02 - np.abs(rng.normal(0, 0.02, 3))
    params = np.column_stack([d * frac, t0, np.log(mode - t0) + sig**2, sig])
    t = np.linspace(0, 1.4, m)
    clean = SigmaLognormal(params).evaluate(t)
    return t, clean + rng.normal(0, rng.uniform(0.01, 0.05) * np.abs(clean).max(), m)


def final_time(model: SigmaLognormal, t_max: float = 10.0, threshold: float = THRESHOLD) -> float:
    """The stable zero crossing of ``model``'s speed (the last time it is >= ``threshold``).

    Raises
    ------
    hrc.HrcError
        ``model`` not a three-axis :class:`hrc.SigmaLognormal`.
    hrc.ShapeError, hrc.InvalidArgumentError
        ``t_max`` or ``threshold`` not one real number (a bool, text, an array); ``t_max`` not
        in (0, MAX_T_MAX] s, ``threshold`` not finite and > 0 m/s (0 made every time "above").
    """
    model, t_max = _three_axis(model), _t_max(t_max)
    threshold = _number(threshold, "threshold", positive=True, unit="m/s")
    grid = np.arange(0.0, t_max, 1e-3)
    s = np.linalg.norm(model.evaluate(grid), axis=1)
    above = np.nonzero(s >= threshold)[0]
    return float(grid[above[-1]]) if len(above) else 0.0


def simulate_action(
    rng: np.random.Generator,
    start: npt.ArrayLike,
    goal: npt.ArrayLike,
    *,
    speed: float = 1.0,
    jitter: float = 0.01,
    noise: float = NOISE,
    rate: float = RATE,
    threshold: Optional[float] = None,
) -> Trial:
    """One simulated action from about ``start`` to about ``goal`` (both jittered by ``jitter``).

    The action ends where its noise-free speed falls below ``threshold`` (m/s) for good; by
    default :func:`end_threshold` (5 % of its peak speed), ``THRESHOLD`` for the paper's rule.

    Raises
    ------
    hrc.ShapeError
        ``start`` or ``goal`` not 3 real numbers (complex, text, ragged or masked values,
        another shape); a setting not one real number (a bool, text, an array).
    hrc.NonFiniteError
        ``start`` or ``goal`` not finite.
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator (a seed or None failed on its first draw); a coordinate
        beyond MAX_COORDINATE m; ``speed``, ``rate`` or ``threshold`` not finite and > 0,
        ``jitter`` or ``noise`` not finite and >= 0, ``rate`` above MAX_RATE Hz.
    """
    rng = generator(rng)
    start, goal = _point(start, "start"), _point(goal, "goal")
    speed = _number(speed, "speed", positive=True, unit="relative to the nominal speed")
    jitter = _number(jitter, "jitter", positive=False, unit="m")
    noise = _number(noise, "noise", positive=False, unit="m")
    rate = _number(rate, "rate", positive=True, unit="Hz")
    if rate > MAX_RATE:
        raise InvalidArgumentError(f"rate: expected at most {MAX_RATE:g} Hz, got {rate}")
    if threshold is not None:
        threshold = _number(threshold, "threshold", positive=True, unit="m/s")
    s = start + rng.normal(0, jitter, 3)
    g = goal + rng.normal(0, jitter, 3)
    p = _stroke_params(rng, g - s, speed * float(np.exp(rng.normal(0, 0.08))))
    model = SigmaLognormal(p)
    T = final_time(model, threshold=end_threshold(model) if threshold is None else threshold)
    n = int(np.floor(T * rate)) + 1
    t = np.arange(n) / rate
    # Displacement before t = 0 (the strokes begin slightly earlier) belongs to the start.
    before = model.displacement(-1.0, 0.0)
    x_true = s - before + np.array([model.displacement(-1.0, ti) for ti in t])
    x = x_true + rng.normal(0, noise, x_true.shape)
    # The goal is where the action ends (its position at T), the target the predictor is given.
    goal_true = s - before + model.displacement(-1.0, T)
    return Trial(t=t, x=x, x_true=x_true, start=x_true[0], goal=goal_true, duration=T, model=model)


def reaching_trials(
    rng: np.random.Generator, start: npt.ArrayLike, goal: npt.ArrayLike, n: int, **kw: float
) -> list[Trial]:
    """``n`` trials of one action (42 train + 7 test in §5.4.3).

    Raises
    ------
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator (checked even for ``n`` = 0); ``n`` not an integer >= 0
        (a bool, 2.5, text); as :func:`simulate_action` otherwise.
    """
    rng = generator(rng)
    n = integer(n, "n")  # refuses a bool, with the message the check here used to give
    start, goal = _point(start, "start"), _point(goal, "goal")
    return [simulate_action(rng, start, goal, **kw) for _ in range(n)]


ASSEMBLY_PLANS: dict[str, tuple[str, str]] = {
    "cpu_fan>memory": ("cpu_fan", "memory"),
    "cpu_fan>system_fan": ("cpu_fan", "system_fan"),
}


#: The parts of the assembly task (each has a case position ``case_PART`` in LAYOUT).
ASSEMBLY_PARTS: tuple[str, ...] = tuple(k for k in LAYOUT if f"case_{k}" in LAYOUT)


def _name(name: object, what: str, known: "tuple[str, ...] | list[str]") -> str:
    if not isinstance(name, str) or name not in known:
        raise UnknownNameError(f"unknown {what} {name!r}; expected one of: {', '.join(known)}")
    return name


def assembly_actions(part: str) -> list[tuple[str, str, str]]:
    """The (name, from, to) actions of one subtask: reach, obtain, install.

    Raises
    ------
    hrc.UnknownNameError
        ``part`` not one of :data:`ASSEMBLY_PARTS`.
    """
    part = _name(part, "part", ASSEMBLY_PARTS)
    case = f"case_{part}"
    return [
        (f"reach_{part}", "", part),
        (f"obtain_{part}", part, case),
        (f"install_{part}", case, case + "+"),
    ]


def target(name: str) -> np.ndarray:
    """A layout point (a new array); ``NAME+`` is the mounting point 8 cm below ``NAME`` (the
    install motion).

    Raises
    ------
    hrc.UnknownNameError
        ``name`` not a key of :data:`LAYOUT`, with or without a trailing ``+``.
    """
    known = [*LAYOUT, *(f"{k}+" for k in LAYOUT)]
    name = _name(name, "layout point", known)
    if name.endswith("+"):
        return LAYOUT[name[:-1]] + np.array([0.0, 0.0, -0.08])
    return LAYOUT[name].copy()  # the caller's to change: not LAYOUT's own array


def simulate_assembly(rng: np.random.Generator, plan: str) -> list[tuple[str, Trial]]:
    """One run of an assembly plan: six consecutive actions, each starting where the last ended.

    Raises
    ------
    hrc.UnknownNameError
        ``plan`` not a key of :data:`ASSEMBLY_PLANS`.
    """
    rng = generator(rng)
    parts = ASSEMBLY_PLANS[_name(plan, "assembly plan", list(ASSEMBLY_PLANS))]
    pos = LAYOUT["home"].copy()
    out = []
    for part in parts:
        for name, _src, dst in assembly_actions(part):
            speed = 0.7 if name.startswith("install") else 1.0
            tr = simulate_action(rng, pos, target(dst), speed=speed, jitter=0.0 if name.startswith("reach") is False else 0.0)
            out.append((name, tr))
            pos = tr.x_true[-1].copy()
    return out


def read_reach_to_grasp(path: Path) -> list[Trial]:
    """The real reach-to-grasp recordings (kinesis ``rtgData.txt``): one :class:`Trial` each.

    The grip position is the midpoint of the index and thumb markers (mm -> m); the time stamp
    is ``globalTime`` (ms since the trial began; ``time`` is the frame interval) -> s. The first
    frame of a trial is dropped (it often holds the previous trial's pose).
    Frames with an occluded finger are dropped. Each recording holds the reach, a hold at the
    object and the return; the reach is cut from its onset (the 5-frame mean speed first above
    5 % of the reach's peak) to where the hand first comes within 3 % of its farthest distance
    from the start; the goal is the grip position there. ``model`` is None (no ground truth).

    Raises
    ------
    hrc.FileReadError
        ``path`` not a readable text file, a missing column, a row too short or a field that
        is not a number (with its line), an empty file.
    """
    if not isinstance(path, (str, Path)):
        raise FileReadError(f"path: expected a str or pathlib.Path, got {type(path).__name__}")
    path = Path(path)
    try:
        raw = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise FileReadError(f"cannot read {path}: {e}") from e
    if not raw:
        raise FileReadError(f"cannot read {path}: the file is empty (expected a header line)")
    head = raw[0].split("\t")
    col = {h: i for i, h in enumerate(head)}
    need = ["trialN", "globalTime", "indexXraw", "indexYraw", "indexZraw", "thumbXraw", "thumbYraw", "thumbZraw", "fingersOccluded"]
    missing = [c for c in need if c not in col]
    if missing:
        raise FileReadError(f"cannot read {path}: missing columns {missing}")
    rows = [(i, r.split("\t")) for i, r in enumerate(raw[1:], start=2) if r.strip()]
    idx = [col[c] for c in need]
    try:
        data = np.array([[float(r[j]) for j in idx] for _, r in rows]).reshape(-1, len(need))
    except (ValueError, IndexError):  # find the line, off the path of a good file
        for line, r in rows:
            if len(r) <= max(idx):
                raise FileReadError(f"cannot read {path}: line {line} has {len(r)} fields, expected at least "
                                    f"{max(idx) + 1}") from None
            for c, j in zip(need, idx):
                try:
                    float(r[j])
                except ValueError:
                    raise FileReadError(f"cannot read {path}: line {line}, column {c}: {r[j]!r:.30} is not a "
                                        "number") from None
        raise
    trials = []
    for k in np.unique(data[:, 0]):
        d = data[(data[:, 0] == k) & (data[:, 8] == 0)][1:]
        if len(d) < 20:
            continue
        t = (d[:, 1] - d[0, 1]) / 1000.0
        keep = np.concatenate([[True], np.diff(t) > 0])
        d, t = d[keep], t[keep]
        x = 0.5 * (d[:, 2:5] + d[:, 5:8]) / 1000.0
        v = np.gradient(x, t, axis=0)
        sp = np.convolve(np.linalg.norm(v, axis=1), np.ones(5) / 5, mode="same")
        if not np.all(np.isfinite(sp)) or sp.max() <= 0:
            continue
        # A recording holds the reach, a hold at the object and the return: the reach ends
        # where the hand first comes within 3 % of its farthest distance from the start.
        dist = np.linalg.norm(x - x[0], axis=1)
        i1 = int(np.nonzero(dist >= 0.97 * dist.max())[0][0])
        if i1 < 10:
            continue
        peak = sp[: i1 + 1].max()
        i0 = max(int(np.nonzero(sp[: i1 + 1] > 0.05 * peak)[0][0]) - 1, 0)
        tt = t[i0 : i1 + 1] - t[i0]
        xx = x[i0 : i1 + 1]
        trials.append(
            Trial(t=tt, x=xx, x_true=xx, start=xx[0], goal=xx[-1], duration=float(tt[-1]), model=None)
        )
    return trials


__all__ = [
    "LAYOUT",
    "RATE",
    "NOISE",
    "THRESHOLD",
    "END_FRACTION",
    "end_threshold",
    "peak_speed",
    "Trial",
    "simulate_action",
    "reaching_trials",
    "simulate_assembly",
    "assembly_actions",
    "target",
    "final_time",
    "read_reach_to_grasp",
    "ASSEMBLY_PARTS",
    "MAX_T_MAX",
    "MAX_RATE",
    "MAX_PROFILE_SAMPLES",
    "ASSEMBLY_PLANS",
]
