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
