"""DTW-based duration estimate (ref. [60]) on hrc's open-end DTW.

The reference template is the mean training trajectory (positions relative to the start,
resampled to the mean duration). The observed prefix, relative to its start, is aligned to the
template with open-end DTW (:func:`hrc.oedtw`); with the end index ``j*`` at template time
``τ*``, the duration estimate is ``T_ref · t_k/τ*`` ("proportionally manipulating the alignment
time"), and the predicted path is the rest of the template, time-scaled by the same ratio and
shifted to the current position.

Readings (times ``t`` are seconds from the action start, as for :mod:`.min_jerk`):

* **No elapsed time.** The ratio ``t_k/τ*`` is the observed pace against the template's, and
  it is undefined while either clock has not moved: at ``t_k = 0`` (only the first sample;
  the ratio 0 gave T = 0 and put the hand at the template's end one step later), or when the
  prefix matches the template's start (``j* = 0``, ``τ* = 0``; the match was moved to sample
  1, as if the hand had already travelled one template step). Then the pace is the
  template's own (ratio 1), the prediction is the whole template from the current position,
  and ``T = t_k + T_ref``: ``T_ref`` at the action start, and a hand still at the start
  later takes the template's duration from now. Both branches are ``t_k + (T_ref − τ*) ·
  ratio``, so the predicted path always ends at ``T``.
* **Template length.** The template has ``round(T_ref / dt) + 1`` samples; a ``dt`` beyond
  twice the trials' mean duration would leave one sample (no template time to align to),
  and is refused.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import numpy.typing as npt

from hrc._arrays import MAX_COORDINATE, check_magnitude, real_array, real_number, reject_bool, training_trials
from hrc._core import InvalidArgumentError, NonFiniteError, ShapeError, oedtw

#: Most template samples (``mean duration / dt + 1``) and most predicted samples.
MAX_SAMPLES = 1_000_000


def _step(dt: object) -> float:
    """``dt`` (s): one finite real number > 0, not a bool."""
    reject_bool(dt, "dt", "a number")
    v = real_number(dt, "dt")
    if not (np.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"invalid dt: must be finite and > 0, got {v}")
    return v


def _samples(t: npt.ArrayLike, x: npt.ArrayLike, what: str, min_len: int) -> tuple[np.ndarray, np.ndarray]:
    """``t`` (K,) strictly increasing and ``x`` (K, 3), K >= ``min_len``, finite float64."""
    t, x = real_array(t, f"{what}t"), real_array(x, f"{what}x")
    if t.ndim != 1 or t.size < min_len:
        raise ShapeError(f"{what}t: expected a (K,) array of times (s), K >= {min_len}, got shape {t.shape}")
    if x.shape != (t.size, 3):
        raise ShapeError(f"{what}x: expected shape ({t.size}, 3), one position (m) per time, got {x.shape}")
    if not (np.isfinite(t).all() and np.isfinite(x).all()):
        raise NonFiniteError(f"{what}t and {what}x must be finite")
    check_magnitude(x, MAX_COORDINATE, f"{what}x", "m")  # as every position input: 1e200 overflowed the DTW
    if (t[1:] <= t[:-1]).any():  # np.diff costs 7 µs of a 25 µs predict
        raise InvalidArgumentError(f"invalid {what}t: times must be strictly increasing")
    return t, x


class DtwDuration:
    """Template from training trials ``[(t, x), …]`` sampled every ``dt`` s."""

    def __init__(self, trials: Sequence[tuple[npt.ArrayLike, npt.ArrayLike]], dt: float) -> None:
        """
        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError, hrc.EmptyInputError
            ``trials`` not a non-empty list of ``(t, x)`` pairs with ``t`` (T,), T >= 2,
            finite, strictly increasing and ending after 0, and ``x`` finite (T, 3), within
            ``MAX_COORDINATE`` m; ``dt`` not one
            finite real number > 0; more than :data:`MAX_SAMPLES` template samples, or fewer
            than 2 (``dt`` not below twice the trials' mean duration: ``InvalidArgumentError``).
        """
        dt = _step(dt)
        checked = []
        for i, (t, x) in enumerate(training_trials(trials, ("t", "x"))):
            t, x = _samples(t, x, f"trials[{i}] ", 2)
            if t[-1] <= 0:
                raise InvalidArgumentError(f"invalid trials[{i}] t: the trial must end after t = 0, got {t[-1]}")
            checked.append((t, x))
        trials = checked
        T = float(np.mean([t[-1] for t, _ in trials]))
        if not T / dt < MAX_SAMPLES:
            raise InvalidArgumentError(f"invalid dt: the template would have {T / dt:.3g} samples, at most {MAX_SAMPLES}")
        n = int(round(T / dt)) + 1
        if n < 2:  # one sample: no template time to align to (predict read self.times[1])
            raise InvalidArgumentError(
                f"invalid dt: {dt:g} s is too large for the trials' mean duration {T:g} s: the template "
                f"would have {n} sample, at least 2 (dt < {2 * T:g} s)")
        u = np.linspace(0.0, 1.0, n)
        rel = [np.array([np.interp(u * t[-1], t, x[:, a] - x[0, a]) for a in range(3)]).T for t, x in trials]
        self.template = np.mean(rel, axis=0)
        self.times = u * T
        self.duration = T

    def predict(self, t: npt.ArrayLike, x: npt.ArrayLike, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(times, positions, T) after ``t[-1]`` in steps ``dt``: ``t`` in s from the action
        start, ``T`` the estimated duration of the action (from t = 0). While no time has
        elapsed on either clock (``t[-1] = 0``, or a match at the template's start) the pace
        is the template's: ``T = t[-1] + T_ref`` (module notes).

        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
            ``t`` (K,), K >= 1, and ``x`` (K, 3) not finite real numbers, a coordinate beyond
            ``MAX_COORDINATE`` m, ``t`` not strictly increasing times from 0 (a negative time: ``InvalidArgumentError``); ``dt`` not one
            finite real number > 0; more than :data:`MAX_SAMPLES` predicted samples.
        """
        dt = _step(dt)
        t, x = _samples(t, x, "", 1)
        if t[0] < 0:  # a negative time gave a negative duration
            raise InvalidArgumentError(f"invalid t: expected strictly increasing times in [0, ∞) s from the "
                                       f"action start, got t[0] = {t[0]}")
        res = oedtw(x - x[0], self.template, step_pattern="symmetric2")
        j, tk = int(res.end), float(t[-1])
        if tk > 0 and j > 0:
            ratio = tk / float(self.times[j])  # times[j] > 0 for j >= 1; Python floats: inf, no warning
            T = self.duration * ratio
        else:  # no elapsed time on one of the clocks: the template's pace (module notes)
            j, ratio = 0, 1.0
            T = tk + self.duration
        if not (max(T, tk + dt) - tk) / dt < MAX_SAMPLES:  # False for an infinite T too
            raise InvalidArgumentError(f"invalid dt: {dt} s would predict more than {MAX_SAMPLES} samples")
        rest = self.template[j:] - self.template[j] + x[-1]
        rt = t[-1] + (self.times[j:] - self.times[j]) * ratio
        times = np.arange(t[-1] + dt, max(T, t[-1] + dt) + 1e-12, dt)
        pos = np.array([np.interp(times, rt, rest[:, a]) for a in range(3)]).T
        return times, pos, T
