"""Task-model strings for the planner and task-model tests."""

from __future__ import annotations

import numpy as np


def deep_nesting(rng: np.random.Generator, ids: list[int]) -> str:
    """A nested model string one level per action: each of ``ids`` but the last beside the
    rest, under a random relation, on a random side (``len(ids) - 1`` levels deep)."""
    text = str(ids[-1])
    for a in reversed(ids[:-1]):
        rel = "sip"[int(rng.integers(3))]
        text = f"{rel}({a},{text})" if rng.random() < 0.5 else f"{rel}({text},{a})"
    return text
