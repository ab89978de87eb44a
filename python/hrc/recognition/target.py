"""Target-object estimation: the Bayes filter of §3.2.2.

The belief over the objects o in O is updated at every frame k from the classified trajectory
types m_{k-1}, m_k and the hand positions h_{k-1}, h_k (eq. 3.2):
    P(o_k | h_1:k, m_1:k) ∝ P(m_k | m_{k-1}, o_k) · P(h_k | o_k, h_{k-1}, m_k)
                            · Σ_{o_{k-1}} P(o_k | m_{k-1}, o_{k-1}) · P(o_{k-1} | h_1:k-1, m_1:k-1)

with the Boltzmann likelihood (eq. 3.3)

    P(h_k | o_k, h_{k-1}, m_k) ∝ exp(β · V(h_k, o_k; m_k)).

Value functions (§3.3.4), with v = h_k - h_{k-1} the hand movement and d = o - h_{k-1} the
displacement from the hand to the object:

- ``"cosine"`` (fetching, and receiving, which is a reach to the hand-over point):
  V = g(|v|) · cos∠(v, d) - (1 - g(|v|)) · min(|h_k - o|, d_cap) / d_ref — a moving hand
  heads for the object, a still one is at it;
- ``"sine"`` (winding/taping): V = g(|v|) · |sin∠(v, d)| - (1 - g(|v|)) · min(|h_k - o|,
  d_cap) / d_ref — the hand circles the object (and is near it when it pauses);
- ``"distance"`` (screwing): V = -|h_k - o| / d_ref — the hand stays at the part. §3.3.4 says
  "constant distance for screwing"; read literally as a constant V, screwing would carry no
  information on its object, which in this task leaves the CPU fan and the system fan (both
  screwed) to the prior, so we read it as the distance the hand keeps to the object being
  constant and small. ``"constant"`` (V = 0) is available for the literal reading.

The hand positions are first smoothed by an exponential moving average with time constant
``tau`` (Kinect joint noise of a few millimetres is comparable to the hand's movement in one
frame at 30 Hz, so raw differences give a movement direction that is mostly noise); v and d
use the smoothed positions. ``tau=0`` uses the raw positions.

g(|v|) = min(1, |v| / (v_ref · dt)) is a speed gate: the book models V "as a function of
distance and velocity" without a formula; with Kinect noise the direction of a still hand is
noise, so a slow hand is judged by its distance to the object instead of its direction. The normalizer of eq. 3.3 over h_k does
not depend on the object for the cosine and sine values (they are rotation invariant in the
movement direction), so dropping it is exact there.

Transition models (Fig. 3.4, σ = 0.01), built from which objects each type acts on
(``compatible``):

- P(m_k | m_{k-1}, o_k) ∝ 1 - σ if type m_k acts on o_k, else σ (normalized over m_k);
- P(o_k | m_{k-1}, o_{k-1}): when m_{k-1} acts on o_{k-1} the object persists (1 - σ on the
  diagonal, σ elsewhere); otherwise the belief moves to the objects m_{k-1} acts on (1 - σ on
  those, σ elsewhere); rows normalized over o_k.

With the book's sets (fetching: every object; screwing: the CPU fan; winding: the tape) the
second rule gives exactly the three blocks of Fig. 3.4 (right): identity for "fetch", every
row to the CPU fan for "screw", every row to the tape for "wind". The figure's left blocks are
not consistent as printed (rows neither normalized nor symmetric in the fans); we use the
compatibility rule above, which states the same prior knowledge. Both tables can be passed
explicitly. The desktop-task pipeline uses ``rule="persist"`` (see :func:`transition_models`):
on simulated development subjects it kept the belief through single misclassified frames.
"""

from __future__ import annotations

import math
from typing import Mapping, Optional, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike

from hrc._arrays import MAX_COORDINATE, check_magnitude, integer, real_array, real_number
from hrc._arrays import setting as _setting
from hrc._core import (
    InvalidArgumentError,
    NonFiniteError,
    ShapeError,
    UnknownNameError,
)

VALUE_FUNCTIONS = ("cosine", "sine", "distance", "constant")


