"""Per-frame action sequences of the desktop-assembly task, with trajectory-type label noise.

The simulation behind Fig. 3.6 (§3.3.5, H2): target objects are perceived perfectly, while the
trajectory type of every frame is classified correctly with a type-specific true-positive rate
and otherwise replaced by one of the other types, uniformly. Frames are independent draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hrc.sim import desktop_task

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
        """The plans consistent with the actions begun up to ``frame`` (§3.3.3)."""
        seq = desktop_task.plans()[self.plan]
        return desktop_task.consistent_plans(tuple(seq[: int(self.action_index[frame]) + 1]))


def shifted_rates(delta_pct: float, base: dict[str, float] = BOOK_TRUE_POSITIVE_RATES) -> dict[str, float]:
    """True-positive rates shifted by ``delta_pct`` percentage points, clipped to [0, 1]."""
    return {k: float(np.clip(v + delta_pct / 100.0, 0.0, 1.0)) for k, v in base.items()}


def classify(true_type: str, rates: dict[str, float], rng: np.random.Generator) -> str:
    """A noisy classifier's output for one frame: ``true_type`` with probability
    ``rates[true_type]``, otherwise one of the other trajectory types, uniformly."""
    if rng.random() < rates[true_type]:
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
        For an unknown plan.
    hrc.InvalidArgumentError
        For rates outside [0, 1], a missing type, or a non-positive frame rate or duration.
    """
    from hrc import InvalidArgumentError, UnknownNameError

    table = desktop_task.plans()
    if plan not in table:
        raise UnknownNameError(f"unknown plan '{plan}'; expected one of: " + ", ".join(table))
    types = desktop_task.TRAJECTORY_TYPES
    missing = [t for t in types if t not in rates]
    if missing or any(not 0.0 <= rates[t] <= 1.0 for t in types):
        raise InvalidArgumentError(
            f"invalid rates: expected a rate in [0, 1] for each of {', '.join(types)}, got {rates}"
        )
    lo, hi = duration_s
    if not (frame_rate > 0 and 0 < lo <= hi):
        raise InvalidArgumentError(
            f"invalid timing: expected frame_rate > 0 and 0 < duration_s[0] <= duration_s[1], "
            f"got frame_rate={frame_rate}, duration_s={duration_s}"
        )
    index, true_types, objs = [], [], []
    for k, name in enumerate(table[plan]):
        action = desktop_task.HUMAN_ACTIONS[name]
        frames = max(1, int(round(rng.uniform(lo, hi) * frame_rate)))
        index += [k] * frames
        true_types += [action.trajectory_type] * frames
        objs += [action.obj] * frames
    observed_types = [classify(t, rates, rng) for t in true_types]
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
