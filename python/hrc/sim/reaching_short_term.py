"""Simulated hand motions of §4.4.1: the time-invariant (TI) and time-varying (TV) systems,
and the smoothing filter of the Kinect data.

Readings of the dissertation (it leaves the noise terms loose):

* **TV.** ``p(t) = a (t + w)² + b (t + w)`` per axis, ``t ∈ [0, 5] s`` sampled every 0.05 s,
  ``w ~ U[−1, 1]`` s. Drawn per sample, a ±1 s jitter of the time would move the hand by up to
  2 m between samples, which no predictor could follow to the 2.2 cm² the paper reports; so
  ``w`` is read as drawn once per trial: a random time shift that makes every trial a different
  stretch of the same curve (and the dynamics time-varying). A quadratic in time is then
  exactly extrapolated from three samples, so to keep the "measurement noise" the paper adds,
  each sample's time also gets a small jitter ``U[−jitter, jitter]`` (default 5 ms, about
  0.5–1 cm at the curve's speed): this jitter is our addition. Positions are in metres.
  That reading leaves (4.1) *time-invariant* for N = 3: every quadratic in t obeys
  ``x(k+1) = 3x(k) − 3x(k−1) + x(k−2)`` whatever the shift, contrary to §4.4.1 ("the
  resulting dynamic model in the form of (4.1) is time-varying"). So ``pace_drift > 0`` (the
  default in ``hrc reproduce short-term``) lets ``w`` vary *within* the trial, still in
  [−1, 1] s: the curve is traversed at a pace ``r = d(t + w)/dt`` that drifts as a random walk
  (increments ``U[−pace_drift, pace_drift]`` per sample, ``r`` kept in ``[1 − pace_range,
  1 + pace_range]``, mirrored about 1 whenever ``w`` would leave [−1, 1]); ``w(0)`` is the
  per-trial ``U[−shift, shift]``. The person speeds up and slows down during the run, which an
  offline network trained on other trials cannot know in advance. With the drift, ``w`` is
  then what the text says, one noise added to ``t`` at every sample and within [−1, 1] s, and
  the extra jitter (a second noise the text does not have, needed only to keep the
  shift-only reading from being exactly extrapolable) is not needed: ``hrc reproduce
  short-term`` sets ``jitter = 0`` and reports the 5 ms jitter as a sensitivity run. (The
  5 ms jitter is not small on this curve: kind 2 moves along y at up to 13 m/s at t = 6 s,
  so 5 ms is up to 6.5 cm.)
* **TI.** ``p(t + Δt) = a p(t)² + b p(t) + w`` per axis in decimetres, ``Δt = 0.05`` s, from a
  random initial position; ``w`` is process noise drawn per sample and axis from
  ``U[−noise, noise]`` dm (default 0.1 dm = 1 cm: the paper gives no range; the three
  equations share the symbol ``w``, read as a noise term of each state equation, independent
  across axes as process noise on a state is, not one scalar moving all three axes together;
  inside the recursion, since the text writes it inside the map) and the initial
  position from ``U[−init, init]`` dm per axis (default 0.5 dm). A trial has ``steps``
  samples (default 50, 2.5 s: with ``b = 1.05`` an axis grows by ``1.05^k``). The x map has an
  unstable fixed point at ``(1 − b)/a`` ≈ 1.1–1.3 dm beyond which it diverges; a trial that
  leaves ``|p| < 50`` dm is drawn again. Returned positions are in metres.
"""

from __future__ import annotations

from typing import Callable, Sequence

import numpy as np
import numpy.typing as npt

from hrc import InvalidArgumentError, NonFiniteError, NumericalError, ShapeError
from hrc._arrays import count, finite_setting, generator, real_array

#: The two TV motion kinds [a_x, b_x, a_y, b_y, a_z, b_z] (m).
TV_PARAMS = ((0.4, -2.0, 0.0, 0.9, 0.0, 1.05), (0.41, -1.9, 1.0, 0.9, 0.0, 0.95))
#: The two TI motion kinds [a_x, b_x, a_y, b_y, a_z, b_z] (dm).
TI_PARAMS = ((0.06, 0.92, 0.0, 0.9, 0.0, 1.05), (0.061, 0.93, 0.0, 1.05, 0.0, 0.96))
DT = 0.05
#: Most samples of one TV trial (``duration / dt + 1``) or TI trial (``steps``).
MAX_SAMPLES = 10**7
#: Largest time shift ``shift`` and per-sample jitter ``jitter`` of a TV trial (s), and its
#: largest ``pace_drift`` per sample: the experiments use a 1 s shift and up to 5 ms of
#: jitter; a shift of 1e300 s put inf and NaN in the positions (numpy's overflow warnings).
MAX_TIME_OFFSET = 1e3


