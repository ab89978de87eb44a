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

from hrc import InvalidArgumentError, NonFiniteError, NumericalError, ShapeError
from hrc._arrays import count, finite_setting, real_array

#: A labelled stream: (action label, (T, 3) positions) per trial.
Stream = Sequence[tuple[float, np.ndarray]]


def _level(level: Any) -> float:
    v = finite_setting(level, "level")
    if not 0.0 < v < 1.0:
        raise InvalidArgumentError(f"level must lie in (0, 1), got {level}")
    return v


def _finite(x: Any, what: str, ndim: int, expected: str) -> np.ndarray:
    a = real_array(x, what)
    if a.ndim != ndim:
        raise ShapeError(f"{what}: expected {expected}, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise NonFiniteError(f"{what} must be finite")
    return a


def _stream(stream: Any) -> list[tuple[Any, np.ndarray]]:
    """``stream`` as a list of (label, (T, 3) float64 positions); the labels are left to the
    predictor, which checks them, but must be numbers (a swapped pair is caught here)."""
    if isinstance(stream, (str, bytes, np.ndarray)) or not hasattr(stream, "__iter__"):
        raise InvalidArgumentError(f"stream: expected a sequence of (label, (T, 3) positions) pairs, got "
                                   f"{type(stream).__name__}")
    out = []
    for i, pair in enumerate(stream):
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2):
            raise InvalidArgumentError(f"stream[{i}]: expected a (label, (T, 3) positions) pair, got {pair!r:.60}")
        label, traj = pair
        finite_setting(label, f"stream[{i}] label")
        p = real_array(traj, f"stream[{i}] positions")
        if p.ndim != 2 or p.shape[1] != 3:
            raise ShapeError(f"stream[{i}] positions: expected a (T, 3) array (m), got shape {p.shape}")
        if not np.all(np.isfinite(p)):
            raise NonFiniteError(f"stream[{i}] positions must be finite")
        out.append((label, p))
    return out


def _horizons(predictor: Any) -> tuple[int, int]:
    """(N, M) of a predictor (``.past``, ``.future``, ``.new_trial()``, ``.step()``)."""
    if not (hasattr(predictor, "past") and hasattr(predictor, "future")
            and callable(getattr(predictor, "new_trial", None)) and callable(getattr(predictor, "step", None))):
        raise InvalidArgumentError(
            "predictor: expected an object with .past, .future, .new_trial() and .step(position, label) "
            f"(an hrc.prediction.ShortTermPredictor), got {type(predictor).__name__}"
        )
    return count(predictor.past, "predictor.past", 1), count(predictor.future, "predictor.future", 1)


def chi2_3_quantile(level: float) -> float:
    """The ``level`` quantile of the chi-square distribution with 3 degrees of freedom, by
    bisection on its closed-form CDF ``erf(√(x/2)) − √(2x/π) e^{−x/2}``.

    Raises
    ------
    hrc.ShapeError
        ``level`` not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``level`` outside (0, 1).
    """
    level = _level(level)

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
    """``eᵀ cov⁻¹ e``, with the eigenvalues of a (numerically) singular ``cov`` floored:
    ``cov`` (n, n), ``e`` (n,), n >= 1.

    Raises
    ------
    hrc.ShapeError
        Not real arrays of those shapes.
    hrc.NonFiniteError
        NaN or inf in either.
    """
    e = _finite(e, "e", 1, "an (n,) error")
    cov = _finite(cov, "cov", 2, f"an ({len(e)}, {len(e)}) covariance")
    if len(e) == 0 or cov.shape != (len(e), len(e)):
        raise ShapeError(f"cov, e: expected an (n, n) covariance and an (n,) error, n >= 1, got shapes {cov.shape} "
                         f"and {e.shape}")
    return float(_mahalanobis2_batch(cov[None], e[None])[0])


