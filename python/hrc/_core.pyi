"""Type stubs of the compiled core ``hrc._core`` (Rust, pyo3).

Arrays are float64 and C-contiguous unless said otherwise; anything numpy can convert is
accepted where an array is expected, except a ``numpy.ma`` masked array with a masked
element, also as a row of a list or tuple (ShapeError: the values under the mask would be
read; pass ``x.filled(np.nan)`` or drop them), and text: a text-dtype array, or a str or
bytes element of an object array or a list, is a ShapeError ('1.5' is not read as 1.5).
Integer labels and indices (plan actions, ``metric="mismatch"`` series,
``PlanRecognizer.update``, ``forbid_human``) are integers: a bool, alone, in a list or as
a bool array, is a ShapeError, not 0 or 1; so is an element that is not an integer or is
out of range (labels are 64-bit, indices >= 0), and the message names it and its index. A
count or size (``n_features``, ``n_outputs``, ``n``, ``window``, ``n_components``,
``n_starts``, ``max_iter``, ``iters_sample``, ``iters_goal``, ``axis``, ``k``) is an integer
>= 0: a bool (True is not 1), a negative value or a non-integer is an InvalidArgumentError.
A ``float`` argument is one real number (a Python or numpy int or float, a 0-d array): a
bool, text, a complex number, a list or an array with dimensions is a ShapeError (pyo3's
``__notes__`` name the argument); so is a lone bool (``True``, ``numpy.True_``) where a
number or an array is accepted (``Capsules.inflated(True)``, a radius, a time, an ``init``,
a sample), while a bool array is read as 0s and 1s as numpy casts it. A ``str``
argument (a name, a URDF document) that is not a str, or is a str with no UTF-8 form, a
``bool`` flag that is not a Python or numpy bool (1, None, a 0-d array), and an argument
typed as an hrc class (``Robot``, ``Capsules``, ``PlanLibrary``, ...) given another object
are an InvalidArgumentError; a path that is not a str or an ``os.PathLike`` of a str is a
FileReadError. Every error on bad input is an :class:`HrcError` (a :class:`ValueError`)
subclass naming what was wrong and what was expected; pyo3's ``__notes__`` name the argument
when its conversion refused it.
"""

from os import PathLike
from typing import Literal, Mapping, Optional, Sequence, Union, final

import numpy as np
import numpy.typing as npt
from numpy.typing import ArrayLike

from hrc._types import MetricName, StepPatternName

__version__: str

__all__ = [
    "__version__",
    "HrcError",
    "ShapeError",
    "EmptyInputError",
    "NonFiniteError",
    "InvalidArgumentError",
    "UnknownNameError",
    "InfeasibleError",
    "NumericalError",
    "UrdfError",
    "FileReadError",
    "dtw",
    "oedtw",
    "DtwResult",
    "OpenEndDtw",
    "PlanLibrary",
    "PlanRecognizer",
    "RlsPaa",
    "MseePropagator",
    "KroneckerMsee",
    "NoiseEstimator",
    "SigmaLognormal",
    "LognormalAdapter",
    "Robot",
    "Capsules",
    "DistanceResult",
    "SafetyController",
    "SeparationMonitor",
    "uncertainty_radii",
    "safety_qp",
    "solve_separation",
]

# ---------------------------------------------------------------- errors
# The classes' ``__module__`` is ``"hrc._core"`` (also exported by ``hrc``): they pickle.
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
@final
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
        (n, m) local cost matrix with ``metric="precomputed"`` (then ``reference=None``;
        non-negative entries).
    reference
        (m,) or (m, d) series of the same kind as ``query``.
    step_pattern
        ``"symmetric1"`` (no normalization), ``"symmetric2"`` (normalized by n + m) or
        ``"asymmetric"`` (normalized by n; the reference may be at most 2n - 1 long).
    metric
        None or ``"euclidean"``: |x - y| for 1-D, Euclidean for (n, d); ``"mismatch"``: 0/1
        for integer labels; ``"precomputed"``: ``query`` is the cost matrix.
    window
        Sakoe-Chiba half-width: only cells with |i - j| <= window exist; None for no window
        (an integer >= 0; one wider than any series, e.g. 2**63, is the same as None).
    path
        Also return the warping path (O(n m) memory; n m at most 2**28 cells).

    Raises
    ------
    EmptyInputError, NonFiniteError, ShapeError
        Empty series, NaN/inf, mismatched kinds or dimensions.
    UnknownNameError
        Unknown step pattern or metric.
    InfeasibleError
        No warping path reaches the end cell (window too narrow, or an asymmetric reference
        longer than 2n - 1).
    InvalidArgumentError
        A negative entry of a precomputed cost matrix; a window that is not an integer >= 0;
        ``path=True`` for more than 2**28 cells.
    NumericalError
        Values so large that the accumulated cost would overflow float64.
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

@final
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

    Raises
    ------
    EmptyInputError, NonFiniteError, ShapeError, UnknownNameError, InvalidArgumentError
        As for the reference and options of :func:`dtw`.
    """

    def __new__(
        cls,
        reference: ArrayLike,
        *,
        step_pattern: StepPatternName = "symmetric2",
        metric: Optional[Literal["euclidean", "mismatch"]] = None,
        window: Optional[int] = None,
    ) -> OpenEndDtw: ...
    def push(self, x: Union[float, int, ArrayLike]) -> DtwResult:
        """Append one query sample (float, (d,) vector, or int label); return the result on the
        prefix.

        A sample is rejected exactly when :func:`oedtw` rejects the prefix it completes:
        ShapeError/NonFiniteError (wrong kind, NaN), NumericalError (values so large that the
        prefix's accumulated cost could overflow float64), InfeasibleError (the window allows
        no reference index). A rejected sample leaves the state unchanged."""
    def reset(self) -> None:
        """Forget every pushed sample."""
    def __len__(self) -> int: ...
    @property
    def reference_length(self) -> int:
        """m, the reference's length."""
    @property
    def step_pattern(self) -> str:
        """The step pattern's name."""

# ---------------------------------------------------------------- plan inference (§3.2.3-3.2.4)
@final
class PlanLibrary:
    """Named reference action sequences: plan name -> integer action labels.

    Parameters
    ----------
    plans
        Mapping plan name (str) -> its reference R_g, a non-empty sequence of integer action
        labels (64-bit; §3.2.3); the library keeps the mapping's order.

    Raises
    ------
    EmptyInputError
        No plan, or an empty plan.
    InvalidArgumentError
        A duplicate plan name.
    ShapeError
        ``plans`` not a mapping; a name that is not a str; a label that is not an integer (a
        bool included) or is out of the 64-bit range.
    """

    def __new__(cls, plans: Mapping[str, Sequence[int]]) -> PlanLibrary: ...
    @property
    def names(self) -> list[str]:
        """Plan names, in library order."""
    def __getitem__(self, name: str, /) -> list[int]:
        """The labels of plan ``name``; UnknownNameError when there is no such plan."""
    def __contains__(self, name: str, /) -> bool: ...
    def __len__(self) -> int: ...
    def to_dict(self) -> dict[str, list[int]]:
        """A new dict plan name -> labels, in library order."""

