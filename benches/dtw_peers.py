"""hrc's DTW and plan inference against dtw-python and dtaidistance, measured in the same run.

Run: ``python benches/dtw_peers.py`` (needs the 'test' extra). Prints one row per case: our
time through Python, the peer's time, and the ratio peer / ours (above 1: hrc is faster), with
the issue's budget. Times are the best of several repeats (per call), which is the least
noisy estimate on a shared machine.
"""

from __future__ import annotations

import os
import timeit

import numpy as np

import hrc


def best_time(fn, number: int, repeat: int = 7) -> float:
    """Seconds per call: the best of ``repeat`` runs of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def row(case: str, ours: float, peer_name: str, peer: float | None, budget: float | None) -> None:
    ratio = f"{peer / ours:8.1f}x" if peer else "      —"
    peer_s = f"{peer * 1e6:10.2f}" if peer else "         —"
    budget_s = f"{budget * 1e6:7.1f}" if budget else "      —"
    flag = "" if budget is None else ("  ok" if ours <= budget else "  OVER BUDGET")
    print(f"{case:<44} {ours * 1e6:10.2f} {peer_name:<28} {peer_s} {ratio} {budget_s}{flag}")


def main() -> None:
    import dtw as dtwpy
    from dtaidistance import dtw as dtai

    rng = np.random.default_rng(0)
    q, r = rng.random(100), rng.random(400)
    ql = rng.integers(0, 9, size=20)
    rl = rng.integers(0, 9, size=12)
    lm = (ql[:, None] != rl[None, :]).astype(float)

    print(f"machine: {os.cpu_count()} cores; times in microseconds per call")
    print(f"{'case':<44} {'hrc':>10} {'peer':<28} {'peer':>10} {'ratio':>9} {'budget':>7}")

    ours = best_time(lambda: hrc.oedtw(q, r), 200)
    peer = best_time(lambda: dtwpy.dtw(q, r, open_end=True, distance_only=True), 20)
    row("OE-DTW float 100x400 symmetric2", ours, "dtw-python open_end", peer, 40e-6)

    ours_s1 = best_time(lambda: hrc.dtw(q, r, step_pattern="symmetric1"), 200)
    peer_s1 = best_time(lambda: dtai.distance_fast(q, r, use_pruning=False), 200)
    # dtaidistance returns sqrt of the summed squared differences; the work is the same grid.
    row("DTW float 100x400 symmetric1 (closed)", ours_s1, "dtaidistance distance_fast", peer_s1, None)

    ours_c = best_time(lambda: hrc.oedtw(ql, rl, metric="mismatch"), 5000)
    peer_c = best_time(lambda: dtwpy.dtw(lm, open_end=True, distance_only=True), 200)
    row("OE-DTW labels 20x12 symmetric2", ours_c, "dtw-python (cost matrix)", peer_c, 1.5e-6)

    stream = hrc.OpenEndDtw(r)
    xs = iter(np.tile(q, 10_000).tolist())

    def push():
        try:
            stream.push(next(xs))
        except StopIteration:
            pass

    ours_p = best_time(push, 2000)
    row("stream push, reference 400 (Python)", ours_p, "—", None, None)

    plans = {f"plan{g}": [int((i * (g + 1) + g) % 11) for i in range(20)] for g in range(6)}
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(plans), beta=10.0)
    labels = iter(np.tile(np.arange(11), 100_000).tolist())
    ours_u = best_time(lambda: rec.update(next(labels)), 5000)
    row("PlanRecognizer.update, 6 plans x 20", ours_u, "—", None, 2e-6)


if __name__ == "__main__":
    main()
