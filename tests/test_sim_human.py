"""The simulated human (hrc.sim): camera, hand model, lognormal reaches, trials, bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hrc
from hrc.sim.desktop_task import HUMAN_ACTIONS, OBJECTS, plans
from hrc.sim.hand import keypoints_local, keypoints_world, rotation_rpy
from hrc.sim.human import (
    KIND_TYPE,
    Subject,
    lognormal_displacement,
    lognormal_speed,
    sample_subject,
    simulate_trial,
)
from hrc.sim.workcell import PinholeCamera, default_workcell


def test_pinhole_projection_by_hand():
    # Camera at the origin looking along +x with z up: camera x = -world y, y = -world z.
    cam = PinholeCamera.look_at(np.zeros(3), np.array([1.0, 0, 0]), focal=1000.0,
                                width=640, height=480)
    uv = cam.project(np.array([[2.0, -0.5, 0.25], [-1.0, 0.0, 0.0]]))
    # p_c = (0.5, -0.25, 2): u = 1000 * 0.5 / 2 + 320, v = 1000 * -0.25 / 2 + 240.
    np.testing.assert_allclose(uv[0], [570.0, 115.0])
    assert np.isnan(uv[1]).all()  # behind the camera
    with pytest.raises(hrc.InvalidArgumentError):
        PinholeCamera.look_at(np.zeros(3), np.zeros(3))


def test_lognormal_against_scipy():
    stats = pytest.importorskip("scipy.stats")
    t = np.linspace(0.01, 2.0, 50)
    mu, sigma = math.log(0.6), 0.3
    np.testing.assert_allclose(lognormal_displacement(t, mu, sigma),
                               stats.lognorm(s=sigma, scale=math.exp(mu)).cdf(t), atol=1e-12)
    np.testing.assert_allclose(lognormal_speed(t, 0.4, mu, sigma),
                               0.4 * stats.lognorm(s=sigma, scale=math.exp(mu)).pdf(t),
                               rtol=1e-10)


def test_hand_model_is_rigid_under_rotation():
    grip = np.array([0.0, 0.5, 1.0])
    local = keypoints_local(grip)
    rot = rotation_rpy(np.array([0.3, -1.0, 2.0]), np.array([0.1, 0.5, -0.4]),
                       np.array([1.0, 0.0, -2.5]))
    np.testing.assert_allclose(np.einsum("tij,tkj->tik", rot, rot), np.broadcast_to(np.eye(3), (3, 3, 3)), atol=1e-12)  # noqa: E501
    world = keypoints_world(np.ones((3, 3)), rot, grip)
    d_local = np.linalg.norm(local[:, 1:] - local[:, :1], axis=2)
    d_world = np.linalg.norm(world[:, 1:] - world[:, :1], axis=2)
    np.testing.assert_allclose(d_world, d_local, atol=1e-12)
    # Closing the hand brings the fingertips towards the wrist.
    tips = [8, 12, 16, 20]
    assert np.all(d_local[2, [t - 1 for t in tips]] < d_local[0, [t - 1 for t in tips]])


def test_trial_is_consistent():
    rng = np.random.default_rng(3)
    cell = default_workcell()
    plan = list(plans())[2]
    tr = simulate_trial(plan, sample_subject(rng), rng, cell=cell, fps=30.0)
    n = len(tr)
    assert tr.keypoints.shape == (n, 21, 2) and tr.hand.shape == (n, 3)
    assert tr.objects.shape == (n, len(OBJECTS), 3)
    np.testing.assert_allclose(np.diff(tr.t), 1 / 30)
    kp = tr.keypoints[tr.valid]
    np.testing.assert_array_equal(kp, np.round(kp))  # integer pixels
    assert (kp[..., 0] >= 0).all() and (kp[..., 0] < 1920).all()
    assert 0.9 < tr.valid.mean() < 1.0 or tr.valid.all()
    # Every action appears, in the plan's order.
    assert list(np.unique(tr.step)) == list(range(9))
    assert np.all(np.diff(tr.step) >= 0)
    # Measurement noise of a few millimetres around the true hand.
    err = tr.hand[tr.valid] - tr.true_hand[tr.valid]
    assert 0.001 < err.std() < 0.02
    # Physiological speeds (m/s).
    assert np.linalg.norm(np.diff(tr.true_hand, axis=0), axis=1).max() * 30 < 3.0
    # Fetching reaches its object, receiving the hand-over point.
    for i, a in enumerate(tr.actions):
        act = HUMAN_ACTIONS[a]
        sel = (tr.step == i) & (tr.kind == KIND_TYPE)
        if act.trajectory_type == "fetching":
            d = np.linalg.norm(tr.true_hand[sel] - cell.pickup[act.obj], axis=1).min()
            assert d < 0.05
        if act.trajectory_type == "receiving":
            d = np.linalg.norm(tr.true_hand[sel] - cell.handover, axis=1).min()
            assert d < 0.05
            j = OBJECTS.index(act.obj)
            np.testing.assert_allclose(tr.objects[np.flatnonzero(sel)[0], j], cell.handover)


def test_subjects_differ_and_runs_repeat():
    a = sample_subject(np.random.default_rng(1))
    b = sample_subject(np.random.default_rng(2))
    assert a != b
    plan = list(plans())[0]
    t1 = simulate_trial(plan, a, np.random.default_rng(5))
    t2 = simulate_trial(plan, a, np.random.default_rng(5))
    np.testing.assert_array_equal(t1.keypoints, t2.keypoints)
    slow = simulate_trial(plan, Subject("slow", tempo=1.3, distraction=0.0), np.random.default_rng(5))
    fast = simulate_trial(plan, Subject("fast", tempo=0.8, distraction=0.0), np.random.default_rng(5))
    assert len(slow) > len(fast)


def test_bad_input():
    rng = np.random.default_rng(0)
    with pytest.raises(hrc.UnknownNameError):
        simulate_trial("cables>cables", Subject("x"), rng)
    with pytest.raises(hrc.InvalidArgumentError):
        simulate_trial(list(plans())[0], Subject("x"), rng, fps=60.0)


def test_plan_labels_follow_the_actions_visibly_begun():
    """§3.3.3: the labels of a frame are the plans consistent with the actions begun so far.
    Oracle: consistent_plans on the ground-truth action prefix, and the onsets' own definition
    (no random frame between an onset and the action's own motion; the hand moving)."""
    from hrc.sim.desktop_task import consistent_plans
    from hrc.sim.human import KIND_RANDOM

    rng = np.random.default_rng(5)
    subject = sample_subject(rng)
    tr = simulate_trial(list(plans())[4], subject, rng)
    on = tr.action_onsets()
    assert np.all(np.diff(on) > 0)
    for i, k in enumerate(on):
        idx = np.flatnonzero(tr.step == i)
        assert idx[0] <= k <= idx[-1]
        first_own = idx[tr.kind[idx] == KIND_TYPE][0]
        assert not (tr.kind[k:first_own] == KIND_RANDOM).any()
    visible, step = tr.plan_labels("visible"), tr.plan_labels("step")
    assert visible[0] == frozenset(plans())  # nothing begun: every plan is a label
    for k in range(len(tr)):
        n_begun = int((on <= k).sum())
        assert visible[k] == consistent_plans(tr.actions[:n_begun])
        assert step[k] == consistent_plans(tr.actions[: tr.step[k] + 1])
        assert step[k] <= visible[k]  # the visible reading only adds labels
    # After the first subtask's first movement, at most two plans; after the second, one.
    assert len(visible[on[0]]) == 2 and len(visible[on[3]]) == 1
    with pytest.raises(hrc.UnknownNameError):
        tr.plan_labels("guess")
