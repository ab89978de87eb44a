"""Regression tests of the core audit's confirmed defects (one section per finding).

Each section has the reproducer, asserting the correct behaviour against an independent
oracle (a closed form, a hand computation, a pure-Python recomputation or a property), and a
check that ordinary input gives what it gave before the fix.
"""

from __future__ import annotations

import ast
import math
import pickle
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import hrc
import hrc._core as core

# ----------------------------------------------------------------------------- 1. SSM


def _sp(v_r: float, v_h=1.6, t_r=0.1, a=5.0, c=0.0, z_d=0.05, z_r=0.01) -> float:
    """ISO/TS 15066 S_p, the closed form of the monitor's header."""
    return v_h * (t_r + v_r / a) + v_r * t_r + v_r * v_r / (2 * a) + c + z_d + z_r


def _limit(s: float, v_h=1.6, t_r=0.1, a=5.0, c=0.0, z_d=0.05, z_r=0.01) -> float:
    """The largest v with S_p(v) <= s: the positive root of v²/(2a) + (T_r + v_h/a) v + S_p(0) - s."""
    c0 = _sp(0.0, v_h, t_r, a, c, z_d, z_r) - s
    if c0 >= 0:
        return 0.0
    a2, b = 1 / (2 * a), t_r + v_h / a
    return (-b + math.sqrt(b * b - 4 * a2 * c0)) / (2 * a2)


@pytest.mark.parametrize("robot_speed", [0.0, 1e-300, 1e-9, 0.3, 2.0])
@pytest.mark.parametrize("separation", [-0.05, 0.0, 0.03, 0.06])
def test_ssm_too_close_with_zero_stop_speed_is_a_stop(separation, robot_speed):
    # Before: S = -0.05, v_r = 0 gave 'slow' with scale (0/0).min(1) = 1 (full command while
    # the human is too close); v_r = 1e-9 gave 'slow' with scale 0. The header's definition:
    # stop when S is below the speed-free part S_p(0) = 0.06 m + 1.6 * 0.1 = 0.22 m.
    m = hrc.SeparationMonitor(stop_speed=0.0)
    v = m.evaluate(separation=separation, robot_speed=robot_speed)
    assert separation < _sp(0.0)
    assert v["state"] == "stop" and v["scale"] == 0.0, v
    assert v["speed_limit"] == 0.0


def test_ssm_state_and_scale_always_agree():
    # Property over settings and inputs of every magnitude: never NaN; run <=> scale 1,
    # stop <=> scale 0, slow <=> 0 < scale <= 1 (and then S_p(0) < S < S_p(v_r)).
    for stop_speed in (0.0, 5e-324, 0.01, 0.5):
        for decel in (1e-300, 1e-3, 5.0, 1e300):
            m = hrc.SeparationMonitor(stop_speed=stop_speed, deceleration=decel)
            for s in (-1e9, -0.05, 0.0, 0.1, 0.22, 0.2200001, 0.3, 0.74, 5.0):
                for v_r in (0.0, 5e-324, 1e-9, 0.01, 0.3, 1.0, 1e6):
                    try:
                        e = m.evaluate(separation=s, robot_speed=v_r)
                    except hrc.HrcError:
                        continue  # S_p beyond double precision: documented NumericalError
                    assert not math.isnan(e["scale"]), e
                    if e["state"] == "run":
                        assert e["scale"] == 1.0 and s >= e["protective_distance"]
                    elif e["state"] == "stop":
                        assert e["scale"] == 0.0
                    else:
                        assert 0.0 < e["scale"] <= 1.0, e
                        assert m.protective_distance(0.0) < s < e["protective_distance"]


def test_ssm_valid_input_unchanged():
    # The default monitor against the closed form: the same verdicts as before the fix.
    m = hrc.SeparationMonitor()
    for s in np.linspace(-0.1, 1.5, 33):
        for v_r in (0.0, 0.05, 0.3, 1.0, 1.5):
            e = m.evaluate(separation=float(s), robot_speed=v_r)
            sp, lim = _sp(v_r), _limit(float(s))
            assert e["protective_distance"] == pytest.approx(sp, rel=1e-12)
            assert e["speed_limit"] == pytest.approx(lim, rel=1e-9, abs=1e-15)
            if s >= sp:
                assert (e["state"], e["scale"]) == ("run", 1.0)
            elif lim < 0.01:
                assert (e["state"], e["scale"]) == ("stop", 0.0)
            else:
                assert e["state"] == "slow"
                assert e["scale"] == pytest.approx(min(lim / v_r, 1.0), rel=1e-9)
    # the README's example
    assert m.evaluate(separation=0.5, robot_speed=0.3)["state"] == "run"
    assert m.evaluate(separation=0.5, robot_speed=1.0)["state"] == "slow"