def _coeffs(params: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The six coefficients of a TV or TI motion; ShapeError unless 6 finite real numbers."""
    p = real_array(params, "params")
    if p.shape != (6,) or not np.all(np.isfinite(p)):
        raise ShapeError(f"params: expected 6 finite values [a_x, b_x, a_y, b_y, a_z, b_z], got {p.shape}")
    return p[0::2], p[1::2]


def tv_trial(params: Sequence[float], rng: np.random.Generator, *, duration: float = 5.0,
             dt: float = DT, shift: float = 1.0, jitter: float = 0.005, pace_drift: float = 0.0,
             pace_range: float = 0.5) -> np.ndarray:
    """One TV trial (T, 3) in metres, ``T = duration/dt + 1``; ``w(0) ~ U[−shift, shift]`` s
    per trial, drifting within the trial when ``pace_drift > 0`` (module notes), plus
    ``U[−jitter, jitter]`` s per sample.

    Raises
    ------
    hrc.ShapeError
        ``params`` not 6 finite real numbers (complex, text, ragged or masked values);
        ``duration``, ``dt``, ``shift``, ``jitter``, ``pace_drift`` or ``pace_range`` not one
        real number (a bool, text, an array).
    hrc.InvalidArgumentError
        One of those settings not finite or out of range (``shift``, ``jitter`` and
        ``pace_drift`` in [0, MAX_TIME_OFFSET], ``pace_range`` in [0, 1)); more than
        :data:`MAX_SAMPLES` samples.
    hrc.NumericalError
        Positions that are not finite (a ``duration`` and ``dt`` so large that ``t²``
        overflows).
    """
    rng = generator(rng)
    duration, dt, shift = finite_setting(duration, "duration"), finite_setting(dt, "dt"), finite_setting(shift, "shift")
    jitter, pace_drift = finite_setting(jitter, "jitter"), finite_setting(pace_drift, "pace_drift")
    pace_range = finite_setting(pace_range, "pace_range")
    if not (dt > 0 and duration > 0):
        raise InvalidArgumentError(f"duration and dt must be positive, got {duration}, {dt}")
    if not (shift >= 0 and jitter >= 0 and pace_drift >= 0):
        raise InvalidArgumentError(
            f"shift, jitter and pace_drift must be non-negative, got {shift}, {jitter}, {pace_drift}"
        )
    for what, v in (("shift", shift), ("jitter", jitter), ("pace_drift", pace_drift)):
        if v > MAX_TIME_OFFSET:
            raise InvalidArgumentError(f"{what}: expected at most {MAX_TIME_OFFSET:g}, got {v}")
    if not 0 <= pace_range < 1:
        raise InvalidArgumentError(f"pace_range must lie in [0, 1), got {pace_range}")
    if not duration / dt < MAX_SAMPLES:
        raise InvalidArgumentError(f"duration / dt: expected at most {MAX_SAMPLES} samples, got {duration / dt:.3g}")
    a, b = _coeffs(params)
    n = int(round(duration / dt)) + 1
    w = np.empty(n)
    w[0] = rng.uniform(-shift, shift)
    pace = 1.0
    bound = max(shift, 1.0)
    w[1:] = w[0]
    for k in range(1, n if pace_drift > 0 else 1):
        pace = float(np.clip(pace + rng.uniform(-pace_drift, pace_drift), 1 - pace_range, 1 + pace_range))
        step = (pace - 1.0) * dt
        if abs(w[k - 1] + step) > bound:
            pace, step = 2.0 - pace, -step  # mirror the pace about 1: w stays in [−1, 1] s
        w[k] = w[k - 1] + step
    t = np.arange(n) * dt + w + rng.uniform(-jitter, jitter, n)
    with np.errstate(over="ignore", invalid="ignore"):  # checked below, with a clear error
        out = a * t[:, None] ** 2 + b * t[:, None]
    if not np.isfinite(out).all():
        raise NumericalError(f"tv_trial: positions overflow at t up to {float(np.abs(t).max()):.3g} s; expected a "
                             "duration and dt of a moderate size")
    return out


def ti_trial(params: Sequence[float], rng: np.random.Generator, *, steps: int = 50,
             noise: float = 0.1, init: float = 0.5) -> np.ndarray:
    """One TI trial (steps, 3) in metres; the recursion runs in decimetres.

    Raises
    ------
    hrc.ShapeError
        ``params`` not 6 finite real numbers (complex, text, ragged or masked values);
        ``noise`` or ``init`` not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``steps`` not an integer in [1, MAX_SAMPLES] (a bool, 2.5, text; 10**29 failed in
        numpy's allocation), ``noise`` or ``init`` out of range, or parameters that diverge.
    """
    rng = generator(rng)
    steps = count(steps, "steps", 1)
    if steps > MAX_SAMPLES:  # 10**29 failed in numpy's allocation
        raise InvalidArgumentError(f"steps: expected at most {MAX_SAMPLES} samples, got {steps}")
    noise, init = finite_setting(noise, "noise"), finite_setting(init, "init")
    if not (0 <= noise <= 0.2 and 0 <= init <= 1.0):
        raise InvalidArgumentError(
            f"noise must lie in [0, 0.2] dm and init in [0, 1] dm (beyond, trials diverge), got {noise}, {init}"
        )
    a, b = _coeffs(params)
    p = np.empty((steps, 3))
    for _ in range(1000):
        p[0] = rng.uniform(-init, init, 3)
        for k in range(1, steps):
            p[k] = a * p[k - 1] ** 2 + b * p[k - 1] + rng.uniform(-noise, noise, 3)
            if np.any(np.abs(p[k]) > 50.0):
                break
        else:
            return p / 10.0
    raise InvalidArgumentError(f"TI parameters {params} diverge from every initial position drawn")


def dataset(kind: str, rng: np.random.Generator, trials_per_motion: int = 50, **kw) -> list[tuple[int, np.ndarray]]:
    """``trials_per_motion`` trials of each of the two motions of ``kind`` ("TI" or "TV"),
    as (action label, (T, 3) trajectory) pairs, motions interleaved trial by trial.

    Raises
    ------
    hrc.UnknownNameError
        ``kind`` neither "TI" nor "TV" (or not a str: an array was numpy's ambiguous truth
        value).
    hrc.InvalidArgumentError
        ``trials_per_motion`` not an integer >= 0; the trial function's errors for ``kw``.
    """
    rng = generator(rng)
    if not isinstance(kind, str):
        from hrc import UnknownNameError

        raise UnknownNameError(f"kind: expected 'TI' or 'TV' (a str), got {type(kind).__name__}")
    trials_per_motion = count(trials_per_motion, "trials_per_motion", 0)
    gen: Callable[..., npt.NDArray[np.float64]]  # ti_trial or tv_trial, called with the caller's keywords
    if kind == "TI":
        gen, params = ti_trial, TI_PARAMS
    elif kind == "TV":
        gen, params = tv_trial, TV_PARAMS
    else:
        from hrc import UnknownNameError

        raise UnknownNameError(f"unknown dataset '{kind}'; expected one of: TI, TV")
    out = []
    for _ in range(trials_per_motion):
        for label, p in enumerate(params):
            out.append((label, gen(p, rng, **kw)))
    return out


def smooth(positions: np.ndarray) -> np.ndarray:
    """The low-pass filter of §4.4.1: ``p_s(k) = 0.6 p̂(k−1) + 0.4 p̂(k)`` (``p_s(0) = p̂(0)``).

    Raises
    ------
    hrc.ShapeError
        ``positions`` not real numbers (complex, text, ragged or masked values) or not a
        non-empty (T, d) array.
    hrc.NonFiniteError
        A position that is not finite (a lost sample would smear into its successor).
    """
    p = real_array(positions, "positions")
    if p.ndim != 2 or p.shape[0] == 0:
        raise ShapeError(f"positions: expected a non-empty (T, d) array, got shape {p.shape}")
    if not np.isfinite(p).all():
        raise NonFiniteError("positions: expected finite positions (m); split the track at lost samples")
    out = p.copy()
    out[1:] = 0.6 * p[:-1] + 0.4 * p[1:]
    return out