def _check_names(names: object, what: str) -> tuple[str, ...]:
    """``names`` as a tuple of str: a str (or anything not iterable) where a sequence of names
    is expected is refused ("ab" was read as the two names "a" and "b"), and so is an element
    that is not a str (a list element made the name set fail with "unhashable type"). Any
    other iterable (a generator too) is read once.

    Raises
    ------
    hrc.InvalidArgumentError
        ``names`` a str or bytes, not iterable, or with an element that is not a str.
    """
    if isinstance(names, (str, bytes)) or not hasattr(names, "__iter__"):
        raise InvalidArgumentError(f"{what}: expected a sequence of names, got {type(names).__name__} {names!r:.40}")
    out = tuple(names)  # iterable: checked just above
    for i, name in enumerate(out):
        if not isinstance(name, str):
            raise InvalidArgumentError(f"{what}[{i}]: expected a name (str), got "
                                       f"{type(name).__name__} {name!r:.40}")
    return out


def _check_mapping(x: object, what: str, expected: str) -> Mapping:
    """``x`` if it is a Mapping (a dict): None or a list failed on ``.items()`` or ``in``.

    Raises
    ------
    hrc.InvalidArgumentError
        ``x`` not a Mapping.
    """
    if not isinstance(x, Mapping):
        raise InvalidArgumentError(f"{what}: expected {expected}, got {type(x).__name__} {x!r:.40}")
    return x


def check_positions(positions, n: int, what: str) -> np.ndarray:
    """(n, 3) finite object positions (m) within ``MAX_COORDINATE``, as float64.

    Parameters
    ----------
    positions
        The positions, array-like (n, 3), m.
    n
        The number of objects expected.
    what
        The argument's name in error messages.

    Returns
    -------
    numpy.ndarray
        (n, 3) float64 (``positions`` itself when it already is one: copy before changing).

    Raises
    ------
    hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
        Not real, not (n, 3); not finite; a coordinate beyond ``MAX_COORDINATE`` m (the
        distances and the value function would overflow).
    """
    p = real_array(positions, what)
    if p.shape != (n, 3):
        raise ShapeError(f"{what}: expected ({n}, 3) object positions, got shape {p.shape}")
    if not np.isfinite(p).all():
        raise NonFiniteError(f"{what}: object positions must be finite")
    check_magnitude(p, MAX_COORDINATE, what, "m")
    return p


def check_hand(hand, what: str) -> np.ndarray:
    """One finite (3,) hand position (m) within ``MAX_COORDINATE``, as float64.

    Parameters
    ----------
    hand
        The position, array-like (3,), m.
    what
        The argument's name in error messages.

    Returns
    -------
    numpy.ndarray
        (3,) float64.

    Raises
    ------
    hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
        Not real or not (3,); not finite; a coordinate beyond ``MAX_COORDINATE`` m.
    """
    h = real_array(hand, what)
    if h.shape != (3,):
        raise ShapeError(f"{what}: expected a (3,) position, got shape {h.shape}")
    if not np.isfinite(h).all():
        raise NonFiniteError(f"{what}: the hand position must be finite")
    check_magnitude(h, MAX_COORDINATE, what, "m")
    return h


def _check_floor_and_rule(sigma: float, rule: str) -> float:
    """The transition floor σ as a float in (0, 0.5), after checking ``rule``.

    Raises
    ------
    hrc.InvalidArgumentError
        ``sigma`` outside (0, 0.5), ``rule`` not a str.
    hrc.UnknownNameError
        ``rule`` neither "figure" nor "persist".
    hrc.ShapeError
        ``sigma`` not one real number.
    """
    sigma = _setting(sigma, "sigma")
    if not (0.0 < sigma < 0.5):
        raise InvalidArgumentError(f"sigma must lie in (0, 0.5), got {sigma}")
    if not isinstance(rule, str):
        raise InvalidArgumentError(f"rule: expected 'figure' or 'persist' (str), got {type(rule).__name__}")
    if rule not in ("figure", "persist"):
        raise UnknownNameError(f"unknown rule '{rule}'; expected 'figure' or 'persist'")
    return sigma