# ----------------------------------------------------------------------------- 2. plan posterior


def test_zero_prior_plan_posterior_is_zero_under_overflow():
    # Before: all NaN. beta * D overflows, the fallback shifted the logits by the least
    # distance of the positive-prior plans (b: 2), and plan a (distance 0, prior 0) got
    # ln 0 - beta (0 - 2) = -inf + inf. The limit: b has all the mass that is not a's 0.
    lib = hrc.PlanLibrary({"a": [1, 2, 3], "b": [7, 8, 9]})
    rec = hrc.PlanRecognizer(lib, beta=1e308, prior=[0.0, 1.0], step_pattern="symmetric1")
    rec.update(1)
    post = rec.update(2)
    assert rec.distances == {"a": 0.0, "b": 2.0}  # hand-computed raw symmetric1 distances
    assert post == {"a": 0.0, "b": 1.0}
    assert rec.best(1) == [("b", 1.0)]


@pytest.mark.parametrize("beta", [1e308, 1e200, 50.0, 1.0])
def test_zero_prior_plan_stays_exactly_zero(beta):
    # a (prior 0) matches the actions best, and b and c reach raw distances >= 2, where
    # 1e308 * D overflows: the fallback's shift (the least distance of b and c) then lies
    # above a's distance
    lib = hrc.PlanLibrary({"a": [1, 2, 3], "b": [7, 8, 9], "c": [9, 9, 4]})
    rec = hrc.PlanRecognizer(lib, beta=beta, prior={"a": 0.0, "b": 1.0, "c": 3.0}, step_pattern="symmetric1")
    for action in (1, 2, 3, 3, 9, 1):
        post = rec.update(action)
        assert post["a"] == 0.0
        assert all(math.isfinite(p) and p >= 0 for p in post.values()), post
        assert sum(post.values()) == pytest.approx(1.0, abs=1e-12)


def test_plan_posterior_valid_input_unchanged():
    # A finite beta: the softmax of ln P(g) - beta D_g, computed here from the distances.
    lib = hrc.PlanLibrary({"cpu-first": [1, 2, 3, 4], "fan-first": [4, 1, 2, 3], "x": [5, 5]})
    prior = np.array([0.5, 0.3, 0.2])
    rec = hrc.PlanRecognizer(lib, beta=20.0, prior=list(prior))
    for action in (1, 1, 2, 4):
        post = rec.update(action)
        d = np.array([rec.distances[n] for n in lib.names])
        logit = np.log(prior) - 20.0 * d
        want = np.exp(logit - logit.max())
        want /= want.sum()
        np.testing.assert_allclose([post[n] for n in lib.names], want, rtol=1e-12, atol=1e-300)


# ----------------------------------------------------------------------------- 3. OE-DTW


def _oedtw_end(query, reference) -> tuple[int, float]:
    """Pure-Python open-end DTW, symmetric2, |x - y| (dtw-python's definition): the first j
    minimizing fl(g[n-1, j] / (n + j + 1)) and that quotient. Python's float arithmetic is
    IEEE double with correct rounding, like the core's."""
    n, m = len(query), len(reference)
    inf = math.inf
    g = [[inf] * m for _ in range(n)]
    for i in range(n):
        for j in range(m):
            d = abs(query[i] - reference[j])
            if i == 0 and j == 0:
                g[i][j] = d
                continue
            best = inf
            if i > 0 and j > 0:
                best = min(best, g[i - 1][j - 1] + 2 * d)
            if j > 0:
                best = min(best, g[i][j - 1] + d)
            if i > 0:
                best = min(best, g[i - 1][j] + d)
            g[i][j] = best
    q = [g[n - 1][j] / (n + j + 1) for j in range(m)]
    j = min(range(m), key=lambda k: (q[k], k))
    return j, q[j]


def test_streaming_oedtw_equals_batch_on_subnormal_data():
    # Before: the stream ended at 4, the batch at 0. Quotients in units of 5e-324:
    # g = [7, 17, 18, 20, 21] / [2, 3, 4, 5, 6] round (half to even) to [4, 6, 4, 4, 4]: j* = 0.
    ref = np.array([7, 10, 1, 2, 1]) * 5e-324
    assert _oedtw_end([0.0], list(ref)) == (0, 4 * 5e-324)
    assert hrc.oedtw([0.0], ref).end == 0
    assert hrc.OpenEndDtw(ref).push(0.0).end == 0


