"""Vector-field baseline (ref. [15]), a documented simplified version.

[15] learns a map of motion vector fields and rolls a prediction forward through it. Here one
field per action: the velocity as a Nadaraya-Watson (Gaussian kernel) average of the training
trials' velocities at their positions, positions taken relative to the goal so that the field
transfers between trials with jittered goals. The prediction integrates the field (forward
Euler, step ``dt``) from the current position until the speed falls below a threshold (the
final time, as in the dissertation's description) or a horizon is reached.
"""

from __future__ import annotations

import numpy as np

from hrc._core import EmptyInputError, InvalidArgumentError, NonFiniteError, ShapeError

#: Most forward-Euler steps of one prediction (``horizon / dt``): a 4 s horizon at 1 kHz is
#: 4000; a vanishing ``dt`` would otherwise loop for ever.
MAX_STEPS = 1_000_000


class VectorField:
    """Field from training trials ``[(t, x, goal), …]`` with kernel width ``bandwidth`` m."""

    def __init__(self, trials: list[tuple[np.ndarray, np.ndarray, np.ndarray]], bandwidth: float = 0.02, threshold: float = 0.02) -> None:
        # A zero bandwidth made every weight NaN, so the field was silently zero everywhere.
        if not (np.isfinite(bandwidth) and bandwidth > 0 and np.isfinite(threshold) and threshold >= 0):
            raise InvalidArgumentError(f"invalid bandwidth/threshold: need bandwidth > 0 and threshold >= 0, finite; got {bandwidth}, {threshold}")
        if len(trials) == 0:
            raise EmptyInputError("trials: expected at least one training trial (t, x, goal)")
        for t, x, g in trials:
            t, x, g = np.asarray(t), np.asarray(x), np.asarray(g)
            if t.ndim != 1 or t.size < 2 or x.shape != (t.size, 3) or g.shape != (3,):
                raise ShapeError(f"trials: expected t (T,), T >= 2, x (T, 3) and goal (3,), got {t.shape}, {x.shape}, {g.shape}")
            if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(g))):
                raise NonFiniteError("trials: t, x and goal must be finite")
            if np.any(np.diff(t) <= 0):
                raise InvalidArgumentError("invalid trials: time must be strictly increasing")
        self.p = np.concatenate([x - g for _, x, g in trials])
        self.v = np.concatenate([np.gradient(x, t, axis=0) for t, x, _ in trials])
        self.h = bandwidth
        self.threshold = threshold

    def velocity(self, p: np.ndarray) -> np.ndarray:
        w = np.exp(-0.5 * ((self.p - p) ** 2).sum(axis=1) / self.h**2)
        s = w.sum()
        return (w @ self.v) / s if s > 1e-12 else np.zeros(3)

    def predict(self, t: np.ndarray, x: np.ndarray, goal: np.ndarray, dt: float, horizon: float = 4.0) -> tuple[np.ndarray, np.ndarray, float]:
        """Integrate the field from ``x[-1]`` in steps ``dt`` > 0 for at most ``horizon`` s
        (at most :data:`MAX_STEPS` steps): ``(times, positions, final time)``."""
        if not (np.isfinite(dt) and dt > 0 and np.isfinite(horizon) and horizon >= 0):
            raise InvalidArgumentError(f"invalid dt/horizon: need dt > 0 and horizon >= 0, finite; got {dt}, {horizon}")
        if horizon / dt > MAX_STEPS:
            raise InvalidArgumentError(f"invalid dt: horizon / dt = {horizon / dt:.3g} steps, at most {MAX_STEPS}")
        # A NaN position passed every stopping test and was integrated to a NaN trajectory.
        if len(t) == 0 or not (np.isfinite(t[-1]) and np.all(np.isfinite(x[-1])) and np.all(np.isfinite(goal))):
            raise NonFiniteError("t[-1], x[-1] and goal must be given and finite")
        p = x[-1] - goal
        times, pos = [], []
        tt = t[-1]
        while tt < t[-1] + horizon:
            if tt + dt <= tt:  # dt below the resolution of the time stamps: no progress
                raise InvalidArgumentError(f"invalid dt: {dt} s does not advance time {tt}")
            v = self.velocity(p)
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
