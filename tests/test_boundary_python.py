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
