"""The human as capsules built from skeleton joints (§4.4.6, ch. 1 motion planner).

Six capsules: torso (pelvis -> neck), head (neck -> head top), the two upper arms
(shoulder -> elbow) and the two forearms with hands (elbow -> hand tip). The hand tip is the
``hand`` joint if given, else the wrist extended by ``hand_length`` along the forearm. Radii
are adult envelopes (m), conservative rather than anthropometric means.
"""

from __future__ import annotations

import collections.abc
import math
from dataclasses import dataclass
from typing import Mapping, Optional

import numpy as np
from numpy.typing import ArrayLike

from hrc._arrays import MAX_COORDINATE, finite_position, real_array, reject_bool
from hrc._core import Capsules, HrcError, InvalidArgumentError, NonFiniteError, ShapeError

#: Capsule names in order.
PARTS: tuple[str, ...] = (
    "torso",
    "head",
    "upper_arm_left",
    "upper_arm_right",
    "forearm_left",
    "forearm_right",
)

#: Skeleton joints the model reads (hand_left/right optional).
JOINTS: tuple[str, ...] = (
    "pelvis",
    "neck",
    "head",
    "shoulder_left",
    "elbow_left",
    "wrist_left",
    "shoulder_right",
    "elbow_right",
    "wrist_right",
)


