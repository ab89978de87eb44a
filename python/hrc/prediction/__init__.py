"""Human motion prediction: short-term (ch. 4) and long-term (ch. 5)."""

from __future__ import annotations

from typing import Any

# --- long-term prediction (ch. 5) ---
from hrc.prediction.long_term import LongTermPredictor

# --- short-term prediction (ch. 4): torch is imported only when these names are used.
_SHORT_TERM = ("SemiAdaptableNet", "ShortTermPredictor", "IdentifierPredictor")


def __getattr__(name: str) -> Any:
    if name in _SHORT_TERM:
        from hrc.prediction import short_term

        return getattr(short_term, name)
    raise AttributeError(f"module 'hrc.prediction' has no attribute '{name}'")


def __dir__() -> list[str]:
    """The module's names, the lazily imported short-term ones included (tab completion)."""
    return sorted({*globals(), *_SHORT_TERM})


__all__ = [*_SHORT_TERM, "LongTermPredictor"]
