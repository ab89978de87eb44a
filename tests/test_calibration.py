"""Covariance calibration on a held-out stream (hrc.prediction.calibration)."""

from __future__ import annotations

import numpy as np
import pytest

from hrc import InvalidArgumentError
from hrc.prediction.calibration import chi2_3_quantile, covariance_scale, horizon_distances, mahalanobis2, mahalanobis2_batch


class ZeroPredictor:
    """Predicts the origin for every horizon with a fixed covariance: on a stream of i.i.d.
    positions the errors are those positions, whose distribution the test chooses."""

    past = future = 3

    def __init__(self, block: np.ndarray) -> None:
        self.cov = np.kron(np.eye(3), block)

    def new_trial(self) -> None:
        pass

    def step(self, position, label):
        return np.zeros((3, 3)), self.cov


def _block() -> np.ndarray:
    a = np.array([[1.0, 0.3, 0.0], [0.3, 2.0, -0.4], [0.0, -0.4, 0.5]]) * 1e-4
    return a


def test_chi2_quantile_matches_scipy():
    stats = pytest.importorskip("scipy.stats")
    for level in (0.01, 0.5, 0.9, 0.95, 0.99, 0.999):
        assert chi2_3_quantile(level) == pytest.approx(stats.chi2.ppf(level, 3), rel=1e-12)
    with pytest.raises(InvalidArgumentError):
        chi2_3_quantile(1.0)


def test_mahalanobis_is_the_quadratic_form_of_the_inverse():
    rng = np.random.default_rng(0)
    b = _block()
    for _ in range(5):
        e = rng.normal(size=3) * 1e-2
        assert mahalanobis2(b, e) == pytest.approx(e @ np.linalg.solve(b, e), rel=1e-10)
    # a batch of different well-conditioned blocks, each pair against its own solve
    a = rng.normal(size=(40, 3, 3))
    covs = a @ np.swapaxes(a, 1, 2) + 0.1 * np.eye(3)
    errs = rng.normal(size=(40, 3))
    expect = [e @ np.linalg.solve(c, e) for c, e in zip(covs, errs)]
    np.testing.assert_allclose(mahalanobis2_batch(covs, errs), expect, rtol=1e-10)


def test_scale_recovers_a_misstated_gaussian_variance():
    # Errors N(0, c² B) with B reported: κ estimates c² (sampling error of a 95 % quantile
    # of 3000 χ² draws is about 3 %).
    rng = np.random.default_rng(1)
    b = _block()
    chol = np.linalg.cholesky(b)
    for c2 in (0.5, 1.0, 3.0):
        stream = [(0, (rng.normal(size=(1000, 3)) @ chol.T) * np.sqrt(c2))]
        kappa = covariance_scale(lambda: ZeroPredictor(b), stream)
        assert kappa == pytest.approx(c2, rel=0.1)
        d2 = horizon_distances(ZeroPredictor(b), stream) / kappa
        assert np.mean(d2 <= chi2_3_quantile(0.95)) == pytest.approx(0.95, abs=0.002)


def test_heavy_tails_widen_and_short_streams_leave_it_alone():
    rng = np.random.default_rng(2)
    b = _block()
    chol = np.linalg.cholesky(b)
    # Student-t with 3 degrees of freedom scaled to the same covariance: heavier tails than
    # the Gaussian, so the 95 % ellipsoid of the covariance alone covers less than 95 %.
    z = rng.normal(size=(3000, 3)) / np.sqrt(rng.chisquare(3, size=(3000, 1)) / 3) / np.sqrt(3.0)
    kappa_t = covariance_scale(lambda: ZeroPredictor(b), [(0, z @ chol.T)])
    assert kappa_t > 1.0
    short = [(0, rng.normal(size=(40, 3)) @ chol.T)]  # 35 evaluated steps < 50
    assert covariance_scale(lambda: ZeroPredictor(b), short) == 1.0
    with pytest.raises(InvalidArgumentError):
        covariance_scale(lambda: ZeroPredictor(b), short, min_steps=0)


def test_scored_count_is_the_number_of_scored_steps():
    class Hold:  # any predictor with past/future: the last position held
        past, future = 3, 2

        def new_trial(self) -> None:
            pass

        def step(self, position, label):
            return np.repeat(np.asarray(position)[None], self.future, axis=0)

    from hrc.prediction.calibration import scored_count, scored_steps

    stream = [(0, np.zeros((n, 3))) for n in (0, 1, 4, 5, 9)]
    assert scored_count(stream, 3, 2) == sum(1 for _ in scored_steps(Hold(), stream)) == 0 + 0 + 0 + 1 + 5


# --- bad input: each argument named, an hrc error (the old code raised AttributeError,
# TypeError, numpy's AxisError, or ran on)

def _stream_of(rng, n=60):
    return [(0, rng.normal(size=(n, 3)) * 1e-2), (1, rng.normal(size=(n, 3)) * 1e-2)]


