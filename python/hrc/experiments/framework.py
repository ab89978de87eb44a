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


#: Largest seed :func:`run_experiment` (and ``hrc reproduce --seed``) accepts: seeds are
#: 32-bit, [0, 2**32). The experiments derive further seeds from it (short-term trains its
#: networks with ``10 * seed + 2 * d``, the safety predictor with the seed itself) for fits that
#: take seeds below 2**63; a larger seed failed there, after minutes of work.
MAX_SEED = 2**32 - 1

#: The environment variable naming the folder of the real recordings (its ``human_motion/``).
REAL_DATA_VAR = "HRC_REAL_DATA"

#: What each experiment reads under $HRC_REAL_DATA, checked before it runs (a trailing "/"
#: marks a folder).
REAL_DATA_PATHS: dict[str, str] = {
    "long-term": "human_motion/kinesis_reach_to_grasp/rtgData.txt",
    "short-term": "human_motion/cmu/",
}


def check_seed(seed: Any) -> int:
    """``seed`` as an int in [0, :data:`MAX_SEED`].

    Raises
    ------
    hrc.InvalidArgumentError
        Not an integer (a bool, 1.5, text), negative (numpy's seed sequences take no negative
        entropy) or above :data:`MAX_SEED`.
    """
    from hrc import InvalidArgumentError
    from hrc._arrays import integer

    seed = integer(seed, "seed", 0)
    if seed > MAX_SEED:
        raise InvalidArgumentError(f"seed: expected an integer >= 0 and < 2**32 (at most {MAX_SEED}), got {seed}")
    return seed


def real_data_path(name: str) -> Optional[Path]:
    """The real recordings experiment ``name`` reads (:data:`REAL_DATA_PATHS`) under
    ``$HRC_REAL_DATA``: None when the variable is unset (or empty: the experiment then says
    which rows it could not run), and for an experiment that reads none.

    Raises
    ------
    hrc.FileReadError
        ``HRC_REAL_DATA`` set to a folder that does not exist, or one that lacks the file or
        folder the experiment reads (a typo in the path was silently read as "not set").
    """
    from hrc import FileReadError

    root = os.environ.get(REAL_DATA_VAR)
    rel = REAL_DATA_PATHS.get(name)
    if not root or rel is None:
        return None
    if not Path(root).is_dir():
        raise FileReadError(f"{REAL_DATA_VAR}={root}: no such folder; expected the folder holding "
                            f"human_motion/ (or leave {REAL_DATA_VAR} unset to skip the real-data rows)")
    path, folder = Path(root) / rel, rel.endswith("/")
    if not (path.is_dir() if folder else path.is_file()):
        raise FileReadError(f"{REAL_DATA_VAR}={root}: {name} reads the {'folder' if folder else 'file'} "
                            f"{rel.rstrip('/')}, which is not there ({path})")
    return path


def output_folder(out: Any, name: str) -> Path:
    """Create ``out/name`` and check that the experiment's outputs can be written there, before
    any work (a file in the way failed only when the results were written).

    Raises
    ------
    OSError
        ``out/name`` cannot be created or written, or ``results.json`` or ``report.md`` in it
        is a folder.
    """
    out_dir = Path(out) / name
    if out_dir.exists() and not out_dir.is_dir():  # mkdir's own error says only "File exists"
        raise NotADirectoryError(20, "is a file, not a folder", str(out_dir))
    out_dir.mkdir(parents=True, exist_ok=True)
    for fname in ("results.json", "report.md"):
        if (out_dir / fname).is_dir():
            raise IsADirectoryError(21, "is a folder, not a file", str(out_dir / fname))
    probe = out_dir / f".hrc-write-test-{os.getpid()}"
    probe.touch()
    probe.unlink()
    return out_dir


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
        ``seed`` not an integer in [0, 2**32) (:func:`check_seed`), ``quick`` not True or
        False.
    hrc.FileReadError
        ``HRC_REAL_DATA`` set to a folder that is not there or lacks what the experiment
        reads (:func:`real_data_path`), found before the experiment runs.
    OSError
        ``out/name`` cannot be created or written (:func:`output_folder`), found before the
        experiment runs; a figure or result file that cannot be written.
    """
    from hrc import UnknownNameError
    from hrc._arrays import flag
    from hrc.experiments import EXPERIMENTS

    seed, quick = check_seed(seed), flag(quick, "quick")
    if not isinstance(name, str):  # a list was a TypeError (unhashable) in the lookup
        raise UnknownNameError(
            f"experiment name: expected one of: {', '.join(EXPERIMENTS)} (str), got {type(name).__name__}"
        )
    if name not in EXPERIMENTS:
        raise UnknownNameError(
            f"unknown experiment '{name}'; expected one of: {', '.join(EXPERIMENTS)}"
        )
    real_data_path(name)  # a wrong HRC_REAL_DATA now, not after the simulated rows
    module = importlib.import_module(f"hrc.experiments.{EXPERIMENTS[name]}")
    out_dir = output_folder(out, name)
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