def test_streaming_oedtw_equals_batch_and_oracle_on_tiny_series():
    rng = np.random.default_rng(3)
    for scale in (5e-324, 3e-322, 1e-310, 2.2250738585072014e-308, 1e-300):
        for _ in range(40):
            ref = rng.integers(0, 40, size=int(rng.integers(1, 12))) * scale
            query = rng.integers(0, 40, size=int(rng.integers(1, 8))) * scale
            stream = hrc.OpenEndDtw(ref)
            for k in range(1, len(query) + 1):
                s = stream.push(float(query[k - 1]))
                b = hrc.oedtw(query[:k], ref)
                assert (s.end, s.distance) == (b.end, b.distance), (scale, ref, query[:k])
                assert (s.end, s.distance) == _oedtw_end(list(query[:k]), list(ref))


def test_streaming_oedtw_valid_input_unchanged():
    # The README's stream against the batch call and the pure-Python oracle.
    ref = np.sin(np.linspace(0, 3, 60))
    query = np.sin(np.linspace(0, 1, 12))
    stream = hrc.OpenEndDtw(ref)
    for k in range(1, len(query) + 1):
        s = stream.push(query[k - 1])
        b = hrc.oedtw(query[:k], ref)
        assert (s.end, s.distance, s.raw) == (b.end, b.distance, b.raw)
        j, v = _oedtw_end(list(query[:k]), list(ref))
        assert s.end == j and s.distance == pytest.approx(v, rel=1e-12)
    r = hrc.oedtw([0.0, 1.0, 2.0], [0.0, 1.0, 2.0, 3.0, 4.0])
    assert (r.distance, r.end) == (0.0, 2)


# ----------------------------------------------------------------------------- 4. URDF limits


def _urdf(limit: str, joint_type: str = "revolute") -> str:
    return (
        '<robot name="r"><link name="a"/><link name="b"/>'
        f'<joint name="j1" type="{joint_type}"><parent link="a"/><child link="b"/>'
        f'<axis xyz="0 0 1"/>{limit}</joint></robot>'
    )


@pytest.mark.parametrize("attr,value", [("velocity", "-2"), ("velocity", "nan"), ("effort", "-1"), ("effort", "nan")])
@pytest.mark.parametrize("joint_type", ["revolute", "continuous", "prismatic"])
def test_urdf_negative_or_nan_rate_is_an_error(attr, value, joint_type):
    # Before: velocity -2 or nan became inf, "no velocity limit".
    lim = {"lower": "-1", "upper": "1", "effort": "1", "velocity": "1", attr: value}
    text = "<limit " + " ".join(f'{k}="{v}"' for k, v in lim.items()) + "/>"
    with pytest.raises(hrc.UrdfError, match=rf"joint 'j1': <limit {attr}=.*must be a number >= 0"):
        hrc.Robot.from_urdf_string(_urdf(text, joint_type))


def test_urdf_zero_velocity_means_no_limit():
    # The documented choice: velocity="0" (and no <limit>) is no velocity limit, as MoveIt
    # reads it; a positive velocity is kept exactly.
    for text in ('<limit lower="-1" upper="1" effort="0" velocity="0"/>', "", '<limit lower="-1" upper="1" effort="1" velocity="inf"/>'):
        assert hrc.Robot.from_urdf_string(_urdf(text)).limits["velocity"].tolist() == [math.inf]
    r = hrc.Robot.from_urdf_string(_urdf('<limit lower="-1" upper="1" effort="1" velocity="2.5"/>'))
    assert r.limits["velocity"].tolist() == [2.5]
    assert (r.limits["lower"].tolist(), r.limits["upper"].tolist()) == ([-1.0], [1.0])


@pytest.mark.parametrize("attr", ["lower", "upper"])
def test_urdf_nan_position_limit_says_not_a_number(attr):
    # Before: "lower limit NaN exceeds upper limit 1".
    lim = {"lower": "-1", "upper": "1", "effort": "1", "velocity": "1", attr: "nan"}
    text = "<limit " + " ".join(f'{k}="{v}"' for k, v in lim.items()) + "/>"
    with pytest.raises(hrc.UrdfError, match=rf"joint 'j1': <limit {attr}=\"NaN\">: the {attr} limit is not a finite number") as e:
        hrc.Robot.from_urdf_string(_urdf(text))
    assert "exceeds" not in str(e.value)
    with pytest.raises(hrc.UrdfError, match="lower limit 2 exceeds upper limit 1"):
        hrc.Robot.from_urdf_string(_urdf('<limit lower="2" upper="1" effort="1" velocity="1"/>'))


def test_urdf_valid_input_unchanged():
    # The shipped FANUC description: the limits as its XML states them.
    from hrc.safety import lrmate200id7l_urdf

    path = lrmate200id7l_urdf()
    robot = hrc.Robot.from_urdf(path)
    joints = [j for j in ET.parse(path).getroot().iter("joint") if j.get("type") != "fixed"]
    assert robot.joint_names == [j.get("name") for j in joints]
    for k, j in enumerate(joints):
        lim = j.find("limit")
        assert robot.limits["velocity"][k] == float(lim.get("velocity"))
        assert robot.limits["lower"][k] == float(lim.get("lower"))
        assert robot.limits["upper"][k] == float(lim.get("upper"))


