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
    def reference_length(self) -> int: ...
    @property
    def step_pattern(self) -> str: ...

# ---------------------------------------------------------------- plan inference (§3.2.3-3.2.4)
@final
class PlanLibrary:
    """Named reference action sequences: plan name -> integer action labels.

    Raises
    ------
    EmptyInputError
        No plan, or an empty plan.
    InvalidArgumentError
        A duplicate plan name.
    """

    def __new__(cls, plans: Mapping[str, Sequence[int]]) -> PlanLibrary: ...
    @property
    def names(self) -> list[str]: ...
    def __getitem__(self, name: str, /) -> list[int]: ...
    def __contains__(self, name: str, /) -> bool: ...
    def __len__(self) -> int: ...
    def to_dict(self) -> dict[str, list[int]]: ...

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
        DTW step pattern of the matching.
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
        """Observe one action label; return the posterior plan -> probability."""
    @property
    def posterior(self) -> dict[str, float]: ...
    def best(self, k: int = 2) -> list[tuple[str, float]]:
        """The k most probable plans, most probable first (ties in library order); k >= 0."""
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
    def prior(self) -> dict[str, float]:
        """P(g) per plan, normalized to sum 1 (uniform when none was given)."""
    @property
    def step_pattern(self) -> StepPatternName:
        """The DTW step pattern every plan is matched with."""
    @property
    def steps(self) -> int: ...
    @property
    def library(self) -> PlanLibrary: ...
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
        (N, 4) for one axis or (d, N, 4); columns (D, t0, mu, sigma), sigma > 0.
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
    def params(self) -> npt.NDArray[np.float64]: ...
    @property
    def cost(self) -> Optional[float]: ...
    @property
    def iterations(self) -> int: ...
    @property
    def initial(self) -> Optional[npt.NDArray[np.float64]]: ...
    @property
    def n_components(self) -> int:
        """Number of lognormal components per axis."""
    @property
    def n_axes(self) -> int: ...
    def evaluate(self, t: Union[float, ArrayLike]) -> npt.NDArray[np.float64]:
        """Velocity (T,) or (T, d). Raises NumericalError where it overflows (extreme D or
        sigma), so do displacement and the Jacobians; outputs beyond 2**28 values raise
        InvalidArgumentError."""
    def displacement(self, t0: float, t1: float) -> Union[float, npt.NDArray[np.float64]]:
        """Closed-form integral of the velocity over [t0, t1] (lognormal CDF)."""
    def jacobian(self, t: ArrayLike, axis: int = 0) -> npt.NDArray[np.float64]:
        """(T, 4N) derivative w.r.t. (D, t0, mu, sigma) of each component."""
    def beta_jacobian(self, t: ArrayLike, beta: ArrayLike, axis: int = 0) -> npt.NDArray[np.float64]:
        """(T, 3N) derivative of the adapted velocity w.r.t. beta = (C_s, t_s, D_s) (5.2-5.4)."""
    def adapted(self, beta: ArrayLike) -> SigmaLognormal:
        """The model after (5.2)-(5.4): ``beta`` of shape (3N,) for a scalar model (params
        (N, 4)), else (d, 3N), a row (C_s, t_s, D_s) x N per axis; another shape (also a
        transposed one with as many values) is a ShapeError naming the expected shape.
        NonFiniteError if a parameter overflows."""
    @staticmethod
    def fit_bounds(t: ArrayLike, v: ArrayLike, n_components: int = 3) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """Box bounds of the fit in internal parameters (D, t0, mu + ln sigma, ln sigma)."""
    @staticmethod
    def initial_guesses(t: ArrayLike, v: ArrayLike, n_components: int = 3, sigmas: Sequence[float] = [0.3, 0.18, 0.5]) -> npt.NDArray[np.float64]:
        """Peak-based starts (k, 4N) in internal parameters."""
    @staticmethod
    def from_internal(q: ArrayLike) -> npt.NDArray[np.float64]:
        """Internal parameters (4N,), (D, t0, w, s) per component (one axis: a row of
        ``initial`` or of ``initial_guesses``), to model parameters (4N,), (D, t0, mu, sigma)
        per component; another shape is a ShapeError."""