def test_bad_levels_and_counts_are_refused():
    from hrc import ShapeError
    from hrc.prediction.calibration import scored_count

    b, stream = _block(), _stream_of(np.random.default_rng(3))
    for bad in (None, "x", [0.5, 0.6], True):
        with pytest.raises(ShapeError, match="level"):
            chi2_3_quantile(bad)
        with pytest.raises(ShapeError, match="level"):
            covariance_scale(lambda: ZeroPredictor(b), stream, level=bad)
    for bad in (float("nan"), 0.0, 1.5):
        with pytest.raises(InvalidArgumentError, match="level"):
            chi2_3_quantile(bad)
    for bad in (None, 2.5, True, "3"):
        with pytest.raises(InvalidArgumentError, match="min_steps: expected an integer >= 1"):
            covariance_scale(lambda: ZeroPredictor(b), stream, min_steps=bad)
        with pytest.raises(InvalidArgumentError, match="past: expected an integer >= 1"):
            scored_count(stream, bad, 3)
        with pytest.raises(InvalidArgumentError, match="future: expected an integer >= 1"):
            scored_count(stream, 3, bad)
    with pytest.raises(InvalidArgumentError, match="past: expected an integer >= 1, got 0"):
        scored_count(stream, 0, 3)


@pytest.mark.parametrize("bad, error, message", [
    (None, InvalidArgumentError, r"stream: expected a sequence of \(label, \(T, 3\) positions\) pairs, got NoneType"),
    ("abc", InvalidArgumentError, "stream: expected a sequence"),
    (np.zeros((5, 3)), InvalidArgumentError, "stream: expected a sequence"),
    ([np.zeros((5, 3))], InvalidArgumentError, r"stream\[0\]: expected a \(label, \(T, 3\) positions\) pair"),
    ([(np.zeros((5, 3)), 0)], "ShapeError", r"stream\[0\] label: expected one number"),
    ([(0, np.zeros((5, 3))), (True, np.zeros((5, 3)))], "ShapeError", r"stream\[1\] label: expected a number, got bool"),
    ([(float("nan"), np.zeros((5, 3)))], InvalidArgumentError, r"stream\[0\] label: expected a finite number"),
    ([(0, np.zeros((5, 2)))], "ShapeError", r"stream\[0\] positions: expected a \(T, 3\) array \(m\), got shape \(5, 2\)"),
    ([(0, [])], "ShapeError", r"stream\[0\] positions: expected a \(T, 3\) array"),
    ([(0, "xyz")], "ShapeError", r"stream\[0\] positions"),
    ([(0, np.full((5, 3), np.inf))], "NonFiniteError", r"stream\[0\] positions must be finite"),
])
def test_bad_streams_are_refused_by_every_function(bad, error, message):
    import hrc
    from hrc.prediction.calibration import scored_count, scored_steps

    error = getattr(hrc, error) if isinstance(error, str) else error
    b = _block()
    calls = [
        lambda: covariance_scale(lambda: ZeroPredictor(b), bad),
        lambda: horizon_distances(ZeroPredictor(b), bad),
        lambda: scored_steps(ZeroPredictor(b), bad),  # refused when called, not when iterated
        lambda: scored_count(bad, 3, 3),
    ]
    for call in calls:
        with pytest.raises(error, match=message):
            call()


def test_a_predictor_of_the_wrong_kind_is_refused():
    from hrc.prediction.calibration import scored_steps

    stream = _stream_of(np.random.default_rng(4))
    for bad in (None, "predictor", _block()):
        for call in (lambda: horizon_distances(bad, stream), lambda: scored_steps(bad, stream),
                     lambda: covariance_scale(lambda: bad, stream)):
            with pytest.raises(InvalidArgumentError, match=r"predictor: expected an object with \.past, \.future"):
                call()
    with pytest.raises(InvalidArgumentError, match="make_predictor: expected a function that builds a predictor, "
                                                   "got ZeroPredictor"):
        covariance_scale(ZeroPredictor(_block()), stream)

    class Halves(ZeroPredictor):
        past = 2.5

    with pytest.raises(InvalidArgumentError, match=r"predictor\.past: expected an integer >= 1, got 2\.5"):
        horizon_distances(Halves(_block()), stream)

    class MeanOnly(ZeroPredictor):
        def step(self, position, label):
            return np.zeros((3, 3))

    class Nan(ZeroPredictor):
        def step(self, position, label):
            return np.zeros((3, 3)), np.full((9, 9), np.nan)

    with pytest.raises(InvalidArgumentError, match=r"predictor\.step: expected \(mean \(3, 3\), covariance \(9, 9\)\)"):
        horizon_distances(MeanOnly(_block()), stream)
    with pytest.raises(InvalidArgumentError, match="predictor.step returned a mean or covariance that is not finite"):
        horizon_distances(Nan(_block()), stream)


