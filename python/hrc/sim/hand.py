"""A simple kinematic right-hand model giving the 21 OpenPose hand keypoints (§3.3.4, [85]).

Keypoint order (OpenPose): 0 wrist; thumb 1-4 (CMC, MCP, IP, tip); index 5-8, middle 9-12,
ring 13-16, little 17-20 (MCP, PIP, DIP, tip). The hand frame has its origin at the palm centre
(the "hand position" a Kinect reports), x towards the fingers, y towards the thumb and z out of
the back of the hand. Each finger is a planar chain that flexes towards -z by ``grip`` times
its maximal joint angles; the thumb flexes towards the palm centre.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from hrc._arrays import real_array, real_number

N_KEYPOINTS = 21

# MCP positions in the hand frame (m) and phalanx lengths (m) of a 19 cm adult hand.
_FINGER_BASE = np.array(
    [
        [0.035, 0.024, 0.0],  # index
        [0.038, 0.006, 0.0],  # middle
        [0.035, -0.012, 0.0],  # ring
        [0.030, -0.028, 0.0],  # little
    ]
)
_FINGER_LENGTHS = np.array(
    [
        [0.040, 0.024, 0.018],
        [0.045, 0.028, 0.019],
        [0.042, 0.026, 0.018],
        [0.033, 0.019, 0.016],
    ]
)
_FINGER_SPLAY = np.array([0.12, 0.02, -0.08, -0.18])  # rad, in the palm plane
_MAX_FLEX = np.array([1.4, 1.6, 1.1])  # MCP, PIP, DIP (rad)
_WRIST = np.array([-0.045, 0.0, 0.0])
_THUMB_CMC = np.array([-0.025, 0.025, -0.008])
_THUMB_LENGTHS = np.array([0.040, 0.032, 0.025])  # CMC-MCP, MCP-IP, IP-tip


def _finite(x: Any, what: str, unit: str) -> np.ndarray:
    """``x`` as float64, refusing complex, text, ragged, masked and non-finite values."""
    from hrc import NonFiniteError

    a = real_array(x, what)
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{what}: expected finite values ({unit}), got {a.size - int(np.isfinite(a).sum())} "
                             f"that are not")
    return a


def _scale(scale: Any) -> float:
    from hrc import InvalidArgumentError

    v = real_number(scale, "scale")
    if not (math.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"scale: expected a positive finite hand size relative to the model hand, got {v}")
    return v


def rotation_rpy(roll: npt.ArrayLike, pitch: npt.ArrayLike, yaw: npt.ArrayLike) -> np.ndarray:
    """(..., 3, 3) rotation Rz(yaw) Ry(pitch) Rx(roll) for arrays of angles (rad).

    Raises
    ------
    hrc.ShapeError
        Angles not real numbers (complex, text, ragged or masked values) or of shapes that do
        not broadcast together.
    hrc.NonFiniteError
        An angle that is not finite.
    """
    from hrc import ShapeError

    angles = [_finite(v, what, "rad") for v, what in ((roll, "roll"), (pitch, "pitch"), (yaw, "yaw"))]
    try:
        roll, pitch, yaw = np.broadcast_arrays(*angles)
    except ValueError:
        raise ShapeError(f"roll, pitch, yaw: shapes {', '.join(str(a.shape) for a in angles)} do not "
                         "broadcast together") from None
    cr, sr = np.cos(roll), np.sin(roll)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cy, sy = np.cos(yaw), np.sin(yaw)
    r = np.empty(roll.shape + (3, 3))
    r[..., 0, 0] = cy * cp
    r[..., 0, 1] = cy * sp * sr - sy * cr
    r[..., 0, 2] = cy * sp * cr + sy * sr
    r[..., 1, 0] = sy * cp
    r[..., 1, 1] = sy * sp * sr + cy * cr
    r[..., 1, 2] = sy * sp * cr - cy * sr
    r[..., 2, 0] = -sp
    r[..., 2, 1] = cp * sr
    r[..., 2, 2] = cp * cr
    return r


def keypoints_local(grip: npt.ArrayLike, scale: float = 1.0) -> np.ndarray:
    """(T, 21, 3) keypoints in the hand frame for grip values in [0, 1] (0 open, 1 fist).

    Parameters
    ----------
    grip
        (T,) hand closure (values outside [0, 1] are clipped to it).
    scale
        Hand size relative to the model hand (subjects differ), > 0.

    Raises
    ------
    hrc.ShapeError
        ``grip`` not real numbers (complex, text, ragged or masked values) or not of shape
        (T,); ``scale`` not one real number.
    hrc.NonFiniteError
        A ``grip`` value that is not finite.
    hrc.InvalidArgumentError
        ``scale`` not positive and finite.
    """
    from hrc import ShapeError

    grip = _finite(grip, "grip", "hand closure in [0, 1]")
    if grip.ndim != 1:
        raise ShapeError(f"grip: expected shape (T,), one hand closure per frame, got {grip.shape}")
    scale = _scale(scale)
    g = np.clip(grip, 0.0, 1.0)
    t = g.shape[0]
    out = np.empty((t, N_KEYPOINTS, 3))
    out[:, 0] = _WRIST
    # Thumb: a chain from the CMC, abducted towards +y, curling towards the palm centre.
    base_dir = np.array([0.55, 0.80, -0.2])
    base_dir = base_dir / np.linalg.norm(base_dir)
    p = np.broadcast_to(_THUMB_CMC, (t, 3)).copy()
    out[:, 1] = p
    ang = np.zeros(t)
    for j, length in enumerate(_THUMB_LENGTHS):
        ang = ang - g * (0.5 if j == 0 else 0.7)  # rotate about z towards -y (across the palm)
        c, s = np.cos(ang), np.sin(ang)
        d = np.stack(
            [c * base_dir[0] - s * base_dir[1], s * base_dir[0] + c * base_dir[1],
             np.full(t, base_dir[2]) - 0.3 * g],
            axis=1,
        )
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        p = p + length * d
        out[:, 2 + j] = p
    # Fingers: planar chains in the (splayed) x-z plane, flexing towards -z.
    for f in range(4):
        sp = _FINGER_SPLAY[f]
        axis_x = np.array([np.cos(sp), np.sin(sp), 0.0])
        p = np.broadcast_to(_FINGER_BASE[f], (t, 3)).copy()
        out[:, 5 + 4 * f] = p
        ang = np.zeros(t)
        for j in range(3):
            ang = ang + g * _MAX_FLEX[j]
            d = np.cos(ang)[:, None] * axis_x + np.sin(ang)[:, None] * np.array([0.0, 0.0, -1.0])
            p = p + _FINGER_LENGTHS[f, j] * d
            out[:, 6 + 4 * f + j] = p
    return out * scale


def keypoints_world(
    hand: npt.ArrayLike, rotation: npt.ArrayLike, grip: npt.ArrayLike, scale: float = 1.0
) -> np.ndarray:
    """(T, 21, 3) world keypoints of a hand at ``hand`` (T, 3) m with orientation (T, 3, 3)
    and closure ``grip`` (T,) (see :func:`keypoints_local`).

    Raises
    ------
    hrc.ShapeError
        Arguments not real numbers (complex, text, ragged or masked values) or not of the
        shapes above for one T.
    hrc.NonFiniteError
        Values that are not finite.
    hrc.InvalidArgumentError
        ``scale`` not positive and finite.
    """
    from hrc import ShapeError

    h = _finite(hand, "hand", "m")
    r = _finite(rotation, "rotation", "a rotation matrix per frame")
    local = keypoints_local(grip, scale)
    t = local.shape[0]
    if h.shape != (t, 3):
        raise ShapeError(f"hand: expected shape ({t}, 3) (T from grip), one position in m per frame, got {h.shape}")
    if r.shape != (t, 3, 3):
        raise ShapeError(f"rotation: expected shape ({t}, 3, 3) (T from grip), got {r.shape}")
    return h[:, None, :] + np.einsum("tij,tkj->tki", r, local)
