"""Glue between the prediction and the safety controller (§4.3.3, §4.4.6, ref. [51]).

The short-term predictor returns M future positions of one joint (the hand) as a mean (M, 3)
and the mean squared estimation error X_x~x~ (3M, 3M) of eq. (4.8). The controller sees each
predicted position as an extra capsule around the forearm, its radius grown by
k * sqrt(lambda_max) of that position's 3x3 block of X (:func:`hrc._core.uncertainty_radii`).
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from hrc._arrays import instance, real_array, real_number, reject_bool
from hrc._core import (Capsules, HrcError, InvalidArgumentError, NonFiniteError, Robot, SeparationMonitor, ShapeError,
                       UnknownNameError, uncertainty_radii)


def predicted_hand_capsules(
    base: Capsules,
    part: str,
    mean: np.ndarray,
    covariance: np.ndarray,
    *,
    k: float = 2.0,
    dt: Optional[float] = None,
    velocity0: Optional[np.ndarray] = None,
    velocity1: Optional[np.ndarray] = None,
) -> tuple[Capsules, np.ndarray, np.ndarray]:
    """``base`` plus one capsule per predicted hand position.

    The capsule of predicted step m runs from the forearm's current proximal end (the elbow,
    ``base.p0`` of ``part``) to the predicted hand position ``mean[m]``, with the forearm's
    radius plus k * sqrt(lambda_max(X_mm)).

    End-point velocities of the new capsules: p0 is the elbow itself, so its velocity is the
    elbow's, ``velocity0`` of ``part`` (zero without ``velocity0``). p1 is the predicted
    position: with ``dt`` the velocity the prediction implies there, the finite difference
    ``(mean[m] - mean[m-1]) / dt`` (``mean[-1]`` read as the current hand, ``base.p1`` of
    ``part``); without ``dt`` zero (no step to differentiate over; ``velocity1`` is the
    current hand's, not the predicted position's).

    Parameters
    ----------
    base
        The current body capsules.
    part
        Name (a str) of the forearm capsule whose distal end is the predicted joint.
    mean, covariance
        (M, 3) predicted positions and their (3M, 3M) covariance.
    k
        Confidence multiplier on the standard deviation.
    dt
        Prediction step (s); with it the new capsules' p1 velocities are the finite
        differences of the mean (returned for the controller's distance rate).
    velocity0, velocity1
        (n, 3) end-point velocities of ``base`` (zeros if None).

    Returns
    -------
    capsules, v0, v1
        The augmented capsules and their end-point velocities (n + M, 3): the rows of
        ``base`` as given, then those of the new capsules as described above.

    Raises
    ------
    hrc.ShapeError
        ``mean``, ``covariance``, ``velocity0``, ``velocity1``, ``k`` or ``dt`` not real numbers
        (complex, text, ragged or masked values, an int too large for a float64; a bool ``k``); a
        mean not of shape (M, 3) with M >= 1, velocities not of shape (n, 3), a covariance not
        (3M, 3M).
    hrc.NonFiniteError
        A mean, velocity or covariance entry that is not finite.
    hrc.InvalidArgumentError
        A ``dt`` that is not a positive finite time; ``base`` not :class:`hrc.Capsules`;
        ``part`` not a str (an array of names made ``part in names`` ambiguous).
    hrc.UnknownNameError
        A ``part`` that is not one of ``base.names``.
    hrc.HrcError
        A covariance not for M positions.
    """
    instance(base, Capsules, "base")
    if not isinstance(part, str):
        raise InvalidArgumentError(f"part: expected a str (a capsule name), got {type(part).__name__}")
    if not isinstance(k, float):  # the per-step fast path: a float is the core's to range-check
        reject_bool(k, "k", "a number (the confidence multiplier)")
        k = real_number(k, "k")
    if dt is not None:
        dt = real_number(dt, "dt")
        if not (math.isfinite(dt) and dt > 0):
            raise InvalidArgumentError(f"dt: expected a positive finite prediction step (s), got {dt}")
    n = len(base)
    velocity0 = _velocities(velocity0, n, "velocity0")
    velocity1 = _velocities(velocity1, n, "velocity1")
    mean = real_array(mean, "mean")
    if mean.ndim != 2 or mean.shape[1] != 3 or len(mean) == 0:
        raise ShapeError(f"mean: expected shape (M, 3) with M >= 1 (predicted positions, m), got {mean.shape}")
    names = base.names
    if part not in names:
        raise UnknownNameError(f"unknown part '{part}'; expected one of: {', '.join(names)}")
    i = names.index(part)
    radii = uncertainty_radii(real_array(covariance, "covariance"), k)
    if len(radii) != len(mean):
        raise HrcError(f"covariance is for {len(radii)} positions but mean has {len(mean)}")
    m = len(mean)
    p0 = np.vstack([base.p0, np.repeat(base.p0[i][None], m, axis=0)])
    p1 = np.vstack([base.p1, mean])
    r = np.concatenate([base.radius, base.radius[i] + radii])
    try:  # Capsules refuses a NaN or inf end point: no test of its own on the per-step path
        caps = Capsules(p0, p1, r, names=list(names) + [f"{part}@{s + 1}" for s in range(m)])
    except NonFiniteError:
        if not np.isfinite(mean).all():
            raise NonFiniteError("mean: the predicted positions must be finite") from None
        raise
    # p0 of every new capsule is the elbow, base.p0[i]: it moves with the elbow (the zero rows
    # made the controller's interpolated human velocity that of a forearm pinned at the elbow).
    v0 = np.zeros((n + m, 3)) if velocity0 is None else np.vstack([velocity0, np.repeat(velocity0[[i]], m, axis=0)])
    v1 = np.zeros((n + m, 3)) if velocity1 is None else np.vstack([velocity1, np.zeros((m, 3))])
    if dt is not None and m >= 1:
        steps = np.diff(np.vstack([base.p1[i][None], mean]), axis=0) / dt
        v1[n:] = steps
    return caps, v0, v1


def _velocities(v: Optional[np.ndarray], n: int, what: str) -> Optional[np.ndarray]:
    """End-point velocities (n, 3) m/s of the base capsules, checked (None stays None)."""
    if v is None:
        return None
    v = real_array(v, what)
    if v.shape != (n, 3):
        raise ShapeError(f"{what}: expected shape ({n}, 3) like the base capsules (m/s), got {v.shape}")
    if not np.isfinite(v).all():
        raise NonFiniteError(f"{what}: the end-point velocities must be finite")
    return v


def separation_check(monitor: SeparationMonitor, robot: Robot, q: np.ndarray, dq: np.ndarray, capsules: Capsules) -> dict:
    """ISO/TS 15066 check of one configuration: the monitor's verdict for the current minimum
    separation and the robot's speed toward the human.

    The robot speed is that of the robot's closest point along the normal toward the human,
    ``max(0, n · J(q) dq)`` (m/s); scale the commanded velocity by the returned ``"scale"``.

    Parameters
    ----------
    monitor
        The :class:`hrc.SeparationMonitor` (its ISO/TS 15066 parameters).
    robot
        The :class:`hrc.Robot`.
    q
        (dof,) joint configuration (rad, or m for prismatic joints).
    dq
        (dof,) joint velocities (rad/s or m/s), the commanded (or measured) velocity.
    capsules
        The human's body capsules (:meth:`hrc.safety.HumanModel.capsules`, or
        :func:`predicted_hand_capsules` with the prediction).

    Returns
    -------
    dict
        The monitor's ``{"state", "protective_distance", "speed_limit", "scale"}``
        (:meth:`hrc.SeparationMonitor.evaluate`) plus ``"separation"``, the minimum signed
        robot-human distance (m, negative for a penetration), and ``"robot_speed"`` (m/s).

    Raises
    ------
    hrc.ShapeError
        ``dq`` not real numbers (complex, text, ragged or masked values, an int too large for
        a float64) or not of shape (dof,); the robot's own errors for ``q`` and ``capsules``.
    hrc.NonFiniteError
        A ``dq`` that is not finite (``max(0, NaN)`` read it as a robot at rest).
    hrc.InvalidArgumentError
        ``monitor``, ``robot`` or ``capsules`` not a :class:`hrc.SeparationMonitor`,
        :class:`hrc.Robot` or :class:`hrc.Capsules`.
    hrc.NumericalError
        A robot speed so large that the protective distance overflows (the monitor's).
    """
    instance(monitor, SeparationMonitor, "monitor")
    instance(robot, Robot, "robot")
    instance(capsules, Capsules, "capsules")
    dq = real_array(dq, "dq")
    if dq.shape != (robot.dof,):
        raise ShapeError(f"dq: expected shape ({robot.dof},), one joint velocity per joint (rad/s or m/s), "
                         f"got {dq.shape}")
    if not np.isfinite(dq).all():
        raise NonFiniteError("dq: the joint velocities must be finite")
    res = robot.distance(q, capsules)
    jac = robot.jacobian(q, res.pair[0], res.points[0])
    v_r = max(0.0, float(res.normal @ (jac @ dq)))
    out = dict(monitor.evaluate(res.min, v_r))
    out.update(separation=res.min, robot_speed=v_r)
    return out
