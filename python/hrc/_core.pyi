"""Type stubs of the compiled core ``hrc._core`` (Rust, pyo3).

Arrays are float64 and C-contiguous unless said otherwise; anything numpy can convert is
accepted where an array is expected. Every error on bad input is an :class:`HrcError`
(a :class:`ValueError`) subclass naming what was wrong and what was expected.
"""

from typing import Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
StepPatternName = Literal["symmetric1", "symmetric2", "asymmetric"]
MetricName = Literal["euclidean", "mismatch", "precomputed"]

# ---------------------------------------------------------------- errors
class HrcError(ValueError):
    """Base class of every error hrc raises on bad input or numerical failure."""

class ShapeError(HrcError):
    """An array or sequence of the wrong size or shape."""

class EmptyInputError(HrcError):
    """An empty (or too short) series or argument."""

class NonFiniteError(HrcError):
    """A NaN or infinite value where a finite one is required."""

class InvalidArgumentError(HrcError):
    """An argument outside its documented domain."""

class UnknownNameError(HrcError):
    """A name (step pattern, metric, plan, link, ...) that is not known."""

class InfeasibleError(HrcError):
    """A problem that, as posed, has no solution (e.g. no warping path reaches the end)."""

class NumericalError(HrcError):
    """A numerical procedure that failed despite valid input."""

class UrdfError(HrcError):
    """A robot description that cannot be used."""

class FileReadError(HrcError):
    """A file that cannot be read."""

# ---------------------------------------------------------------- DTW (dissertation §3.2.3)
class DtwResult:
    """The result of an alignment.

    Attributes
    ----------
    distance : float
        Normalized distance: raw / (n + j* + 1) for symmetric2, raw / n for asymmetric, the
        raw distance for symmetric1 (not normalizable).
    raw : float
        Accumulated cost g[n-1, j*].
    end : int
        0-based reference index j* where the alignment ends (m - 1 for a closed end).
    row : numpy.ndarray
        (m,) normalized last row g[n-1, j] / norm(j); NaN where no path reaches.
    path : numpy.ndarray or None
        (L, 2) int64 (query index, reference index) pairs from (0, 0) to (n-1, j*), when
        requested with ``path=True``.
    """

    @property
    def distance(self) -> float: ...
    @property
    def raw(self) -> float: ...
    @property
    def end(self) -> int: ...
    @property
    def row(self) -> npt.NDArray[np.float64]: ...
    @property
    def path(self) -> Optional[npt.NDArray[np.int64]]: ...

def dtw(
    query: ArrayLike,
    reference: Optional[ArrayLike] = None,
    *,
    step_pattern: StepPatternName = "symmetric2",
    metric: Optional[MetricName] = None,
    window: Optional[int] = None,
    path: bool = False,
) -> DtwResult:
    """Closed-end dynamic time warping, defined exactly as dtw-python defines it.

    Parameters
    ----------
    query
        (n,) or (n, d) float series; (n,) integer labels with ``metric="mismatch"``; the
        (n, m) local cost matrix with ``metric="precomputed"`` (then ``reference=None``).
    reference
        (m,) or (m, d) series of the same kind as ``query``.
    step_pattern
        ``"symmetric1"`` (no normalization), ``"symmetric2"`` (normalized by n + m) or
        ``"asymmetric"`` (normalized by n; the reference may be at most 2n - 1 long).
    metric
        None or ``"euclidean"``: |x - y| for 1-D, Euclidean for (n, d); ``"mismatch"``: 0/1
        for integer labels; ``"precomputed"``: ``query`` is the cost matrix.
    window
        Sakoe-Chiba half-width: only cells with |i - j| <= window exist; None for no window.
    path
        Also return the warping path (O(n m) memory).

    Raises
    ------
    EmptyInputError, NonFiniteError, ShapeError
        Empty series, NaN/inf, mismatched kinds or dimensions.
    UnknownNameError
        Unknown step pattern or metric.
    InfeasibleError
        No warping path reaches the end cell (window too narrow, or an asymmetric reference
        longer than 2n - 1).
    """

def oedtw(
    query: ArrayLike,
    reference: Optional[ArrayLike] = None,
    *,
    step_pattern: StepPatternName = "symmetric2",
    metric: Optional[MetricName] = None,
    window: Optional[int] = None,
    path: bool = False,
) -> DtwResult:
    """Open-end DTW (Tormene et al. 2009): the alignment may end at any reference index.

    ``end`` is the j* minimizing the normalized last row (ties to the smallest j), and
    ``distance`` is that minimum: D_OE(A, R) = min_j D_DTW(A, R^j). Arguments and errors as
    in :func:`dtw`.
    """

