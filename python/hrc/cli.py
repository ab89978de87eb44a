"""The ``hrc`` command.

``hrc reproduce [NAME ...] [--quick] [--out DIR] [--seed N]`` reruns the dissertation's
experiments in simulation (see :mod:`hrc.experiments`); ``hrc list`` names them; ``hrc
--version`` prints the version.

Exit status of ``hrc reproduce``: 0 when every experiment ran; 2 for a usage or setup error,
found before any experiment runs (an unknown name, a seed outside [0, 2**32), an output
folder DIR/NAME that cannot be created or written, ``HRC_REAL_DATA`` set to a folder that is
not there or lacks what a selected experiment reads); 1 when an experiment failed while it
ran (its error is printed as ``NAME: message`` and the remaining experiments still run).
``HRC_REAL_DATA`` unset: the experiments that read real recordings say which rows they could
not run.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Optional, Sequence


def _progress_bar(label: str, width: int = 30):
    """A one-line progress bar on stderr, redrawn at most 10 times a second."""
    state = {"last": 0.0}
    tty = sys.stderr.isatty()

    def update(fraction: float) -> None:
        now = time.monotonic()
        if fraction < 1.0 and now - state["last"] < 0.1:
            return
        state["last"] = now
        fraction = min(max(fraction, 0.0), 1.0)
        filled = int(round(width * fraction))
        bar = "#" * filled + "-" * (width - filled)
        if tty:
            sys.stderr.write(f"\r{label:<18} [{bar}] {100 * fraction:5.1f}%")
            if fraction >= 1.0:
                sys.stderr.write("\n")
            sys.stderr.flush()

    return update


def _seed(text: str) -> int:
    """``--seed``: an integer >= 0 (numpy's seed sequences take no negative entropy) and
    < 2**32 (:data:`hrc.experiments.framework.MAX_SEED`: the experiments derive seeds from it
    for fits that take them below 2**63)."""
    from hrc.experiments.framework import MAX_SEED

    try:
        seed = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}") from None
    if seed < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {seed}")
    if seed > MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected an integer < 2**32 (at most {MAX_SEED}), got {seed}")
    return seed


def _reproduce(args: argparse.Namespace) -> int:
    from hrc import HrcError
    from hrc.experiments import EXPERIMENTS, run_experiment
    from hrc.experiments.framework import output_folder, real_data_path

    names = args.names or list(EXPERIMENTS)
    unknown = [n for n in names if n not in EXPERIMENTS]
    if unknown:
        print(
            f"hrc reproduce: unknown experiment(s) {', '.join(unknown)}; "
            f"expected any of: {', '.join(EXPERIMENTS)}",
            file=sys.stderr,
        )
        return 2
    # Every selected experiment's setup, before the first one runs (and before anything is
    # written): a wrong HRC_REAL_DATA, or a file in the way of OUT/NAME, failed only after
    # the experiments before it (or the experiment itself) had run.
    for name in names:
        try:
            real_data_path(name)
        except HrcError as err:
            print(f"hrc reproduce: {name}: {err}", file=sys.stderr)
            return 2
    out = Path(args.out)
    try:  # before the first experiment, not after its minutes of work
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".hrc-write-test-{os.getpid()}"
        probe.touch()
        probe.unlink()
    except OSError as err:
        print(f"hrc reproduce: cannot write the output folder {out}: {err.strerror or err}", file=sys.stderr)
        return 2
    for name in names:
        try:
            output_folder(out, name)
        except OSError as err:
            print(f"hrc reproduce: cannot write the output folder {out / name}: {err.strerror or err}"
                  f"{f' ({err.filename})' if err.filename else ''}", file=sys.stderr)
            return 2
    failed = []
    for i, name in enumerate(names, 1):
        print(f"[{i}/{len(names)}] {name}", file=sys.stderr)
        try:
            results = run_experiment(
                name, out, seed=args.seed, quick=args.quick, progress=_progress_bar(name)
            )
        except (ImportError, OSError, HrcError) as err:
            # reported, and the remaining experiments still run; the exit status says it (1)
            print(f"  {name}: {err}", file=sys.stderr)
            failed.append(name)
            continue
        print(f"  {name}: {results['seconds']:.1f} s -> {out / name / 'report.md'}", file=sys.stderr)
    if failed:
        print(f"hrc reproduce: failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of the ``hrc`` command."""
    from hrc import __version__

    parser = argparse.ArgumentParser(prog="hrc", description="Safe and efficient human-robot collaboration.")
    parser.add_argument("--version", action="version", version=f"hrc {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    rep = sub.add_parser(
        "reproduce", help="rerun the dissertation's experiments in simulation",
        description="Rerun the dissertation's experiments in simulation; each writes DIR/NAME/results.json, "
                    "report.md and its figures.",
        epilog="HRC_REAL_DATA: the folder holding human_motion/ (the real recordings read by\n"
               "long-term and short-term). Unset: those rows are not run. Set to a folder that\n"
               "is not there, or that lacks the recordings: an error.\n\n"
               "exit status: 0 every experiment ran; 2 a usage or setup error, found before\n"
               "any experiment runs (unknown name, bad seed, an output folder DIR/NAME that\n"
               "cannot be written, a wrong HRC_REAL_DATA); 1 an experiment failed while it\n"
               "ran (reported as NAME: message; the others still run).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    rep.add_argument("names", nargs="*", metavar="NAME", help="experiments to run (default: all)")
    rep.add_argument("--quick", action="store_true", help="reduced runs, each under 30 s")
    rep.add_argument("--out", default="results", metavar="DIR", help="output folder (default: results)")
    rep.add_argument("--seed", type=_seed, default=0, metavar="N", help="random seed, an integer in [0, 2**32) (default: 0)")
    rep.set_defaults(func=_reproduce)
    lst = sub.add_parser("list", help="list the experiments")
    lst.set_defaults(func=lambda args: print("\n".join(__import__("hrc.experiments", fromlist=["EXPERIMENTS"]).EXPERIMENTS)) or 0)
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
