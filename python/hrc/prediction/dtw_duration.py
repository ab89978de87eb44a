"""DTW-based duration estimate (ref. [60]) on hrc's open-end DTW.

The reference template is the mean training trajectory (positions relative to the start,
resampled to the mean duration). The observed prefix, relative to its start, is aligned to the
template with open-end DTW (:func:`hrc.oedtw`); with the end index ``j*`` at template time
``τ*``, the duration estimate is ``T_ref · t_k/τ*`` ("proportionally manipulating the alignment
time"), and the predicted path is the rest of the template, time-scaled by the same ratio and
shifted to the current position.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import numpy.typing as npt

from hrc._arrays import real_array, real_number, reject_bool, training_trials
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
            finite, strictly increasing and ending after 0, and ``x`` finite (T, 3); ``dt`` not one
            finite real number > 0; more than :data:`MAX_SAMPLES` template samples.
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
        u = np.linspace(0.0, 1.0, n)
        rel = [np.array([np.interp(u * t[-1], t, x[:, a] - x[0, a]) for a in range(3)]).T for t, x in trials]
        self.template = np.mean(rel, axis=0)
        self.times = u * T
        self.duration = T

    def predict(self, t: npt.ArrayLike, x: npt.ArrayLike, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(times, positions, T) after ``t[-1]`` in steps ``dt``.

        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
            ``t`` (K,), K >= 1, and ``x`` (K, 3) not finite real numbers, ``t`` not strictly
            increasing; ``dt`` not one finite real number > 0; more than :data:`MAX_SAMPLES`
            predicted samples.
        """
        dt = _step(dt)
        t, x = _samples(t, x, "", 1)
        res = oedtw(x - x[0], self.template, step_pattern="symmetric2")
        j = max(int(res.end), 1)
        ratio = t[-1] / self.times[j] if self.times[j] > 0 else 1.0
        T = self.duration * ratio
        if not (max(T, t[-1] + dt) - t[-1]) / dt < MAX_SAMPLES:
            raise InvalidArgumentError(f"invalid dt: {dt} s would predict more than {MAX_SAMPLES} samples")
        rest = self.template[j:] - self.template[j] + x[-1]
        rt = t[-1] + (self.times[j:] - self.times[j]) * ratio
        times = np.arange(t[-1] + dt, max(T, t[-1] + dt) + 1e-12, dt)
        pos = np.array([np.interp(times, rt, rest[:, a]) for a in range(3)]).T
        return times, pos, T
