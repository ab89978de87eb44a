"""Target-object Bayes filter (§3.2.2): closed-form cases, properties, bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import hrc
from hrc.recognition import TargetEstimator, transition_models


def _two_objects(beta=1.5, sigma=0.1, values="cosine"):
    return TargetEstimator(["reach", "other"], ["a", "b"], values={"reach": values,
                           "other": "constant"}, compatible={"reach": ["a", "b"],
                           "other": ["b"]}, sigma=sigma, beta=beta, tau=0.0, v_ref=0.01)


def test_closed_form_two_updates():
    """Eq. 3.2 by hand: object a straight ahead (cos 1), b at a right angle (cos 0)."""
    sigma, beta = 0.1, 1.5
    est = _two_objects(beta, sigma)
    pos = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    # First frame: no movement yet; the still hand is judged by distance (1 m to both).
    b1 = est.update("reach", np.zeros(3), pos)
    # P(reach | o): a acts with reach only -> (1-s)/((1-s)+s); b with both -> (1-s)/(2(1-s)).
    t_a = (1 - sigma) / ((1 - sigma) + sigma)
    t_b = 0.5
    expect = np.array([t_a, t_b]) / (t_a + t_b)
    np.testing.assert_allclose(b1, expect, rtol=1e-12)
    # Second frame: move 0.1 m along x (gate = 1): V_a = cos 0 = 1, V_b = cos 90° = 0.
    b2 = est.update("reach", np.array([0.1, 0.0, 0.0]), pos, dt=1.0)
    q = np.array([[1 - sigma, sigma], [sigma, 1 - sigma]])  # both compatible with reach
    pred = b1 @ q
    post = np.array([t_a, t_b]) * np.exp(beta * np.array([1.0, 0.0])) * pred
    np.testing.assert_allclose(b2, post / post.sum(), rtol=1e-12)


def test_sine_prefers_the_circled_object():
    est = TargetEstimator(["wind"], ["centre", "side"], values={"wind": "sine"}, tau=0.0)
    pos = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0]])
    r, n = 0.05, 60
    for k in range(n):
        phi = 2 * np.pi * k / 30
        belief = est.update(0, np.array([r * np.cos(phi), r * np.sin(phi), 0.0]), pos)
    assert belief[0] > 0.95


def test_reach_converges_to_the_target_and_switches():
    est = _two_objects(beta=2.0, sigma=0.01)
    pos = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    h = np.zeros(3)
    for _ in range(20):
        h = h + np.array([0.02, 0.0, 0.0])
        b = est.update(0, h, pos)
    assert b[0] > 0.99
    for _ in range(20):
        h = h + np.array([-0.02, 0.03, 0.0]) * 0.7
        b = est.update(0, h, pos)
    assert b[1] > 0.9


def test_figure_3_4_blocks_from_the_books_sets():
    """With fetch: all, screw: CPU fan, wind: tape, the rule gives Fig. 3.4 (right)."""
    s = 0.01
    objs = ["cpu_fan", "system_fan", "tape"]
    types = ["fetch", "screw", "wind"]
    _, q = transition_models(types, objs, {"fetch": objs, "screw": ["cpu_fan"],
                                           "wind": ["tape"]}, sigma=s)
    hi, lo = 1 - s, s
    fig = {
        "fetch": [[hi, lo, lo], [lo, hi, lo], [lo, lo, hi]],
        "screw": [[hi, lo, lo], [hi, lo, lo], [hi, lo, lo]],
        "wind": [[lo, lo, hi], [lo, lo, hi], [lo, lo, hi]],
    }
    for i, m in enumerate(types):
        f = np.array(fig[m])
        np.testing.assert_allclose(q[i], f / f.sum(axis=1, keepdims=True), rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3), st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
                          st.floats(0, 0.5)), min_size=1, max_size=20),
       st.sampled_from(["figure", "persist"]))
def test_belief_is_a_distribution(steps, rule):
    import importlib

    importlib.import_module("hrc.recognition.pipeline")  # import check only
    from hrc.sim import desktop_task as task
    from hrc.sim.workcell import default_workcell

    comp: dict[str, list[str]] = {m: [] for m in task.TRAJECTORY_TYPES}
    for a in task.HUMAN_ACTIONS.values():
        comp[a.trajectory_type].append(a.obj)
    est = TargetEstimator(task.TRAJECTORY_TYPES, task.OBJECTS, values={
        "fetching": "cosine", "screwing": "distance", "receiving": "cosine", "taping": "sine"},
        compatible=comp, rule=rule)
    pos = default_workcell().object_positions({}, {})
    for m, x, y, z in steps:
        b = est.update(m, np.array([x, y, z]), pos)
        assert np.all(b >= 0) and abs(b.sum() - 1) < 1e-12


def test_lost_hand_holds_the_estimate():
    est = _two_objects()
    pos = np.eye(3)[:2]
    est.update(0, np.zeros(3), pos)
    b = est.update(0, np.array([0.05, 0.0, 0.0]), pos)
    held = est.update(0, np.array([np.nan, 0.0, 0.0]), pos)
    np.testing.assert_array_equal(b, held)
    # The next valid frame moves on from the last valid hand position.
    after = est.update(0, np.array([0.1, 0.0, 0.0]), pos)
    assert after[0] > b[0]


def test_bad_input():
    est = _two_objects()
    pos = np.eye(3)[:2]
    with pytest.raises(hrc.UnknownNameError):
        est.update("juggling", np.zeros(3), pos)
    with pytest.raises(hrc.UnknownNameError):
        est.update(5, np.zeros(3), pos)
    with pytest.raises(hrc.ShapeError):
        est.update(0, np.zeros(3), np.zeros((3, 3)))
    with pytest.raises(hrc.ShapeError):
        est.update(0, np.zeros(2), pos)
    with pytest.raises(hrc.NonFiniteError):
        est.update(0, np.zeros(3), np.array([[np.nan, 0, 0], [0, 1, 0]]))
    with pytest.raises(hrc.InvalidArgumentError):
        est.update(0, np.zeros(3), pos, dt=0.0)
    with pytest.raises(hrc.UnknownNameError):
        TargetEstimator(["a"], ["x"], values={"a": "tangent"})
    with pytest.raises(hrc.InvalidArgumentError):
        TargetEstimator(["a", "b"], ["x"], values={"a": "cosine"})
    with pytest.raises(hrc.UnknownNameError):
        transition_models(["a"], ["x"], {"a": ["y"]})
    with pytest.raises(hrc.ShapeError):
        TargetEstimator(["a"], ["x", "y"], values={"a": "cosine"},
                        type_given_object=np.ones((1, 1, 1)), object_transition=np.ones((1, 1)))


def test_non_finite_parameters_repeated_names_and_infinite_dt_are_refused():
    """beta = inf made every likelihood NaN (the motion term silently dropped); v_ref, d_ref,
    d_cap or tau = inf silently removed a term; repeated type or object names made names
    ambiguous; dt = inf was accepted."""
    values = {"a": "cosine"}
    for key in ("beta", "v_ref", "d_ref", "d_cap", "tau"):
        with pytest.raises(hrc.InvalidArgumentError, match="finite"):
            TargetEstimator(["a"], ["x", "y"], values=values, **{key: float("inf")})
    with pytest.raises(hrc.InvalidArgumentError, match="distinct"):
        TargetEstimator(["a"], ["x", "x"], values=values)
    with pytest.raises(hrc.InvalidArgumentError, match="distinct"):
        TargetEstimator(["a", "a"], ["x"], values=values)
    est = _two_objects()
    pos = np.eye(3)[:2]
    with pytest.raises(hrc.InvalidArgumentError, match="dt"):
        est.update(0, np.zeros(3), pos, dt=float("inf"))
    np.testing.assert_array_equal(est.belief, est.prior)


def test_prior_weights_whose_sum_overflows_keep_their_proportions():
    """The prior [1.5e308, 1e308] summed to inf and became [0, 0]: the belief stayed zero."""
    big = TargetEstimator(["a"], ["x", "y"], values={"a": "distance"}, prior=[1.5e308, 1e308])
    small = TargetEstimator(["a"], ["x", "y"], values={"a": "distance"}, prior=[3.0, 2.0])
    np.testing.assert_allclose(big.prior, [0.6, 0.4], rtol=1e-15)
    pos = np.eye(3)[:2]
    for h in (np.zeros(3), np.array([0.5, 0.0, 0.0])):
        np.testing.assert_allclose(big.update(0, h, pos), small.update(0, h, pos), rtol=1e-12)


def test_non_integer_type_indices_bad_arrays_and_huge_coordinates_are_refused():
    """1.7 was read as type 1; complex/str input was cast; a 1e308 m coordinate overflowed
    the distances (the motion term was then silently dropped). Refused, belief unchanged."""
    est = _two_objects()
    pos = np.eye(3)[:2]
    est.update(0, np.zeros(3), pos)
    belief = est.belief.copy()
    for m in (1.7, 1.0, None):
        with pytest.raises((hrc.InvalidArgumentError, hrc.UnknownNameError)):
            est.update(m, np.full(3, 0.1), pos)
    with pytest.raises(hrc.InvalidArgumentError, match="1e\\+308 m is beyond"):
        est.update(0, np.full(3, 0.1), np.array([[1e308, 0, 0], [0, 1, 0]]))
    with pytest.raises(hrc.InvalidArgumentError, match="hand"):
        est.update(0, np.array([1e308, 0, 0]), pos)
    with pytest.raises(hrc.ShapeError):
        est.update(0, np.full(3, 0.1) + 1j, pos)
    with pytest.raises(hrc.ShapeError):
        est.update(0, np.full(3, 0.1), [[1, 0, 0], [0, 1]])
    with pytest.raises(hrc.ShapeError):
        est.update(0, np.full(3, 0.1), "abc")
    with pytest.raises(hrc.ShapeError):
        est.update(0, np.full(3, 0.1), pos, dt=0.1 + 0j)
    np.testing.assert_array_equal(est.belief, belief)
    # Integers of any kind are types; the refused calls left the filter where it was.
    fresh = _two_objects()
    fresh.update(0, np.zeros(3), pos)
    np.testing.assert_array_equal(est.update(np.int64(1), np.full(3, 0.1), pos),
                                  fresh.update(1, np.full(3, 0.1), pos))
