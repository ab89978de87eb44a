"""Minimum-jerk baseline (Flash & Hogan [26]) with the final-time search of ref. [46].

Given the start ``x0`` at the action start (t = 0), the goal and the samples so far, the
duration ``T`` is the value on a grid that minimizes the squared distance between the
minimum-jerk path ``x0 + (g - x0)(10τ³ - 15τ⁴ + 6τ⁵)``, ``τ = t/T``, and the observed
positions (a 1-D search, as in [46]); the prediction follows that path to ``T``.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from hrc._core import EmptyInputError, InvalidArgumentError, NonFiniteError, ShapeError


def shape(tau: np.ndarray) -> np.ndarray:
    """The minimum-jerk position profile s(τ) on [0, 1] (clamped outside)."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


#: Latest sample time (s from the action start) the 10 ms grid search accepts: its grid
#: reaches 3 t[-1], and a day of samples would be a grid of 10^7 durations times K samples.
MAX_TIME = 600.0


#: Most durations of the 10 ms grid (a range of 10^4 s).
MAX_GRID = 10**6


def _check_samples(t: np.ndarray, x: np.ndarray, goal: np.ndarray) -> None:
    t, x, goal = np.asarray(t), np.asarray(x), np.asarray(goal)
    if t.ndim != 1 or t.size == 0:
        raise EmptyInputError(f"t: expected a non-empty (K,) array, got shape {t.shape}")
    if x.shape != (t.size, 3) or goal.shape != (3,):
        raise ShapeError(f"x, goal: expected shapes ({t.size}, 3) and (3,), got {x.shape} and {goal.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x)) and np.all(np.isfinite(goal))):
        raise NonFiniteError("t, x and goal must be finite")
    if t[0] < 0 or np.any(np.diff(t) < 0) or t[-1] > MAX_TIME:
        raise InvalidArgumentError(f"invalid t: expected increasing times in [0, {MAX_TIME}] s from the action start")


def search_duration(t: np.ndarray, x: np.ndarray, goal: np.ndarray, t_max: float = 6.0, t_min: Optional[float] = None) -> float:
    """Grid search (10 ms steps, then a 0.1 ms refinement) of the duration T in [t_min, t_max]
    (t_min defaults to the last sample time: the movement is still going on).

    Raises
    ------
    HrcError
        Unless ``t`` (K,), K >= 1, is finite, non-negative and increasing, ``x`` finite (K, 3),
        ``goal`` finite (3,) and the bounds finite, spanning a non-empty range of at most
        10^4 s.
    """
    _check_samples(t, x, goal)
    if not (np.isfinite(t_max) and (t_min is None or np.isfinite(t_min))):
        raise NonFiniteError(f"t_max and t_min must be finite, got {t_max}, {t_min}")
    if t_min is None:
        t_min = float(t[-1])
    x0 = x[0]
    d = goal - x0

    def sse(T: np.ndarray) -> np.ndarray:
        pred = x0 + shape(t[None, :] / T[:, None])[..., None] * d
        return ((pred - x[None]) ** 2).sum(axis=(1, 2))

    lo, hi = max(t_min, 0.05), max(t_max, 3.0 * t[-1] + 0.1)
    if not 0 < hi - lo <= 1e-2 * MAX_GRID:  # argmin of an empty grid, or one of 10^14 points
        raise InvalidArgumentError(f"invalid t_min/t_max: the search range [{lo}, {hi}) s must be non-empty and at most {1e-2 * MAX_GRID} s long")
    grid = np.arange(lo, hi, 1e-2)
    T0 = grid[int(np.argmin(sse(grid)))]
    fine = np.arange(max(T0 - 0.01, t_min, 0.05), T0 + 0.01, 1e-4)
    return float(fine[int(np.argmin(sse(fine)))])


def predict(t: np.ndarray, x: np.ndarray, goal: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
    """(times, positions, T) of the minimum-jerk prediction after ``t[-1]`` (``dt`` > 0)."""
    if not (np.isfinite(dt) and dt > 0):
        raise InvalidArgumentError(f"invalid dt: must be finite and > 0, got {dt}")
    T = search_duration(t, x, goal)
    times = np.arange(t[-1] + dt, max(T, t[-1] + dt) + 1e-12, dt)
    pos = x[0] + shape(times / T)[:, None] * (goal - x[0])
    return times, pos, T