class OpenEndDtw:
    """Streaming open-end DTW against a fixed reference.

    Each :meth:`push` costs O(m) time and memory; after k pushes the result equals
    ``oedtw(query[:k], reference, ...)`` exactly (bit for bit).

    Parameters
    ----------
    reference
        (m,) or (m, d) floats, or (m,) integer labels with ``metric="mismatch"``.
    step_pattern, metric, window
        As in :func:`dtw` (``"precomputed"`` is not available).
    """

    def __init__(
        self,
        reference: ArrayLike,
        *,
        step_pattern: StepPatternName = "symmetric2",
        metric: Optional[Literal["euclidean", "mismatch"]] = None,
        window: Optional[int] = None,
    ) -> None: ...
    def push(self, x: Union[float, int, ArrayLike]) -> DtwResult:
        """Append one query sample (float, (d,) vector, or int label); return the result on the
        prefix. A rejected sample (wrong kind, NaN) leaves the state unchanged."""
    def reset(self) -> None:
        """Forget every pushed sample."""
    def __len__(self) -> int: ...
    @property
    def reference_length(self) -> int: ...
    @property
    def step_pattern(self) -> str: ...

# ---------------------------------------------------------------- plan inference (§3.2.3-3.2.4)
class PlanLibrary:
    """Named reference action sequences: plan name -> integer action labels.

    Raises
    ------
    EmptyInputError
        No plan, or an empty plan.
    InvalidArgumentError
        A duplicate plan name.
    """

    def __init__(self, plans: dict[str, Sequence[int]]) -> None: ...
    @property
    def names(self) -> list[str]: ...
    def __getitem__(self, name: str) -> list[int]: ...
    def __contains__(self, name: str) -> bool: ...
    def __len__(self) -> int: ...
    def to_dict(self) -> dict[str, list[int]]: ...

