"""Vector-field baseline (ref. [15]), a documented simplified version.

[15] learns a map of motion vector fields and rolls a prediction forward through it. Here one
field per action: the velocity as a Nadaraya-Watson (Gaussian kernel) average of the training
trials' velocities at their positions, positions taken relative to the goal so that the field
transfers between trials with jittered goals. The prediction integrates the field (forward
Euler, step ``dt``) from the current position until the speed falls below a threshold (the
final time, as in the dissertation's description) or a horizon is reached.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import numpy.typing as npt

from hrc._arrays import finite_position, real_array, training_trials
from hrc._arrays import setting as _number
from hrc._core import InvalidArgumentError, NonFiniteError, ShapeError

#: Most forward-Euler steps of one prediction (``horizon / dt``): a 4 s horizon at 1 kHz is
#: 4000; a vanishing ``dt`` would otherwise loop for ever.
MAX_STEPS = 1_000_000


class VectorField:
    """Field from training trials ``[(t, x, goal), …]`` with kernel width ``bandwidth`` m."""

    def __init__(self, trials: Sequence[tuple[npt.ArrayLike, npt.ArrayLike, npt.ArrayLike]], bandwidth: float = 0.02, threshold: float = 0.02) -> None:
        """
        Raises
        ------
        hrc.ShapeError
            ``bandwidth`` or ``threshold`` not one real number (a bool, text, an array);
            ``trials`` not a sequence of ``(t, x, goal)`` triples; a trial's arrays not real
            numbers (complex, text, ragged or masked values) or not of shapes (T,), T >= 2,
            (T, 3) and (3,).
        hrc.EmptyInputError
            No trials.
        hrc.NonFiniteError
            A trial's values not finite.
        hrc.InvalidArgumentError
            ``bandwidth`` not finite and > 0, ``threshold`` not finite and >= 0, or a trial's
            times not strictly increasing.
        """
        bandwidth, threshold = _number(bandwidth, "bandwidth"), _number(threshold, "threshold")
        # A zero bandwidth made every weight NaN, so the field was silently zero everywhere.
        if not (np.isfinite(bandwidth) and bandwidth > 0 and np.isfinite(threshold) and threshold >= 0):
            raise InvalidArgumentError(f"invalid bandwidth/threshold: need bandwidth > 0 and threshold >= 0, finite; got {bandwidth}, {threshold}")
        checked = []
        for i, trial in enumerate(training_trials(trials, ("t", "x", "goal"))):
            t, x, g = (real_array(a, f"trials[{i}] {name}") for a, name in zip(trial, ("t", "x", "goal")))
            if t.ndim != 1 or t.size < 2 or x.shape != (t.size, 3) or g.shape != (3,):
                raise ShapeError(f"trials[{i}]: expected t (T,), T >= 2, x (T, 3) and goal (3,), got {t.shape}, {x.shape}, {g.shape}")
            for a, name in ((t, "t"), (x, "x"), (g, "goal")):
                if not np.all(np.isfinite(a)):
                    raise NonFiniteError(f"trials[{i}] {name}: t, x and goal must be finite")
            if np.any(np.diff(t) <= 0):
                raise InvalidArgumentError(f"invalid trials[{i}] t: time must be strictly increasing")
            checked.append((t, x, g))
        self.p = np.concatenate([x - g for _, x, g in checked])
        self.v = np.concatenate([np.gradient(x, t, axis=0) for t, x, _ in checked])
        self.h = bandwidth
        self.threshold = threshold

    def velocity(self, p: npt.ArrayLike) -> np.ndarray:
        """The field's velocity (3,) m/s at ``p`` (3,), a position relative to the goal (m).

        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError
            ``p`` not 3 real numbers, or not finite.
        """
        q = real_array(p, "p")
        if q.shape != (3,):
            raise ShapeError(f"p: expected shape (3,) (a position relative to the goal, m), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise NonFiniteError(f"p: expected finite values, got {q}")
        return self._velocity(q)

    def _velocity(self, p: np.ndarray) -> np.ndarray:
        w = np.exp(-0.5 * ((self.p - p) ** 2).sum(axis=1) / self.h**2)
        s = w.sum()
        return (w @ self.v) / s if s > 1e-12 else np.zeros(3)

    def predict(self, t: npt.ArrayLike, x: npt.ArrayLike, goal: npt.ArrayLike, dt: float, horizon: float = 4.0) -> tuple[np.ndarray, np.ndarray, float]:
        """Integrate the field from ``x[-1]`` in steps ``dt`` > 0 for at most ``horizon`` s
        (at most :data:`MAX_STEPS` steps): ``(times, positions, final time)``.

        Raises
        ------
        hrc.ShapeError
            ``dt`` or ``horizon`` not one real number; ``t``, ``x`` or ``goal`` not real
            numbers (complex, text, ragged or masked values) or not of shapes (K,), K >= 1,
            (K, 3) and (3,).
        hrc.InvalidArgumentError
            ``dt`` not finite and > 0 (or too small to advance time), ``horizon`` not finite
            and >= 0, or more than :data:`MAX_STEPS` steps.
        hrc.NonFiniteError
            ``t[-1]``, ``x[-1]`` or ``goal`` not finite.
        """
        dt, horizon = _number(dt, "dt"), _number(horizon, "horizon")
        if not (np.isfinite(dt) and dt > 0 and np.isfinite(horizon) and horizon >= 0):
            raise InvalidArgumentError(f"invalid dt/horizon: need dt > 0 and horizon >= 0, finite; got {dt}, {horizon}")
        if horizon / dt > MAX_STEPS:
            raise InvalidArgumentError(f"invalid dt: horizon / dt = {horizon / dt:.3g} steps, at most {MAX_STEPS}")
        t, x = real_array(t, "t"), real_array(x, "x")
        if t.ndim != 1 or t.size == 0:
            raise ShapeError(f"t: expected a non-empty (K,) array of sample times (s), got shape {t.shape}")
        if x.shape != (t.size, 3):
            raise ShapeError(f"x: expected shape ({t.size}, 3), one position (m) per sample time, got {x.shape}")
        goal = finite_position(goal, "goal")
        # A NaN position passed every stopping test and was integrated to a NaN trajectory.
        if not (np.isfinite(t[-1]) and np.all(np.isfinite(x[-1]))):
            raise NonFiniteError("t[-1] and x[-1] must be given and finite")
        p = x[-1] - goal
        times, pos = [], []
        tt = t[-1]
        while tt < t[-1] + horizon:
            if tt + dt <= tt:  # dt below the resolution of the time stamps: no progress
                raise InvalidArgumentError(f"invalid dt: {dt} s does not advance time {tt}")
            v = self._velocity(p)
            # Stop when the field is slow or would carry the hand past the goal (no longer closing
            # in on it): training trials that end still moving never make the field slow there.
            if np.linalg.norm(v) < self.threshold or float(v @ p) >= 0.0:
                break
            p = p + v * dt
            tt += dt
            times.append(tt)
            pos.append(p + goal)
        if not times:
            return np.array([t[-1]]), x[-1][None].copy(), float(t[-1])
        return np.array(times), np.array(pos), float(tt)
