"""Long-term hand trajectory prediction with adaptable sigma-lognormal models (ch. 5).

:class:`LongTermPredictor` runs Algorithm 3 per sample: the velocity from the last two
positions (line 3), the per-sample update of the adaptation factors (5.5)-(5.7) and the
goal-aware update (5.8)-(5.13) in the Rust core (:class:`hrc.LognormalAdapter`, lines 8-15),
the hand trajectory to the final time ``t_f`` in closed form (lines 16-18) and the chained
trajectories of the predicted future actions (lines 19-22).

Time inside a model runs from the start of its action; :meth:`LongTermPredictor.step` takes
absolute time stamps (s) and positions (m).
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from hrc._core import (
    HrcError,
    InvalidArgumentError,
    LognormalAdapter,
    NonFiniteError,
    NumericalError,
    ShapeError,
    SigmaLognormal,
)
from hrc._arrays import finite_position, flag, instance, real_array, real_number, setting, training_trials

#: Default settings of the adaptation (the paper's gamma and threshold; ``lam`` the starting
#: curvature diag(lam), a hand-set ridge documented in the core's AdaptOptions, replaced by
#: :func:`learn_prior` where training trials exist; ``lam_goal`` the goal steps' LM damping).
DEFAULT_ADAPT = dict(
    lam=(1.0, 10.0, 0.1),
    lam_goal=(100.0, 100.0, 1e-3),
    prior=(0.0, 0.0, 0.0),
    gamma=(1.0, 1.0, 0.01),
    iters_sample=1,
    iters_goal=10,
    threshold=1e-4,
    horizon=10.0,
)

#: Most points returned for one action's predicted trajectory: an action longer than
#: ``MAX_POINTS · dt`` is sampled at ``MAX_POINTS`` uniformly spaced times over ``(t, t_f]``
#: instead of every ``dt`` (coarser, but covering the whole action up to ``t_f``).
MAX_POINTS = 4000


#: The keyword arguments of :class:`hrc.LognormalAdapter` (what ``adapter=`` may set).
ADAPTER_KEYS = frozenset(inspect.signature(LognormalAdapter).parameters) - {"model"}


def _adapter_settings(base: dict, extra: Any, what: str) -> dict:
    """``base`` overridden by the mapping ``extra`` (None: nothing), whose keys must be
    :data:`ADAPTER_KEYS`: a misspelt key would otherwise reach the core as a TypeError."""
    if extra is None:
        return dict(base)
    if not isinstance(extra, Mapping):
        raise InvalidArgumentError(f"{what}: expected a dict of hrc.LognormalAdapter keyword "
                                   f"arguments or None, got {type(extra).__name__}")
    unknown = sorted(map(repr, set(extra) - ADAPTER_KEYS))
    if unknown:
        raise InvalidArgumentError(f"{what}: unknown setting(s) {', '.join(unknown)}; expected "
                                   f"some of {', '.join(sorted(ADAPTER_KEYS))}")
    return {**base, **extra}


def _new_adapter(model: SigmaLognormal, settings: dict, what: str) -> LognormalAdapter:
    """A :class:`hrc.LognormalAdapter` of ``settings``; a value of the wrong type (the text
    "1" for a gain, a number for a triple) is an InvalidArgumentError naming ``what`` and the
    setting (the core's ShapeError names it in its note)."""
    try:
        return LognormalAdapter(model, **settings)
    except (TypeError, ShapeError) as e:
        notes = [n.replace("while processing ", "") for n in getattr(e, "__notes__", [])]
        key = f" for {notes[0]}" if notes else ""
        raise InvalidArgumentError(f"{what}: a value of the wrong type{key} ({e})") from None


def _time(x: object, what: str) -> float:
    """A finite time (s) as a float (one real number: no complex, text or array)."""
    v = real_number(x, what)
    if not np.isfinite(v):
        raise NonFiniteError(f"{what} must be finite, got {v}")
    return v


@dataclass
class FutureAction:
    """A predicted future action (Algorithm 3, lines 19-22): its offline model and goal,
    adapter settings of its own (e.g. its end threshold) over the predictor's, and its starting
    curvature (3, 3N, 3N) (e.g. from :func:`learn_prior`; ``diag(lam)`` if None).

    ``goal`` is stored as a float64 copy of the caller's (a later change to the caller's list
    or array does not move the goal).

    Raises
    ------
    hrc.ShapeError, hrc.NonFiniteError
        ``goal`` not 3 real numbers (complex, text, ragged or masked values, another shape),
        or not finite.
    """

    model: SigmaLognormal
    goal: Optional[np.ndarray] = None
    adapter: Optional[dict] = None
    prior_info: Optional[np.ndarray] = None

    def __post_init__(self) -> None:
        if self.goal is not None:
            self.goal = np.array(finite_position(self.goal, "future goal"))  # a copy, not the caller's array


@dataclass
class Prediction:
    """The last prediction: times (K,), positions (K, 3), final times of each action.

    Each action's times run every ``dt`` from its start (the current time for the current
    action) up to its final time, the last one at the final time itself; an action that would
    need more than :data:`MAX_POINTS` of them gets :data:`MAX_POINTS` times uniformly spaced
    up to its final time instead."""

    times: np.ndarray
    positions: np.ndarray
    final_time: float
    action_final_times: list[float] = field(default_factory=list)


class LongTermPredictor:
    """Algorithm 3 for one current action and its predicted successors.

    Parameters
    ----------
    model
        The current action's offline model: a three-axis :class:`hrc.SigmaLognormal`.
    goal
        Target position (3,) m of the current action, or None for "ours without task context"
        (no lines 12-15).
    future
        The predicted future actions, in order: ``(model, goal)`` pairs or :class:`FutureAction`.
    start_time
        Absolute time (s) at which the current action started; the first :meth:`step` if None.
    dt
        Spacing (s) of the returned trajectory; the last sample interval if None.
    adapter
        Keyword arguments of :class:`hrc.LognormalAdapter` (defaults :data:`DEFAULT_ADAPT`).
    prior_info
        Starting curvature (3, 3N, 3N) of the current action's adaptation, e.g. from
        :func:`learn_prior`; ``diag(lam)`` if None.

    Raises
    ------
    hrc.ShapeError
        A goal (also a future action's) not 3 real numbers (complex, text, ragged or masked
        values, another shape); ``start_time`` or ``dt`` not one real number (``dt`` a bool).
    hrc.NonFiniteError
        A goal or ``start_time`` not finite.
    hrc.InvalidArgumentError
        ``dt`` not positive and finite; ``adapter`` (also a future action's) not a dict, with a
        key that is not :data:`ADAPTER_KEYS` or a value of the wrong type; ``future`` not a
        list of ``(model, goal)`` pairs and :class:`FutureAction`.
    hrc.HrcError
        A model that is not a three-axis :class:`hrc.SigmaLognormal`; the adapter's own
        errors for ``adapter`` values out of range and for ``prior_info``.
    """

    def __init__(
        self,
        model: SigmaLognormal,
        goal: Optional[npt.ArrayLike] = None,
        *,
        future: Sequence[tuple[SigmaLognormal, Optional[npt.ArrayLike]] | FutureAction] = (),
        start_time: Optional[float] = None,
        dt: Optional[float] = None,
        adapter: Optional[dict] = None,
        prior_info: Optional[npt.ArrayLike] = None,
    ) -> None:
        if not isinstance(model, SigmaLognormal) or model.n_axes != 3:
            raise HrcError("model: expected a three-axis hrc.SigmaLognormal")
        self.settings = _adapter_settings(DEFAULT_ADAPT, adapter, "adapter")
        self.adapter = _new_adapter(model, self.settings, "adapter")
        if prior_info is not None:
            self.adapter.set_prior_info(prior_info)
        # Copies (goals, the future actions, the last sample below): a caller that reuses one
        # array, refilled in place, must not move what the predictor holds.
        self.goal = None if goal is None else finite_position(goal, "goal").copy()
        self.future: list[FutureAction] = []
        if not isinstance(future, (list, tuple)):
            raise InvalidArgumentError(f"future: expected a list of (model, goal) pairs or "
                                       f"FutureAction, got {type(future).__name__}")
        for i, f in enumerate(future):
            if isinstance(f, FutureAction):
                fa = replace(f)
            elif isinstance(f, (tuple, list)) and len(f) == 2:
                fa = FutureAction(f[0], None if f[1] is None else finite_position(f[1], "future goal"))
            else:
                raise InvalidArgumentError(f"future[{i}]: expected a (model, goal) pair or a "
                                           f"FutureAction, got {type(f).__name__}")
            if not isinstance(fa.model, SigmaLognormal) or fa.model.n_axes != 3:
                raise HrcError("future: every model must be a three-axis hrc.SigmaLognormal")
            if fa.goal is not None:  # checked here, not first in the middle of a step
                finite_position(fa.goal, "future goal")
            self.future.append(fa)
        self._future_adapters = []
        for i, f in enumerate(self.future):
            what = f"future[{i}].adapter"
            self._future_adapters.append(_new_adapter(f.model, _adapter_settings(self.settings, f.adapter, what), what))
        for f, ad in zip(self.future, self._future_adapters):
            if f.prior_info is not None:
                ad.set_prior_info(f.prior_info)
        if start_time is not None:
            start_time = _time(start_time, "start_time")
        self.start_time = start_time
        if dt is not None:
            dt = setting(dt, "dt")
            if not (np.isfinite(dt) and dt > 0):
                raise InvalidArgumentError(f"invalid dt: must be > 0, got {dt}")
        self.dt = dt
        self._last_t: Optional[float] = None
        self._last_x: Optional[np.ndarray] = None
        self.last: Optional[Prediction] = None

    def reset(self, start_time: Optional[float] = None, *, keep_adaptation: bool = False) -> None:
        """Start a new action: forget the samples; keep beta if ``keep_adaptation`` (§5.4.6 H3).

        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError
            ``start_time`` not one real number, or not finite; the predictor is unchanged.
        hrc.InvalidArgumentError
            ``keep_adaptation`` not True or False (the text "no" is not read as its truth
            value); the predictor is unchanged.
        """
        if start_time is not None:
            start_time = _time(start_time, "start_time")
        if flag(keep_adaptation, "keep_adaptation"):
            self.adapter.restart()
        else:
            self.adapter.reset()
        self.start_time = start_time
        self._last_t = None
        self._last_x = None
        self.last = None

    def step(self, t: float, position: npt.ArrayLike) -> tuple[np.ndarray, float]:
        """One sample of Algorithm 3.

        Parameters
        ----------
        t
            Absolute time (s), strictly after the previous sample.
        position
            Hand position (3,) m.

        Returns
        -------
        trajectory
            (K, 3) predicted positions at ``t + dt, t + 2 dt, …`` up to the current action's
            ``t_f`` (the last one at ``t_f``) and then through each future action (see
            :attr:`last` for the times). An action longer than ``MAX_POINTS · dt`` is sampled
            at :data:`MAX_POINTS` times uniformly spaced over ``(t, t_f]`` (its own start to
            its end for a future action) instead.
        t_f
            Predicted absolute final time of the current action.

        Raises
        ------
        hrc.ShapeError
            ``t`` not one real number, ``position`` not 3 real numbers (complex, text, ragged
            or masked values, another shape).
        hrc.NonFiniteError
            ``t`` or ``position`` not finite.
        hrc.InvalidArgumentError
            ``t`` not after the previous sample, or the first position equal to the goal.
        hrc.NumericalError
            A predicted trajectory or the velocity overflows.

        On any of these the predictor is unchanged (the sample may be given again).
        """
        t = _time(t, "t")
        x = finite_position(position, "position")
        if self._last_t is not None and t <= self._last_t:
            raise InvalidArgumentError(
                f"invalid t: time must be strictly increasing, got {t} after {self._last_t}"
            )
        if self.goal is not None and self._last_t is None and np.linalg.norm(self.goal - x) < 1e-9:
            raise InvalidArgumentError("invalid goal: equal to the start position")
        # Nothing is stored before the whole prediction has succeeded: a refused sample leaves
        # the start time, the last sample and the adaptation as they were.
        start_time = t if self.start_time is None else self.start_time
        tk = t - start_time
        if self._last_t is None:
            v = self.adapter.velocity(tk)[0]  # no velocity yet: the model's own
            dt_obs = self.dt or 1.0 / 30.0
            tv = tk
        else:
            dt_obs = t - self._last_t
            with np.errstate(over="ignore"):  # an overflow raises below
                v = (x - self._last_x) / dt_obs  # line 3
            # The mean velocity of the last interval belongs to its midpoint (see
            # LognormalAdapter.update_goal_at): compared at t_k it lags by half a sample.
            tv = tk - 0.5 * dt_obs
            if not np.all(np.isfinite(v)):
                raise NumericalError(
                    f"numerical failure: the velocity (x - x_prev)/(t - t_prev) overflows: a step "
                    f"of {x - self._last_x} m in {dt_obs} s"
                )
        # The prediction below can still fail after the adapter has taken the sample (a
        # future model whose trajectory overflows): keep a copy to put back.
        saved = self.adapter.copy()
        try:
            self.last = self._predict(tk, v, tv, x, start_time, self.dt or dt_obs)
        except BaseException:
            self.adapter = saved
            raise
        self.start_time = start_time
        self._last_t, self._last_x = t, x.copy()
        return self.last.positions, self.last.final_time

    def _predict(self, tk: float, v: np.ndarray, tv: float, x: np.ndarray, start_time: float, dt_out: float) -> Prediction:
        """Lines 8-22 for a checked sample; changes only the adapters."""
        if self.goal is not None:
            tf = self.adapter.step(tk, v, self.goal - x, t_v=tv)  # lines 8-15
        else:
            tf = self.adapter.step(tk, v, t_v=tv)  # lines 8-11 only
        times, pos = _trajectory(self.adapter, tk, tf, x, dt_out)
        all_t = [times + start_time]
        all_x = [pos]
        finals = [tf + start_time]
        t_prev, x_prev = tf + start_time, pos[-1] if len(pos) else x
        for fa, ad in zip(self.future, self._future_adapters):  # lines 19-22
            ad.reset()
            if fa.goal is not None:
                tfi = ad.update_goal(0.0, ad.velocity(0.0)[0], fa.goal - x_prev)
            else:
                tfi = ad.final_time(0.0)
            ti, xi = _trajectory(ad, 0.0, tfi, x_prev, dt_out)
            all_t.append(ti + t_prev)
            all_x.append(xi)
            t_prev = t_prev + tfi
            finals.append(t_prev)
            if len(xi):
                x_prev = xi[-1]
        return Prediction(
            times=np.concatenate(all_t),
            positions=np.concatenate(all_x, axis=0),
            final_time=finals[0],
            action_final_times=finals,
        )


def fit_beta(model: SigmaLognormal, t: np.ndarray, x: np.ndarray, settings: Optional[dict] = None) -> tuple[np.ndarray, np.ndarray]:
    """The adaptation factors of one whole recorded action, and its velocity residuals.

    Runs the per-sample update (5.5)-(5.7) (no goal) through every sample of the action, the
    velocity from consecutive positions as in Algorithm 3 line 3, at the interval midpoints.

    Returns
    -------
    beta
        (3, 3N) factors at the end of the action.
    residuals
        (T - 1, 3) velocity residuals (m/s) of the final factors at the interval midpoints.

    Raises
    ------
    hrc.ShapeError
        ``t`` or ``x`` not real numbers (complex, text, ragged or masked values), ``t`` not
        (T,) with T >= 2 or ``x`` not (T, 3) (an action of one sample has no velocity: its
        residuals would be empty and :func:`learn_prior` would return NaN).
    hrc.NonFiniteError
        ``t`` or ``x`` not finite.
    hrc.InvalidArgumentError
        ``model`` not a three-axis :class:`hrc.SigmaLognormal`; ``t`` not strictly
        increasing; ``settings`` not a dict of :data:`ADAPTER_KEYS` with values of the right
        type.
    """
    _three_axis(model)
    t, x = _action(t, x)
    ad = _new_adapter(model, _adapter_settings(DEFAULT_ADAPT, settings, "settings"), "settings")
    tt = t - float(t[0])
    v = np.diff(x, axis=0) / np.diff(tt)[:, None]
    mid = 0.5 * (tt[1:] + tt[:-1])  # where each difference quotient's velocity belongs
    for tk, vk in zip(mid, v):
        ad.update_sample(float(tk), vk)
    return ad.beta, v - ad.velocity(mid)


def _three_axis(model: Any) -> None:
    """InvalidArgumentError unless ``model`` is a three-axis :class:`hrc.SigmaLognormal` (checked
    first: the adapter built from another one failed as "a value of the wrong type" of the
    settings)."""
    if instance(model, SigmaLognormal, "model", "a three-axis hrc.SigmaLognormal").n_axes != 3:
        raise InvalidArgumentError(f"model: expected a three-axis hrc.SigmaLognormal, got one of {model.n_axes} axes")


def _action(t: npt.ArrayLike, x: npt.ArrayLike, what: str = "") -> tuple[np.ndarray, np.ndarray]:
    """A recorded action's times (T,) and positions (T, 3), checked (see :func:`fit_beta`);
    the messages name them ``{what}t`` and ``{what}x``."""
    t = real_array(t, what + "t")
    x = real_array(x, what + "x")
    if t.ndim != 1 or t.size < 2:
        raise ShapeError(f"{what}t: expected shape (T,) with T >= 2 (time stamps, s), got {t.shape}")
    if x.shape != (t.size, 3):
        raise ShapeError(f"{what}x: expected shape ({t.size}, 3) (positions, m), got {x.shape}")
    for name, a in (("t", t), ("x", x)):
        if not np.all(np.isfinite(a)):
            raise NonFiniteError(f"{what}{name} must be finite")
    if np.any(np.diff(t) <= 0):
        raise InvalidArgumentError(f"{what}t: time must be strictly increasing")
    return t, x


def learn_prior(model: SigmaLognormal, trials: Sequence[tuple[np.ndarray, np.ndarray]], settings: Optional[dict] = None) -> np.ndarray:
    """The starting curvature ``A_0 = r Σ⁻¹`` (3, 3N, 3N) of the adaptation, from training trials.

    Empirical-Bayes reading of the damping of (5.5)-(5.7): the factors β of every training
    action ``(t, x)`` are fitted with :func:`fit_beta` (from the default ``diag(lam)``); ``Σ``
    is their covariance across the trials per axis, about the identity (the offline model the
    adaptation starts from, §5.3.3), and ``r`` the mean squared velocity residual of those fits
    (model mismatch included). Factors the trials vary together (a slower trial's components)
    are then learned together online, and the samples of the early strokes inform the late
    ones, which decide the end; a factor the trials never vary stays put. A ridge of 1e-6 of
    the largest variance keeps Σ invertible.

    (A structured prior, common time-scale/amplitude/shift modes of [96] plus ``diag(λ)``, was
    tried: it over-reacted to the early samples, 4.3-6.9 % duration error at 40-60 % vs
    2.8-3.6 % with this one on seed 0.)

    Parameters
    ----------
    model
        The action's offline model, a three-axis :class:`hrc.SigmaLognormal`.
    trials
        A list of at least 2 training trials, each a ``(t, x)`` pair: times (T,) s, T >= 2,
        finite and strictly increasing, and positions (T, 3) m, finite.
    settings
        Keyword arguments of :class:`hrc.LognormalAdapter` over :data:`DEFAULT_ADAPT`, or None.

    Raises
    ------
    hrc.InvalidArgumentError
        ``model`` not a three-axis :class:`hrc.SigmaLognormal`; a trial's ``t`` not strictly
        increasing (``trials[i] t: ...``); ``settings`` not a dict of :data:`ADAPTER_KEYS`
        with values of the right type.
    hrc.EmptyInputError
        Fewer than 2 trials.
    hrc.ShapeError
        ``trials`` not a list (None, a str, an array), a trial not a ``(t, x)`` pair, its
        ``t`` or ``x`` not real numbers (complex, text, ragged or masked values) or of the
        wrong shape (named ``trials[i] t`` / ``trials[i] x``).
    hrc.NonFiniteError
        A trial's ``t`` or ``x`` not finite.
    hrc.NumericalError
        The learned information is not finite.
    """
    _three_axis(model)
    checked = [_action(t, x, f"trials[{i}] ") for i, (t, x) in enumerate(training_trials(trials, ("t", "x"), 2))]
    fits = [fit_beta(model, t, x, settings) for t, x in checked]
    betas = np.array([b for b, _ in fits])  # (n, 3, 3N)
    res = np.concatenate([r for _, r in fits])
    n3 = betas.shape[2]
    ident = np.tile([1.0, 0.0, 1.0], n3 // 3)
    out = np.empty((3, n3, n3))
    for k in range(3):
        d = betas[:, k, :] - ident
        cov = d.T @ d / len(trials)
        cov += 1e-6 * max(float(np.diag(cov).max()), 1e-12) * np.eye(n3)
        r = float(np.mean(res[:, k] ** 2))
        info = r * np.linalg.inv(cov)
        out[k] = 0.5 * (info + info.T)
    if not np.all(np.isfinite(out)):
        raise NumericalError("numerical failure: the learned prior information is not finite")
    return out


def _trajectory(ad: LognormalAdapter, tk: float, tf: float, x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Lines 16-18: ``x(t) = x(t_k) + ∫_{t_k}^t v̂ ds`` at ``t_k + dt, …`` up to ``t_f`` (included),
    or at :data:`MAX_POINTS` uniformly spaced times over ``(t_k, t_f]`` when ``dt`` would need
    more (truncating at ``MAX_POINTS`` steps of ``dt`` jumped from there to ``t_f``: 4 s of a
    10 s action, then one point 6 s later)."""
    if tf <= tk:
        return np.array([tk]), x[None, :].copy()
    steps = np.ceil((tf - tk) / dt)  # inf for an overflowing ratio: the cap binds
    if steps <= MAX_POINTS:
        n = int(max(1, steps))
        times = tk + dt * np.arange(1, n + 1)
    else:
        n = MAX_POINTS
        times = tk + (tf - tk) * (np.arange(1, n + 1) / n)
    times[-1] = tf
    return times, x + ad.displacement(tk, times)


__all__ = ["LongTermPredictor", "learn_prior", "fit_beta", "FutureAction", "Prediction", "DEFAULT_ADAPT", "SigmaLognormal"]
