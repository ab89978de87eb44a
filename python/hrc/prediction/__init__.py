"""Human motion prediction: short-term (ch. 4) and long-term (ch. 5)."""

# --- long-term prediction (ch. 5) ---
from hrc.prediction.long_term import LongTermPredictor  # noqa: E402

__all__ = [*globals().get("__all__", []), "LongTermPredictor"]
