"""Per-frame action sequences of the desktop-assembly task, with trajectory-type label noise.

The simulation behind Fig. 3.6 (§3.3.5, H2): target objects are perceived perfectly, while the
trajectory type of every frame is classified correctly with a type-specific true-positive rate
and otherwise replaced by one of the other types, uniformly. Frames are independent draws.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from hrc import InvalidArgumentError, UnknownNameError
from hrc._arrays import finite_setting, generator, integer
from hrc.sim import desktop_task

#: Most frames of one simulated trial (``frame_rate * duration_s[1]`` per action).
MAX_FRAMES = 10**7

#: True-positive rates of the trajectory-type classifier measured in the book's experiments
#: (§3.3.5): screwing 83.4 %, fetching 64.2 %, receiving 59.1 %, taping 84.2 %.
BOOK_TRUE_POSITIVE_RATES: dict[str, float] = {
    "screwing": 0.834,
    "fetching": 0.642,
    "receiving": 0.591,
    "taping": 0.842,
}


@dataclass(frozen=True)
class Trial:
    """One simulated execution of a plan.

    Attributes
    ----------
    plan
        The plan name.
    action_index
        (T,) index into the plan's action sequence of the action under way at each frame.
    true_labels
        (T,) action label of each frame.
    observed_labels
        (T,) action label with the classified (possibly wrong) trajectory type.
    true_types, observed_types
        (T,) trajectory type names per frame.
    """

    plan: str
    action_index: np.ndarray
    true_labels: np.ndarray
    observed_labels: np.ndarray
    true_types: tuple[str, ...]
    observed_types: tuple[str, ...]

    def consistent_plans(self, frame: int) -> set[str]:
        """The plans consistent with the actions begun up to ``frame`` (§3.3.3).

        Raises
        ------
        hrc.InvalidArgumentError
            ``frame`` not an integer index of the trial's frames (negative counts from the
            end; a bool is refused).
        """
        n = len(self.action_index)
        if type(frame) is not int or not -n <= frame < n:
            if isinstance(frame, (bool, np.bool_)):
                raise InvalidArgumentError(f"frame: expected a frame index, got bool {frame!r}")
            frame = integer(frame, "frame", -n, n - 1)
        seq = desktop_task.plans()[self.plan]
        return desktop_task.consistent_plans(tuple(seq[: int(self.action_index[frame]) + 1]))


def _rate(rates: Mapping[str, Any], t: str, what: str = "rates") -> float:
    """``rates[t]`` as a float in [0, 1]; ``rates`` already a mapping.

    Raises ``hrc.InvalidArgumentError`` for a missing rate or one outside [0, 1] (or not
    finite), ``hrc.ShapeError`` for one that is not one real number.
    """
    if t not in rates:
        raise InvalidArgumentError(f"{what}: no rate for '{t}'; expected a rate in [0, 1] for each of "
                                   f"{', '.join(desktop_task.TRAJECTORY_TYPES)}")
    v = finite_setting(rates[t], f"{what}[{t!r}]")
    if not 0.0 <= v <= 1.0:
        raise InvalidArgumentError(f"{what}[{t!r}]: expected a true-positive rate in [0, 1], got {v}")
    return v


def _mapping(rates: Any, what: str) -> None:
    if not isinstance(rates, Mapping):
        raise InvalidArgumentError(f"{what}: expected a dict of trajectory type -> true-positive rate, got "
                                   f"{type(rates).__name__}")


def shifted_rates(delta_pct: float, base: dict[str, float] = BOOK_TRUE_POSITIVE_RATES) -> dict[str, float]:
    """True-positive rates shifted by ``delta_pct`` percentage points, clipped to [0, 1].

    Raises
    ------
    hrc.ShapeError
        ``delta_pct`` or a rate of ``base`` not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``delta_pct`` not finite; ``base`` not a dict (a mapping) of rates in [0, 1].
    """
    delta_pct = finite_setting(delta_pct, "delta_pct")
    _mapping(base, "base")
    return {k: float(np.clip(_rate(base, k, "base") + delta_pct / 100.0, 0.0, 1.0)) for k in base}


def classify(true_type: str, rates: dict[str, float], rng: np.random.Generator) -> str:
    """A noisy classifier's output for one frame: ``true_type`` with probability
    ``rates[true_type]``, otherwise one of the other trajectory types, uniformly.

    Raises
    ------
    hrc.UnknownNameError
        ``true_type`` not one of :data:`hrc.sim.desktop_task.TRAJECTORY_TYPES`.
    hrc.InvalidArgumentError
        ``rates`` not a dict (a mapping) with a rate in [0, 1] for ``true_type``; ``rng`` not
        a numpy Generator.
    hrc.ShapeError
        That rate not one real number (a bool, text, an array).
    """
    if not isinstance(true_type, str) or true_type not in desktop_task.TRAJECTORY_TYPES:
        raise UnknownNameError(f"true_type: unknown trajectory type {true_type!r}; expected one of: "
                               + ", ".join(desktop_task.TRAJECTORY_TYPES))
    # the per-frame path (collaboration.run_task): a dict holding a float and a Generator pass
    # with a few type tests
    rate = rates.get(true_type) if type(rates) is dict else None
    if type(rate) is not float or not 0.0 <= rate <= 1.0:
        _mapping(rates, "rates")
        rate = _rate(rates, true_type)
    return _classify(true_type, rate, generator(rng))


def _classify(true_type: str, rate: float, rng: np.random.Generator) -> str:
    """:func:`classify` of checked arguments, ``rate`` the rate of ``true_type``."""
    if rng.random() < rate:
        return true_type
    others = [o for o in desktop_task.TRAJECTORY_TYPES if o != true_type]
    return others[int(rng.integers(len(others)))]


def simulate_trial(
    plan: str,
    rates: dict[str, float],
    rng: np.random.Generator,
    *,
    frame_rate: float = 30.0,
    duration_s: tuple[float, float] = (1.0, 3.0),
) -> Trial:
    """Simulate one trial of ``plan``: each action lasts a uniform random duration, and every
    frame's trajectory type is misclassified with probability 1 - rate of its true type.

    Parameters
    ----------
    plan
        A plan name of :func:`hrc.sim.desktop_task.plans`.
    rates
        True-positive rate per trajectory type.
    rng
        The random generator.
    frame_rate
        Frames per second.
    duration_s
        Range of an action's duration in seconds.

    Raises
    ------
    hrc.UnknownNameError
        For an unknown plan (or not a str).
    hrc.ShapeError
        A rate, ``frame_rate`` or a duration not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        For ``rates`` not a dict (a mapping) with a rate in [0, 1] for each trajectory type;
        ``rng`` not a numpy Generator; a frame rate or duration not finite and positive,
        ``duration_s`` not two durations low <= high; more than :data:`MAX_FRAMES` frames.
    """
    table = desktop_task.plans()
    if not isinstance(plan, str) or plan not in table:
        raise UnknownNameError(f"plan: unknown plan {plan!r}; expected one of: " + ", ".join(table))
    types = desktop_task.TRAJECTORY_TYPES
    _mapping(rates, "rates")
    rate = {t: _rate(rates, t) for t in types}
    generator(rng)
    frame_rate = finite_setting(frame_rate, "frame_rate", "> 0")
    pair = tuple(duration_s) if isinstance(duration_s, (tuple, list, np.ndarray)) else ()
    if len(pair) != 2:
        raise InvalidArgumentError(f"duration_s: expected two durations (low, high) in s, got {duration_s!r:.60}")
    lo, hi = finite_setting(pair[0], "duration_s", "> 0"), finite_setting(pair[1], "duration_s", "> 0")
    if lo > hi:
        raise InvalidArgumentError(f"duration_s: expected low <= high, got ({lo}, {hi})")
    if not hi * frame_rate * len(table[plan]) <= MAX_FRAMES:
        raise InvalidArgumentError(f"frame_rate, duration_s: up to {hi * frame_rate * len(table[plan]):.3g} frames; "
                                   f"expected at most {MAX_FRAMES}")
    index, true_types, objs = [], [], []
    for k, name in enumerate(table[plan]):
        action = desktop_task.HUMAN_ACTIONS[name]
        frames = max(1, int(round(rng.uniform(lo, hi) * frame_rate)))
        index += [k] * frames
        true_types += [action.trajectory_type] * frames
        objs += [action.obj] * frames
    observed_types = [_classify(t, rate[t], rng) for t in true_types]
    true_labels = [desktop_task.action_label(t, o) for t, o in zip(true_types, objs)]
    observed = [desktop_task.action_label(t, o) for t, o in zip(observed_types, objs)]
    return Trial(
        plan=plan,
        action_index=np.asarray(index),
        true_labels=np.asarray(true_labels),
        observed_labels=np.asarray(observed),
        true_types=tuple(true_types),
        observed_types=tuple(observed_types),
    )