# ----------------------------------------------------------------------------- 5. integer lists


@pytest.mark.parametrize(
    "bad,shown",
    [
        ([-1], r"int -1 at index 0 \(negative\)"),
        ([0, 0.0], r"float 0\.0 at index 1 \(not an integer\)"),
        ([1.5], r"float 1\.5 at index 0 \(not an integer\)"),
        ([None], r"NoneType None at index 0 \(not an integer\)"),
        ([[1]], r"list \[1\] at index 0 \(not an integer\)"),
        ([0, 2**70], rf"int {2**70} at index 1 \(out of range: expected 0 to {2**64 - 1}\)"),
        ([True], r"bool True at index 0"),
    ],
)
def test_index_lists_name_the_bad_element(bad, shown):
    # Before: "... got list", whatever the element.
    with pytest.raises(hrc.ShapeError, match=r"forbid_human: expected a sequence of non-negative integer subtask indices, got " + shown):
        hrc.solve_separation([1.0, 1.0], [1.0, 1.0], 0.0, forbid_human=bad)


def test_labels_name_the_bad_element_and_the_range():
    lo, hi = -(2**63), 2**63 - 1
    lib = hrc.PlanLibrary({"a": [1, 2, 3]})
    with pytest.raises(hrc.ShapeError, match=rf"action: expected an integer label, got int {2**63} \(out of range: expected {lo} to {hi}\)"):
        hrc.PlanRecognizer(lib).update(2**63)
    with pytest.raises(hrc.ShapeError, match=rf"plan 'a': .*got int {2**64} at index 0 \(out of range: expected {lo} to {hi}\)"):
        hrc.PlanLibrary({"a": [2**64]})
    with pytest.raises(hrc.ShapeError, match=r"plan 'a': .*got float 2\.5 at index 1 \(not an integer\)"):
        hrc.PlanLibrary({"a": [1, 2.5]})
    with pytest.raises(hrc.ShapeError, match=r"integer labels, got float 1\.5 at index 0"):
        hrc.dtw([1.5, 2.0], [1, 2], metric="mismatch")
    with pytest.raises(hrc.ShapeError, match=r"got uint64 .* at index 0 \(out of range"):
        hrc.PlanLibrary({"a": np.array([2**63], dtype=np.uint64)})


def test_integer_lists_valid_input_unchanged():
    # Makespans by hand: both to the robot (forbid_human) -> t = 2 + 3; the optimum otherwise.
    t, x_h = hrc.solve_separation([2.0, 3.0], [2.0, 3.0], 0.0, forbid_human=[0, 1])
    assert (t, x_h) == (5.0, [False, False])
    for form in ([0, 1], (0, 1), np.array([0, 1]), np.array([0, 1], dtype=np.uint8), range(2)):
        assert hrc.solve_separation([2.0, 3.0], [2.0, 3.0], 0.0, forbid_human=form) == (5.0, [False, False])
    assert hrc.solve_separation([2.0, 3.0], [2.0, 3.0], 0.0)[0] == 3.0
    lib = hrc.PlanLibrary({"a": [1, 2, 3], "b": np.array([2**63 - 1, -(2**63)])})
    assert lib["b"] == [2**63 - 1, -(2**63)]
    rec = hrc.PlanRecognizer(lib)
    rec.update(np.int64(1))
    rec.update(2)
    assert rec.match_end("a") == 1


# ----------------------------------------------------------------------------- 6. bools


def _caps() -> hrc.Capsules:
    return hrc.Capsules([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], [0.1])


@pytest.mark.parametrize("flag", [True, False, np.bool_(True), np.bool_(False)])
def test_a_lone_bool_is_not_a_number(flag):
    # Before: inflated(True) grew every radius by 1 m (the rule of every float setting:
    # a bool is not read as 0 or 1).
    with pytest.raises(hrc.ShapeError, match=rf"extra: expected a number or an array of numbers, got bool {flag} \(a bool is not read as 0 or 1\)"):
        _caps().inflated(flag)
    with pytest.raises(hrc.ShapeError, match="radius: .*a bool is not read"):
        hrc.Capsules([[0.0, 0.0, 0.0]], [[0.0, 0.0, 1.0]], flag)
    with pytest.raises(hrc.ShapeError, match="init: expected one real number, got .*bool"):
        hrc.NoiseEstimator(3, init=flag)
    model = hrc.SigmaLognormal([[0.2, -0.1, -1.0, 0.3]])
    with pytest.raises(hrc.ShapeError, match="t: .*a bool is not read"):
        model.evaluate(flag)
    with pytest.raises(hrc.ShapeError, match="query sample.*bool"):
        hrc.OpenEndDtw(np.zeros((3, 1))).push(flag)


