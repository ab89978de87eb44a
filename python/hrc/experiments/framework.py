"""What every experiment shares: its context, its outcome, and how both are written.

An experiment module defines ``run(ctx: Context) -> Outcome``. :func:`run_experiment` times it
and writes, under ``out/NAME/``:

- ``results.json``: ``{"experiment", "seed", "quick", "seconds", "paper", "measured",
  "config"}``; ``paper`` holds the dissertation's numbers, ``measured`` the same quantities
  measured now, ``config`` every parameter used;
- ``report.md``: a header (command, seed, time, machine) and the experiment's own text, in which
  the paper's numbers sit beside ours and a miss is said plainly;
- the figures (PNG) the experiment saved through :meth:`Context.save_figure`.
"""

from __future__ import annotations

import importlib
import json
import math
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Sequence

import numpy as np


@dataclass
class Context:
    """What an experiment is given.

    Attributes
    ----------
    name
        The CLI name of the experiment.
    out_dir
        The experiment's own output folder (created).
    seed
        The seed every random draw derives from.
    quick
        True for the reduced run that finishes in under 30 s on 2 cores.
    progress
        Called with a fraction in [0, 1] as the experiment advances (may be ignored).
    """

    name: str
    out_dir: Path
    seed: int = 0
    quick: bool = False
    progress: Callable[[float], None] = lambda fraction: None
    figures: list[str] = field(default_factory=list)

    def rng(self, stream: int = 0) -> np.random.Generator:
        """An independent generator for sub-stream ``stream`` of this run's seed."""
        return np.random.default_rng(np.random.SeedSequence([self.seed, stream]))

    def save_figure(self, fig: Any, filename: str) -> str:
        """Save a matplotlib figure as PNG in the output folder; return its file name."""
        if not filename.endswith(".png"):
            filename += ".png"
        fig.savefig(self.out_dir / filename, dpi=120, bbox_inches="tight")
        self.figures.append(filename)
        try:
            import matplotlib.pyplot as plt

            plt.close(fig)
        except ImportError:
            pass
        return filename


@dataclass
class Outcome:
    """What an experiment returns.

    Attributes
    ----------
    paper
        The dissertation's numbers for this experiment.
    measured
        The same quantities measured now (the keys each issue names are a contract).
    config
        Every parameter used.
    report
        Markdown body of the report: tables with paper and measured side by side, a plain
        statement of every goal met or missed, and the figures referenced by file name.
    """

    paper: dict[str, Any]
    measured: dict[str, Any]
    config: dict[str, Any]
    report: str


def _jsonable(value: Any) -> Any:
    """numpy scalars and arrays to plain Python; NaN/inf to None (JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def machine() -> str:
    """A one-line description of this machine for reports."""
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, {platform.system()}"


def run_experiment(
    name: str,
    out: Path,
    *,
    seed: int = 0,
    quick: bool = False,
    progress: Optional[Callable[[float], None]] = None,
) -> dict[str, Any]:
    """Run experiment ``name`` and write its outputs under ``out/name``.

    Returns
    -------
    dict
        The content written to ``results.json``.

    Raises
    ------
    hrc.UnknownNameError
        If ``name`` is not an experiment.
    hrc.InvalidArgumentError
        ``seed`` not an integer >= 0 (numpy's seed sequences take no negative entropy),
        ``quick`` not True or False.
    OSError
        ``out/name`` cannot be created.
    """
    from hrc import UnknownNameError
    from hrc._arrays import flag, integer
    from hrc.experiments import EXPERIMENTS

    seed, quick = integer(seed, "seed", 0), flag(quick, "quick")
    if not isinstance(name, str):  # a list was a TypeError (unhashable) in the lookup
        raise UnknownNameError(
            f"experiment name: expected one of: {', '.join(EXPERIMENTS)} (str), got {type(name).__name__}"
        )
    if name not in EXPERIMENTS:
        raise UnknownNameError(
            f"unknown experiment '{name}'; expected one of: {', '.join(EXPERIMENTS)}"
        )
    module = importlib.import_module(f"hrc.experiments.{EXPERIMENTS[name]}")
    out_dir = Path(out) / name
    out_dir.mkdir(parents=True, exist_ok=True)
    ctx = Context(name=name, out_dir=out_dir, seed=seed, quick=quick)
    if progress is not None:
        ctx.progress = progress
    start = time.perf_counter()
    outcome: Outcome = module.run(ctx)
    seconds = time.perf_counter() - start
    results = _jsonable(
        {
            "experiment": name,
            "seed": seed,
            "quick": quick,
            "seconds": round(seconds, 3),
            "paper": outcome.paper,
            "measured": outcome.measured,
            "config": outcome.config,
        }
    )
    (out_dir / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    flags = (" --quick" if quick else "") + f" --seed {seed}"
    header = (
        f"# {name}\n\n"
        f"`hrc reproduce {name}{flags}` — {seconds:.1f} s on {machine()}.\n\n"
    )
    (out_dir / "report.md").write_text(header + outcome.report.strip() + "\n")
    return results


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]], digits: int = 3) -> str:
    """A Markdown table; floats are rounded to ``digits`` significant decimals, None is '—'."""

    def cell(v: Any) -> str:
        if v is None:
            return "—"
        if isinstance(v, (float, np.floating)):
            return "—" if not math.isfinite(float(v)) else f"{float(v):.{digits}f}"
        return str(v)

    lines = [
        "| " + " | ".join(headers) + " |",
        "|" + "|".join("---" for _ in headers) + "|",
    ]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def verdict(met: bool, goal: str) -> str:
    """A plain sentence on a goal: met or missed."""
    return f"- **{'Met' if met else 'Missed'}**: {goal}"
