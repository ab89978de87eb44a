"""The §4.4.6 scenario's pieces: the constant-velocity predictor and a trial's bookkeeping."""

from __future__ import annotations

import numpy as np
import pytest

import hrc
from hrc.safety import lrmate200id7l
from hrc.sim.safety_scenario import ConstantVelocityPredictor, Scenario, ScenarioConfig, SimulatedHuman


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


@pytest.mark.parametrize("field, bad, msg", [
    ("dt", -0.02, "dt: expected a finite number > 0, got -0.02"),
    ("eta", 0.0, "eta: expected a finite number > 0"),
    ("noise", -0.01, "noise: expected a finite number >= 0"),
    ("d_min", float("nan"), "d_min: expected a finite number >= 0, got nan"),
    ("latency_steps", 2.5, r"latency_steps: expected an integer in \[0, 1000000\], got 2.5"),
    ("future_steps", 0, r"future_steps: expected an integer in \[1, 1000000\], got 0"),
    ("aggressive_speed", (1.6, 1.0), r"aggressive_speed: expected low <= high, got \(1.6, 1.0\)"),
    ("normal_speed", 0.5, r"normal_speed: expected two speeds \(low, high\)"),
    ("normal_speed", (0.0, 0.5), "normal_speed: expected a finite number > 0, got 0.0"),
])
def test_scenario_config_refuses_settings_out_of_range(field, bad, msg):
    """ScenarioConfig took anything: dt=-1 or "x" only failed (or ran backwards) inside a
    trial, latency_steps=2.5 broke the delay line."""
    with pytest.raises(hrc.InvalidArgumentError, match=msg):
        ScenarioConfig(**{field: bad})


@pytest.mark.parametrize("bad", [True, "0.02", [0.02]])
def test_scenario_config_settings_are_one_number(bad):
    with pytest.raises(hrc.ShapeError, match="dt: expected"):
        ScenarioConfig(dt=bad)
    with pytest.raises(hrc.InvalidArgumentError, match="future_steps: expected an integer"):
        ScenarioConfig(future_steps=bad)  # a count, as hrc's integer() reads counts


def test_scenario_config_reads_numpy_settings_as_the_python_ones():
    cfg = ScenarioConfig(dt=np.float64(0.02), latency_steps=np.int64(5), aggressive_speed=[1.0, 1.6])
    assert cfg == ScenarioConfig()
    assert type(cfg.dt) is float and type(cfg.latency_steps) is int and cfg.aggressive_speed == (1.0, 1.6)


def test_scenario_and_human_name_their_bad_arguments():
    robot = lrmate200id7l()
    for kwargs, msg in (({"robot": None}, "robot: expected an hrc.Robot, got NoneType"),
                        ({"robot": robot, "config": {"dt": 0.02}}, "config: expected a ScenarioConfig or None, got dict"),
                        ({"robot": robot, "predictor": "cv"}, r"predictor: expected an object with predict\(history, dt\)")):
        with pytest.raises(hrc.InvalidArgumentError, match=msg):
            Scenario(**kwargs)
    with pytest.raises(hrc.ShapeError, match=r"base: expected 3 finite coordinates \(m\), got shape \(2,\)"):
        SimulatedHuman(base=np.array([1.0, 0.0]))
    with pytest.raises(hrc.NonFiniteError, match=r"base: expected 3 finite coordinates \(m\), got array"):
        SimulatedHuman(base=np.array([1.0, np.nan, 0.0]))
    with pytest.raises(hrc.NonFiniteError, match=r"offset: expected 3 finite coordinates"):
        SimulatedHuman(base=np.zeros(3), offset=[0.0, 0.0, np.inf])
    with pytest.raises(hrc.InvalidArgumentError, match="forearm: expected a finite number > 0"):
        SimulatedHuman(base=np.zeros(3), forearm=-0.27)
    base = np.array([1.0, 0.0, -0.2])
    human = SimulatedHuman(base=base)
    base[0] = 9.0  # the caller's array is not the human's
    assert human.base[0] == 1.0
