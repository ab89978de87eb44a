"""The whole recognition step per frame (LSTM step, Bayes update, recognizer update) through
Python, budget <= 0.3 ms on the CPU (the book: about 3 ms), with its parts and a peer.

Peer: the same LSTM step run by torch (``nn.LSTM`` + ``nn.Linear`` on a (1, 1, 45) input with
the carried state), the obvious way to run the network online; measured in the same run.

    python benches/recognition_peers.py
"""

from __future__ import annotations

import time

import numpy as np
import torch

from hrc.recognition import Pipeline, TrajectoryTypeClassifier, sequence_features
from hrc.sim.desktop_task import TRAJECTORY_TYPES, plans
from hrc.sim.human import Subject, simulate_trial

BUDGET_MS = 0.3


def best_of(fn, repeats: int = 5) -> float:
    """Best wall time of ``fn`` over ``repeats`` runs (s)."""
    out = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out = min(out, time.perf_counter() - t0)
    return out


def main() -> None:
    torch.set_num_threads(1)
    rng = np.random.default_rng(0)
    names = list(plans())
    trials = [simulate_trial(p, Subject("bench"), rng) for p in names[:2]]
    xs, ys = zip(*(tr.training_pair() for tr in trials))
    clf = TrajectoryTypeClassifier(TRAJECTORY_TYPES, seed=0)
    clf.fit(xs, ys, epochs=1)  # timing does not depend on the weights' quality
    tr = trials[0]
    n = len(tr)
    pipe = Pipeline.desktop_task(clf)

    def whole():
        pipe.reset()
        for k in range(n):
            pipe.step(tr.keypoints[k], tr.hand[k], tr.t[k], tr.objects[k])

    feats, valid = sequence_features(tr.keypoints, tr.hand, tr.t)

    def lstm_numpy():
        clf.reset()
        for x in feats:
            clf.step(x)

    _, net = clf._module()
    net = net.float()
    xt = torch.from_numpy(((feats - clf.mean) / clf.std).astype(np.float32))

    def lstm_torch():
        state = None
        with torch.no_grad():
            for k in range(xt.shape[0]):
                y, state = net.lstm(xt[k].view(1, 1, -1), state)
                torch.softmax(net.fc(y[0, 0]), dim=-1)

    labels = np.argmax(clf.predict_proba(feats), axis=1)
    hands, objs = tr.hand[valid], tr.objects[valid]

    def bayes():
        pipe.estimator.reset()
        for k in range(len(labels)):
            pipe.estimator.update(int(labels[k]), hands[k], objs[k], dt=1 / 30)

    actions = np.random.default_rng(1).integers(0, 28, len(labels))

    def recognizer():
        pipe.recognizer.reset()
        for a in actions:
            pipe.recognizer.update(int(a))

    # The debouncing the Table 3.2 run typically chooses (confidence gates, 1 s window).
    gated = Pipeline.desktop_task(clf, min_type_probability=0.8, window=30,
                                  lookahead_window=3, off_library="drop")

    def whole_gated():
        gated.reset()
        for k in range(n):
            gated.step(tr.keypoints[k], tr.hand[k], tr.t[k], tr.objects[k])

    whole()  # warm up
    whole_gated()
    t_whole = best_of(whole) / n
    t_gated = best_of(whole_gated) / n
    t_np = best_of(lstm_numpy) / len(feats)
    t_torch = best_of(lstm_torch, 3) / len(feats)
    t_bayes = best_of(bayes) / len(labels)
    t_rec = best_of(recognizer) / len(actions)
    us = 1e6
    print(f"frames per run: {n} ({len(feats)} valid), 1 thread")
    print(f"whole Pipeline.step per frame: {t_whole * us:8.1f} us   budget {BUDGET_MS * 1e3:.0f} us"
          f"   {'within' if t_whole * 1e3 <= BUDGET_MS else 'OVER'} budget")
    print(f"  with the Table 3.2 gates:     {t_gated * us:8.1f} us   "
          f"{'within' if t_gated * 1e3 <= BUDGET_MS else 'OVER'} budget")
    print(f"  LSTM step (ours, numpy):      {t_np * us:8.1f} us")
    print(f"  LSTM step (peer, torch):      {t_torch * us:8.1f} us   peer/ours = "
          f"{t_torch / t_np:.1f}x")
    print(f"  Bayes target update:          {t_bayes * us:8.1f} us")
    print(f"  PlanRecognizer.update (every frame): {t_rec * us:8.1f} us")


if __name__ == "__main__":
    main()