def test_bool_arrays_are_arrays():
    # Unchanged: a bool array, also a 0-d one, is read as 0s and 1s as numpy casts it (as
    # a list of bools is); a scalar setting read as one real number refuses it (as before).
    c = _caps()
    assert c.inflated(np.array([True])).radius.tolist() == [1.1]
    assert c.inflated(np.array(False)).radius.tolist() == [0.1]
    with pytest.raises(hrc.ShapeError, match="init: expected one real number"):
        hrc.NoiseEstimator(3, init=np.array(True))


def _fit_data():
    t = np.linspace(0.0, 1.0, 46)
    v = 0.3 * np.exp(-((np.log(t + 0.05) + 1.0) ** 2) / (2 * 0.3**2))
    return t, v


@pytest.mark.parametrize("flag", [True, False, np.bool_(True)])
def test_counts_refuse_bools(flag):
    # Before: RlsPaa(True, 2) had one feature, n_components=True one component.
    t, v = _fit_data()
    calls = {
        "RlsPaa n_features": lambda: hrc.RlsPaa(flag, 2),
        "RlsPaa n_outputs": lambda: hrc.RlsPaa(2, flag),
        "constant_gain": lambda: hrc.RlsPaa.constant_gain(flag, 2, gain=0.1),
        "MseePropagator window": lambda: hrc.MseePropagator(2, 2, window=flag),
        "KroneckerMsee": lambda: hrc.KroneckerMsee(flag, 2),
        "NoiseEstimator n": lambda: hrc.NoiseEstimator(flag),
        "fit n_components": lambda: hrc.SigmaLognormal.fit(t, v, n_components=flag),
        "fit n_starts": lambda: hrc.SigmaLognormal.fit(t, v, n_starts=flag),
        "fit max_iter": lambda: hrc.SigmaLognormal.fit(t, v, max_iter=flag),
        "fit_bounds": lambda: hrc.SigmaLognormal.fit_bounds(t, v, flag),
        "jacobian axis": lambda: hrc.SigmaLognormal([[0.2, -0.1, -1.0, 0.3]]).jacobian(t, flag),
        "best k": lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]})).best(flag),
        "dtw window": lambda: hrc.dtw([1.0, 2.0], [1.0, 2.0], window=flag),
        "OpenEndDtw window": lambda: hrc.OpenEndDtw([1.0, 2.0], window=flag),
    }
    for name, call in calls.items():
        with pytest.raises(hrc.InvalidArgumentError, match="a bool is not read as 0 or 1"):
            call()
        assert name


def test_numbers_and_counts_valid_input_unchanged():
    t, v = _fit_data()
    a = hrc.SigmaLognormal.fit(t, v, n_components=3)
    b = hrc.SigmaLognormal.fit(t, v, n_components=np.int64(3), n_starts=np.uint8(3), max_iter=30)
    np.testing.assert_array_equal(a.params, b.params)
    assert hrc.RlsPaa(np.int32(4), 2).n_features == 4
    c = _caps()
    assert c.inflated(0.05).radius.tolist() == [0.1 + 0.05]
    assert c.inflated(np.float64(0.05)).radius.tolist() == [0.1 + 0.05]
    assert c.inflated([0.05]).radius.tolist() == [0.1 + 0.05]
    assert c.inflated(1).radius.tolist() == [1.1]
    np.testing.assert_array_equal(hrc.NoiseEstimator(2, init=0.3).value, 0.3 * np.eye(2))
    np.testing.assert_array_equal(hrc.NoiseEstimator(2, init=2).value, 2.0 * np.eye(2))
    np.testing.assert_array_equal(a.evaluate(0.5), a.evaluate([0.5]))
    assert hrc.dtw([1.0, 2.0], [1.0, 2.0], window=1).distance == 0.0


# ----------------------------------------------------------------------------- 7. messages


def test_rls_messages_name_the_argument_given():
    # Before: "invalid max_trace: ... got inf" with no max_trace passed.
    with pytest.raises(hrc.InvalidArgumentError, match=r"invalid init_gain: the default max_trace n_features · init_gain = 5 · 1e308 overflows.*pass a finite max_trace"):
        hrc.RlsPaa(5, 2, init_gain=1e308)
    assert hrc.RlsPaa(5, 2, init_gain=1e308, max_trace=1e300).max_trace == 1e300
    with pytest.raises(hrc.InvalidArgumentError, match="invalid max_trace"):
        hrc.RlsPaa(5, 2, max_trace=math.inf)
    # Before: "invalid init_gain" for constant_gain's `gain`.
    for g in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(hrc.InvalidArgumentError, match=r"^invalid gain: the gain must be finite and positive") as e:
            hrc.RlsPaa.constant_gain(5, 2, gain=g)
        assert "init_gain" not in str(e.value)
        with pytest.raises(hrc.InvalidArgumentError, match="^invalid init_gain"):
            hrc.RlsPaa(5, 2, init_gain=g)