@final
class LognormalAdapter:
    """Online adaptation of a three-axis model (Algorithm 3, lines 8-15, eqs. 5.5-5.13)."""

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
    def update_sample(self, t: float, v: ArrayLike) -> None: ...
    def update_goal(self, t: float, v: ArrayLike, d_togo: ArrayLike, t_v: Optional[float] = None) -> float: ...
    def step(self, t: float, v: ArrayLike, d_togo: Optional[ArrayLike] = None, t_v: Optional[float] = None) -> float: ...
    def final_time(self, t: float) -> float: ...
    def velocity(self, t: Union[float, ArrayLike]) -> npt.NDArray[np.float64]: ...
    def displacement(self, a: float, t: Union[float, ArrayLike]) -> npt.NDArray[np.float64]: ...
    @property
    def beta(self) -> npt.NDArray[np.float64]: ...
    def model(self) -> SigmaLognormal: ...
    def copy(self) -> "LognormalAdapter":
        """An independent copy of the whole adaptation state."""
    def __copy__(self) -> "LognormalAdapter": ...
    def __deepcopy__(self, memo: dict) -> "LognormalAdapter": ...
    def reset(self) -> None: ...
    def restart(self) -> None:
        """A new action of the same kind: keep beta, forget the samples' curvature."""
    def set_prior_info(self, info: ArrayLike) -> None:
        """Starting curvature (3, 3N, 3N) of every axis (symmetric positive definite); on an
        error no axis is changed."""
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

        Raises
        ------
        UrdfError
            Bad XML, a cycle, a missing link, an unsupported joint type, a missing or
            unsupported (e.g. DAE) collision mesh, a movable joint's negative or NaN
            ``<limit velocity>`` or ``effort``, a NaN ``lower``/``upper``; the message names
            the element (joint and attribute) and the file.
        FileReadError
            The file cannot be read.
        """
    @staticmethod
    def from_urdf_string(xml: str, *, package_dirs: Optional[Union[str, Sequence[str]]] = None, base_dir: Optional[str] = None) -> "Robot":
        """Load a URDF document; relative mesh names resolve against ``base_dir``, and
        without one against the current working directory (pass ``base_dir``, the folder the
        document's mesh names are relative to, when it is not the current one). A relative
        mesh that is not found is a UrdfError naming ``base_dir`` (and the current directory
        without one). Errors otherwise as in :meth:`from_urdf`."""
    @property
    def name(self) -> str: ...
    @property
    def dof(self) -> int:
        """Number of movable joints."""
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def link_names(self) -> list[str]:
        """Link names, the root first."""
    @property
    def shape_names(self) -> list[str]:
        """Collision shape names (rows of :attr:`DistanceResult.matrix`)."""
    @property
    def shape_links(self) -> list[str]: ...
    @property
    def limits(self) -> dict[str, np.ndarray]:
        """``{"lower", "upper", "velocity"}``, each (dof,); inf where the URDF gives none
        (continuous joints' positions; a velocity of a joint without ``<limit>``, or given
        as ``velocity="0"`` or ``"inf"``: many descriptions write 0 on joints they do not
        limit, and MoveIt reads 0 as unbounded too). A negative or NaN velocity is a
        UrdfError, not "no limit"."""
    def fk(self, q: ArrayLike) -> dict[str, np.ndarray]:
        """Link poses (link -> root): q (dof,) -> {link: (4, 4)}; Q (B, dof) -> {link: (B, 4, 4)}.
        A batch whose poses would exceed 2**28 values (B x links x 16) raises
        InvalidArgumentError before any is computed."""
    def jacobian(self, q: ArrayLike, link: str, point: ArrayLike) -> np.ndarray:
        """(3, dof) Jacobian of a point (root frame, m) attached to ``link``."""
    def distance(self, q: ArrayLike, capsules: "Capsules") -> "DistanceResult":
        """Every robot-shape x human-capsule signed distance at q (negative = penetration)."""
    def distances(self, q: ArrayLike, capsules: "Capsules") -> np.ndarray:
        """Minimum signed distance per configuration of Q (B, dof) -> (B,); releases the GIL.
        B beyond 2**28 (possible for a robot without joints, Q (B, 0)) raises
        InvalidArgumentError."""
    def horizon_distances(self, q: ArrayLike, horizon: Sequence["Capsules"]) -> np.ndarray:
        """q (dof,) or Q (H, dof) against H capsule sets (one per predicted step) -> (H,)."""

@final
class Capsules:
    """Human body parts: segments ``p0[i]``-``p1[i]`` (n, 3) swept by ``radius[i]`` (n,), m.

    Coordinates and radii (also inflated ones) must be finite (NonFiniteError otherwise) and
    within 1e6 m (InvalidArgumentError otherwise); a negative radius or inflation is an
    InvalidArgumentError. Every robot shape a configuration puts in place for the distance
    queries must be within the same bound.
    """

    def __new__(cls, p0: ArrayLike, p1: ArrayLike, radius: ArrayLike, names: Optional[Sequence[str]] = None) -> Capsules: ...
    def __len__(self) -> int: ...
    @property
    def p0(self) -> np.ndarray: ...
    @property
    def p1(self) -> np.ndarray: ...
    @property
    def radius(self) -> np.ndarray: ...
    @property
    def names(self) -> list[str]: ...
    def inflated(self, extra: ArrayLike) -> "Capsules":
        """A copy with radius[i] + extra[i] (a scalar applies to all; a bool is a ShapeError,
        not 1 m)."""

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
    """

    def __new__(cls, robot: Robot, *, d_min: float = 0.15, k_phi: float = 0.2, eta: float = 0.01, dt: float = 0.05, weights: Optional[ArrayLike] = None, joint_limits: bool = True) -> SafetyController: ...
    def step(self, q: ArrayLike, dq: ArrayLike, u_ref: ArrayLike, capsules: Capsules, v0: Optional[ArrayLike] = None, v1: Optional[ArrayLike] = None) -> tuple[np.ndarray, dict]:
        """Safe joint velocity (dof,) and ``{"phi", "distance", "distance_rate", "constraints", "slack", "modified", "joint_limited"}``.

        ``modified``: the command differs from ``u_ref`` clamped to the bounds (velocity
        and position); ``joint_limited``: a position limit cut the bounds at ``u_ref``
        (``u_ref`` clamped to the velocity limits alone would leave some joint's range).
        ``dq`` is the velocity being applied; ``v0``, ``v1`` (n, 3) the capsules' end-point
        velocities (None: a static human). A ``u_ref`` entry above 100 x the largest finite
        velocity limit (100 x 10 = 1000 when no limit is finite and positive), on any joint,
        is an InvalidArgumentError (the command is bounded by the limits; the QP cannot be
        solved reliably that far outside them).
        """
    def distance(self, q: ArrayLike, capsules: Capsules) -> DistanceResult: ...
    @property
    def d_min(self) -> float: ...
    @property
    def k_phi(self) -> float: ...
    @property
    def eta(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def joint_limits(self) -> bool: ...

@final
class SeparationMonitor:
    """ISO/TS 15066 speed and separation monitoring.

    S_p = v_h (T_r + T_s) + v_r T_r + v_r^2 / (2 a) + C + Z_d + Z_r with T_s = v_r / a.
    """

    def __new__(cls, *, human_speed: float = 1.6, reaction_time: float = 0.1, deceleration: float = 5.0, intrusion: float = 0.0, human_uncertainty: float = 0.05, robot_uncertainty: float = 0.01, stop_speed: float = 0.01) -> SeparationMonitor: ...
    def protective_distance(self, v_r: float) -> float:
        """S_p (m) at robot speed ``v_r`` >= 0 (m/s); NumericalError where it overflows
        (so does :meth:`evaluate`)."""
    def speed_limit(self, separation: float) -> float:
        """Largest robot speed toward the human (m/s) with S_p <= separation; NumericalError
        where it is beyond double precision."""
    def evaluate(self, separation: float, robot_speed: float) -> dict:
        """``{"state": "run" | "slow" | "stop", "protective_distance", "speed_limit", "scale"}``.

        ``"run"`` (scale 1) when ``separation >= S_p(robot_speed)``; otherwise ``"stop"``
        (scale 0) when the separation is at or below S_p(0) (too close even for a standing
        robot, whatever ``stop_speed``) or the speed limit is below ``stop_speed``; otherwise
        ``"slow"`` with scale ``speed_limit / robot_speed`` in (0, 1]. The scale is never
        NaN, and a state always agrees with its scale."""
    @property
    def human_speed(self) -> float: ...

def uncertainty_radii(covariance: ArrayLike, k: float = 2.0) -> np.ndarray:
    """k * sqrt(lambda_max) of each 3x3 diagonal block of X (3M, 3M) -> (M,) (eq. 4.8's X).

    NumericalError when a block's eigenvalues overflow, InvalidArgumentError when k * sigma does.
    """

def safety_qp(u_ref: ArrayLike, a: ArrayLike, b: ArrayLike, vmax: ArrayLike, weights: Optional[ArrayLike] = None, *, lower: Optional[ArrayLike] = None) -> tuple[np.ndarray, float]:
    """min 1/2 (u - u_ref)^T W (u - u_ref) s.t. A u <= b, |u| <= vmax -> (u, slack).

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
    theta0
        Initial θ, shape (n_outputs, n_features) (row o = column o of W) or flat; zero if None.
    max_trace
        Finite bound on tr P against wind-up (default n_features · init_gain): P is scaled
        down to it. An ``init_gain`` whose default bound overflows (e.g. 1e308) is an
        InvalidArgumentError naming ``init_gain``; pass ``max_trace`` to use such a gain.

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
    """

    def __new__(cls, n_features: int, n_outputs: int, *, window: int = 10) -> MseePropagator: ...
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

@final
class KroneckerMsee:
    """MSEE propagation (4.8)–(4.11) in Kronecker form X_θ̃θ̃ = V ⊗ Q + E[θ̃]E[θ̃]ᵀ, exact for
    a constant Var(w) = V; Q is (n_features, n_features), O(n_features²) per step. A step
    that overflows raises ``NumericalError`` and is undone; steps follow updates, and
    ``noise`` must be a covariance, as for ``MseePropagator``."""

    def __new__(cls, n_features: int, n_outputs: int, *, window: int = 10) -> KroneckerMsee: ...
    def propagate_predict(
        self, rls: RlsPaa, phi: ArrayLike, noise: ArrayLike, phi_next: ArrayLike
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """As ``MseePropagator.propagate_predict``, with X read as noise ⊗ Q + E Eᵀ."""
    def prediction_msee(self, phi: ArrayLike, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """X_x̃x̃ = Φ X_θ̃θ̃ Φᵀ + Var(w) (4.8), (n_outputs, n_outputs)."""
    def param_msee(self, noise: ArrayLike) -> npt.NDArray[np.float64]:
        """X_θ̃θ̃ = noise ⊗ Q + E Eᵀ (n, n)."""
    @property
    def q(self) -> npt.NDArray[np.float64]: ...
    @property
    def param_bias(self) -> npt.NDArray[np.float64]: ...

@final
class NoiseEstimator:
    """Var(w) of (4.8): exponentially weighted mean (``memory``) of e eᵀ − Φ X_θ̃θ̃ Φᵀ over
    the a-priori errors, read with its eigenvalues floored at ``floor``; starts at ``init · I``
    (a float >= 0; a bool is a ShapeError) or at the covariance ``init`` itself (an (n, n)
    array, symmetric to 1e-9 of its largest entry and positive semi-definite to 1e-9 of its
    largest eigenvalue in magnitude, then floored like every estimate: a zero eigenvalue
    becomes ``floor``; a non-symmetric or indefinite ``init`` is an InvalidArgumentError),
    default 1e-4 · I. ``n`` is at most 2048: every update projects the (n, n) estimate at
    O(n³) cost."""

    def __new__(cls, n: int, *, memory: float = 0.98, init: Union[float, ArrayLike, None] = None, floor: float = 1e-8) -> NoiseEstimator: ...
    def update(self, error: ArrayLike, param_part: Optional[ArrayLike] = None) -> npt.NDArray[np.float64]:
        """One error (n,) and Φ X_θ̃θ̃ Φᵀ (n, n) (None: zeros); returns the new estimate (n, n).
        An error so large that e eᵀ overflows raises ``NumericalError``; the estimate is then
        unchanged. ``param_part`` must be symmetric positive semi-definite, to the tolerance of
        the ``init`` check (``InvalidArgumentError`` otherwise)."""
    @property
    def value(self) -> npt.NDArray[np.float64]: ...
