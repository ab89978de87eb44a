"""The §4.4.6 scenario's pieces: the constant-velocity predictor and a trial's bookkeeping."""

from __future__ import annotations

import numpy as np

from hrc.safety import lrmate200id7l
from hrc.sim.safety_scenario import ConstantVelocityPredictor, Scenario, SimulatedHuman


def test_constant_velocity_predictor_is_exact_on_lines_and_its_covariance_grows():
    p = ConstantVelocityPredictor(horizon=5, window=4, noise=0.01, accel_psd=1.0)
    dt = 0.05
    v = np.array([0.4, -0.2, 0.1])
    hist = np.array([[1.0, 2.0, 3.0]]) + np.arange(6)[:, None] * dt * v
    mean, cov = p.predict(hist, dt)
    expect = hist[-1] + np.arange(1, 6)[:, None] * dt * v
    np.testing.assert_allclose(mean, expect, atol=1e-12)
    assert cov.shape == (15, 15)
    np.testing.assert_allclose(cov, cov.T)
    assert np.linalg.eigvalsh(cov).min() > -1e-15
    block_var = [cov[3 * m, 3 * m] for m in range(5)]
    assert all(b > a for a, b in zip(block_var, block_var[1:]))


def test_human_arm_reaches_and_keeps_its_lengths():
    h = SimulatedHuman(base=np.array([1.0, 0.0, -0.2]))
    target = np.array([0.3, 0.2, 0.3])  # out of reach: the torso leans, the arm stretches
    hand = h.reach_hand(target)
    j = h.joints(hand)
    assert abs(np.linalg.norm(j["elbow_right"] - j["shoulder_right"]) - h.upper_arm) < 1e-6
    assert abs(np.linalg.norm(j["hand_right"] - j["elbow_right"]) - h.forearm) < 1e-6
    assert 0 < np.linalg.norm(h.offset) <= h.lean + 1e-12


def test_trials_are_paired_and_report_true_distances():
    sc = Scenario(lrmate200id7l())
    rng = lambda: np.random.default_rng(np.random.SeedSequence([3, 1, 0]))  # noqa: E731
    a = sc.trial(rng(), aggressive=False, use_prediction=True)
    b = sc.trial(rng(), aggressive=False, use_prediction=True)
    assert a == b  # same seed, same trial
    assert np.isfinite(a.min_distance) and a.steps > 0
    assert a.collided == (a.min_distance <= 0.0)
    # From the bones, the envelope's padding is gone: at least the thinnest radius farther.
    assert a.min_skeleton_distance >= a.min_distance + min(sc.model.forearm_radius, sc.model.upper_arm_radius) - 1e-9
    assert a.min_skeleton_distance <= a.min_distance + sc.model.torso_radius + 1e-9


def test_with_the_safety_controller_off_prediction_changes_nothing():
    """Prediction reaches the robot only through the SSA: switched off, both arms of a pair
    are the same trial, and the aggressive hand (aimed at the end effector) then hits it."""
    sc = Scenario(lrmate200id7l())
    hits = 0
    for i in range(6):
        rng = lambda: np.random.default_rng(np.random.SeedSequence([3, 1, i]))  # noqa: E731
        a = sc.trial(rng(), aggressive=True, use_prediction=True, use_safety=False)
        b = sc.trial(rng(), aggressive=True, use_prediction=False, use_safety=False)
        assert a == b
        hits += a.collided
    assert hits >= 1
