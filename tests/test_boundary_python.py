"""Bad input at the Python entry points that converted their arguments with
``np.asarray(x, dtype=float)`` themselves: that drops an imaginary part (with only numpy's
warning), parses text, reads a masked value's hidden data and raises numpy's own errors on
ragged input. Each entry point must now raise hrc's error naming the argument, and give on
valid input exactly what the plain ``np.asarray`` conversion gave."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import hrc
from hrc import InvalidArgumentError, NonFiniteError, ShapeError

# Values that are not real numbers, each with the message it must raise.
NOT_REAL = [
    pytest.param(np.array([0.1, 0.2, 0.3]) + 1e-3j, "real numbers", id="complex"),
    pytest.param(["0.1", "0.2", "0.3"], "real numbers", id="text-list"),
    pytest.param(np.array([0.1, "0.2", 0.3], dtype=object), "text", id="text-object"),
    pytest.param("0.1", "real numbers", id="str"),
    pytest.param([[0.1, 0.2], [0.3]], "real numbers", id="ragged"),
    pytest.param(np.ma.masked_array([0.1, 0.2, 0.3], mask=[0, 1, 0]), "masked", id="masked"),
]
NOT_FINITE = [pytest.param(np.nan, id="nan"), pytest.param(np.inf, id="inf")]


@pytest.fixture(autouse=True)
def _numpy_warnings_are_errors():
    # A ComplexWarning or a masked-to-NaN warning means numpy converted the bad input.
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield


def _with(value, i=0, base=(0.1, 0.2, 0.3)):
    """``base`` as a float array with element ``i`` replaced by ``value``."""
    a = np.array(base, dtype=float)
    a[i] = value
    return a


# ----------------------------------------------------------------------------- long term
def _model():
    return hrc.SigmaLognormal(np.array([[[0.2, -0.05, -1.0, 0.3], [0.02, -0.03, -0.5, 0.2],
                                         [0.01, -0.04, -0.2, 0.15]]] * 3))


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_long_term_positions_must_be_real(bad, msg):
    from hrc.prediction import LongTermPredictor

    with pytest.raises(ShapeError, match=f"goal: .*{msg}"):
        LongTermPredictor(_model(), bad)
    with pytest.raises(ShapeError, match=f"future goal: .*{msg}"):
        LongTermPredictor(_model(), [0.3, 0.2, 0.1], future=[(_model(), bad)])
    pred = LongTermPredictor(_model(), [0.3, 0.2, 0.1])
    with pytest.raises(ShapeError, match=f"position: .*{msg}"):
        pred.step(0.0, bad)
    assert pred.last is None


@pytest.mark.parametrize("bad", NOT_FINITE)
def test_long_term_positions_must_be_finite_and_3d(bad):
    from hrc.prediction import LongTermPredictor

    with pytest.raises(NonFiniteError, match="goal must be finite"):
        LongTermPredictor(_model(), _with(bad))
    pred = LongTermPredictor(_model(), [0.3, 0.2, 0.1])
    with pytest.raises(NonFiniteError, match="position must be finite"):
        pred.step(0.0, _with(bad, 2))
    with pytest.raises(ShapeError, match=r"position: expected shape \(3,\) \(a position in m\), got \(2,\)"):
        pred.step(0.0, [0.1, 0.2])
    with pytest.raises(ShapeError, match=r"goal: expected shape \(3,\).*got \(1, 3\)"):
        LongTermPredictor(_model(), [[0.3, 0.2, 0.1]])


@pytest.mark.parametrize("bad", [1.0 + 0.5j, "0.5", np.array([0.5, 0.6]), None])
def test_long_term_times_must_be_one_real_number(bad):
    """float('0.5') parsed text; float(0.5j) raised Python's TypeError; np.isfinite('0.5')
    numpy's; a complex start_time was stored and failed in the first step."""
    from hrc.prediction import LongTermPredictor

    pred = LongTermPredictor(_model(), [0.3, 0.2, 0.1], start_time=0.0)
    if bad is not None:
        with pytest.raises(ShapeError, match="t: expected"):
            pred.step(bad, [0.0, 0.0, 0.0])
        with pytest.raises(ShapeError, match="start_time: expected"):
            LongTermPredictor(_model(), [0.3, 0.2, 0.1], start_time=bad)
        with pytest.raises(ShapeError, match="start_time: expected"):
            pred.reset(start_time=bad)
        with pytest.raises(ShapeError, match="dt: expected"):
            LongTermPredictor(_model(), [0.3, 0.2, 0.1], dt=bad)
        assert pred.start_time == 0.0 and pred.last is None
    with pytest.raises(NonFiniteError, match="t must be finite"):
        pred.step(np.inf, [0.0, 0.0, 0.0])


