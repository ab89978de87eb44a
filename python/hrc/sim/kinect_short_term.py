"""Kinect-like wrist trajectories for the short-term prediction experiment (§4.4.1, "Kinect").

The paper's Kinect dataset (a person assembling a desktop beside a robot, right wrist at about
20 Hz, two trajectory types, 50 trajectories each, 80 % for offline training) was never
published. This module cuts the same kind of data out of the work-cell simulator that stands in
for those recordings in chapter 3 (:mod:`hrc.sim.human`): simulated people doing whole plans of
the desktop task, their hand seen by the Kinect-like sensor model (white noise plus a slowly
drifting bias, bursts of lost frames).

Readings:

- *Trajectory types*: the paper's person has two options, "obtain and insert the RAMs" or
  "fetch and assemble the disk". The simulated task's two subtasks of that kind are mounting the
  CPU fan (H1-H3: fetch, receive the screwdriver, screw) and the system fan (H4-H6); they are
  types 0 and 1. The third subtask (taping the cables) has no counterpart and is left out.
- *One trajectory* is the frames of one subtask in one trial: every plan does each subtask once,
  so a trial gives one trajectory of each type, in the order the plan does them.
- *Lost frames* (NaN) are never filled in: a trajectory is cut at them and each unbroken run of
  at least ``min_length`` frames is kept as a trajectory of its own (a predictor starts a new
  position history at the cut).
- *Smoothing*: each run is filtered by p_s(k) = 0.6 p̂(k−1) + 0.4 p̂(k) (§4.4.1,
  :func:`hrc.sim.reaching_short_term.smooth`).
- *People*: a trajectory belongs to a subject (:func:`hrc.sim.human.sample_subject`), so an
  experiment can test on people the offline network never saw (the individual differences that
  §4.1 gives as the reason to adapt online).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hrc import InvalidArgumentError
from hrc._arrays import count, generator
from hrc.sim.desktop_task import SUBTASKS, plans
from hrc.sim.human import check_fps, sample_subject, simulate_trial
from hrc.sim.reaching_short_term import smooth

#: The two trajectory types: label -> subtask of :data:`hrc.sim.desktop_task.SUBTASKS`.
TYPES = ("cpu_fan", "system_fan")


def _unbroken_runs(positions: np.ndarray, min_length: int) -> list[np.ndarray]:
    """The runs of consecutive finite rows of ``positions`` (T, 3) at least ``min_length`` long."""
    ok = np.all(np.isfinite(positions), axis=1)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    return [positions[a:b] for a, b in zip(edges[0::2], edges[1::2]) if b - a >= min_length]


def _check(rng: Any, fps: Any, min_length: Any) -> tuple[float, int]:
    """The arguments both functions take, checked: (fps, min_length)."""
    generator(rng)
    return check_fps(fps), _at_least_one(min_length, "min_length", "frames")


def _at_least_one(v: Any, what: str, unit: str) -> int:
    """A count >= 1 (not a bool); the message says "at least 1" as it always did."""
    v = count(v, what, None)
    if v < 1:
        raise InvalidArgumentError(f"{what}: must be at least 1 ({unit}), got {v}")
    return v


def subject_trajectories(rng: np.random.Generator, trials: int, *, fps: float = 20.0,
                         min_length: int = 6, name: str = "subject") -> list[tuple[int, np.ndarray]]:
    """One new simulated person doing ``trials`` plans drawn at random; their trajectories.

    Parameters
    ----------
    rng
        Random stream (the subject and every trial are functions of it).
    trials
        Number of plans the person does (each gives one trajectory per type, more where lost
        frames cut one).
    fps
        Sensor rate in [20, 30] Hz (§4.4.1: about 20 Hz).
    min_length
        Shortest unbroken run kept (frames); at least 1.
    name
        The subject's name.

    Returns
    -------
    list of (int, ndarray)
        (type label, (T, 3) smoothed wrist positions in m), in the order they were done.

    Raises
    ------
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator; ``trials`` or ``min_length`` not an integer >= 1 (a
        bool is refused); ``fps`` outside [20, 30]; ``name`` not a str.
    hrc.ShapeError
        ``fps`` not one real number (a bool, text, an array).
    """
    fps, min_length = _check(rng, fps, min_length)
    trials = _at_least_one(trials, "trials", "plans")
    subject = sample_subject(rng, name)  # checks the name
    names = list(plans())
    out: list[tuple[int, np.ndarray]] = []
    for _ in range(trials):
        trial = simulate_trial(names[int(rng.integers(len(names)))], subject, rng, fps=fps)
        subtask_of = [next(s for s in SUBTASKS if a in SUBTASKS[s].human) for a in trial.actions]
        frame_subtask = np.array(subtask_of)[trial.step]
        for s in dict.fromkeys(subtask_of):  # the subtasks in the order the plan does them
            if s not in TYPES:
                continue
            frames = trial.hand[frame_subtask == s]
            out += [(TYPES.index(s), smooth(run)) for run in _unbroken_runs(frames, min_length)]
    return out


def dataset(rng: np.random.Generator, subjects: int, trials_per_subject: int, *, fps: float = 20.0,
            min_length: int = 6) -> list[list[tuple[int, np.ndarray]]]:
    """``subjects`` new people, ``trials_per_subject`` plans each: per subject, the list that
    :func:`subject_trajectories` gives.

    Raises
    ------
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator; ``subjects`` not an integer >= 0, ``trials_per_subject``
        or ``min_length`` not an integer >= 1 (a bool is refused); ``fps`` outside [20, 30].
    hrc.ShapeError
        ``fps`` not one real number (a bool, text, an array).
    """
    fps, min_length = _check(rng, fps, min_length)
    subjects = count(subjects, "subjects", 0)
    trials_per_subject = _at_least_one(trials_per_subject, "trials_per_subject", "plans")
    return [subject_trajectories(rng, trials_per_subject, fps=fps, min_length=min_length, name=f"subject {i}")
            for i in range(subjects)]