@dataclass(frozen=True)
class HumanModel:
    """Capsule radii (m) and the hand length used when no hand joint is tracked.

    Parameters
    ----------
    torso_radius
        Radius of the torso capsule (pelvis -> neck), m (default 0.15).
    head_radius
        Radius of the head capsule (neck -> head top), m (default 0.11).
    upper_arm_radius
        Radius of both upper-arm capsules (shoulder -> elbow), m (default 0.06).
    forearm_radius
        Radius of both forearm-and-hand capsules (elbow -> hand tip), m (default 0.05).
    hand_length
        Wrist-to-hand-tip length along the forearm, m, used for a side without a
        ``hand_left`` / ``hand_right`` joint (default 0.09).

    Raises
    ------
    hrc.InvalidArgumentError
        A radius that is not a real number (a bool, text, an array, complex), not finite, not
        > 0 or beyond :data:`hrc._arrays.MAX_COORDINATE` m; the same for ``hand_length``,
        which may be 0 (the hand tip at the wrist). The values are stored as floats.
    """

    torso_radius: float = 0.15
    head_radius: float = 0.11
    upper_arm_radius: float = 0.06
    forearm_radius: float = 0.05
    hand_length: float = 0.09

    def __post_init__(self) -> None:
        # A negative hand length would put the hand tip behind the wrist without a word; a
        # bool (a flag passed by mistake) was read as a radius of 1 m, a zero radius shrank a
        # body part to its bone.
        for name in ("torso_radius", "head_radius", "upper_arm_radius", "forearm_radius", "hand_length"):
            v = getattr(self, name)
            zero_ok = name == "hand_length"
            expected = f"a finite length {'>= 0' if zero_ok else '> 0'} (m), at most {MAX_COORDINATE:g} m"
            if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.floating, np.integer)):
                why = " (a bool is not read as 0 or 1)" if isinstance(v, (bool, np.bool_)) else ""
                raise InvalidArgumentError(f"HumanModel.{name}: expected {expected}, got {v!r:.40} "
                                           f"({type(v).__name__}){why}")
            try:
                f = float(v)
            except OverflowError:  # float(10**400)
                f = math.inf
            if not (math.isfinite(f) and (f >= 0.0 if zero_ok else f > 0.0) and f <= MAX_COORDINATE):
                raise InvalidArgumentError(f"HumanModel.{name}: expected {expected}, got {v!r:.40}")
            object.__setattr__(self, name, f)  # frozen: the checked float, not the caller's object

    def segments(self, joints: Mapping[str, ArrayLike]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """End points p0, p1 (6, 3) and radii (6,) of the capsules, in :data:`PARTS` order.

        Parameters
        ----------
        joints
            Skeleton joint name -> (3,) position (m), world frame: every joint of
            :data:`JOINTS`, and optionally ``hand_left`` / ``hand_right`` (the hand tips;
            without one, the wrist extended by ``hand_length`` along the forearm, or the
            wrist itself when the elbow and wrist coincide). Other keys are ignored.

        Returns
        -------
        p0, p1, radius
            (6, 3), (6, 3) float64 end points (m) and the (6,) radii (m) of this model.

        Raises
        ------
        hrc.InvalidArgumentError
            ``joints`` not a mapping (None, a number, a list of positions).
        hrc.HrcError
            A joint is missing.
        hrc.ShapeError
            A joint not 3 real numbers (complex, text, ragged or masked values, another shape).
        hrc.NonFiniteError
            A joint not finite.
        """
        _check_joints(joints)
        pts = {}
        for name in JOINTS + ("hand_left", "hand_right"):
            if name not in joints:
                if name.startswith("hand_"):
                    continue
                raise HrcError(f"skeleton joint '{name}' is missing; expected joints {', '.join(JOINTS)}")
            p = finite_position(joints[name], f"skeleton joint '{name}'")
            pts[name] = p
        tips = {}
        for side in ("left", "right"):
            if f"hand_{side}" in pts:
                tips[side] = pts[f"hand_{side}"]
            else:
                fore = pts[f"wrist_{side}"] - pts[f"elbow_{side}"]
                n = np.linalg.norm(fore)
                tips[side] = pts[f"wrist_{side}"] + (fore / n * self.hand_length if n > 1e-9 else 0.0)
        p0 = np.array([pts["pelvis"], pts["neck"], pts["shoulder_left"], pts["shoulder_right"], pts["elbow_left"], pts["elbow_right"]])
        p1 = np.array([pts["neck"], pts["head"], pts["elbow_left"], pts["elbow_right"], tips["left"], tips["right"]])
        r = np.array([self.torso_radius, self.head_radius, self.upper_arm_radius, self.upper_arm_radius, self.forearm_radius, self.forearm_radius])
        return p0, p1, r

    def capsules(self, joints: Mapping[str, ArrayLike], extra: Optional[np.ndarray] = None) -> Capsules:
        """The six body capsules; ``extra`` (6,) grows the radii (e.g. uncertainty), one
        number grows them all.

        Parameters
        ----------
        joints
            Skeleton joint name -> (3,) position (m), as for :meth:`segments`.
        extra
            Radius increases (m): (6,) in :data:`PARTS` order, or one number for all; may be
            negative as long as every radius stays >= 0. None (default): none.

        Returns
        -------
        hrc.Capsules
            Six capsules named by :data:`PARTS`, end points as :meth:`segments` gives them.

        Raises
        ------
        hrc.HrcError
            As :meth:`segments`; ``extra`` a bool (True is not read as 1 m), not real numbers
            (complex, text, ragged or masked values, an int too large for a float64; all
            ``ShapeError``), not of shape (6,) or () (``ShapeError``), not finite
            (``NonFiniteError``), or making a radius negative (``InvalidArgumentError``).
        """
        p0, p1, r = self.segments(joints)
        if extra is not None:
            _reject_lone_bool(extra)
            e = real_array(extra, "extra")
            if e.shape not in ((), (len(PARTS),)):
                raise ShapeError(f"extra: expected shape ({len(PARTS)},), one radius increase (m) per capsule "
                                 f"in PARTS order, or one number, got {e.shape}")
            if not np.isfinite(e).all():
                raise NonFiniteError(f"extra: the radius increases must be finite, got {e}")
            r = r + e
        return Capsules(p0, p1, r, names=list(PARTS))


def _check_joints(joints: object) -> None:
    """Refuse ``joints`` that is not a mapping: ``name in joints`` raised Python's TypeError on
    None or a number. A mapping is a :class:`collections.abc.Mapping` or, as for ``dict()``,
    an object with ``keys`` and ``__getitem__``.

    Raises
    ------
    hrc.InvalidArgumentError
        ``joints`` not a mapping.
    """
    if isinstance(joints, collections.abc.Mapping) or (hasattr(joints, "keys") and hasattr(joints, "__getitem__")):
        return
    raise InvalidArgumentError(f"joints: expected a mapping joint name -> (3,) position, got "
                               f"{type(joints).__name__}")


def _reject_lone_bool(extra: object) -> None:
    """Refuse a bool ``extra`` (also numpy's, also 0-d): real_array reads True as 1, which grew
    every radius by 1 m. An array or list of numbers is left to real_array, as elsewhere.

    Raises
    ------
    hrc.ShapeError
        ``extra`` a Python or numpy bool, or a 0-d bool array.
    """
    if isinstance(extra, (bool, np.bool_)) or (isinstance(extra, np.ndarray) and extra.ndim == 0):
        reject_bool(extra, "extra", "a number or (6,) numbers (radius increases, m)")