@final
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
        DTW step pattern of the matching (see :func:`dtw`).

    Raises
    ------
    InvalidArgumentError
        ``beta`` not finite and > 0; a prior weight negative or not finite, or weights that
        sum to zero; ``library`` not a :class:`PlanLibrary`.
    ShapeError
        A prior sequence whose length is not the number of plans.
    UnknownNameError
        A prior dict naming a plan the library lacks; an unknown step pattern.
    """

    def __new__(
        cls,
        library: PlanLibrary,
        *,
        beta: float = 1.0,
        prior: Optional[Union[Mapping[str, float], Sequence[float]]] = None,
        step_pattern: StepPatternName = "symmetric2",
    ) -> PlanRecognizer: ...
    def update(self, action: int) -> dict[str, float]:
        """Observe one action label; return the posterior plan -> probability.

        ``action`` is an integer label a_k (a bool or a non-integer is a ShapeError); the
        posterior is recomputed from every plan's open-end distance to a_1:k (§3.2.3)."""
    @property
    def posterior(self) -> dict[str, float]:
        """P(g | a_1:k) per plan (the prior before any update)."""
    def best(self, k: int = 2) -> list[tuple[str, float]]:
        """The k most probable plans, most probable first (ties in library order); k >= 0."""
    def corrected_action(self) -> Optional[int]:
        """Posterior action correction a_post = R*(j*) (§3.2.4); None before any update."""
    def next_actions(self, plan: str) -> list[int]:
        """The actions of ``plan`` after its match point j* (the whole plan before any update).
        UnknownNameError for a plan the library lacks (so for :meth:`match_end`)."""
    def match_end(self, plan: str) -> Optional[int]:
        """0-based j* of ``plan`` so far; None before any update."""
    @property
    def distances(self) -> dict[str, float]:
        """D_OE(a_1:k, R_g) per plan (normalized as ``step_pattern`` says); empty before any
        update."""
    @property
    def beta(self) -> float:
        """The Boltzmann rationality of the likelihood."""
    @property
    def prior(self) -> dict[str, float]:
        """P(g) per plan, normalized to sum 1 (uniform when none was given)."""
    @property
    def step_pattern(self) -> StepPatternName:
        """The DTW step pattern every plan is matched with."""
    @property
    def steps(self) -> int:
        """Number of observed actions k."""
    @property
    def library(self) -> PlanLibrary:
        """The plan library matched against."""
    def reset(self) -> None:
        """Forget every observation; the posterior returns to the prior."""

# ---------------------------------------------------------------- task planning (ch. 6, eq. 6.1)
def solve_separation(
    t1: ArrayLike,
    t2: ArrayLike,
    t_o: float,
    *,
    forbid_human: Optional[Sequence[int]] = None,
    forbid_robot: Optional[Sequence[int]] = None,
) -> tuple[float, list[bool]]:
    """Exact optimum of the separation MILP (6.1).

    ``min t  s.t.  x_h·t1 + t_o <= t,  x_r·t2 <= t,  x_h + x_r = 1,  x binary``, with the
    subtasks in ``forbid_human`` (outside C_h) given to the robot and those in ``forbid_robot``
    (outside C_r) to the human. Meet-in-the-middle over the free subtasks (at most 40).

    Parameters
    ----------
    t1, t2
        Human's and robot's completion times of the k subtasks (s), shape (k,), finite, >= 0.
    t_o
        Remaining time of the human's current subtask (s), >= 0.
    forbid_human, forbid_robot
        Indices of subtasks the human (robot) cannot do; None: none.

    Returns
    -------
    (t, x_h)
        The completion time of the horizon (recomputed from the assignment) and the human's
        assignment (True = human); the robot's is its negation.

    Raises
    ------
    ShapeError, NonFiniteError, InvalidArgumentError, InfeasibleError
        Unequal lengths, NaN/inf, negative times or indices out of range, times whose total
        overflows f64, a subtask neither agent can do.
    """