def test_a_vanishing_covariance_is_a_numerical_error_not_a_silent_scale_of_one():
    from hrc import NumericalError

    stream = _stream_of(np.random.default_rng(5))
    # the old code returned 1.0 here, as if the stream were too short
    with pytest.raises(NumericalError, match="d² overflows"):
        covariance_scale(lambda: ZeroPredictor(np.zeros((3, 3)) + 1e-320), stream)


def test_bad_matrices_are_refused():
    from hrc import NonFiniteError, ShapeError
    from hrc.prediction.calibration import block_distances

    b = _block()
    with pytest.raises(ShapeError, match=r"e: expected an \(n,\) error, got shape \(\)"):
        mahalanobis2(b, None)
    with pytest.raises(ShapeError, match=r"cov: expected an \(3, 3\) covariance, got shape \(3,\)"):
        mahalanobis2(np.ones(3), np.ones(3))
    with pytest.raises(ShapeError, match=r"cov, e: expected an \(n, n\) covariance and an \(n,\) error"):
        mahalanobis2(np.eye(2), np.ones(3))
    with pytest.raises(ShapeError, match="cov, e"):
        mahalanobis2(np.zeros((0, 0)), np.zeros(0))
    with pytest.raises(NonFiniteError, match="cov must be finite"):
        mahalanobis2(b * np.nan, np.ones(3))
    with pytest.raises(ShapeError, match="e: expected real numbers, got str"):
        mahalanobis2(b, "abc")
    with pytest.raises(ShapeError, match=r"errors: expected a \(K, n\) array of errors, got shape \(\)"):
        mahalanobis2_batch(None, None)
    with pytest.raises(ShapeError, match=r"covs, errors: expected \(K, n, n\) covariances and \(K, n\) errors"):
        mahalanobis2_batch(np.ones((2, 3, 3)), np.ones((3, 3)))
    with pytest.raises(NonFiniteError, match="errors must be finite"):
        mahalanobis2_batch(np.ones((1, 3, 3)), [[1.0, np.inf, 0.0]])
    with pytest.raises(ShapeError, match=r"errors: expected an \(M, 3\) array of position errors, got shape \(3,\)"):
        block_distances(np.eye(9), np.ones(3))
    with pytest.raises(ShapeError, match=r"cov, errors: expected a \(3M, 3M\) covariance and \(M, 3\) errors"):
        block_distances(np.eye(6), np.ones((3, 3)))
    with pytest.raises(ShapeError, match=r"cov, errors"):
        block_distances(np.eye(4), np.ones((2, 2)))
    with pytest.raises(NonFiniteError, match="cov must be finite"):
        block_distances(np.eye(9) * np.nan, np.ones((3, 3)))


def test_valid_input_gives_what_the_unchecked_arithmetic_gives():
    from hrc.prediction.calibration import block_distances, scored_count, scored_steps

    rng = np.random.default_rng(6)
    a = rng.normal(size=(9, 9))
    cov = a @ a.T + 0.1 * np.eye(9)
    err = rng.normal(size=(3, 3))
    # the old body of block_distances / mahalanobis2_batch, written out
    blocks = cov.reshape(3, 3, 3, 3)[np.arange(3), :, np.arange(3), :]
    w, v = np.linalg.eigh(0.5 * (blocks + np.swapaxes(blocks, -1, -2)))
    w = np.maximum(w, 1e-12 * np.maximum(w.max(axis=-1, keepdims=True), 1e-300))
    z = np.einsum("kji,kj->ki", v, err)
    expect = np.sum(z * z / w, axis=-1)
    assert np.array_equal(block_distances(cov, err), expect)
    assert np.array_equal(block_distances(cov.tolist(), err.tolist()), expect)
    assert np.array_equal(mahalanobis2_batch(blocks, err), expect)
    assert mahalanobis2(blocks[1].tolist(), list(err[1])) == expect[1]
    assert chi2_3_quantile(np.float64(0.95)) == chi2_3_quantile(0.95)

    b = _block()
    stream = _stream_of(rng)
    as_lists = [(np.int64(label), traj.tolist()) for label, traj in stream]
    d2 = horizon_distances(ZeroPredictor(b), stream)
    assert np.array_equal(horizon_distances(ZeroPredictor(b), as_lists), d2)
    assert np.array_equal(d2, [block_distances(np.kron(np.eye(3), b), -traj[k + 1:k + 4])
                               for _, traj in stream for k in range(2, len(traj) - 3)])
    assert covariance_scale(lambda: ZeroPredictor(b), iter(as_lists), level=np.float64(0.9), min_steps=np.int64(5)) \
        == float(np.quantile(d2, 0.9) / chi2_3_quantile(0.9))
    assert scored_count(tuple(as_lists), np.int64(3), 3) == len(d2) == sum(1 for _ in scored_steps(ZeroPredictor(b), stream))