def transition_models(
    types: Sequence[str],
    objects: Sequence[str],
    compatible: Mapping[str, Sequence[str]],
    sigma: float = 0.01,
    rule: str = "figure",
) -> tuple[np.ndarray, np.ndarray]:
    """The Fig. 3.4 tables from the objects each type acts on.

    ``rule="figure"`` builds the object transition by the rule of the module docstring (the
    three blocks of Fig. 3.4, right); ``rule="persist"`` uses the figure's "fetch" block
    (persistence: 1 - σ on the diagonal) after every type, so that a single misclassified
    frame does not move the belief off the object it was on (the type term then does all the
    selecting, and the belief's proportions among the objects of the true type survive).

    Parameters
    ----------
    types
        The n_m trajectory type names, in the classifier's output order.
    objects
        The n_o object names.
    compatible
        Type -> the objects it acts on (a sequence of names from ``objects``). A type left
        out acts on no object: it has the floor σ in ``P(m_k | m_{k-1}, o_k)`` for every
        object, and after it (``rule="figure"``) the object transition is uniform.
    sigma
        The floor σ of Fig. 3.4, in (0, 0.5) (default 0.01, the figure's).
    rule
        ``"figure"`` (default) or ``"persist"``, as above.

    Returns
    -------
    type_given_object
        (n_m, n_o, n_m) array T[m_prev, o, m] = P(m_k = m | m_{k-1} = m_prev, o_k = o).
    object_transition
        (n_m, n_o, n_o) array Q[m_prev, o_prev, o] = P(o_k = o | m_{k-1} = m_prev,
        o_{k-1} = o_prev).

    Raises
    ------
    hrc.UnknownNameError
        An unknown type or object in ``compatible``, or an unknown ``rule``.
    hrc.InvalidArgumentError
        ``types`` or ``objects`` not a sequence of str names (a str itself is not);
        ``compatible`` not a mapping, or one of its values not a sequence of str names
        (``{"f": "ab"}`` is not the objects a and b); sigma outside (0, 0.5).
    hrc.ShapeError
        ``sigma`` not one real number (a bool, text, an array).
    """

    types = _check_names(types, "types")
    objects = _check_names(objects, "objects")
    compatible = _check_mapping(compatible, "compatible", "a mapping type -> objects it acts on")
    sigma = _check_floor_and_rule(sigma, rule)
    nm, no = len(types), len(objects)
    c = np.zeros((nm, no), dtype=bool)
    for m, objs in compatible.items():
        if m not in types:
            raise UnknownNameError(f"compatible: unknown trajectory type '{m}'")
        for o in _check_names(objs, f"compatible[{m!r}]"):
            if o not in objects:
                raise UnknownNameError(
                    f"compatible['{m}']: unknown object '{o}'; expected one of: "
                    + ", ".join(objects)
                )
            c[types.index(m), objects.index(o)] = True
    # P(m | m_prev, o): same for every m_prev.
    tm = np.where(c.T, 1.0 - sigma, sigma)  # (n_o, n_m)
    tm = tm / tm.sum(axis=1, keepdims=True)
    type_given_object = np.broadcast_to(tm, (nm, no, nm)).copy()
    q = np.empty((nm, no, no))
    for mp in range(nm):
        for op in range(no):
            if c[mp, op] or rule == "persist":
                row = np.full(no, sigma)
                row[op] = 1.0 - sigma
            else:
                row = np.where(c[mp], 1.0 - sigma, sigma)
            q[mp, op] = row / row.sum()
    return type_given_object, q