def test_rls_valid_input_unchanged():
    # The default trace bound n_f · δ, and one update by hand: P = δ I, φ = e_0, λ1 = λ2 = 1:
    # the gain is δ/(1 + δ) on θ[:, 0] and P[0, 0] becomes δ/(1 + δ).
    r = hrc.RlsPaa(5, 2, forgetting=1.0, init_gain=4.0)
    assert r.max_trace == 20.0
    err = r.update([1.0, 0, 0, 0, 0], [1.0, -2.0])
    assert err.tolist() == [1.0, -2.0]
    np.testing.assert_allclose(r.theta[:, 0], [0.8, -1.6], rtol=1e-15)
    assert r.gain[0, 0] == pytest.approx(0.8, rel=1e-15)
    assert hrc.RlsPaa.constant_gain(5, 2, gain=0.1).max_trace == pytest.approx(0.5)


# ----------------------------------------------------------------------------- 8. covariances


def _stepped(kind: str):
    rls = hrc.RlsPaa(3, 2, forgetting=0.98, init_gain=10.0)
    phi = np.array([1.0, 0.5, 1.0])
    rls.update(phi, [0.3, -0.1])
    return rls, phi, (hrc.KroneckerMsee if kind == "kron" else hrc.MseePropagator)(3, 2, window=3)


def _is_covariance(a: np.ndarray) -> bool:
    """The definition, with numpy: symmetric to 1e-9 of the largest entry, and no eigenvalue
    below -1e-9 times the largest in magnitude."""
    scale = np.abs(a).max()
    if scale == 0:
        return True
    if np.abs(a - a.T).max() > 1e-9 * scale:
        return False
    eig = np.linalg.eigvalsh(0.5 * (a + a.T))
    return bool(eig[0] >= -1e-9 * np.abs(eig).max())


BAD_COVARIANCES = [
    [[1.0, 0.5], [0.0, 1.0]],  # asymmetric (the audit's)
    [[1.0, 2.0], [2.0, 1.0]],  # symmetric, eigenvalues 3 and -1
    [[1.0, 0.5 + 1e-6], [0.5, 1.0]],
    [[1.0, 0.0], [0.0, -1e-6]],  # diagonal < 0 (refused before too)
]
GOOD_COVARIANCES = [
    [[1.0, 0.5], [0.5, 1.0]],
    [[1.0, 1.0], [1.0, 1.0]],  # singular PSD
    [[0.0, 0.0], [0.0, 0.0]],
    [[1.0, 0.5 + 1e-12], [0.5, 1.0]],  # rounding-level asymmetry
    [[2e-4, 0.0], [0.0, 0.0]],
]


@pytest.mark.parametrize("kind", ["kron", "blocks"])
@pytest.mark.parametrize("noise", BAD_COVARIANCES)
def test_msee_refuses_a_noise_that_is_not_a_covariance(kind, noise):
    # Before: an asymmetric Var(w) was accepted and X came out asymmetric.
    assert not _is_covariance(np.array(noise))
    rls, phi, m = _stepped(kind)
    with pytest.raises(hrc.InvalidArgumentError, match="noise variance"):
        m.propagate_predict(rls, phi, noise, phi)
    with pytest.raises(hrc.InvalidArgumentError, match="noise variance"):
        m.prediction_msee(phi, noise)
    if kind == "kron":
        with pytest.raises(hrc.InvalidArgumentError, match="noise variance"):
            m.param_msee(noise)
    else:
        with pytest.raises(hrc.InvalidArgumentError, match="noise variance"):
            m.propagate(rls, phi, noise)
    # refused without a trace: the step can still follow the update
    m.propagate_predict(rls, phi, np.eye(2) * 1e-2, phi)


@pytest.mark.parametrize("noise", GOOD_COVARIANCES)
def test_msee_covariance_valid_input_unchanged(noise):
    assert _is_covariance(np.array(noise))
    rls, phi, kron = _stepped("kron")
    _, _, blocks = _stepped("blocks")
    a = kron.propagate_predict(rls, phi, noise, phi)
    b = blocks.propagate_predict(rls, phi, noise, phi)
    # Two independent forms of (4.8)-(4.11) agree, and the outputs are symmetric (to the
    # rounding-level asymmetry of an accepted noise, which is used as given, as before).
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, rtol=1e-10, atol=1e-15)
        np.testing.assert_allclose(x, x.T, rtol=1e-10, atol=1e-15)
    np.testing.assert_allclose(blocks.param_msee, kron.param_msee(noise), rtol=1e-10, atol=1e-15)