def test_long_term_valid_input_unchanged():
    """Lists, ints and numpy scalars give bit for bit what float64 arrays give."""
    from hrc.prediction import LongTermPredictor

    goal = np.array([0.3, 0.2, 0.1])
    a = LongTermPredictor(_model(), goal, start_time=0.0, dt=0.05)
    b = LongTermPredictor(_model(), goal.tolist(), start_time=0, dt=np.float64(0.05))
    for k, x in enumerate([[0, 0, 0], [0.01, 0.005, 0.002], [0.03, 0.02, 0.01]]):
        ta, fa = a.step(k / 30.0, np.asarray(x, dtype=float))
        tb, fb = b.step(np.float64(k / 30.0), x)
        assert fa == fb and np.array_equal(ta, tb) and np.array_equal(a.last.times, b.last.times)


def _action():
    t = np.linspace(0.0, 0.9, 28)
    s = t / 0.9
    x = (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * np.array([0.3, 0.2, 0.1])
    return t, x


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_fit_beta_refuses_times_that_are_not_real(bad, msg):
    from hrc.prediction.long_term import fit_beta, learn_prior

    t, x = _action()
    with pytest.raises(ShapeError, match=f"t: .*{msg}"):
        fit_beta(_model(), bad, x[:3])
    with pytest.raises(ShapeError, match=f"t: .*{msg}"):
        learn_prior(_model(), [(t, x), (bad, x[:3])])


def test_fit_beta_refuses_positions_that_are_not_real():
    from hrc.prediction.long_term import fit_beta

    t, x = _action()
    ragged = x.tolist()
    ragged[2] = ragged[2][:2]
    for bad, msg in ((x + 1e-3j, "complex"), (x.astype(str), "<U"), (ragged, "inhomogeneous"),
                     (np.ma.masked_array(x, mask=x > 0.2), "masked")):
        with pytest.raises(ShapeError, match=f"x: .*{msg}"):
            fit_beta(_model(), t, bad)
    with pytest.raises(ShapeError, match=r"x: expected shape \(28, 3\) \(positions, m\), got \(28, 2\)"):
        fit_beta(_model(), t, x[:, :2])


@pytest.mark.parametrize("bad", NOT_FINITE)
def test_fit_beta_names_the_array_that_is_not_finite(bad):
    from hrc.prediction.long_term import fit_beta

    t, x = _action()
    with pytest.raises(NonFiniteError, match="^t must be finite"):
        fit_beta(_model(), _with(bad, 3, t), x)
    xb = x.copy()
    xb[4, 1] = bad
    with pytest.raises(NonFiniteError, match="^x must be finite"):
        fit_beta(_model(), t, xb)


def test_fit_beta_valid_input_unchanged():
    from hrc.prediction.long_term import fit_beta

    t, x = _action()
    b0, r0 = fit_beta(_model(), np.asarray(t.tolist(), dtype=float), np.asarray(x.tolist(), dtype=float))
    b1, r1 = fit_beta(_model(), t.tolist(), x.tolist())
    assert np.array_equal(b0, b1) and np.array_equal(r0, r1)


# ----------------------------------------------------------------------------- safety
JOINTS = {n: np.array([0.05 * i, 0.2 - 0.03 * i, 0.3 + 0.1 * i]) for i, n in enumerate(
    ["pelvis", "neck", "head", "shoulder_left", "elbow_left", "wrist_left", "shoulder_right", "elbow_right",
     "wrist_right"])}


def _as_matrix(bad, rows):
    """A bad value of NOT_REAL made into a (rows, 3) argument."""
    if isinstance(bad, str):
        return [[bad] * 3] * rows
    if isinstance(bad, np.ma.MaskedArray):
        return np.ma.masked_array(np.tile(bad.data, (rows, 1)), mask=np.tile(bad.mask, (rows, 1)))
    if isinstance(bad, list) and isinstance(bad[0], list):  # ragged
        return [[0.1, 0.2, 0.3]] * (rows - 1) + [[0.1, 0.2]]
    return np.array([bad] * rows)


def _doubled(bad):
    """A bad value of NOT_REAL (3 values) made into 6 values of the same kind."""
    if isinstance(bad, str) or (isinstance(bad, list) and isinstance(bad[0], list)):
        return bad  # a str and a ragged list are refused whatever their length
    if isinstance(bad, np.ma.MaskedArray):
        return np.ma.concatenate([bad, bad])
    if isinstance(bad, np.ndarray):
        return np.r_[bad, bad]
    return bad * 2


def _prediction_args():
    from hrc.safety import HumanModel

    caps = HumanModel().capsules(JOINTS)
    mean = np.array([[0.6, 0.0, 0.5], [0.62, 0.01, 0.5]])
    return caps, mean, np.eye(6) * 1e-4


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_predicted_hand_capsules_refuses_what_is_not_real(bad, msg):
    """The mean, covariance and velocities lost an imaginary part or parsed text; text
    velocities were stacked into a returned array of strings."""
    from hrc.safety import predicted_hand_capsules

    caps, mean, cov = _prediction_args()
    with pytest.raises(ShapeError, match=f"mean: .*{msg}"):
        predicted_hand_capsules(caps, "forearm_right", _as_matrix(bad, 2), cov)
    with pytest.raises(ShapeError, match=f"covariance: .*{msg}"):
        predicted_hand_capsules(caps, "forearm_right", mean, _as_matrix(bad, 6))
    for what in ("velocity0", "velocity1"):
        with pytest.raises(ShapeError, match=f"{what}: .*{msg}"):
            predicted_hand_capsules(caps, "forearm_right", mean, cov, **{what: _as_matrix(bad, 6)})


@pytest.mark.parametrize("bad", [0.1j, "0.1", [0.1]])
def test_predicted_hand_capsules_dt_must_be_one_real_number(bad):
    """np.isfinite('0.1') and 0.1j > 0 raised numpy's or Python's TypeError."""
    from hrc.safety import predicted_hand_capsules

    caps, mean, cov = _prediction_args()
    with pytest.raises(ShapeError, match="dt: expected"):
        predicted_hand_capsules(caps, "forearm_right", mean, cov, dt=bad)


@pytest.mark.parametrize("bad", NOT_FINITE)
def test_predicted_hand_capsules_refuses_what_is_not_finite(bad):
    """A NaN velocity was returned as the controller's distance-rate input."""
    from hrc.safety import predicted_hand_capsules

    caps, mean, cov = _prediction_args()
    m = mean.copy()
    m[1, 2] = bad
    with pytest.raises(NonFiniteError, match="mean: the predicted positions must be finite"):
        predicted_hand_capsules(caps, "forearm_right", m, cov)
    v = np.zeros((6, 3))
    v[3, 0] = bad
    for what in ("velocity0", "velocity1"):
        with pytest.raises(NonFiniteError, match=f"{what}: the end-point velocities must be finite"):
            predicted_hand_capsules(caps, "forearm_right", mean, cov, **{what: v})
    with pytest.raises(ShapeError, match=r"mean: expected shape \(M, 3\) with M >= 1 \(predicted positions, m\), got \(6,\)"):
        predicted_hand_capsules(caps, "forearm_right", mean.ravel(), cov)
    with pytest.raises(ShapeError, match=r"velocity1: expected shape \(6, 3\).*got \(6, 2\)"):
        predicted_hand_capsules(caps, "forearm_right", mean, cov, velocity1=v[:, :2])


def test_predicted_hand_capsules_valid_input_unchanged():
    from hrc._core import Capsules, uncertainty_radii
    from hrc.safety import predicted_hand_capsules

    caps, mean, cov = _prediction_args()
    vel = np.arange(18.0).reshape(6, 3) / 100
    out, v0, v1 = predicted_hand_capsules(caps, "forearm_right", mean.tolist(), cov.tolist(), k=2,
                                          dt=np.float64(0.02), velocity0=vel.tolist(), velocity1=vel)
    i = caps.names.index("forearm_right")
    radii = uncertainty_radii(np.asarray(cov, dtype=float), 2.0)
    ref = Capsules(np.vstack([caps.p0, caps.p0[[i, i]]]), np.vstack([caps.p1, mean]),
                   np.concatenate([caps.radius, caps.radius[i] + radii]))
    assert np.array_equal(out.p0, ref.p0) and np.array_equal(out.p1, ref.p1)
    assert np.array_equal(out.radius, ref.radius)
    assert np.array_equal(v0, np.vstack([vel, np.zeros((2, 3))]))
    assert np.array_equal(v1[:6], vel)
    assert np.array_equal(v1[6:], np.diff(np.vstack([caps.p1[i], mean]), axis=0) / 0.02)


@pytest.fixture(scope="module")
def robot():
    from hrc.safety import lrmate200id7l

    return lrmate200id7l()


def _separation_args(robot):
    q = np.array([0.0, 0.3, -0.2, 0.0, -0.5, 0.0])
    ee = robot.fk(q)["flange"][:3, 3]
    caps = hrc.Capsules([ee + [0.35, 0, -0.1]], [ee + [0.35, 0, 0.2]], [0.05])
    return hrc.SeparationMonitor(), q, caps


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_separation_check_refuses_joint_velocities_that_are_not_real(robot, bad, msg):
    from hrc.safety import separation_check

    m, q, caps = _separation_args(robot)
    with pytest.raises(ShapeError, match=f"dq: .*{msg}"):
        separation_check(m, robot, q, _doubled(bad), caps)


@pytest.mark.parametrize("bad", NOT_FINITE)
def test_separation_check_refuses_joint_velocities_that_are_not_finite(robot, bad):
    """max(0, NaN) is 0: a NaN joint velocity read as a robot at rest, so the protective
    distance came out shorter than for the robot moving (a silent unsafe answer)."""
    from hrc.safety import separation_check

    m, q, caps = _separation_args(robot)
    dq = np.full(6, 0.1)
    dq[2] = bad
    with pytest.raises(NonFiniteError, match="dq: the joint velocities must be finite"):
        separation_check(m, robot, q, dq, caps)
    with pytest.raises(ShapeError, match=r"dq: expected shape \(6,\), one joint velocity per joint.*got \(3,\)"):
        separation_check(m, robot, q, dq[:3], caps)


def test_separation_check_valid_input_unchanged(robot):
    from hrc.safety import separation_check

    m, q, caps = _separation_args(robot)
    res = robot.distance(q, caps)
    jac = robot.jacobian(q, res.pair[0], res.points[0])
    dq = jac.T @ res.normal * 3.0
    v = max(0.0, float(res.normal @ (jac @ np.asarray(dq.tolist(), dtype=float))))
    out = separation_check(m, robot, q, dq.tolist(), caps)
    assert out == {**m.evaluate(res.min, v), "separation": res.min, "robot_speed": v}


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_human_model_joints_and_extra_must_be_real(bad, msg):
    """A complex joint lost its imaginary part, a text joint or extra radius was parsed."""
    from hrc.safety import HumanModel

    with pytest.raises(ShapeError, match=f"skeleton joint 'elbow_left': .*{msg}"):
        HumanModel().capsules({**JOINTS, "elbow_left": bad})
    with pytest.raises(ShapeError, match=f"extra: .*{msg}"):
        HumanModel().capsules(JOINTS, extra=_doubled(bad))


@pytest.mark.parametrize("bad", NOT_FINITE)
def test_human_model_joints_and_extra_must_be_finite(bad):
    from hrc.safety import HumanModel

    with pytest.raises(NonFiniteError, match="skeleton joint 'hand_right': expected 3 finite coordinates"):
        HumanModel().capsules({**JOINTS, "hand_right": _with(bad, 1)})
    with pytest.raises(ShapeError, match=r"skeleton joint 'neck': expected 3 finite coordinates \(m\), got shape \(2,\)"):
        HumanModel().capsules({**JOINTS, "neck": [0.1, 0.2]})
    with pytest.raises(NonFiniteError, match="extra: the radius increases must be finite"):
        HumanModel().capsules(JOINTS, extra=_with(bad, 4, np.zeros(6)))
    with pytest.raises(ShapeError, match=r"extra: expected shape \(6,\).*got \(2,\)"):
        HumanModel().capsules(JOINTS, extra=[0.1, 0.2])


def test_human_model_valid_input_unchanged():
    from hrc.safety import HumanModel

    hm = HumanModel()
    extra = np.linspace(0.0, 0.05, 6)
    a = hm.capsules({k: np.asarray(v.tolist(), dtype=float) for k, v in JOINTS.items()},
                    extra=np.asarray(extra.tolist(), dtype=float))
    b = hm.capsules({k: v.tolist() for k, v in JOINTS.items()}, extra=extra.tolist())
    assert np.array_equal(a.p0, b.p0) and np.array_equal(a.p1, b.p1) and np.array_equal(a.radius, b.radius)
    assert np.array_equal(b.radius, hm.capsules(JOINTS).radius + extra)
    assert np.array_equal(hm.capsules(JOINTS, extra=0.01).radius, hm.capsules(JOINTS).radius + 0.01)


# ----------------------------------------------------------------------------- short term
@pytest.fixture(scope="module")
def net():
    pytest.importorskip("torch")
    from hrc.prediction import SemiAdaptableNet

    return SemiAdaptableNet(past=3, future=2, hidden=5)


def _windows(rows=2):
    return np.arange(rows * 9, dtype=float).reshape(rows, 3, 3) / 100


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_net_inputs_and_origin_refuse_what_is_not_real(net, bad, msg):
    """inputs and origin converted with np.asarray: an imaginary part dropped, text parsed."""
    with pytest.raises(ShapeError, match=f"past: .*{msg}"):
        net.inputs(_as_matrix(bad, 3), 0.0)
    with pytest.raises(ShapeError, match=f"action: .*{msg}"):
        net.inputs(_windows(3), bad)
    with pytest.raises(ShapeError, match=f"p: .*{msg}"):
        net.origin(bad)


@pytest.mark.parametrize("bad", NOT_FINITE)
def test_net_inputs_and_origin_refuse_what_is_not_finite(net, bad):
    w = _windows()
    w[1, 2, 0] = bad
    with pytest.raises(InvalidArgumentError, match="past: positions must be finite"):
        net.inputs(w, 0.0)
    with pytest.raises(InvalidArgumentError, match="action must be finite"):
        net.inputs(_windows(), [0.0, bad])
    with pytest.raises(InvalidArgumentError, match="p: positions must be finite"):
        net.origin(_with(bad))


def test_net_inputs_and_origin_check_shapes(net):
    """A wrong window length failed in numpy's broadcasting against the standardization."""
    with pytest.raises(ShapeError, match=r"past: expected shape \(\.\.\., 3, 3\), 3 positions \(m\) per window.*got \(2, 4, 3\)"):
        net.inputs(np.zeros((2, 4, 3)), 0.0)
    with pytest.raises(ShapeError, match=r"action: expected one label or labels broadcastable.*\(2,\), got shape \(3,\)"):
        net.inputs(_windows(), [0.0, 1.0, 2.0])
    with pytest.raises(ShapeError, match="action: expected numbers"):
        net.inputs(_windows(), True)
    with pytest.raises(ShapeError, match=r"p: expected shape \(\.\.\., 3\), positions in m, got \(2,\)"):
        net.origin([0.1, 0.2])


def test_net_inputs_and_origin_valid_input_unchanged(net):
    from hrc.prediction.short_term import _encode

    w = _windows()
    a = [1.0, 0.0]
    x = (_encode(np.asarray(w, dtype=float)) - net.in_mean.numpy()) / net.in_std.numpy()
    ref = np.concatenate([x, np.array(a)[:, None], np.ones((2, 1))], axis=-1)
    assert np.array_equal(net.inputs(w.tolist(), a), ref)
    ref[:, -2] = 1.0
    assert np.array_equal(net.inputs(w, 1), ref)
    assert np.array_equal(net.origin(w[0].tolist()), np.asarray(w[0], dtype=float) * float(net.relative))


@pytest.mark.parametrize("bad, msg", NOT_REAL)
def test_short_term_noise_init_must_be_real(net, bad, msg):
    """An array noise_init went through np.asarray (complex lost its imaginary part, text was
    parsed, a masked value's hidden data was used); a scalar one was named 'init'."""
    from hrc.prediction import ShortTermPredictor

    with pytest.raises(ShapeError, match=f"noise_init: .*{msg}"):
        ShortTermPredictor(net, past=3, future=2, noise_init=_as_matrix(bad, 3 * net.future))
    for scalar in ("1e-4", 1e-4 + 0j):
        with pytest.raises(ShapeError, match="noise_init: expected real numbers"):
            ShortTermPredictor(net, past=3, future=2, noise_init=scalar)


def test_short_term_noise_init_valid_input_unchanged(net):
    from hrc.prediction import ShortTermPredictor

    m = 3 * net.future
    init = np.diag(np.linspace(1e-4, 6e-4, m))
    a = ShortTermPredictor(net, past=3, future=2, noise_init=np.asarray(init.tolist(), dtype=float))
    b = ShortTermPredictor(net, past=3, future=2, noise_init=init.tolist())
    c = ShortTermPredictor(net, past=3, future=2, noise_init=np.float32(2e-4))
    assert np.array_equal(a.noise.value, b.noise.value)
    assert np.array_equal(c.noise.value, float(np.float32(2e-4)) * np.eye(m))