# ---------------------------------------------------------------- long-term prediction (ch. 5)
@final
class SigmaLognormal:
    """Sigma-lognormal velocity model (eq. 5.1): N weighted lognormals per axis.

    Parameters
    ----------
    params
        (N, 4) for one axis or (d, N, 4); columns (D, t0, mu, sigma), sigma > 0: amplitude
        D (m), onset t0 (s), log-time delay mu (ln s) and log-time width sigma.

    Raises
    ------
    ShapeError
        Another shape, or no axis or no component.
    NonFiniteError
        A NaN or infinite parameter.
    InvalidArgumentError
        A sigma <= 0.
    """

    def __new__(cls, params: ArrayLike) -> SigmaLognormal: ...
    @staticmethod
    def fit(
        t: ArrayLike, v: ArrayLike, *, n_components: int = 3, n_starts: int = 3, max_iter: int = 30
    ) -> SigmaLognormal:
        """Offline fit (§5.3.2): bounded Levenberg-Marquardt per axis of ``v`` (T,) or (T, d)
        on strictly increasing ``t`` (T,); sigma in [0.1, 0.8], every t0 before t[0], every
        component at least two sample intervals wide; greedy + peak-based starts raced for a
        few iterations, the best continued (then the others, if it converges early).
        ``max_iter`` is the total LM budget over all starts and stages: the default 30 fits 46
        samples in about 80 us; pass a few hundred where time does not matter (it ends closer
        to the local minimum on noisy profiles). ``n_components`` in 1..100 with
        4 n_components T <= 2**26, ``n_starts`` in 1..1000 (the starts cycle through six
        start sigmas)."""
    @property
    def params(self) -> npt.NDArray[np.float64]:
        """(N, 4) or (d, N, 4), columns (D, t0, mu, sigma)."""
    @property
    def cost(self) -> Optional[float]:
        """Final least-squares cost of the fit, summed over the axes ((m/s)^2); None for a
        model built from ``params``."""
    @property
    def iterations(self) -> int:
        """LM iterations of the fit (all axes and starts); 0 for a model built from params."""
    @property
    def initial(self) -> Optional[npt.NDArray[np.float64]]:
        """(d, 4N) start of the kept fit per axis, internal parameters (see
        :meth:`fit_bounds`); None for a model built from params."""
    @property
    def n_components(self) -> int:
        """Number of lognormal components per axis."""
    @property
    def n_axes(self) -> int:
        """Number of axes d (1 for a scalar model)."""
    def evaluate(self, t: Union[float, ArrayLike]) -> npt.NDArray[np.float64]:
        """Velocity (m/s) at times ``t`` (s; a float or (T,), finite): (T,) for a scalar model
        (params (N, 4)), else (T, d). Raises NumericalError where it overflows (extreme D or
        sigma), so do displacement and the Jacobians; outputs beyond 2**28 values raise
        InvalidArgumentError."""
    def displacement(self, t0: float, t1: float) -> Union[float, npt.NDArray[np.float64]]:
        """Closed-form integral of the velocity over [t0, t1] (s, finite; lognormal CDF):
        the displacement (m), a float for a scalar model, else (d,)."""
    def jacobian(self, t: ArrayLike, axis: int = 0) -> npt.NDArray[np.float64]:
        """(T, 4N) derivative of axis ``axis``'s velocity at times ``t`` (s, (T,)) w.r.t.
        (D, t0, mu, sigma) of each component; an axis outside 0..d-1 is an
        InvalidArgumentError."""
    def beta_jacobian(self, t: ArrayLike, beta: ArrayLike, axis: int = 0) -> npt.NDArray[np.float64]:
        """(T, 3N) derivative of the adapted velocity w.r.t. beta = (C_s, t_s, D_s) (5.2-5.4).

        ``beta`` (3N,) of axis ``axis`` (C_s > 0, else InvalidArgumentError; another length is
        a ShapeError); ``t`` (s) and ``axis`` as in :meth:`jacobian`."""
    def adapted(self, beta: ArrayLike) -> SigmaLognormal:
        """The model after (5.2)-(5.4): ``beta`` of shape (3N,) for a scalar model (params
        (N, 4)), else (d, 3N), a row (C_s, t_s, D_s) x N per axis; another shape (also a
        transposed one with as many values) is a ShapeError naming the expected shape.
        NonFiniteError if a parameter overflows."""
    @staticmethod
    def fit_bounds(t: ArrayLike, v: ArrayLike, n_components: int = 3) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Box bounds (lower, upper), each (4N,), of the fit in internal parameters
        (D, t0, mu + ln sigma, ln sigma) per component, for the samples ``t`` (T,) s, strictly
        increasing, and ``v`` (T,) m/s of one axis (checked as in :meth:`fit`)."""
    @staticmethod
    def initial_guesses(t: ArrayLike, v: ArrayLike, n_components: int = 3, sigmas: Sequence[float] = [0.3, 0.18, 0.5]) -> npt.NDArray[np.float64]:
        """Peak-based starts (k, 4N) in internal parameters, one row per log-time width of
        ``sigmas`` (k of them, finite), for one axis's samples ``t``, ``v`` (as in
        :meth:`fit_bounds`)."""
    @staticmethod
    def from_internal(q: ArrayLike) -> npt.NDArray[np.float64]:
        """Internal parameters (4N,), (D, t0, w, s) per component (one axis: a row of
        ``initial`` or of ``initial_guesses``), to model parameters (4N,), (D, t0, mu, sigma)
        per component; another shape is a ShapeError."""

@final
class LognormalAdapter:
    """Online adaptation of a three-axis model (Algorithm 3, lines 8-15, eqs. 5.5-5.13).

    The factors beta = (C_s, t_s, D_s) per component (5.2-5.4) start at the identity (1, 0, 1)
    and are adapted per axis (§5.3.3). Triples below are per factor (C_s, t_s, D_s), the same
    for every component and axis; a tuple or list of 3 real numbers (another length or a bool
    element is a ShapeError).

    Parameters
    ----------
    model
        The offline :class:`SigmaLognormal` of the action, of three axes (x, y, z); at most 100
        components per axis.
    lam
        Damping lambda of (5.5)-(5.7), each > 0: the starting curvature diag(lambda) of the
        samples' recursive least-squares step (lambda_j = r / s_j^2 for a velocity noise
        variance r and a prior spread s_j of factor j; :meth:`set_prior_info` replaces it).
    lam_goal
        Damping lambda' of the goal update (5.11)-(5.13), each > 0 (multiplied by 10 after a
        rejected step, divided by 3 after a kept one, within one update).
    gamma
        Weights (gamma1, gamma2, gamma3) >= 0 of K = gamma1 J1 + gamma2 J2 + gamma3 J3
        (5.8-5.10; §5.4.5 uses 1, 1, 0.01).
    iters_sample
        Iterations of lines 8-10 (the sample update), 0..1000.
    iters_goal
        Iterations of lines 12-15 (the goal update), 0..1000.
    threshold
        Speed threshold of the stable zero crossing giving t_f (m/s, > 0; §5.4.5: 0.1 mm/s).
    horizon
        Longest predicted action (s, > 0): t_f <= t + horizon; also bounds |t_s|.
    prior
        Weights rho >= 0 of an extra term sum_j rho_j (beta_j - beta0_j)^2 towards the
        identity in the goal update (0: the samples' curvature alone holds the prior).
    threshold_fraction
        In [0, 1); > 0: the threshold is this fraction of the adapted model's peak speed
        instead of ``threshold``.
    goal_scale
        Scale s > 0 of the goal's terms: s (gamma1 J1 + gamma3 J3) + gamma2 J2, against the
        samples' unit weight (about r / sigma_p^2 for a goal known to sigma_p m).
    forget
        Forgetting factor mu in (0, 1] of the samples' curvature,
        A_k = A_0 + mu (A_{k-1} - A_0) + g g^T (1: every sample of the action counts alike).
    distance_fraction
        In [0, 1); > 0: a distance-based end (see below).

    Raises
    ------
    ShapeError
        A model without three axes; a triple of another length.
    NonFiniteError
        A NaN or infinite setting.
    InvalidArgumentError
        A setting outside its range above; more than 100 components per axis; ``model`` not a
        :class:`SigmaLognormal`.

    Every method's times ``t``, ``t_v``, ``a`` are seconds on the model's clock and must be
    finite (NonFiniteError); velocities ``v`` and ``d_togo`` are (3,) (x, y, z), m/s and m
    (ShapeError for another length, NonFiniteError for NaN/inf).
    """

    def __new__(
        cls,
        model: SigmaLognormal,
        *,
        lam: tuple[float, float, float] = (1.0, 10.0, 0.1),
        lam_goal: tuple[float, float, float] = (100.0, 100.0, 0.001),
        gamma: tuple[float, float, float] = (1.0, 1.0, 0.01),
        iters_sample: int = 1,
        iters_goal: int = 10,
        threshold: float = 1e-4,
        horizon: float = 10.0,
        prior: tuple[float, float, float] = (0.0, 0.0, 0.0),
        threshold_fraction: float = 0.0,
        goal_scale: float = 1000.0,
        forget: float = 1.0,
        distance_fraction: float = 0.0,
    ) -> LognormalAdapter:
        """``distance_fraction`` q > 0: t_f is the first time the adapted trajectory covers q
        of its total displacement (an action segmented by distance, e.g. within 3 % of its
        farthest point) instead of the speed crossing of ``threshold``; J3 (5.10) is dropped.
        At most 100 components per axis (the curvature is dense 3N x 3N); ``iters_sample`` and
        ``iters_goal`` at most 1000, the iterations of Algorithm 3's loops of lines 8-10 and
        12-15: 0 runs none (``iters_sample=0``: ``update_sample`` leaves beta and the samples'
        curvature as they are; ``iters_goal=0``: no goal update).

        ``final_time`` (and the end the goal update recomputes) is the earliest time after which
        the adapted speed stays below the threshold for good, late narrow strokes included
        (a closed-form bound, a scan, and a branch-and-bound proof over the rest)."""
    def update_sample(self, t: float, v: ArrayLike) -> None:
        """Lines 8-10: update beta with the measured velocity ``v`` (3,) m/s at time ``t`` (s)
        (5.5-5.7, read as a recursive damped Gauss-Newton step on all the action's samples)."""
    def update_goal(self, t: float, v: ArrayLike, d_togo: ArrayLike, t_v: Optional[float] = None) -> float:
        """Lines 11-15: the goal-aware update (5.8-5.13) at the current time ``t`` (s).

        Parameters
        ----------
        t
            Current time t_k (s); J1 integrates the velocity from here to t_f.
        v
            Measured velocity (3,) m/s of J2 (5.9).
        d_togo
            Displacement to the goal p_O - p_tk (3,) m of J1 (5.8).
        t_v
            Time (s) ``v`` belongs to; None: ``t`` (the midpoint of the last interval for a
            backward difference, line 3).

        Returns
        -------
        float
            The predicted final time t_f (s), in [t, t + horizon].
        """
    def step(self, t: float, v: ArrayLike, d_togo: Optional[ArrayLike] = None, t_v: Optional[float] = None) -> float:
        """Lines 8-15 in one call: :meth:`update_sample` with ``v`` (3,) m/s at ``t_v``
        (None: ``t``), then, given ``d_togo`` (3,) m, :meth:`update_goal` at ``t`` (s);
        returns t_f (s) (without ``d_togo``: :meth:`final_time` at ``t``)."""
    def final_time(self, t: float) -> float:
        """The predicted end t_f (s) after ``t`` (s), line 11: the stable zero crossing of the
        adapted speed with the threshold (or the distance-based end), capped at
        ``t + horizon``; ``t`` itself when the action has already ended."""
    def velocity(self, t: Union[float, ArrayLike]) -> npt.NDArray[np.float64]:
        """Adapted velocity (m/s) at times ``t`` (s; a float or (T,)): (T, 3)."""
    def displacement(self, a: float, t: Union[float, ArrayLike]) -> npt.NDArray[np.float64]:
        """Adapted displacement (m) from time ``a`` to each time of ``t`` (s; a float or
        (T,)), closed form (line 17): (T, 3)."""
    @property
    def beta(self) -> npt.NDArray[np.float64]:
        """The adaptation factors (3, 3N): (C_s, t_s, D_s) per component, one row per axis."""
    def model(self) -> SigmaLognormal:
        """The current adapted model (three axes, params (3, N, 4)), eqs. 5.2-5.4."""
    def copy(self) -> "LognormalAdapter":
        """An independent copy of the whole adaptation state."""
    def __copy__(self) -> "LognormalAdapter": ...
    def __deepcopy__(self, memo: dict) -> "LognormalAdapter": ...
    def reset(self) -> None:
        """Back to the offline model (beta = identity), forgetting the samples' curvature."""
    def restart(self) -> None:
        """A new action of the same kind: keep beta, forget the samples' curvature."""
    def set_prior_info(self, info: ArrayLike) -> None:
        """Starting curvature (3, 3N, 3N) of every axis (symmetric positive definite); on an
        error no axis is changed.

        ``info`` is the prior information r Sigma^-1 of each axis's factors (replacing
        diag(``lam``), now and at every :meth:`restart`/:meth:`reset`). Another shape is a
        ShapeError, NaN/inf a NonFiniteError, an asymmetric (beyond 1e-9 relative) or
        indefinite matrix an InvalidArgumentError."""
# ---------------------------------------------------------------- safety (issue 7): robot, distance, SSA, SSM

@final
class Robot:
    """A kinematic tree with collision geometry, loaded from URDF.

    Revolute, continuous, prismatic and fixed joints; collision box, cylinder, sphere, capsule
    and mesh (binary/ASCII STL made into a convex hull); visual elements are never loaded.
    A configuration holds one value per movable joint in URDF order (rad or m).
    """

    @staticmethod
    def from_urdf(path: Union[str, "PathLike[str]"], *, package_dirs: Optional[Union[str, Sequence[str]]] = None) -> "Robot":
        """Load a URDF file; ``package_dirs`` resolve ``package://`` mesh names.

        Parameters
        ----------
        path
            The URDF file (a str or an ``os.PathLike`` of a str); relative mesh names resolve
            against its folder.
        package_dirs
            A folder or a sequence of folders, searched in order: ``package://pkg/rest`` is
            ``<dir>/rest`` for a folder named ``pkg``, then ``<dir>/pkg/rest``; None: none (a
            ``package://`` collision mesh is then a UrdfError). ``file://`` names are absolute.

        Returns
        -------
        Robot
            The kinematic tree with its collision shapes (lengths in m, angles in rad).

        Raises
        ------
        UrdfError
            Bad XML, a cycle, a missing link, an unsupported joint type, a missing or
            unsupported (e.g. DAE) collision mesh, a movable joint's negative or NaN
            ``<limit velocity>`` or ``effort``, a NaN ``lower``/``upper``; the message names
            the element (joint and attribute) and the file.
        FileReadError
            The file cannot be read, or ``path`` is not a path.
        ShapeError
            ``package_dirs`` neither a path nor a sequence of paths.
        """
    @staticmethod
    def from_urdf_string(xml: str, *, package_dirs: Optional[Union[str, Sequence[str]]] = None, base_dir: Optional[str] = None) -> "Robot":
        """Load a URDF document; relative mesh names resolve against ``base_dir``, and
        without one against the current working directory (pass ``base_dir``, the folder the
        document's mesh names are relative to, when it is not the current one). A relative
        mesh that is not found is a UrdfError naming ``base_dir`` (and the current directory
        without one). Errors otherwise as in :meth:`from_urdf`.

        Parameters
        ----------
        xml
            The URDF document (a str; another object is an InvalidArgumentError).
        package_dirs
            As in :meth:`from_urdf`.
        base_dir
            Folder of the relative mesh names (a str or ``os.PathLike``; another object is a
            FileReadError); None: the current working directory.
        """
    @property
    def name(self) -> str:
        """The ``<robot name>`` of the description."""
    @property
    def dof(self) -> int:
        """Number of movable joints."""
    @property
    def joint_names(self) -> list[str]:
        """Movable joint names, in configuration order."""
    @property
    def link_names(self) -> list[str]:
        """Link names, the root first."""
    @property
    def shape_names(self) -> list[str]:
        """Collision shape names (rows of :attr:`DistanceResult.matrix`)."""
    @property
    def shape_links(self) -> list[str]:
        """The link of each collision shape, in :attr:`shape_names` order."""
    @property
    def limits(self) -> dict[str, np.ndarray]:
        """``{"lower", "upper", "velocity"}``, each (dof,); inf where the URDF gives none
        (continuous joints' positions; a velocity of a joint without ``<limit>``, or given
        as ``velocity="0"`` or ``"inf"``: many descriptions write 0 on joints they do not
        limit, and MoveIt reads 0 as unbounded too). A negative or NaN velocity is a
        UrdfError, not "no limit". Units: rad and rad/s (revolute), m and m/s (prismatic)."""
    def fk(self, q: ArrayLike) -> dict[str, np.ndarray]:
        """Link poses (link -> root): q (dof,) -> {link: (4, 4)}; Q (B, dof) -> {link: (B, 4, 4)}.
        A batch whose poses would exceed 2**28 values (B x links x 16) raises
        InvalidArgumentError before any is computed.

        Homogeneous transforms, translation in m, keyed by link name (root first). Another
        last dimension than dof is a ShapeError naming the joints, NaN/inf a NonFiniteError;
        poses that overflow a NumericalError."""
    def jacobian(self, q: ArrayLike, link: str, point: ArrayLike) -> np.ndarray:
        """(3, dof) Jacobian of a point (root frame, m) attached to ``link``.

        ``q`` (dof,) rad or m; ``point`` (3,) m; the columns are m/rad (m/m for a prismatic
        joint). UnknownNameError for a link the robot lacks (the message lists them),
        ShapeError for a wrong length, NonFiniteError for NaN/inf, NumericalError when the
        Jacobian overflows (a point near 1e308 m)."""
    def distance(self, q: ArrayLike, capsules: "Capsules") -> "DistanceResult":
        """Every robot-shape x human-capsule signed distance at q (negative = penetration).

        ``q`` (dof,) rad or m. InvalidArgumentError for a robot without collision geometry, or
        a configuration that puts a shape beyond 1e6 m; ShapeError and NonFiniteError for a
        wrong or non-finite ``q``."""
    def distances(self, q: ArrayLike, capsules: "Capsules") -> np.ndarray:
        """Minimum signed distance per configuration of Q (B, dof) -> (B,); releases the GIL.
        B beyond 2**28 (possible for a robot without joints, Q (B, 0)) raises
        InvalidArgumentError.

        Distances in m; one configuration q (dof,) gives (1,). Errors otherwise as in
        :meth:`distance`."""
    def horizon_distances(self, q: ArrayLike, horizon: Sequence["Capsules"]) -> np.ndarray:
        """q (dof,) or Q (H, dof) against H capsule sets (one per predicted step) -> (H,).

        The minimum signed distance (m) at each predicted step, the capsules already inflated
        by the prediction's uncertainty (:func:`uncertainty_radii`, :meth:`Capsules.inflated`).
        An empty ``horizon`` is an EmptyInputError; Q with another number of rows than H a
        ShapeError; errors otherwise as in :meth:`distance`."""

@final
class Capsules:
    """Human body parts: segments ``p0[i]``-``p1[i]`` (n, 3) swept by ``radius[i]`` (n,), m.

    Coordinates and radii (also inflated ones) must be finite (NonFiniteError otherwise) and
    within 1e6 m (InvalidArgumentError otherwise); a negative radius or inflation is an
    InvalidArgumentError. Every robot shape a configuration puts in place for the distance
    queries must be within the same bound.

    Parameters
    ----------
    p0, p1
        (n, 3) segment end points (m, the robot's root frame); a (3,) point is one capsule.
    radius
        (n,) radii (m), >= 0; a scalar for one capsule.
    names
        n part names (str); None: ``part0``, ``part1``, ...

    Attributes
    ----------
    p0, p1 : numpy.ndarray
        (n, 3) end points (m).
    radius : numpy.ndarray
        (n,) radii (m).
    names : list[str]
        The part names (columns of :attr:`DistanceResult.matrix`).

    Raises
    ------
    EmptyInputError
        No capsule (n = 0).
    ShapeError
        End points not (n, 3), or p0, p1, radius and names of different counts.
    NonFiniteError, InvalidArgumentError
        As above.
    """

    def __new__(cls, p0: ArrayLike, p1: ArrayLike, radius: ArrayLike, names: Optional[Sequence[str]] = None) -> Capsules: ...
    def __len__(self) -> int: ...
    @property
    def p0(self) -> np.ndarray:
        """(n, 3) first end points (m)."""
    @property
    def p1(self) -> np.ndarray:
        """(n, 3) second end points (m)."""
    @property
    def radius(self) -> np.ndarray:
        """(n,) radii (m)."""
    @property
    def names(self) -> list[str]:
        """The n part names."""
    def inflated(self, extra: ArrayLike) -> "Capsules":
        """A copy with radius[i] + extra[i] (a scalar applies to all; a bool is a ShapeError,
        not 1 m).

        ``extra`` (n,) or a scalar, m, >= 0 and finite (e.g. :func:`uncertainty_radii`); another
        length is a ShapeError, a negative value an InvalidArgumentError, NaN/inf a
        NonFiniteError, an inflated radius beyond 1e6 m an InvalidArgumentError."""

@final
class DistanceResult:
    """Distances of one configuration.

    Attributes
    ----------
    min : float
        Minimum signed distance (m).
    pair : tuple[str, str]
        (robot link, human part) of the minimum.
    shape : str
        Robot collision shape of the minimum.
    points : numpy.ndarray
        (2, 3): closest point on the robot, then on the human.
    normal : numpy.ndarray
        (3,) unit normal from the robot toward the human.
    matrix : numpy.ndarray
        (robot shapes, human parts) signed distances.
    shape_names : list[str]
        The robot's collision shapes, in the rows' order.
    part_names : list[str]
        The human parts, in the columns' order.

    Every attribute is read-only.
    """

    @property
    def min(self) -> float: ...
    @property
    def pair(self) -> tuple[str, str]: ...
    @property
    def shape(self) -> str: ...
    @property
    def shape_names(self) -> list[str]: ...
    @property
    def part_names(self) -> list[str]: ...
    @property
    def points(self) -> np.ndarray: ...
    @property
    def normal(self) -> np.ndarray: ...
    @property
    def matrix(self) -> np.ndarray: ...

@final
class SafetyController:
    """The safe set algorithm (ref. [51]) on joint velocities.

    Safety index per pair: phi = d_min^2 - d^2 - k_phi * d_dot. Whenever phi >= 0 the command
    must make phi decrease by eta*dt over one period dt (first-order discrete reading, see
    ``hrc_core::safety::ssa``); the command is the smallest weighted change of ``u_ref`` that
    does so under the joint velocity limits (a QP solved with clarabel; a slack relaxes the
    safety rows only when the limits make them infeasible). Where phi < 0 the command must keep
    the next phi <= 0 (discrete invariance: a pair inside d_min with phi < 0 only because the
    arm is retreating does not get an approaching ``u_ref`` back); these rows enter the QP only
    when they would otherwise be violated.

    Joint limits: with ``joint_limits=True`` (the default) the command also keeps every
    joint inside its URDF position range over the period: joint i's bounds are
    ``clamp((lower_i - q_i)/dt, -v_i, v_i) <= u_i <= clamp((upper_i - q_i)/dt, -v_i, v_i)``
    ([51] has only the velocity limits; this is the same first-order reading as the safety
    rows). A joint found outside its range is sent back at up to its velocity limit. The
    slack relaxes the safety rows only, never these bounds. A robot with a joint whose lower
    and upper limits are equal (URDF reads a missing ``lower``/``upper`` as 0) or at one
    infinity raises InvalidArgumentError: give the joint a range, make it fixed, or pass
    ``joint_limits=False`` (the velocity limits alone).

    This is the safety controller of the robot system (ch. 1, Fig. 1.2, after [51]); the
    human capsules it is given may be inflated by the prediction's uncertainty (§4.3.3,
    §4.4.6: :func:`uncertainty_radii`).

    Parameters
    ----------
    robot
        The :class:`Robot`, with collision geometry and at least one movable joint.
    d_min
        Safe distance d_min (m), >= 0 and finite.
    k_phi
        Gain k_phi on the distance rate (s), > 0 and finite.
    eta
        Required decrease rate eta of phi (m^2/s) while phi >= 0, >= 0 and finite.
    dt
        Control period dt (s), > 0 and finite: the command is held for dt.
    weights
        (dof,) diagonal of W in the QP cost (u - u_ref)^T W (u - u_ref), each > 0 and finite;
        None: ones (a joint of larger weight is changed less).
    joint_limits
        Also keep every joint inside its URDF position range over dt (see above).

    Raises
    ------
    InvalidArgumentError
        A setting outside its range; a robot without collision geometry or movable joint;
        with ``joint_limits``, a movable joint with equal position limits or a range at one
        infinity (continuous joints, infinite both ways, are fine);
        ``robot`` not a :class:`Robot`.
    ShapeError
        ``weights`` of another length than dof.
    """

    def __new__(cls, robot: Robot, *, d_min: float = 0.15, k_phi: float = 0.2, eta: float = 0.01, dt: float = 0.05, weights: Optional[ArrayLike] = None, joint_limits: bool = True) -> SafetyController: ...
    def step(self, q: ArrayLike, dq: ArrayLike, u_ref: ArrayLike, capsules: Capsules, v0: Optional[ArrayLike] = None, v1: Optional[ArrayLike] = None) -> tuple[np.ndarray, dict]:
        """Safe joint velocity (dof,) and ``{"phi", "distance", "distance_rate", "constraints", "slack", "modified", "joint_limited"}``.

        Parameters
        ----------
        q
            Configuration (dof,) (rad or m).
        dq
            Joint velocity being applied (dof,) (rad/s or m/s), for the distance rate now.
        u_ref
            The efficiency controller's command (dof,) (rad/s or m/s).
        capsules
            The human (:class:`Capsules`, n parts), possibly inflated.
        v0, v1
            (n, 3) velocities (m/s) of the capsules' ``p0`` and ``p1`` (the closest point's is
            interpolated); None: zeros.

        Returns
        -------
        (u, info)
            ``u`` (dof,) the safe command. ``info``: ``phi`` the largest safety index over the
            pairs (>= 0: the decrease rows are active), ``distance`` the minimum signed
            distance (m) and ``distance_rate`` its rate at ``dq`` (m/s), ``constraints`` the
            number of safety rows imposed, ``slack`` the violation allowed (0 when every row
            held), and the flags below.

        ``modified``: the command differs from ``u_ref`` clamped to the bounds (velocity
        and position); ``joint_limited``: a position limit cut the bounds at ``u_ref``
        (``u_ref`` clamped to the velocity limits alone would leave some joint's range).
        ``dq`` is the velocity being applied; ``v0``, ``v1`` (n, 3) the capsules' end-point
        velocities (None: a static human). A ``u_ref`` entry above 100 x the largest finite
        velocity limit (100 x 10 = 1000 when no limit is finite and positive), on any joint,
        is an InvalidArgumentError (the command is bounded by the limits; the QP cannot be
        solved reliably that far outside them).

        Raises
        ------
        ShapeError
            ``q``, ``dq``, ``u_ref`` not of dof values; ``v0``/``v1`` not (n, 3).
        NonFiniteError
            A NaN or infinite entry.
        InvalidArgumentError
            ``u_ref`` beyond the bound above; a configuration that puts a shape beyond 1e6 m.
        NumericalError
            A safety index that overflows (velocities or d_min, k_phi too large); the QP
            solver failed (see :func:`safety_qp`).
        """
    def distance(self, q: ArrayLike, capsules: Capsules) -> DistanceResult:
        """The distance result at ``q`` (dof,) against ``capsules``, as
        :meth:`Robot.distance`."""
    @property
    def d_min(self) -> float:
        """Safe distance d_min (m)."""
    @property
    def k_phi(self) -> float:
        """Gain k_phi on the distance rate (s)."""
    @property
    def eta(self) -> float:
        """Required decrease rate eta of phi (m^2/s)."""
    @property
    def dt(self) -> float:
        """Control period (s)."""
    @property
    def joint_limits(self) -> bool:
        """Whether the command keeps the joints inside their position ranges."""

@final
class SeparationMonitor:
    """ISO/TS 15066 speed and separation monitoring.

    S_p = v_h (T_r + T_s) + v_r T_r + v_r^2 / (2 a) + C + Z_d + Z_r with T_s = v_r / a.

    A constant-deceleration reading of the robot's stopping distance and time. It complements
    the SSA of :class:`SafetyController` (ch. 1) as a stop/slow-down rule on the measured
    separation.

    Parameters
    ----------
    human_speed
        v_h, the human's speed toward the robot (m/s), >= 0 (1.6 m/s: ISO 13855).
    reaction_time
        T_r, the system's reaction time (s), >= 0.
    deceleration
        a, the robot's stopping deceleration (m/s^2), > 0.
    intrusion
        C, the intrusion distance (m), >= 0.
    human_uncertainty
        Z_d, the position uncertainty of the human (sensing) (m), >= 0.
    robot_uncertainty
        Z_r, the position uncertainty of the robot (m), >= 0.
    stop_speed
        Speed limit (m/s), >= 0, below which a slow-down becomes a stop.

    Raises
    ------
    InvalidArgumentError
        A value out of its range or not finite.
    """

    def __new__(cls, *, human_speed: float = 1.6, reaction_time: float = 0.1, deceleration: float = 5.0, intrusion: float = 0.0, human_uncertainty: float = 0.05, robot_uncertainty: float = 0.01, stop_speed: float = 0.01) -> SeparationMonitor: ...
    def protective_distance(self, v_r: float) -> float:
        """S_p (m) at robot speed ``v_r`` >= 0 (m/s); NumericalError where it overflows
        (so does :meth:`evaluate`). A negative or non-finite ``v_r`` is an
        InvalidArgumentError."""
    def speed_limit(self, separation: float) -> float:
        """Largest robot speed toward the human (m/s) with S_p <= separation; NumericalError
        where it is beyond double precision.

        ``separation`` (m) must be finite (InvalidArgumentError); 0 when even a standing robot
        is too close (separation <= S_p(0))."""
    def evaluate(self, separation: float, robot_speed: float) -> dict:
        """``{"state": "run" | "slow" | "stop", "protective_distance", "speed_limit", "scale"}``.

        ``"run"`` (scale 1) when ``separation >= S_p(robot_speed)``; otherwise ``"stop"``
        (scale 0) when the separation is at or below S_p(0) (too close even for a standing
        robot, whatever ``stop_speed``) or the speed limit is below ``stop_speed``; otherwise
        ``"slow"`` with scale ``speed_limit / robot_speed`` in (0, 1]. The scale is never
        NaN, and a state always agrees with its scale.

        ``separation`` (m, finite) is the measured human-robot distance, ``robot_speed``
        (m/s, >= 0, finite) the robot's speed toward the human (InvalidArgumentError
        otherwise); ``protective_distance`` is S_p(robot_speed) (m), ``speed_limit`` as in
        :meth:`speed_limit` (m/s), ``scale`` the factor in [0, 1] for the robot's velocity."""
    @property
    def human_speed(self) -> float:
        """v_h (m/s)."""

def uncertainty_radii(covariance: ArrayLike, k: float = 2.0) -> np.ndarray:
    """k * sqrt(lambda_max) of each 3x3 diagonal block of X (3M, 3M) -> (M,) (eq. 4.8's X).

    NumericalError when a block's eigenvalues overflow, InvalidArgumentError when k * sigma does.

    The radius is the semi-axis of the k-sigma ellipsoid of each predicted position along its
    longest direction, to inflate the human's capsules by (:meth:`Capsules.inflated`; §4.3.3,
    §4.4.6).

    Parameters
    ----------
    covariance
        X_x~x~(k+1|k) (3M, 3M) of M predicted 3-D positions (m^2), e.g.
        :meth:`MseePropagator.prediction_msee`; only the 3x3 diagonal blocks are read, each
        symmetric (to 1e-9 relative) and positive semi-definite (to 1e-9 of its largest
        eigenvalue).
    k
        Number of standard deviations, >= 0 and finite.

    Returns
    -------
    numpy.ndarray
        (M,) radii (m).

    Raises
    ------
    ShapeError
        Not (3M, 3M) with M >= 1.
    NonFiniteError
        A NaN or infinite entry.
    InvalidArgumentError
        ``k`` negative or not finite; a block not symmetric or not positive semi-definite.
    """

def safety_qp(u_ref: ArrayLike, a: ArrayLike, b: ArrayLike, vmax: ArrayLike, weights: Optional[ArrayLike] = None, *, lower: Optional[ArrayLike] = None) -> tuple[np.ndarray, float]:
    """min 1/2 (u - u_ref)^T W (u - u_ref) s.t. A u <= b, |u| <= vmax -> (u, slack).

    Parameters
    ----------
    u_ref
        (n,) reference command, n >= 1 (rad/s or m/s).
    a
        (m, n) rows of A (m may be 0).
    b
        (m,) right-hand sides.
    vmax
        (n,) velocity limits, >= 0 (inf: none; 0: the joint is locked); the upper bounds with
        ``lower``.
    weights
        (n,) diagonal of W, each > 0 and finite; None: ones.
    lower
        (n,) lower bounds of a box; None: ``-vmax``.

    Returns
    -------
    (u, slack)
        The command (n,) and the violation s >= 0 the rows needed (0 when all hold).

    With ``lower`` (n,) the bounds are the box ``lower <= u <= vmax`` instead (each pair
    ordered, not NaN, and not both at the same infinity; the velocity scale below is then
    the largest finite max(|lower_i|, |vmax_i|)): what ``SafetyController`` solves with its
    position limits.

    ``weights`` (the diagonal of W, default ones) must be positive and finite. A joint of
    limit 0 (of equal bounds) is locked: its command is exactly that value and the QP runs
    on the others (slack: the largest violation of ``b`` when every joint is locked). Every entry
    of ``u_ref``, on joints with or without a finite limit, must be at most 100 x the problem's
    velocity scale: the largest finite positive ``vmax``, or 10 (rad/s or m/s, about the
    fastest joint of an industrial arm) when there is none, i.e. |u_ref| <= 1000 with every
    limit infinite or zero. Beyond, the unequilibrated QP failed in the solver
    (NumericalError on valid input); it is an InvalidArgumentError.

    When the rows cannot all hold within the limits, the command is the relaxed QP's
    (slack s on every row, cost 1e3 s + 500 s^2), and ``slack`` its s. The QP is solved
    on the rows as given first. Only if that fails (a solver status, a false "infeasible"
    for the relaxed QP, or an answer off the limits or rows by more than 1e-6 relative)
    is it solved again with each row scaled by a power of two; there a relaxed QP too
    badly scaled for the solver is solved as its lexicographic limit: the least
    violation s* (an LP), then the command nearest ``u_ref`` with violation at most
    s* + 1e-6 (s* + sigma), sigma the power of two nearest the largest |b_k| or
    max|a_k| x velocity scale. That path gives the solver a working set of rows: those
    ``u_ref`` (clamped to the bounds) violates, then those each answer violates, until none
    is (exact; rows that never bind, such as a row of 1e-11 with b = 0.3, stalled the
    solver). On that path ``slack`` is the command's violation, max_k (a_k . u - b_k)+.
    Either answer is clamped to the bounds exactly.

    Limit: without finite limits, a feasible problem whose nearest command lies 1e4 or
    more times the velocity scale from ``u_ref`` (a row of 1e-7 with b = -0.2 needs
    |u| ~ 2e6) may be answered by the relaxed QP (slack > 0): at that distance its cost
    outweighs the slack's, and the solver cannot tell the problem from an infeasible one.

    Raises
    ------
    ShapeError
        Mismatched lengths, or input that is not real numbers.
    NonFiniteError, InvalidArgumentError
        Non-finite u_ref, A or b; weights not positive and finite; a NaN or negative limit
        (a box pair out of order, NaN or at one infinity); a reference beyond the bound above.
    NumericalError
        The solver failed (not seen on random rows of 1e-200 to 1e300 with offsets
        |b| / |a| up to 100 x the limits, nor on rows mixing 1e-12 and 1, but not ruled
        out).
    """
# --- short-term prediction (ch. 4) -------------------------------------------------------

@final
class RlsPaa:
    """RLS-PAA with forgetting for x = (I ⊗ φᵀ) θ, the last layer of the semi-adaptable
    network (eqs. 4.3–4.7). The gain F = I ⊗ P is kept as P (n_features, n_features).

    Parameters
    ----------
    n_features, n_outputs
        Feature length n_f (hidden width + bias) and output length n_out (3M).
    forgetting
        λ1 in (0, 1]. lambda2: λ2 in (0, 2]. init_gain: δ > 0, F₀ = δ I.
    lambda2
        λ2 in (0, 2] of the gain update (4.7); λ2 = 0 is :meth:`constant_gain`.
    init_gain
        δ > 0 and finite, F₀ = δ I (Algorithm 2: 1000 I).
    theta0
        Initial θ, shape (n_outputs, n_features) (row o = column o of W) or flat; zero if None.
    max_trace
        Finite bound on tr P against wind-up (default n_features · init_gain): P is scaled
        down to it. An ``init_gain`` whose default bound overflows (e.g. 1e308) is an
        InvalidArgumentError naming ``init_gain``; pass ``max_trace`` to use such a gain.

    Raises
    ------
    InvalidArgumentError
        ``n_features`` or ``n_outputs`` 0 (or matrices beyond 2**28 entries); a factor, gain
        or ``max_trace`` outside its range or not finite.
    ShapeError
        ``theta0`` of another shape or size; NonFiniteError for NaN/inf in it.

    Notes
    -----
    An update that would overflow (in θ, P, the gain or the error) raises
    ``NumericalError`` and changes nothing, ``last_*`` included. Should rounding cost P its
    positive definiteness (φᵀPφ < 0, possible only for gains around 1e16 relative to the
    features), P is reset to F₀ = δ I before that update (covariance resetting; counted by
    ``resets``).
    """

    def __new__(
        cls,
        n_features: int,
        n_outputs: int,
        *,
        forgetting: float = 0.998,
        lambda2: float = 1.0,
        init_gain: float = 1000.0,
        theta0: Optional[ArrayLike] = None,
        max_trace: Optional[float] = None,
    ) -> RlsPaa: ...
    @staticmethod
    def constant_gain(
        n_features: int, n_outputs: int, *, gain: float, theta0: Optional[ArrayLike] = None
    ) -> RlsPaa:
        """Choice 3 of §4.3.2 (λ1 = 1, λ2 = 0): F = gain · I for ever; ``gain`` finite and
        > 0 (InvalidArgumentError naming ``gain`` otherwise)."""
    def predict(self, phi: ArrayLike) -> npt.NDArray[np.float64]:
        """Φθ̂ (4.4), shape (n_outputs,).

        ``phi`` is the regressor φ (n_features,) (the hidden layer's output and the bias);
        another length is a ShapeError, NaN/inf a NonFiniteError."""
    def update(self, phi: ArrayLike, target: ArrayLike) -> npt.NDArray[np.float64]:
        """(4.7) then (4.6) on the pair (regressor that made the prediction, measured target);
        returns the a-priori error target − Φθ̂, shape (n_outputs,).

        ``phi`` (n_features,), ``target`` (n_outputs,) (e.g. M positions, m); ShapeError for
        another length, NonFiniteError for NaN/inf, NumericalError on overflow (class
        notes)."""
    @property
    def theta(self) -> npt.NDArray[np.float64]:
        """(n_outputs, n_features)."""
    @property
    def gain(self) -> npt.NDArray[np.float64]:
        """P (n_features, n_features)."""
    @property
    def last_gain_vector(self) -> npt.NDArray[np.float64]:
        """g = P φ (n_features,) of the last update (the gain of (4.6) is I ⊗ g)."""
    @property
    def last_dtheta(self) -> npt.NDArray[np.float64]:
        """dθ of the last update, (n_outputs, n_features)."""
    @property
    def n_features(self) -> int: ...
    @property
    def n_outputs(self) -> int: ...
    @property
    def forgetting(self) -> float:
        """λ1."""
    @property
    def lambda2(self) -> float:
        """λ2."""
    @property
    def max_trace(self) -> float:
        """The bound on tr P."""
    @property
    def updates(self) -> int:
        """Number of updates made."""
    @property
    def resets(self) -> int:
        """Number of covariance resets (class notes)."""

@final
class MseePropagator:
    """MSEE propagation (4.8)–(4.11): X_θ̃θ̃ (n, n) and E[θ̃], n = n_outputs · n_features;
    δθ is the mean of the last ``window`` parameter changes. O(n²) per step.

    A step that overflows part-way raises ``NumericalError`` and leaves the propagator
    unusable (every later call raises): undoing it would need a copy of X_θ̃θ̃ at every step.
    Each step must follow exactly one ``update`` of the same estimator and pass that update's
    ``phi`` (the step reads its gain and dθ); anything else is an ``InvalidArgumentError``.

    Every ``noise`` argument is Var(w), a covariance (n_outputs, n_outputs): finite, symmetric
    to 1e-9 of its largest entry and positive semi-definite (no eigenvalue below −1e-9 times
    the largest in magnitude; a zero eigenvalue is fine). Otherwise an
    ``InvalidArgumentError`` saying which, and the step changes nothing.

    Parameters
    ----------
    n_features, n_outputs
        The dimensions of the :class:`RlsPaa` it follows (each >= 1; n² at most 2**28).
    window
        n_w >= 1, the number of parameter changes dθ averaged into δθ ≈ Δθ (§4.3.3).

    Raises
    ------
    InvalidArgumentError
        A dimension or ``window`` of 0, or matrices beyond 2**28 entries.

    Starts from X_θ̃θ̃ = 0, E[θ̃] = 0 (Algorithm 2). For every step, ``phi`` is the
    (n_features,) regressor (ShapeError for another length, NonFiniteError for NaN/inf),
    ``noise`` (n_outputs, n_outputs) (ShapeError for another shape), and an ``rls`` of other
    dimensions is a ShapeError.
    """

    def __new__(cls, n_features: int, n_outputs: int, *, window: int = 10) -> MseePropagator: ...
    def propagate(self, rls: RlsPaa, phi: ArrayLike, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """One step after ``rls.update(phi, ...)``; ``noise`` is Var(w) (n_outputs, n_outputs).
        Returns Φ X_θ̃θ̃ Φᵀ before the step (n_outputs, n_outputs).

        The step is (4.10)-(4.11): ``rls`` the estimator just updated, ``phi`` the regressor
        of that update."""
    def propagate_predict(
        self, rls: RlsPaa, phi: ArrayLike, noise: ArrayLike, phi_next: ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """``propagate`` fused with the parameter part of (4.8) for ``phi_next``: returns
        (Φ X_θ̃θ̃(k) Φᵀ, Φ_next X_θ̃θ̃(k+1) Φ_nextᵀ) in one pass over X_θ̃θ̃.

        ``phi_next`` (n_features,) is the regressor of the next prediction; both results are
        (n_outputs, n_outputs)."""
    def prediction_msee(self, phi: ArrayLike, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """X_x̃x̃ = Φ X_θ̃θ̃ Φᵀ + Var(w) (4.8), (n_outputs, n_outputs).

        ``phi`` (n_features,) the regressor of the prediction, ``noise`` Var(w); the result is
        the prediction's covariance (m² for positions), e.g. for :func:`uncertainty_radii`."""
    @property
    def param_msee(self) -> npt.NDArray[np.float64]:
        """X_θ̃θ̃ (n, n), n = n_outputs · n_features."""
    @property
    def param_bias(self) -> npt.NDArray[np.float64]:
        """E[θ̃] (n,) (4.10)."""
    @property
    def delta_theta(self) -> npt.NDArray[np.float64]:
        """δθ (n,), the mean of the last ``window`` parameter changes."""

@final
class KroneckerMsee:
    """MSEE propagation (4.8)–(4.11) in Kronecker form X_θ̃θ̃ = V ⊗ Q + E[θ̃]E[θ̃]ᵀ, exact for
    a constant Var(w) = V; Q is (n_features, n_features), O(n_features²) per step. A step
    that overflows raises ``NumericalError`` and is undone; steps follow updates, and
    ``noise`` must be a covariance, as for ``MseePropagator``.

    Parameters
    ----------
    n_features, n_outputs
        The dimensions of the :class:`RlsPaa` it follows, each >= 1.
    window
        n_w >= 1, the parameter changes averaged into δθ (§4.3.3).

    Raises
    ------
    InvalidArgumentError
        A dimension or ``window`` of 0, or matrices beyond 2**28 entries.
    """

    def __new__(cls, n_features: int, n_outputs: int, *, window: int = 10) -> KroneckerMsee: ...
    def propagate_predict(
        self, rls: RlsPaa, phi: ArrayLike, noise: ArrayLike, phi_next: ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """As ``MseePropagator.propagate_predict``, with X read as noise ⊗ Q + E Eᵀ."""
    def prediction_msee(self, phi: ArrayLike, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """X_x̃x̃ = Φ X_θ̃θ̃ Φᵀ + Var(w) (4.8), (n_outputs, n_outputs)."""
    def param_msee(self, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """X_θ̃θ̃ = noise ⊗ Q + E Eᵀ (n, n), n = n_outputs · n_features; ``noise`` the
        Var(w) (n_outputs, n_outputs) of the steps."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """Q (n_features, n_features)."""
    @property
    def param_bias(self) -> npt.NDArray[np.float64]:
        """E[θ̃] (n,) (4.10)."""

@final
class NoiseEstimator:
    """Var(w) of (4.8): exponentially weighted mean (``memory``) of e eᵀ − Φ X_θ̃θ̃ Φᵀ over
    the a-priori errors, read with its eigenvalues floored at ``floor``; starts at ``init · I``
    (a float >= 0; a bool is a ShapeError) or at the covariance ``init`` itself (an (n, n)
    array, symmetric to 1e-9 of its largest entry and positive semi-definite to 1e-9 of its
    largest eigenvalue in magnitude, then floored like every estimate: a zero eigenvalue
    becomes ``floor``; a non-symmetric or indefinite ``init`` is an InvalidArgumentError),
    default 1e-4 · I. ``n`` is at most 2048: every update projects the (n, n) estimate at
    O(n³) cost.

    Parameters
    ----------
    n
        Dimension of w (n_outputs of the estimator), 1..2048.
    memory
        EWMA factor in (0, 1): estimate ← memory · estimate + (1 − memory) · sample.
    init
        Starting estimate: a float >= 0 (``init · I``), an (n, n) covariance, or None
        (1e-4 · I), in the errors' units squared (m² for positions).
    floor
        Smallest eigenvalue of the value returned, > 0 and finite.

    Raises
    ------
    InvalidArgumentError
        ``n`` of 0 or above 2048; ``memory``, ``init`` or ``floor`` out of range or not
        finite; a non-symmetric or indefinite ``init`` matrix.
    ShapeError
        An ``init`` matrix not (n, n); a bool ``init``.
    """

    def __new__(cls, n: int, *, memory: float = 0.98, init: Union[float, ArrayLike, None] = None, floor: float = 1e-8) -> NoiseEstimator: ...
    def update(self, error: ArrayLike, param_part: Optional[ArrayLike] = None) -> npt.NDArray[np.float64]:
        """One error (n,) and Φ X_θ̃θ̃ Φᵀ (n, n) (None: zeros); returns the new estimate (n, n).
        An error so large that e eᵀ overflows raises ``NumericalError``; the estimate is then
        unchanged. ``param_part`` must be symmetric positive semi-definite, to the tolerance of
        the ``init`` check (``InvalidArgumentError`` otherwise). An ``error`` of another
        length or a ``param_part`` not (n, n) is a ShapeError, NaN/inf a NonFiniteError."""
    @property
    def value(self) -> npt.NDArray[np.float64]:
        """The current estimate of Var(w) (n, n), eigenvalues floored at ``floor``."""
