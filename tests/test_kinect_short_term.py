"""Kinect-like trajectories for the short-term experiment (hrc.sim.kinect_short_term)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import hrc
from hrc.sim import human
from hrc.sim import kinect_short_term as kin
from hrc.sim.desktop_task import SUBTASKS


def test_unbroken_runs_cut_at_lost_frames_and_drop_short_runs():
    p = np.arange(30, dtype=float).reshape(10, 3)
    p[[2, 6, 7]] = np.nan
    runs = kin._unbroken_runs(p, min_length=2)
    assert [r[0, 0] for r in runs] == [0.0, 9.0, 24.0]  # rows 0-1, 3-5 and 8-9
    assert [len(r) for r in runs] == [2, 3, 2]
    assert len(kin._unbroken_runs(p, min_length=3)) == 1
    assert kin._unbroken_runs(np.full((4, 3), np.nan), min_length=1) == []


def test_without_lost_frames_each_trial_gives_one_smoothed_trajectory_per_type(monkeypatch):
    """Oracle: the same random stream run through the simulator by hand."""
    steady = lambda rng, name="subject": dataclasses.replace(human.sample_subject(rng, name), dropout=0.0)  # noqa: E731
    monkeypatch.setattr(kin, "sample_subject", steady)
    got = kin.subject_trajectories(np.random.default_rng(7), trials=2)

    rng = np.random.default_rng(7)
    subject = steady(rng)
    names = list(kin.plans())
    want = []
    for _ in range(2):
        trial = human.simulate_trial(names[int(rng.integers(len(names)))], subject, rng, fps=20.0)
        done = [s for a in trial.actions for s in SUBTASKS if a in SUBTASKS[s].human]
        for s in dict.fromkeys(done):  # the plan's order of subtasks
            if s in kin.TYPES:
                frames = np.isin(np.array(trial.actions)[trial.step], SUBTASKS[s].human)
                want.append((kin.TYPES.index(s), trial.hand[frames]))
    assert [a for a, _ in got] == [a for a, _ in want]
    assert sorted(a for a, _ in got) == [0, 0, 1, 1]
    for (_, g), (_, w) in zip(got, want):
        np.testing.assert_allclose(g[0], w[0])
        np.testing.assert_allclose(g[1:], 0.6 * w[:-1] + 0.4 * w[1:])  # the §4.4.1 filter


def test_trajectories_are_finite_labelled_and_long_enough():
    people = kin.dataset(np.random.default_rng(0), subjects=2, trials_per_subject=2, min_length=6)
    assert len(people) == 2
    for person in people:
        assert {a for a, _ in person} == {0, 1}
        for label, traj in person:
            assert label in (0, 1)
            assert traj.ndim == 2 and traj.shape[1] == 3 and traj.shape[0] >= 6
            assert np.all(np.isfinite(traj))
            # a hand in the work cell moves at human speeds (m/s at 20 Hz)
            assert np.max(np.linalg.norm(np.diff(traj, axis=0), axis=1)) * 20.0 < 5.0


def test_bad_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(hrc.InvalidArgumentError, match="at least 1"):
        kin.subject_trajectories(rng, trials=0)
    with pytest.raises(hrc.InvalidArgumentError, match="at least 1"):
        kin.subject_trajectories(rng, trials=1, min_length=0)
    with pytest.raises(hrc.InvalidArgumentError, match="fps"):
        kin.subject_trajectories(rng, trials=1, fps=60.0)
