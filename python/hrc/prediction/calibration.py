"""Calibration of a short-term predictor's covariance on a held-out stream (not in ch. 4).

(4.8) gives X_x̃x̃ as a second moment; the 95 % ellipsoid drawn from it assumes Gaussian
errors. Real hand motion has bursts (a jump's take-off, a turn) whose errors are heavier-tailed
than a Gaussian of the same second moment, and simulated noise can be lighter-tailed (uniform).
:func:`covariance_scale` measures that mismatch on a held-out stream, as split-conformal
calibration does: the factor κ that puts exactly ``level`` of the held-out errors inside
their ellipsoids, ``κ = quantile_level(d²) / χ²₃(level)`` with ``d² = eᵀ X⁻¹ e`` per horizon.
``ShortTermPredictor(covariance_scale=κ)`` then issues ``κ X_x̃x̃``. A stream too short to
estimate a quantile (fewer than ``min_steps`` steps) leaves κ = 1.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from hrc import InvalidArgumentError

#: A labelled stream: (action label, (T, 3) positions) per trial.
Stream = Sequence[tuple[float, np.ndarray]]


def chi2_3_quantile(level: float) -> float:
    """The ``level`` quantile of the chi-square distribution with 3 degrees of freedom, by
    bisection on its closed-form CDF ``erf(√(x/2)) − √(2x/π) e^{−x/2}``."""
    if not 0.0 < level < 1.0:
        raise InvalidArgumentError(f"level must lie in (0, 1), got {level}")

    def cdf(x: float) -> float:
        return math.erf(math.sqrt(x / 2.0)) - math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2.0)

    lo, hi = 0.0, 1.0
    while cdf(hi) < level:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if cdf(mid) < level else (lo, mid)
        if hi - lo <= 1e-15 * hi:
            break
    return 0.5 * (lo + hi)


def mahalanobis2(cov: np.ndarray, e: np.ndarray) -> float:
    """``eᵀ cov⁻¹ e``, with the eigenvalues of a (numerically) singular ``cov`` floored."""
    return float(mahalanobis2_batch(cov[None], e[None])[0])


def mahalanobis2_batch(covs: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """:func:`mahalanobis2` of each pair: ``covs`` (K, n, n), ``errors`` (K, n) -> (K,)."""
    w, v = np.linalg.eigh(0.5 * (covs + np.swapaxes(covs, -1, -2)))
    w = np.maximum(w, 1e-12 * np.maximum(w.max(axis=-1, keepdims=True), 1e-300))
    z = np.einsum("kji,kj->ki", v, errors)
    return np.sum(z * z / w, axis=-1)


def block_distances(cov: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """``d²`` of each position's error against its 3 × 3 diagonal block of ``cov``:
    ``cov`` (3M, 3M), ``errors`` (M, 3) -> (M,)."""
    m = len(errors)
    blocks = cov.reshape(m, 3, m, 3)[np.arange(m), :, np.arange(m), :]  # (M, 3, 3)
    return mahalanobis2_batch(blocks, errors)


def scored_steps(predictor: Any, stream: Stream) -> Iterator[tuple[Any, np.ndarray]]:
    """Run ``predictor`` (``.new_trial()``, ``.step(position, label)``) through ``stream``;
    yield (its output, the true future positions (M, 3)) at every step that is scored: N real
    past positions (N = ``predictor.past``) and a full future (M = ``predictor.future``)."""
    m, n = predictor.future, predictor.past
    for label, traj in stream:
        predictor.new_trial()
        for k in range(len(traj)):
            out = predictor.step(traj[k], label)
            if k >= n - 1 and k + m < len(traj):
                yield out, traj[k + 1 : k + 1 + m]


def scored_count(stream: Stream, past: int, future: int) -> int:
    """How many steps :func:`scored_steps` yields on ``stream`` for a predictor with N =
    ``past`` and M = ``future``: those with N real past positions and a full future."""
    return sum(max(0, len(traj) - past - future + 1) for _, traj in stream)


def horizon_distances(predictor: Any, stream: Stream) -> np.ndarray:
    """``d²`` of every horizon's error against its 3 × 3 block of the predictor's covariance
    (``.step`` returns (mean (M, 3), cov (3M, 3M))), (K, M) over the K scored steps
    (:func:`scored_steps`)."""
    m = predictor.future
    out = [block_distances(cov, mean - future) for (mean, cov), future in scored_steps(predictor, stream)]
    return np.array(out).reshape(-1, m)


def covariance_scale(make_predictor: Callable[[], Any], stream: Stream, *, level: float = 0.95,
                     min_steps: int = 50) -> float:
    """κ such that ``level`` of the held-out errors fall inside the ellipsoids of ``κ X_x̃x̃``
    (module notes); 1.0 when ``stream`` has fewer than ``min_steps`` evaluated steps.

    Parameters
    ----------
    make_predictor
        Builds a fresh predictor (its own ``covariance_scale`` 1) for the held-out stream.
    stream
        (label, (T, 3) positions) per trial, never the data to be evaluated.
    """
    if min_steps < 1:
        raise InvalidArgumentError(f"min_steps must be at least 1, got {min_steps}")
    d2 = horizon_distances(make_predictor(), stream)
    if len(d2) < min_steps or not np.all(np.isfinite(d2)):
        return 1.0
    return float(np.quantile(d2, level) / chi2_3_quantile(level))


def noise_prior(net: Any, stream: Stream) -> np.ndarray:
    """A prior of Var(w) (3M × 3M, m²) for :class:`~hrc.prediction.ShortTermPredictor`'s
    ``noise_init``: the second moment of the offline network's errors on a held-out ``stream``
    (out of sample; the training residual is in-sample and optimistic), pooled with the
    training residual σ̂² I counted as n = 3M pseudo-errors, i.e. the mean of an
    inverse-Wishart posterior whose prior has the fewest degrees of freedom that make it full
    rank: ``(Σ e eᵀ + n σ̂² I) / (K + n)``. A short stream (K = 1) then cannot give a
    rank-deficient prior.

    Parameters
    ----------
    net
        A trained :class:`~hrc.prediction.SemiAdaptableNet`.
    stream
        (label, (T, 3) positions) per trial, never the data to be evaluated.
    """
    from hrc.prediction.short_term import ShortTermPredictor

    offline = ShortTermPredictor(net, past=net.past, future=net.future, adapt=False)
    n = 3 * net.future
    errs = [(mean - future).ravel() for (mean, _), future in scored_steps(offline, stream)]
    e = np.array(errs, dtype=float).reshape(-1, n)
    return (e.T @ e + n * float(net.residual_var) * np.eye(n)) / (len(e) + n)