class PlanRecognizer:
    """Online plan inference: P(g | a_1:k) ∝ exp(-beta * D_OE(a_1:k, R_g)) * P(g).

    The likelihood is a Boltzmann policy on the open-end DTW distance (0/1 mismatch cost) of the
    whole observed prefix, so the posterior is recomputed from the current distances at every
    update. A label no plan holds is a valid observation that mismatches every plan.

    Parameters
    ----------
    library
        The plan library.
    beta
        Boltzmann rationality, > 0. Normalized distances lie in [0, 1] (symmetric2, asymmetric),
        so a larger beta (e.g. 10-30) gives sharper posteriors.
    prior
        Plan weights (dict name -> weight, or a sequence in library order); uniform if None.
    step_pattern
        DTW step pattern of the matching.
    """

    def __init__(
        self,
        library: PlanLibrary,
        *,
        beta: float = 1.0,
        prior: Optional[Union[dict[str, float], Sequence[float]]] = None,
        step_pattern: StepPatternName = "symmetric2",
    ) -> None: ...
    def update(self, action: int) -> dict[str, float]:
        """Observe one action label; return the posterior plan -> probability."""
    @property
    def posterior(self) -> dict[str, float]: ...
    def best(self, k: int = 2) -> list[tuple[str, float]]:
        """The k most probable plans, most probable first (ties in library order)."""
    def corrected_action(self) -> Optional[int]:
        """Posterior action correction a_post = R*(j*) (§3.2.4); None before any update."""
    def next_actions(self, plan: str) -> list[int]:
        """The actions of ``plan`` after its match point j* (the whole plan before any update)."""
    def match_end(self, plan: str) -> Optional[int]:
        """0-based j* of ``plan`` so far; None before any update."""
    @property
    def distances(self) -> dict[str, float]: ...
    @property
    def beta(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def library(self) -> PlanLibrary: ...
    def reset(self) -> None:
        """Forget every observation; the posterior returns to the prior."""

# --- short-term prediction (ch. 4) -------------------------------------------------------

class RlsPaa:
    """RLS-PAA with forgetting for x = (I ⊗ φᵀ) θ, the last layer of the semi-adaptable
    network (eqs. 4.3–4.7). The gain F = I ⊗ P is kept as P (n_features, n_features).

    Parameters
    ----------
    n_features, n_outputs
        Feature length n_f (hidden width + bias) and output length n_out (3M).
    forgetting
        λ1 in (0, 1]. lambda2: λ2 in (0, 2]. init_gain: δ > 0, F₀ = δ I.
    theta0
        Initial θ, shape (n_outputs, n_features) (row o = column o of W) or flat; zero if None.
    max_trace
        Bound on tr P against wind-up (default n_features · init_gain): P is scaled down to it.
    """

    def __init__(
        self,
        n_features: int,
        n_outputs: int,
        *,
        forgetting: float = 0.998,
        lambda2: float = 1.0,
        init_gain: float = 1000.0,
        theta0: Optional[ArrayLike] = None,
        max_trace: Optional[float] = None,
    ) -> None: ...
    @staticmethod
    def constant_gain(
        n_features: int, n_outputs: int, *, gain: float, theta0: Optional[ArrayLike] = None
    ) -> RlsPaa:
        """Choice 3 of §4.3.2 (λ1 = 1, λ2 = 0): F = gain · I for ever."""
    def predict(self, phi: ArrayLike) -> npt.NDArray[np.float64]:
        """Φθ̂ (4.4), shape (n_outputs,)."""
    def update(self, phi: ArrayLike, target: ArrayLike) -> npt.NDArray[np.float64]:
        """(4.7) then (4.6) on the pair (regressor that made the prediction, measured target);
        returns the a-priori error target − Φθ̂, shape (n_outputs,)."""
    @property
    def theta(self) -> npt.NDArray[np.float64]:
        """(n_outputs, n_features)."""
    @property
    def gain(self) -> npt.NDArray[np.float64]:
        """P (n_features, n_features)."""
    @property
    def last_gain_vector(self) -> npt.NDArray[np.float64]: ...
    @property
    def last_dtheta(self) -> npt.NDArray[np.float64]: ...
    @property
    def n_features(self) -> int: ...
    @property
    def n_outputs(self) -> int: ...
    @property
    def forgetting(self) -> float: ...
    @property
    def lambda2(self) -> float: ...
    @property
    def max_trace(self) -> float: ...
    @property
    def updates(self) -> int: ...

class MseePropagator:
    """MSEE propagation (4.8)–(4.11): X_θ̃θ̃ (n, n) and E[θ̃], n = n_outputs · n_features;
    δθ is the mean of the last ``window`` parameter changes. O(n²) per step."""

    def __init__(self, n_features: int, n_outputs: int, *, window: int = 10) -> None: ...
    def propagate(self, rls: RlsPaa, phi: ArrayLike, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """One step after ``rls.update(phi, ...)``; ``noise`` is Var(w) (n_outputs, n_outputs).
        Returns Φ X_θ̃θ̃ Φᵀ before the step (n_outputs, n_outputs)."""
    def propagate_predict(
        self, rls: RlsPaa, phi: ArrayLike, noise: ArrayLike, phi_next: ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``propagate`` fused with the parameter part of (4.8) for ``phi_next``: returns
        (Φ X_θ̃θ̃(k) Φᵀ, Φ_next X_θ̃θ̃(k+1) Φ_nextᵀ) in one pass over X_θ̃θ̃."""
    def prediction_msee(self, phi: ArrayLike, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """X_x̃x̃ = Φ X_θ̃θ̃ Φᵀ + Var(w) (4.8), (n_outputs, n_outputs)."""
    @property
    def param_msee(self) -> npt.NDArray[np.float64]: ...
    @property
    def param_bias(self) -> npt.NDArray[np.float64]: ...
    @property
    def delta_theta(self) -> npt.NDArray[np.float64]: ...

class NoiseEstimator:
    """Var(w) of (4.8): exponentially weighted mean (``memory``) of e eᵀ − Φ X_θ̃θ̃ Φᵀ over
    the a-priori errors, read with its eigenvalues floored at ``floor``; starts at init · I."""

    def __init__(self, n: int, *, memory: float = 0.98, init: float = 1e-4, floor: float = 1e-8) -> None: ...
    def update(self, error: ArrayLike, param_part: Optional[ArrayLike] = None) -> npt.NDArray[np.float64]:
        """One error (n,) and Φ X_θ̃θ̃ Φᵀ (n, n) (None: zeros); returns the new estimate (n, n)."""
    @property
    def value(self) -> npt.NDArray[np.float64]: ...
