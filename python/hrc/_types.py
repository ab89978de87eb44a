"""Type aliases shared by the extension's stub (``_core.pyi``) and the Python modules.

They live in a real module, not in the stub alone, so that annotations using them resolve at
run time too (``typing.get_type_hints``).
"""

from __future__ import annotations

from typing import Literal

#: The DTW step patterns, by their dtw-python names.
StepPatternName = Literal["symmetric1", "symmetric2", "asymmetric"]
#: The local distances of the DTW functions.
MetricName = Literal["euclidean", "mismatch", "precomputed"]

__all__ = ["StepPatternName", "MetricName"]