@pytest.mark.parametrize("init", [[[1.0, 3.0], [0.0, -1.0]], [[1.0, 3.0], [3.0, 1.0]], -np.eye(9), [[1.0, 0.5], [0.0, 1.0]]])
def test_noise_init_must_be_a_covariance(init):
    # Before: [[1, 3], [0, -1]] became [[1.40, 0.75], [0.75, 0.40]] and -eye(9) became 1e-8 I.
    a = np.array(init)
    assert not _is_covariance(a)
    with pytest.raises(hrc.InvalidArgumentError, match=r"noise init: expected a (symmetric|positive semi-definite) covariance"):
        hrc.NoiseEstimator(len(a), init=a)


@pytest.mark.parametrize("part", BAD_COVARIANCES)
def test_noise_update_refuses_a_parameter_part_that_is_not_a_covariance(part):
    """Φ X_θ̃θ̃ Φᵀ was symmetrized and subtracted whatever it was; refused, the estimate
    is unchanged."""
    assert not _is_covariance(np.array(part))
    est = hrc.NoiseEstimator(2, memory=0.5, init=0.3)
    with pytest.raises(hrc.InvalidArgumentError, match=r"param_part: expected a (symmetric|positive semi-definite) covariance"):
        est.update([0.1, 0.2], part)
    np.testing.assert_array_equal(est.value, 0.3 * np.eye(2))


@pytest.mark.parametrize("part", GOOD_COVARIANCES)
def test_noise_update_with_a_covariance_part_is_the_ewma(part):
    """Valid input: the EWMA of e eᵀ − part (floored), as before."""
    est = hrc.NoiseEstimator(2, memory=0.5, init=1.0)
    e = np.array([0.3, -0.2])
    expected = 0.5 * np.eye(2) + 0.5 * (np.outer(e, e) - 0.5 * (np.array(part) + np.array(part).T))
    w, v = np.linalg.eigh(expected)
    np.testing.assert_allclose(est.update(e, part), (v * np.maximum(w, 1e-8)) @ v.T, rtol=1e-10, atol=1e-15)


def test_noise_init_valid_input_unchanged():
    init = np.array([[2.0, 0.5], [0.5, 1.0]])
    est = hrc.NoiseEstimator(2, memory=0.5, init=init)
    np.testing.assert_allclose(est.value, init, rtol=1e-15)
    np.testing.assert_allclose(est.update([2.0, 0.0]), 0.5 * init + 0.5 * np.diag([4.0, 0.0]), rtol=1e-12)
    # a singular PSD init is floored as before
    sing = hrc.NoiseEstimator(2, init=[[1.0, 0.0], [0.0, 0.0]], floor=1e-6).value
    np.testing.assert_allclose(sing, np.diag([1.0, 1e-6]), rtol=1e-12)
    # a Gram matrix with rounding-level asymmetry passes
    rng = np.random.default_rng(0)
    g = rng.normal(size=(9, 4))
    gram = g @ g.T
    assert hrc.NoiseEstimator(9, init=gram).value.shape == (9, 9)


# ----------------------------------------------------------------------------- 9. pickling


def _error_classes() -> list[type]:
    return [getattr(hrc, n) for n in hrc.__all__ if isinstance(getattr(hrc, n), type) and issubclass(getattr(hrc, n), hrc.HrcError)]


@pytest.mark.parametrize("cls", _error_classes(), ids=lambda c: c.__name__)
def test_errors_pickle(cls):
    # Before: "Can't pickle <class '_core.UrdfError'>: import of module '_core' failed".
    e = cls("a message")
    again = pickle.loads(pickle.dumps(e))
    assert type(again) is cls and str(again) == "a message"
    assert cls.__module__ == "hrc._core" and getattr(core, cls.__name__) is cls
    assert isinstance(again, hrc.HrcError) and isinstance(again, ValueError)


def test_errors_raised_by_the_core_pickle():
    with pytest.raises(hrc.UrdfError) as e:
        hrc.Robot.from_urdf_string("<robot")
    again = pickle.loads(pickle.dumps(e.value))
    assert type(again) is hrc.UrdfError and str(again) == str(e.value)
    assert len(_error_classes()) == 10


# ----------------------------------------------------------------------------- 10. stub


def _stub_class(name: str) -> ast.ClassDef:
    tree = ast.parse((Path(hrc.__file__).parent / "_core.pyi").read_text(encoding="utf-8"))
    return next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name)