def mahalanobis2_batch(covs: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """:func:`mahalanobis2` of each pair: ``covs`` (K, n, n), ``errors`` (K, n) -> (K,).

    Raises
    ------
    hrc.ShapeError
        Not real arrays of those shapes (n >= 1).
    hrc.NonFiniteError
        NaN or inf in either.
    """
    errors = _finite(errors, "errors", 2, "a (K, n) array of errors")
    covs = _finite(covs, "covs", 3, "a (K, n, n) array of covariances")
    k, n = errors.shape
    if n == 0 or covs.shape != (k, n, n):
        raise ShapeError(f"covs, errors: expected (K, n, n) covariances and (K, n) errors, n >= 1, got shapes "
                         f"{covs.shape} and {errors.shape}")
    return _mahalanobis2_batch(covs, errors)


def _mahalanobis2_batch(covs: np.ndarray, errors: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(0.5 * (covs + np.swapaxes(covs, -1, -2)))
    w = np.maximum(w, 1e-12 * np.maximum(w.max(axis=-1, keepdims=True), 1e-300))
    z = np.einsum("kji,kj->ki", v, errors)
    with np.errstate(over="ignore"):  # a covariance that vanishes where its error does not: d² = inf
        return np.sum(z * z / w, axis=-1)


def block_distances(cov: np.ndarray, errors: np.ndarray) -> np.ndarray:
    """``d²`` of each position's error against its 3 × 3 diagonal block of ``cov``:
    ``cov`` (3M, 3M), ``errors`` (M, 3) -> (M,), M >= 1.

    Raises
    ------
    hrc.ShapeError
        Not real arrays of those shapes.
    hrc.NonFiniteError
        NaN or inf in either.
    """
    errors = _finite(errors, "errors", 2, "an (M, 3) array of position errors")
    cov = _finite(cov, "cov", 2, "a (3M, 3M) covariance")
    m = len(errors)
    if m == 0 or errors.shape[1] != 3 or cov.shape != (3 * m, 3 * m):
        raise ShapeError(f"cov, errors: expected a (3M, 3M) covariance and (M, 3) errors, M >= 1, got shapes "
                         f"{cov.shape} and {errors.shape}")
    return _block_distances(cov, errors)


def _block_distances(cov: np.ndarray, errors: np.ndarray) -> np.ndarray:
    m = len(errors)
    blocks = cov.reshape(m, 3, m, 3)[np.arange(m), :, np.arange(m), :]  # (M, 3, 3)
    return _mahalanobis2_batch(blocks, errors)


def scored_steps(predictor: Any, stream: Stream) -> Iterator[tuple[Any, np.ndarray]]:
    """Run ``predictor`` (``.new_trial()``, ``.step(position, label)``) through ``stream``;
    yield (its output, the true future positions (M, 3)) at every step that is scored: N real
    past positions (N = ``predictor.past``) and a full future (M = ``predictor.future``).

    Raises
    ------
    hrc.InvalidArgumentError
        ``predictor`` without those methods or with ``past``/``future`` not integers >= 1,
        ``stream`` not a sequence of (label, positions) pairs or a label not a finite number.
    hrc.ShapeError
        Positions not a (T, 3) real array (or a label not one real number).
    hrc.NonFiniteError
        NaN or inf in the positions.
    """
    n, m = _horizons(predictor)
    return _scored_steps(predictor, _stream(stream), n, m)


def _scored_steps(predictor: Any, stream: list[tuple[Any, np.ndarray]], n: int, m: int
                  ) -> Iterator[tuple[Any, np.ndarray]]:
    for label, traj in stream:
        predictor.new_trial()
        for k in range(len(traj)):
            out = predictor.step(traj[k], label)
            if k >= n - 1 and k + m < len(traj):
                yield out, traj[k + 1 : k + 1 + m]


def scored_count(stream: Stream, past: int, future: int) -> int:
    """How many steps :func:`scored_steps` yields on ``stream`` for a predictor with N =
    ``past`` and M = ``future``: those with N real past positions and a full future.

    Raises
    ------
    hrc.InvalidArgumentError
        ``past`` or ``future`` not an integer >= 1; ``stream`` as for :func:`scored_steps`.
    hrc.ShapeError, hrc.NonFiniteError
        As for :func:`scored_steps`.
    """
    past, future = count(past, "past", 1), count(future, "future", 1)
    return sum(max(0, len(traj) - past - future + 1) for _, traj in _stream(stream))


def horizon_distances(predictor: Any, stream: Stream) -> np.ndarray:
    """``d²`` of every horizon's error against its 3 × 3 block of the predictor's covariance
    (``.step`` returns (mean (M, 3), cov (3M, 3M))), (K, M) over the K scored steps
    (:func:`scored_steps`).

    Raises
    ------
    hrc.InvalidArgumentError
        ``predictor`` or ``stream`` as for :func:`scored_steps`; a step that does not return
        a finite (mean (M, 3), covariance (3M, 3M)) pair.
    hrc.ShapeError, hrc.NonFiniteError
        As for :func:`scored_steps`.
    """
    return _horizon_distances(predictor, _stream(stream))


def _horizon_distances(predictor: Any, stream: list[tuple[Any, np.ndarray]]) -> np.ndarray:
    """:func:`horizon_distances` on a checked ``stream`` (the predictor is checked here)."""
    n, m = _horizons(predictor)
    out = []
    for step, future in _scored_steps(predictor, stream, n, m):
        mean, cov = _prediction(step, m)
        out.append(_block_distances(cov, mean - future))
    return np.array(out).reshape(-1, m)


def _prediction(step: Any, m: int) -> tuple[np.ndarray, np.ndarray]:
    try:
        mean, cov = step
        mean, cov = np.asarray(mean, dtype=float), np.asarray(cov, dtype=float)
    except (TypeError, ValueError):
        mean = cov = None
    if mean is None or cov is None or mean.shape != (m, 3) or cov.shape != (3 * m, 3 * m):
        raise InvalidArgumentError(f"predictor.step: expected (mean ({m}, 3), covariance ({3 * m}, {3 * m})), "
                                   f"got {type(step).__name__}")
    if not (np.all(np.isfinite(mean)) and np.all(np.isfinite(cov))):
        raise InvalidArgumentError("predictor.step returned a mean or covariance that is not finite")
    return mean, cov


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
    level
        The fraction of held-out errors inside their ellipsoids, in (0, 1).
    min_steps
        The fewest scored steps to estimate κ from (an integer >= 1).

    Raises
    ------
    hrc.InvalidArgumentError
        ``make_predictor`` not callable, ``level`` outside (0, 1), ``min_steps`` not an
        integer >= 1; the predictor it builds or ``stream`` as for :func:`horizon_distances`.
    hrc.ShapeError, hrc.NonFiniteError
        As for :func:`horizon_distances`.
    hrc.NumericalError
        A distance ``d²`` that overflows (a covariance that vanishes where its error does
        not): κ cannot be estimated.
    """
    if not callable(make_predictor):
        raise InvalidArgumentError(f"make_predictor: expected a function that builds a predictor, got "
                                   f"{type(make_predictor).__name__}")
    level, min_steps = _level(level), count(min_steps, "min_steps", 1)
    stream = _stream(stream)
    d2 = _horizon_distances(make_predictor(), stream)
    if len(d2) < min_steps:
        return 1.0
    if not np.all(np.isfinite(d2)):
        raise NumericalError("covariance_scale: a held-out distance d² overflows (a covariance that vanishes where "
                             "its error does not); κ cannot be estimated")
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

    Raises
    ------
    hrc.InvalidArgumentError
        ``net`` not a trained :class:`~hrc.prediction.SemiAdaptableNet`; ``stream`` as for
        :func:`scored_steps`.
    hrc.ShapeError, hrc.NonFiniteError
        As for :func:`scored_steps`.
    """
    from hrc._arrays import instance
    from hrc.prediction.short_term import SemiAdaptableNet, ShortTermPredictor

    instance(net, SemiAdaptableNet, "net", "a trained hrc.prediction.SemiAdaptableNet")
    stream = _stream(stream)
    offline = ShortTermPredictor(net, past=net.past, future=net.future, adapt=False)
    n = 3 * net.future
    errs = [(mean - future).ravel() for (mean, _), future in _scored_steps(offline, stream, net.past, net.future)]
    e = np.array(errs, dtype=float).reshape(-1, n)
    return (e.T @ e + n * float(net.residual_var) * np.eye(n)) / (len(e) + n)
