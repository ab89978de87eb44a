"""The dissertation's experiments, rerun in simulation by ``hrc reproduce``.

Each experiment is a module with a function ``run(ctx: Context) -> Outcome``; the registry
below maps the CLI name to it. See :mod:`hrc.experiments.framework` for the output format
(``DIR/NAME/report.md``, figures, ``DIR/NAME/results.json``).
"""

from __future__ import annotations

from hrc.experiments.framework import Context, Outcome, run_experiment

#: CLI name -> module (under hrc.experiments) that implements it, in the order of the book.
EXPERIMENTS: dict[str, str] = {
    "plan-recognition": "plan_recognition",
    "short-term": "short_term",
    "long-term": "long_term",
    "task-model": "task_model",
    "planner": "planner",
    "safety": "safety",
    "system": "system",
}

__all__ = ["EXPERIMENTS", "Context", "Outcome", "run_experiment"]
