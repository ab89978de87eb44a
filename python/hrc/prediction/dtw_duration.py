"""DTW-based duration estimate (ref. [60]) on hrc's open-end DTW.

The reference template is the mean training trajectory (positions relative to the start,
resampled to the mean duration). The observed prefix, relative to its start, is aligned to the
template with open-end DTW (:func:`hrc.oedtw`); with the end index ``j*`` at template time
``τ*``, the duration estimate is ``T_ref · t_k/τ*`` ("proportionally manipulating the alignment
time"), and the predicted path is the rest of the template, time-scaled by the same ratio and
shifted to the current position.
"""

from __future__ import annotations

import numpy as np

from hrc._core import oedtw


class DtwDuration:
    """Template from training trials ``[(t, x), …]`` sampled every ``dt`` s."""

    def __init__(self, trials: list[tuple[np.ndarray, np.ndarray]], dt: float) -> None:
        T = float(np.mean([t[-1] for t, _ in trials]))
        n = int(round(T / dt)) + 1
        u = np.linspace(0.0, 1.0, n)
        rel = [np.array([np.interp(u * t[-1], t, x[:, a] - x[0, a]) for a in range(3)]).T for t, x in trials]
        self.template = np.mean(rel, axis=0)
        self.times = u * T
        self.duration = T

    def predict(self, t: np.ndarray, x: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, float]:
        res = oedtw(x - x[0], self.template, step_pattern="symmetric2")
        j = max(int(res.end), 1)
        ratio = t[-1] / self.times[j] if self.times[j] > 0 else 1.0
        T = self.duration * ratio
        rest = self.template[j:] - self.template[j] + x[-1]
        rt = t[-1] + (self.times[j:] - self.times[j]) * ratio
        times = np.arange(t[-1] + dt, max(T, t[-1] + dt) + 1e-12, dt)
        pos = np.array([np.interp(times, rt, rest[:, a]) for a in range(3)]).T
        return times, pos, T
