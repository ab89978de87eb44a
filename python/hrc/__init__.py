"""hrc: safe and efficient human-robot collaboration.

The robot system of Y. Cheng, *Safe and Efficient Human-Robot Collaboration* (UC Berkeley,
2021): plan recognition (ch. 3), short-term (ch. 4) and long-term (ch. 5) human motion
prediction, task models and the separation planner (ch. 6), and the safety layer. The hot
paths run in a Rust core (``hrc._core``); this package orchestrates.

Every error raised on bad input is an :class:`HrcError`, a subclass of :class:`ValueError`.
"""

from __future__ import annotations

from hrc._core import (
    DtwResult,
    EmptyInputError,
    FileReadError,
    HrcError,
    InfeasibleError,
    InvalidArgumentError,
    NonFiniteError,
    NumericalError,
    OpenEndDtw,
    PlanLibrary,
    PlanRecognizer,
    ShapeError,
    UnknownNameError,
    UrdfError,
    __version__,
    dtw,
    oedtw,
)

# short-term prediction core (ch. 4)
from hrc._core import KroneckerMsee, MseePropagator, NoiseEstimator, RlsPaa

__all__ = [
    "__version__",
    # errors
    "HrcError",
    "ShapeError",
    "EmptyInputError",
    "NonFiniteError",
    "InvalidArgumentError",
    "UnknownNameError",
    "InfeasibleError",
    "NumericalError",
    "UrdfError",
    "FileReadError",
    # plan recognition core (ch. 3)
    "dtw",
    "oedtw",
    "DtwResult",
    "OpenEndDtw",
    "PlanLibrary",
    "PlanRecognizer",
    # short-term prediction core (ch. 4)
    "RlsPaa",
    "MseePropagator",
    "KroneckerMsee",
    "NoiseEstimator",
]

# ---- task model and separation planner (ch. 6) ----------------------------------------------
from hrc._core import solve_separation  # noqa: E402
from hrc.planning.task_model import TaskModel  # noqa: E402
from hrc.planning.separation import SeparationPlanner  # noqa: E402

__all__ += ["solve_separation", "TaskModel", "SeparationPlanner"]

# --- long-term prediction (ch. 5) ---
from hrc._core import LognormalAdapter, SigmaLognormal  # noqa: E402

__all__ += ["SigmaLognormal", "LognormalAdapter"]

# --- safety (issue 7): robot from URDF, human-robot distance, SSA controller, SSM monitor ---
from hrc._core import (  # noqa: E402
    Capsules,
    DistanceResult,
    Robot,
    SafetyController,
    SeparationMonitor,
)

__all__ += ["Robot", "Capsules", "DistanceResult", "SafetyController", "SeparationMonitor"]
# --- end safety ---
