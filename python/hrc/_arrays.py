"""Conversions of the Python classes' arguments that refuse what numpy would lose silently."""

from __future__ import annotations

from typing import Any

import numpy as np

from hrc._core import ShapeError


def real_array(x: Any, what: str) -> np.ndarray:
    """``x`` as float64, refusing what numpy would convert by losing information."""
    if isinstance(x, (str, bytes, bytearray)) or np.iscomplexobj(x):
        raise ShapeError(f"{what}: expected real numbers, got {type(x).__name__}")
    try:
        return np.asarray(x, dtype=float)
    except (TypeError, ValueError) as e:
        raise ShapeError(f"{what}: expected real numbers ({e})") from None