class TargetEstimator:
    """The recursive Bayes filter over target objects (eqs. 3.2-3.3).

    Parameters
    ----------
    types
        Trajectory type names (the classifier's output order).
    objects
        Object names.
    values
        Type -> value function name (one of ``"cosine"``, ``"sine"``, ``"distance"``,
        ``"constant"``); every type needs one.
    compatible
        Type -> objects the type acts on; builds the Fig. 3.4 tables (see
        :func:`transition_models`). Ignored where a table is given explicitly.
    sigma
        Transition floor σ of Fig. 3.4 (0.01), in (0, 0.5).
    rule
        ``"figure"`` or ``"persist"``, see :func:`transition_models`. Like ``sigma``, checked
        even where both tables are given and neither is used.
    beta
        Boltzmann rationality β of eq. 3.3 (the book gives no value; default 4: a frame
        moving straight at one object and straight away from another favours the first by
        e^{2β} ≈ 3000, while the transition floor σ = 0.01 lets a new target win within a few
        frames).
    v_ref
        Reference hand speed of the speed gate (m/s).
    d_ref
        Length scale of the distance value (m).
    d_cap
        Distance beyond which a slow hand's proximity carries no information (m).
    tau
        Time constant of the hand-position smoothing (s); 0 for none.
    type_given_object, object_transition
        Optional explicit tables, shapes (n_m, n_o, n_m) and (n_m, n_o, n_o), indexed as
        returned by :func:`transition_models`; each last axis must sum to 1.
    prior
        Initial belief (n_o,); uniform if None.

    Raises
    ------
    hrc.InvalidArgumentError, hrc.UnknownNameError, hrc.ShapeError
        Bad (or non-finite) parameters, repeated or unknown names, tables of the wrong shape
        or not normalized; a numeric setting that is not one real number (a bool, text, an
        array: ``ShapeError`` naming it).
    hrc.InvalidArgumentError
        ``types`` or ``objects`` not a sequence of str names; ``values`` not a mapping (None);
        ``compatible`` neither a mapping nor None, or one of its values not a sequence of str
        names.
    """

    def __init__(
        self,
        types: Sequence[str],
        objects: Sequence[str],
        *,
        values: Mapping[str, str],
        compatible: Optional[Mapping[str, Sequence[str]]] = None,
        sigma: float = 0.01,
        rule: str = "figure",
        beta: float = 4.0,
        v_ref: float = 0.15,
        d_ref: float = 0.1,
        d_cap: float = 0.2,
        tau: float = 0.1,
        type_given_object: Optional[np.ndarray] = None,
        object_transition: Optional[np.ndarray] = None,
        prior: Optional[ArrayLike] = None,
    ) -> None:
        self.types = _check_names(types, "types")
        self.objects = _check_names(objects, "objects")
        values = _check_mapping(values, "values", "a mapping type -> value function name")
        if compatible is not None:
            compatible = _check_mapping(compatible, "compatible",
                                        "a mapping type -> objects it acts on, or None")
        nm, no = len(self.types), len(self.objects)
        if nm == 0 or no == 0:
            raise InvalidArgumentError("types and objects must not be empty")
        if len(set(self.types)) != nm or len(set(self.objects)) != no:
            raise InvalidArgumentError(
                f"types and objects must be distinct names, got {self.types} and {self.objects}"
            )
        beta, v_ref, d_ref = _setting(beta, "beta"), _setting(v_ref, "v_ref"), _setting(d_ref, "d_ref")
        d_cap, tau = _setting(d_cap, "d_cap"), _setting(tau, "tau")
        # Checked even where both tables are given (and they go unused): sigma is reported.
        sigma = _check_floor_and_rule(sigma, rule)
        # Infinite values gave NaN likelihoods (beta) or silently dropped a term.
        if not all(math.isfinite(v) for v in (beta, v_ref, d_ref, d_cap, tau)):
            raise InvalidArgumentError(
                f"beta, v_ref, d_ref, d_cap and tau must be finite, got {beta}, {v_ref}, "
                f"{d_ref}, {d_cap} and {tau}"
            )
        if not (beta > 0 and v_ref > 0 and d_ref > 0 and tau >= 0):
            raise InvalidArgumentError("beta, v_ref and d_ref must be positive, tau >= 0")
        self.tau = float(tau)
        if not d_cap > 0:
            raise InvalidArgumentError("d_cap must be positive")
        self.d_cap = float(d_cap)
        self.beta, self.v_ref, self.d_ref, self.sigma = float(beta), float(v_ref), float(d_ref), \
            float(sigma)
        codes = []
        for m in self.types:
            if m not in values:
                raise InvalidArgumentError(f"values: no value function for type '{m}'")
            if values[m] not in VALUE_FUNCTIONS:
                raise UnknownNameError(
                    f"values['{m}']: unknown value function '{values[m]}'; expected one of: "
                    + ", ".join(VALUE_FUNCTIONS)
                )
            codes.append(VALUE_FUNCTIONS.index(values[m]))
        for m in values:
            if m not in self.types:
                raise UnknownNameError(f"values: unknown trajectory type '{m}'")
        self.values = {m: values[m] for m in self.types}
        self._codes = codes
        if type_given_object is None or object_transition is None:
            if compatible is None:
                compatible = {m: self.objects for m in self.types}
            t_default, q_default = transition_models(self.types, self.objects, compatible, sigma, rule)
            tm = t_default if type_given_object is None else \
                real_array(type_given_object, "type_given_object")
            q = q_default if object_transition is None else \
                real_array(object_transition, "object_transition")
        else:
            tm = real_array(type_given_object, "type_given_object")
            q = real_array(object_transition, "object_transition")
        if tm.shape != (nm, no, nm) or q.shape != (nm, no, no):
            raise ShapeError(
                f"type_given_object and object_transition: expected ({nm}, {no}, {nm}) and "
                f"({nm}, {no}, {no}), got {tm.shape} and {q.shape}"
            )
        for name, a in (("type_given_object", tm), ("object_transition", q)):
            if not (np.isfinite(a).all() and (a >= 0).all() and np.allclose(a.sum(-1), 1.0)):
                raise InvalidArgumentError(
                    f"{name}: entries must be non-negative and each last-axis row sum to 1"
                )
        self.type_given_object = tm
        self.object_transition = q
        if prior is None:
            self.prior = np.full(no, 1.0 / no)
        else:
            p = real_array(prior, "prior")
            if p.shape != (no,) or not np.isfinite(p).all() or (p < 0).any() or p.max() <= 0:
                raise InvalidArgumentError(
                    f"prior: expected {no} non-negative finite weights, not all zero"
                )
            with np.errstate(over="ignore"):
                total = p.sum()
            if not math.isfinite(total):  # weights whose sum overflows: keep the proportions
                p = p / p.max()
                total = p.sum()
            self.prior = p / total
        self.reset()

    def reset(self) -> None:
        """Return to the prior and forget the previous frame."""
        self.belief = self.prior.copy()
        self._m_prev: Optional[int] = None
        self._h_prev: Optional[np.ndarray] = None  # smoothed h_{k-1}

    # ---------------------------------------------------------------- pieces of eq. 3.2
    def value(self, m: Union[int, str], hand: ArrayLike, hand_prev: Optional[ArrayLike],
              positions: ArrayLike, dt: float) -> np.ndarray:
        """The value V(h_k, o; m) of every object (eq. 3.3), shape (n_o,).

        Parameters
        ----------
        m
            Trajectory type, by name or index.
        hand, hand_prev
            The hand now and one frame before (m), shape (3,); ``hand_prev`` None at the
            first frame (the value is then the proximity alone).
        positions
            Object positions (m), shape (n_o, 3).
        dt
            The frame interval (s), > 0.

        Raises
        ------
        hrc.UnknownNameError
            An unknown type name or an index out of range.
        hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
            A position of the wrong shape, not real or not finite; a coordinate beyond
            ``MAX_COORDINATE`` m; dt not positive and finite.
        """
        mi, pos, dt = self._frame_arguments(m, positions, dt)
        h = check_hand(hand, "hand")
        prev = None if hand_prev is None else check_hand(hand_prev, "hand_prev")
        return self._value(mi, h, prev, pos, dt)

    def _value(self, m: int, hand: np.ndarray, hand_prev: Optional[np.ndarray],
               positions: np.ndarray, dt: float) -> np.ndarray:
        """:meth:`value` on validated input."""
        code = self._codes[m]
        if code == 3:
            return np.zeros(len(self.objects))
        if code == 2:
            return -np.linalg.norm(positions - hand, axis=1) / self.d_ref
        # A slow hand is judged by proximity, capped at d_cap: a hand resting far from every
        # object (e.g. at the start of a trial) says nothing about which one comes next.
        near = -np.minimum(np.linalg.norm(positions - hand, axis=1), self.d_cap) / self.d_ref
        if hand_prev is None:
            return near
        v = hand - hand_prev
        speed = float(np.sqrt(v @ v))
        if speed == 0.0:
            return near
        d = positions - hand_prev
        dn = np.sqrt(np.einsum("ij,ij->i", d, d))
        denom = dn * speed
        cos = np.divide(d @ v, denom, out=np.zeros_like(dn), where=denom > 1e-12)
        gate = min(1.0, speed / (self.v_ref * dt))
        if code == 0:
            return gate * cos + (1.0 - gate) * near
        return gate * np.sqrt(np.clip(1.0 - cos * cos, 0.0, 1.0)) + (1.0 - gate) * near

    def _type_index(self, m: Union[int, str]) -> int:
        if isinstance(m, str):
            if m not in self.types:
                raise UnknownNameError(
                    f"unknown trajectory type '{m}'; expected one of: " + ", ".join(self.types)
                )
            return self.types.index(m)
        mi = integer(m, "trajectory type index", None)  # 1.7 is no type (int() read 1)
        if not (0 <= mi < len(self.types)):
            raise UnknownNameError(f"trajectory type index {mi} outside [0, {len(self.types)})")
        return mi

    def _frame_arguments(self, m: Union[int, str], positions: ArrayLike, dt: float) -> tuple[int, np.ndarray, float]:
        """The type index, the (n_o, 3) object positions and dt > 0 of one frame, checked."""
        mi = self._type_index(m)
        pos = check_positions(positions, len(self.objects), "positions")
        dt = real_number(dt, "dt")
        if not 0 < dt < math.inf:
            raise InvalidArgumentError(f"dt: expected a positive finite time step (s), got {dt}")
        return mi, pos, dt

    def update(
        self,
        m: Union[int, str],
        hand: np.ndarray,
        positions: np.ndarray,
        *,
        dt: float = 1.0 / 30.0,
    ) -> np.ndarray:
        """One step of eq. 3.2; returns the (n_o,) posterior over the objects.

        Parameters
        ----------
        m
            The classified trajectory type m_k (index or name).
        hand
            (3,) hand position h_k (m). A non-finite hand (a lost hand) holds the last
            estimate: the belief, m_{k-1} and h_{k-1} are left as they were.
        positions
            (n_o, 3) interaction points of the objects now (m).
        dt
            Time since the previous frame (s), for the speed gate.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
            Unknown type (or an index that is not an integer); positions or hand of the
            wrong shape or not real; positions not finite; a coordinate beyond
            ``MAX_COORDINATE`` m; dt not positive and finite. A refused call changes nothing.
        """

        mi, pos, dt = self._frame_arguments(m, positions, dt)
        h = real_array(hand, "hand")
        if h.shape != (3,):
            raise ShapeError(f"hand: expected a (3,) position, got shape {h.shape}")
        if not np.isfinite(h).all():
            return self.belief.copy()
        check_magnitude(h, MAX_COORDINATE, "hand", "m")
        return self._update(mi, h, pos, dt)

    def _update(self, mi: int, h: np.ndarray, pos: np.ndarray, dt: float) -> np.ndarray:
        """Eq. 3.2 on validated input (finite h, (n_o, 3) finite pos, dt > 0)."""
        if self._h_prev is not None and self.tau > 0:
            alpha = 1.0 - math.exp(-dt / self.tau)
            h = self._h_prev + alpha * (h - self._h_prev)
        if self._m_prev is None:
            predicted = self.belief
            # First frame: no m_{k-1}; P(m_k | o_k) is the same for every m_{k-1} by default,
            # take it from row m_k's own block.
            type_term = self.type_given_object[mi, :, mi]
        else:
            predicted = self.belief @ self.object_transition[self._m_prev]
            type_term = self.type_given_object[self._m_prev, :, mi]
        v = self._value(mi, h, self._h_prev, pos, dt)
        like = np.exp(self.beta * (v - v.max()))
        post = type_term * like * predicted
        s = post.sum()
        if not (s > 0 and math.isfinite(s)):
            post = type_term * predicted  # the motion term underflowed: keep the rest
            s = post.sum()
        if s > 0 and math.isfinite(s):
            self.belief = post / s
        self._m_prev = mi
        self._h_prev = h.copy()
        return self.belief.copy()

    @property
    def best(self) -> int:
        """Index of the most probable object."""
        return int(np.argmax(self.belief))