def _stub_properties(cls: ast.ClassDef) -> set[str]:
    return {f.name for f in cls.body if isinstance(f, ast.FunctionDef) and any(getattr(d, "id", None) == "property" for d in f.decorator_list)}


def test_read_only_attributes_are_stub_properties_and_read_only():
    from hrc.safety import lrmate200id7l_urdf

    robot = hrc.Robot.from_urdf(lrmate200id7l_urdf())
    ctl = hrc.SafetyController(robot, d_min=0.2, dt=0.04)
    mon = hrc.SeparationMonitor(human_speed=1.2)
    for obj, names in ((ctl, ("d_min", "k_phi", "eta", "dt", "joint_limits")), (mon, ("human_speed",))):
        props = _stub_properties(_stub_class(type(obj).__name__))
        assert set(names) <= props
        annotated = {f.target.id for f in _stub_class(type(obj).__name__).body if isinstance(f, ast.AnnAssign)}
        assert not set(names) & annotated
        for n in names:
            with pytest.raises(AttributeError):
                setattr(obj, n, getattr(obj, n))
    assert (ctl.d_min, ctl.k_phi, ctl.eta, ctl.dt, ctl.joint_limits) == (0.2, 0.2, 0.01, 0.04, True)
    assert mon.human_speed == 1.2


def test_capsules_stub_says_nonfinite_error():
    doc = ast.get_docstring(_stub_class("Capsules"))
    assert "finite (NonFiniteError" in doc
    with pytest.raises(hrc.NonFiniteError):
        hrc.Capsules([[math.nan, 0, 0]], [[0, 0, 1]], [0.1])
    with pytest.raises(hrc.NonFiniteError):
        hrc.Capsules([[0, 0, 0]], [[0, 0, 1]], [math.inf])
    with pytest.raises(hrc.InvalidArgumentError):
        hrc.Capsules([[1e7, 0, 0]], [[0, 0, 1]], [0.1])


MESH_URDF = ('<robot name="m"><link name="a"><collision><geometry><mesh filename="meshes/absent.stl"/>'
             "</geometry></collision></link></robot>")


def test_from_urdf_string_missing_relative_mesh_names_base_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(hrc.UrdfError, match=r"file not found at meshes/absent.stl \(relative mesh names of a URDF string resolve against base_dir, and without one against the current directory"):
        hrc.Robot.from_urdf_string(MESH_URDF)
    with pytest.raises(hrc.UrdfError, match=rf"resolve against base_dir \({tmp_path / 'sub'}\)"):
        hrc.Robot.from_urdf_string(MESH_URDF, base_dir=str(tmp_path / "sub"))
    # from a file, relative names resolve against its folder: no base_dir to name
    f = tmp_path / "r.urdf"
    f.write_text(MESH_URDF)
    with pytest.raises(hrc.UrdfError) as e:
        hrc.Robot.from_urdf(f)
    assert "base_dir" not in str(e.value) and str(tmp_path / "meshes" / "absent.stl") in str(e.value)


def test_from_urdf_string_relative_mesh_valid_input_unchanged(tmp_path, monkeypatch):
    # A relative mesh resolves against base_dir, and without one against the current
    # directory (as documented now); the hull is the same either way.
    from hrc.safety import lrmate200id7l_urdf

    stl = tmp_path / "meshes" / "box.stl"
    stl.parent.mkdir()
    tri = [((0, 0, 0), (1, 0, 0), (0, 1, 0)), ((0, 0, 0), (0, 1, 0), (0, 0, 1)), ((0, 0, 0), (0, 0, 1), (1, 0, 0)), ((1, 0, 0), (0, 1, 0), (0, 0, 1))]
    stl.write_text("solid t\n" + "".join(
        "facet normal 0 0 0\nouter loop\n" + "".join(f"vertex {x} {y} {z}\n" for x, y, z in t) + "endloop\nendfacet\n" for t in tri
    ) + "endsolid t\n")
    xml = MESH_URDF.replace("absent.stl", "box.stl")
    caps = hrc.Capsules([[2.0, 0.0, 0.0]], [[2.0, 0.0, 1.0]], [0.1])
    a = hrc.Robot.from_urdf_string(xml, base_dir=str(tmp_path))
    monkeypatch.chdir(tmp_path)
    b = hrc.Robot.from_urdf_string(xml)
    da, db = a.distance(np.zeros(0), caps).min, b.distance(np.zeros(0), caps).min
    # the tetrahedron's nearest point (1, 0, 0) to the segment x = 2, radius 0.1: 1 - 0.1
    assert da == db == pytest.approx(0.9, abs=1e-9)
    assert hrc.Robot.from_urdf(lrmate200id7l_urdf()).dof == 6
