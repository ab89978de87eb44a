"""Task models learned from demonstrations and the separation planner (ch. 6)."""

# ---- task model and separation planner (ch. 6) ----
from hrc.planning.separation import Horizon, SeparationPlanner, TaskState  # noqa: E402
from hrc.planning.task_model import Action, Entry, TaskModel, find_lcs, learn_table  # noqa: E402

__all__ = [
    "Action",
    "Entry",
    "TaskModel",
    "find_lcs",
    "learn_table",
    "SeparationPlanner",
    "TaskState",
    "Horizon",
]
