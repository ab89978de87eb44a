"""The classifier input x_k = {w_k, h_k} of §3.2.1 / §3.3.4, batch and streaming.

w_k are the velocities of the 21 finger keypoints in the image (42 values, px/s): the
difference of the keypoints to the previous *valid* frame over the time between them; h_k is
the 3D hand position in the world frame (m). The first valid frame has w = 0.

A frame with any non-finite keypoint or hand coordinate is a lost hand (the Kinect or the
keypoint detector dropped it): it gives no feature, and the next valid frame's velocity spans
the gap. A frame with a non-finite time stamp is read the same way: no velocity can be
measured over an unknown time, so it gives no feature either. Only the frames that give a
feature must have strictly increasing time stamps (a lost frame's stamp enters no feature).
:func:`sequence_features` and :class:`FeatureStream` agree exactly on all of this: the batch
features are the stream's, bit for bit, and the batch refuses a recording exactly when the
stream refuses one of its frames.

A valid frame is refused (not read as lost) when a coordinate is beyond a sane bound
(``MAX_PIXEL`` px, ``MAX_COORDINATE`` m) or its velocity overflows float64 (time stamps a few
1e-300 s apart): such a feature would only overflow the classifier downstream.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np
import numpy.typing as npt

from hrc._arrays import MAX_COORDINATE, check_magnitude, real_array, real_number
from hrc._core import InvalidArgumentError, NonFiniteError, ShapeError

N_KEYPOINTS = 21
FEATURE_SIZE = 2 * N_KEYPOINTS + 3
#: Largest keypoint coordinate (px) taken for a measurement (hand and object coordinates are
#: bounded by :data:`hrc._arrays.MAX_COORDINATE`, m).
MAX_PIXEL = 1e6
# Below this time step a velocity of keypoints within MAX_PIXEL may overflow float64.
_MIN_SAFE_STEP = 2 * MAX_PIXEL / np.finfo(float).max


def check_bounds(kp: npt.ArrayLike, h: npt.ArrayLike) -> None:
    """Refuse keypoints beyond ``MAX_PIXEL`` px or a hand beyond ``MAX_COORDINATE`` m.

    Parameters
    ----------
    kp
        The keypoints of a frame that gives a feature, (21, 2) or (42,) px, or of V such
        frames, (V, 21, 2) or (V, 42).
    h
        Its hand position (3,) m, or the V frames' (V, 3).

    Raises
    ------
    hrc.ShapeError
        ``kp`` or ``h`` not real numbers (None, complex, text, ragged or masked values) or of
        another shape (``h`` not of ``kp``'s frames).
    hrc.NonFiniteError
        A NaN coordinate: a lost frame gives no feature, so it has no bound to check (and a
        NaN made the check pass whatever the other coordinates).
    hrc.InvalidArgumentError
        A coordinate beyond the bound (an infinite one too).
    """
    for a, name in ((kp, "kp"), (h, "h")):
        if a is None:  # np.asarray reads it as NaN
            raise ShapeError(f"{name}: expected real numbers (coordinates), got None")
    kp, h = real_array(kp, "kp"), real_array(h, "h")
    if kp.shape in ((N_KEYPOINTS, 2), (2 * N_KEYPOINTS,)):
        want: tuple[int, ...] = (3,)
    elif kp.ndim in (2, 3) and kp.shape[1:] in ((N_KEYPOINTS, 2), (2 * N_KEYPOINTS,)):
        want = (kp.shape[0], 3)
    else:
        raise ShapeError(f"kp: expected the keypoints (px) of a frame, (21, 2) or (42,), or of V "
                         f"frames, (V, 21, 2) or (V, 42), got shape {kp.shape}")
    if h.shape != want:
        raise ShapeError(f"h: expected shape {want} (a hand position in m per keypoint frame), got "
                         f"{h.shape}")
    for a, name in ((kp, "kp"), (h, "h")):
        if np.isnan(a).any():
            raise NonFiniteError(f"{name}: expected coordinates of frames that give a feature, got "
                                 f"{np.count_nonzero(np.isnan(a))} NaN (a lost frame gives none)")
    check_magnitude(kp, MAX_PIXEL, "kp", "px")
    check_magnitude(h, MAX_COORDINATE, "h", "m")


def _check_bounds(kp: np.ndarray, h: np.ndarray) -> None:
    """:func:`check_bounds` of checked arrays (the per-frame path), naming them
    ``keypoints`` and ``hand`` as the stream's arguments."""
    check_magnitude(kp, MAX_PIXEL, "keypoints", "px")
    check_magnitude(h, MAX_COORDINATE, "hand", "m")


def _overflow(dt: float) -> InvalidArgumentError:
    return InvalidArgumentError(
        f"t: over a time step of {dt:.3g} s the keypoint velocity overflows float64 (time "
        "stamps too close together for the keypoints' movement)"
    )


def check_frame(keypoints: np.ndarray, hand: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate one frame's shapes; return float64 (21, 2) and (3,) arrays.

    Parameters
    ----------
    keypoints
        The 21 finger keypoints (px), (21, 2) or flat (42,) as x0, y0, x1, ...; NaN allowed
        (a lost hand).
    hand
        The hand position (3,) in the world frame (m); NaN allowed.

    Returns
    -------
    keypoints, hand
        (21, 2) and (3,) float64 arrays (values not checked: see :func:`check_bounds`).

    Raises
    ------
    hrc.ShapeError
        Keypoints not 21 x 2 (or 42 values), hand not 3 values, or not real numbers.
    """

    kp = real_array(keypoints, "keypoints")
    if kp.shape == (2 * N_KEYPOINTS,):
        kp = kp.reshape(N_KEYPOINTS, 2)
    if kp.shape != (N_KEYPOINTS, 2):
        raise ShapeError(
            f"keypoints: expected the 21 finger keypoints as a (21, 2) array of pixel "
            f"coordinates, got shape {kp.shape}"
        )
    h = real_array(hand, "hand")
    if h.shape != (3,):
        raise ShapeError(f"hand: expected a (3,) world position in metres, got shape {h.shape}")
    return kp, h


def sequence_features(
    keypoints: np.ndarray, hand: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Features of a whole recording.

    Parameters
    ----------
    keypoints
        (T, 21, 2) pixel coordinates (NaN where lost).
    hand
        (T, 3) hand positions (m).
    t
        (T,) time stamps (s), strictly increasing over the valid frames; a non-finite one
        makes its frame lost (module notes).

    Returns
    -------
    features
        (V, 45) float64 features of the V valid frames, in order.
    valid
        (T,) bool, the frames that gave a feature: finite keypoints, hand and time stamp.

    Raises
    ------
    hrc.ShapeError, hrc.InvalidArgumentError
        Mismatched shapes or not real numbers; the time stamps of the valid frames not
        strictly increasing; a valid frame's coordinate beyond ``MAX_PIXEL`` /
        ``MAX_COORDINATE``, or a velocity that overflows.
    """

    kp = real_array(keypoints, "keypoints")
    h = real_array(hand, "hand")
    t = real_array(t, "t")
    if kp.ndim != 3 or kp.shape[1:] != (N_KEYPOINTS, 2):
        raise ShapeError(f"keypoints: expected (T, 21, 2), got shape {kp.shape}")
    n = kp.shape[0]
    if h.shape != (n, 3) or t.shape != (n,):
        raise ShapeError(
            f"hand and t: expected ({n}, 3) and ({n},) to match {n} keypoint frames, got "
            f"{h.shape} and {t.shape}"
        )
    valid = np.isfinite(kp).all(axis=(1, 2)) & np.isfinite(h).all(axis=1) & np.isfinite(t)
    kv, hv, tv = kp[valid].reshape(-1, 2 * N_KEYPOINTS), h[valid], t[valid]
    # The order is checked where FeatureStream checks it: between consecutive valid frames
    # (a NaN time stamp, a lost frame, compared as "not increasing" before).
    late = np.flatnonzero(~(np.diff(tv) > 0))
    if late.size:
        frame = np.flatnonzero(valid)[late[0] + 1]
        raise InvalidArgumentError(
            f"t: time stamps must be strictly increasing over the frames that give a feature; "
            f"frame {frame} at {tv[late[0] + 1]} s is not after the previous valid frame's "
            f"{tv[late[0]]} s"
        )
    _check_bounds(kv, hv)
    out = np.zeros((kv.shape[0], FEATURE_SIZE))
    if kv.shape[0] > 1:
        with np.errstate(over="ignore"):
            w = np.diff(kv, axis=0) / np.diff(tv)[:, None]
        if not np.isfinite(w).all():
            raise _overflow(float(np.diff(tv)[~np.isfinite(w).all(axis=1)].min()))
        out[1:, : 2 * N_KEYPOINTS] = w
    out[:, 2 * N_KEYPOINTS :] = hv
    return out, valid


class FeatureStream:
    """The causal, frame-by-frame form of :func:`sequence_features`.

    Its state is the previous valid frame's keypoints and time stamp; a new stream (or one
    after :meth:`reset`) gives w = 0 at its first valid frame.
    """

    def __init__(self) -> None:
        self._kp: Optional[np.ndarray] = None
        self._t = 0.0

    def reset(self) -> None:
        """Forget the previous valid frame (start of a new recording): the next valid frame
        gives w = 0, and its time stamp is not compared with the earlier ones."""
        self._kp = None

    def step(self, keypoints: np.ndarray, hand: np.ndarray, t: float) -> Optional[np.ndarray]:
        """The (45,) feature of this frame, or None for a lost hand or a non-finite time
        stamp (the state is kept; module notes).

        Parameters
        ----------
        keypoints
            The 21 finger keypoints (px), (21, 2) or (42,); any NaN or inf makes the frame
            lost.
        hand
            The hand position (3,) in the world frame (m); any non-finite value makes the
            frame lost.
        t
            The time stamp (s), after the previous valid frame's; NaN or inf makes the frame
            lost.

        Returns
        -------
        numpy.ndarray or None
            (45,) float64 ``x_k = {w_k, h_k}``: the 42 keypoint velocities (px/s, x and y
            per keypoint) since the previous valid frame (0 at the first one), then the hand
            (m). None for a lost frame.

        Raises
        ------
        hrc.ShapeError
            Wrong frame sizes, or not real numbers.
        hrc.InvalidArgumentError
            A time stamp not after the previous valid frame's; a coordinate beyond
            ``MAX_PIXEL`` / ``MAX_COORDINATE``; a velocity that overflows. A refused frame
            leaves the state unchanged.
        """

        kp, h = check_frame(keypoints, hand)
        t = real_number(t, "t")
        x = self._feature(kp, h, t)
        if x is not None:
            self._advance(kp, t)
        return x

    def _feature(self, kp: np.ndarray, h: np.ndarray, t: float) -> Optional[np.ndarray]:
        """:meth:`step` on a frame from :func:`check_frame`, without advancing the stream.

        The pipeline computes every stage of a frame before it commits any (a refused frame
        changes nothing); :meth:`_advance` then commits this one.
        """
        if not (np.isfinite(kp).all() and np.isfinite(h).all() and math.isfinite(t)):
            return None
        _check_bounds(kp, h)
        x = np.empty(FEATURE_SIZE)
        if self._kp is None:
            x[: 2 * N_KEYPOINTS] = 0.0
        else:
            if not t > self._t:
                raise InvalidArgumentError(
                    f"t: frame time {t} s is not after the previous frame's {self._t} s"
                )
            dt = t - self._t
            if dt < _MIN_SAFE_STEP:  # only then can the velocity overflow
                with np.errstate(over="ignore"):
                    w = (kp.reshape(-1) - self._kp) / dt
                if not np.isfinite(w).all():
                    raise _overflow(dt)
            x[: 2 * N_KEYPOINTS] = (kp.reshape(-1) - self._kp) / dt
        x[2 * N_KEYPOINTS :] = h
        return x

    def _advance(self, kp: np.ndarray, t: float) -> None:
        """Commit a valid frame :meth:`_feature` accepted: it becomes the previous one."""
        self._kp = kp.reshape(-1).copy()
        self._t = t
