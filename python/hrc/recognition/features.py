"""The classifier input x_k = {w_k, h_k} of §3.2.1 / §3.3.4, batch and streaming.

w_k are the velocities of the 21 finger keypoints in the image (42 values, px/s): the
difference of the keypoints to the previous *valid* frame over the time between them; h_k is
the 3D hand position in the world frame (m). The first valid frame has w = 0.

A frame with any non-finite keypoint or hand coordinate is a lost hand (the Kinect or the
keypoint detector dropped it): it gives no feature, and the next valid frame's velocity spans
the gap. :func:`sequence_features` and :class:`FeatureStream` agree exactly on this.
"""

from __future__ import annotations

import math
from typing import Optional

import numpy as np

from hrc._core import InvalidArgumentError, ShapeError

N_KEYPOINTS = 21
FEATURE_SIZE = 2 * N_KEYPOINTS + 3


def check_frame(keypoints: np.ndarray, hand: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate one frame's shapes; return float64 (21, 2) and (3,) arrays.

    Raises
    ------
    hrc.ShapeError
        Keypoints not 21 x 2 (or 42 values), hand not 3 values.
    """

    kp = np.asarray(keypoints, dtype=float)
    if kp.shape == (2 * N_KEYPOINTS,):
        kp = kp.reshape(N_KEYPOINTS, 2)
    if kp.shape != (N_KEYPOINTS, 2):
        raise ShapeError(
            f"keypoints: expected the 21 finger keypoints as a (21, 2) array of pixel "
            f"coordinates, got shape {kp.shape}"
        )
    h = np.asarray(hand, dtype=float)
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
        (T,) strictly increasing time stamps (s).

    Returns
    -------
    features
        (V, 45) float64 features of the V valid frames, in order.
    valid
        (T,) bool, the frames that gave a feature.

    Raises
    ------
    hrc.ShapeError, hrc.InvalidArgumentError
        Mismatched shapes; time stamps not increasing.
    """

    kp = np.asarray(keypoints, dtype=float)
    h = np.asarray(hand, dtype=float)
    t = np.asarray(t, dtype=float)
    if kp.ndim != 3 or kp.shape[1:] != (N_KEYPOINTS, 2):
        raise ShapeError(f"keypoints: expected (T, 21, 2), got shape {kp.shape}")
    n = kp.shape[0]
    if h.shape != (n, 3) or t.shape != (n,):
        raise ShapeError(
            f"hand and t: expected ({n}, 3) and ({n},) to match {n} keypoint frames, got "
            f"{h.shape} and {t.shape}"
        )
    if n > 1 and not np.all(np.diff(t) > 0):
        raise InvalidArgumentError("t: time stamps must be strictly increasing")
    valid = np.isfinite(kp).all(axis=(1, 2)) & np.isfinite(h).all(axis=1) & np.isfinite(t)
    kv, hv, tv = kp[valid].reshape(-1, 2 * N_KEYPOINTS), h[valid], t[valid]
    out = np.zeros((kv.shape[0], FEATURE_SIZE))
    if kv.shape[0] > 1:
        out[1:, : 2 * N_KEYPOINTS] = np.diff(kv, axis=0) / np.diff(tv)[:, None]
    out[:, 2 * N_KEYPOINTS :] = hv
    return out, valid


class FeatureStream:
    """The causal, frame-by-frame form of :func:`sequence_features`."""

    def __init__(self) -> None:
        self._kp: Optional[np.ndarray] = None
        self._t = 0.0

    def reset(self) -> None:
        self._kp = None

    def step(self, keypoints: np.ndarray, hand: np.ndarray, t: float) -> Optional[np.ndarray]:
        """The (45,) feature of this frame, or None for a lost hand (the state is kept).

        Raises
        ------
        hrc.ShapeError
            Wrong frame sizes.
        hrc.InvalidArgumentError
            A time stamp not after the previous valid frame's.
        """

        kp, h = check_frame(keypoints, hand)
        t = float(t)
        if not (np.isfinite(kp).all() and np.isfinite(h).all() and math.isfinite(t)):
            return None
        x = np.empty(FEATURE_SIZE)
        flat = kp.reshape(-1)
        if self._kp is None:
            x[: 2 * N_KEYPOINTS] = 0.0
        else:
            if not t > self._t:
                raise InvalidArgumentError(
                    f"t: frame time {t} s is not after the previous frame's {self._t} s"
                )
            x[: 2 * N_KEYPOINTS] = (flat - self._kp) / (t - self._t)
        x[2 * N_KEYPOINTS :] = h
        self._kp = flat.copy()
        self._t = t
        return x
