"""RLS-PAA and the short-term predictor step against numpy peers, timed in the same run.

Peers: the structured update written in numpy (P only, n_f × n_f) and the dense formula
(4.6)–(4.7) with the full 369 × 369 gain; for the MSEE step, the Kronecker form in numpy and
(4.10)–(4.11) in dense numpy.
Budgets (issue 3): one update ≤ 5 µs through Python; a predictor step (network forward + RLS-PAA
+ MSEE) ≤ 100 µs.

Run: python benches/rls_peers.py
"""

from __future__ import annotations

import time

import numpy as np

import hrc

N_F, N_OUT = 41, 9


def timeit(fn, repeat: int) -> float:
    """Best-of-5 mean seconds per call."""
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def main() -> None:
    rng = np.random.default_rng(0)
    phis = np.maximum(rng.normal(size=(64, N_F)), 0.0)
    phis[:, -1] = 1.0
    target = rng.normal(size=N_OUT) * 0.01

    rls = hrc.RlsPaa(N_F, N_OUT)
    it = iter(range(10**9))
    ours = timeit(lambda: rls.update(phis[next(it) % 64], target), 20000)

    P = 1000.0 * np.eye(N_F)
    theta = np.zeros((N_OUT, N_F))

    def structured():
        nonlocal P, theta
        phi = phis[next(it) % 64]
        pphi = P @ phi
        denom = 0.998 + phi @ pphi
        g = pphi / denom
        theta = theta + np.outer(target - theta @ phi, g)
        P = (P - np.outer(pphi, pphi) / denom) / 0.998

    peer_s = timeit(structured, 5000)

    n = N_F * N_OUT
    F = 1000.0 * np.eye(n)
    th = np.zeros(n)

    def dense():
        nonlocal F, th
        phi = phis[next(it) % 64]
        Phi = np.kron(np.eye(N_OUT), phi[None, :])
        S = 0.998 * np.eye(N_OUT) + Phi @ F @ Phi.T
        FP = F @ Phi.T
        th = th + FP @ np.linalg.solve(S, target - Phi @ th)
        F = (F - FP @ np.linalg.solve(S, FP.T)) / 0.998

    peer_d = timeit(dense, 50)
    print(f"RLS-PAA update (n_f={N_F}, n_out={N_OUT}, 369 parameters)")
    print(f"  hrc.RlsPaa.update       {ours * 1e6:9.2f} us")
    print(f"  numpy structured (P)    {peer_s * 1e6:9.2f} us   ratio {peer_s / ours:7.1f}x")
    print(f"  numpy dense 369x369 F   {peer_d * 1e6:9.2f} us   ratio {peer_d / ours:7.1f}x")

    # MSEE step: ours (fused, Rust) against (4.10)-(4.11) in dense numpy
    msee = hrc.MseePropagator(N_F, N_OUT)
    V = 1e-4 * np.eye(N_OUT)

    def ours_msee():
        k = next(it) % 64
        rls.update(phis[k], target)
        msee.propagate_predict(rls, phis[k], V, phis[(k + 3) % 64])

    t_msee = timeit(ours_msee, 2000)
    X = np.zeros((n, n))
    E = np.zeros(n)

    def dense_msee():
        nonlocal X, E
        k = next(it) % 64
        phi = phis[k]
        Phi = np.kron(np.eye(N_OUT), phi[None, :])
        K = np.kron(np.eye(N_OUT), rls.gain @ phi[:, None]) / (0.998 + phi @ rls.gain @ phi)
        d = rng.normal(size=n) * 1e-3
        KPhi = K @ Phi
        Xx = Phi @ X @ Phi.T + V
        E = E - KPhi @ E + d
        X = X - KPhi @ X - X @ KPhi.T + K @ Xx @ K.T + np.outer(E, d) + np.outer(d, E) - np.outer(d, d)
        phn = np.kron(np.eye(N_OUT), phis[(k + 3) % 64][None, :])
        return phn @ X @ phn.T

    t_dense_msee = timeit(dense_msee, 20)
    kron = hrc.KroneckerMsee(N_F, N_OUT)

    def ours_kron():
        k = next(it) % 64
        rls.update(phis[k], target)
        kron.propagate_predict(rls, phis[k], V, phis[(k + 3) % 64])

    t_kron = timeit(ours_kron, 5000)
    Q = np.zeros((N_F, N_F))
    Ek = np.zeros((N_OUT, N_F))
    hist = [np.zeros((N_OUT, N_F))] * 10

    def numpy_kron():
        # the same Kronecker form in numpy: Q' = AQAᵀ + ggᵀ, E' = E − (ΦE) gᵀ + δ
        nonlocal Q, Ek, hist
        k = next(it) % 64
        phi, phn = phis[k], phis[(k + 3) % 64]
        rls.update(phi, target)
        g = rls.last_gain_vector
        hist = hist[1:] + [rls.last_dtheta]
        d = np.mean(hist, axis=0)
        pe = Ek @ phi
        used = (phi @ Q @ phi) * V + np.outer(pe, pe)
        Ek = Ek - np.outer(pe, g) + d
        qp = Q @ phi
        Q = Q - np.outer(g, qp) - np.outer(qp, g) + (phi @ qp + 1.0) * np.outer(g, g)
        pn = Ek @ phn
        return used, (phn @ Q @ phn) * V + np.outer(pn, pn)

    t_numpy_kron = timeit(numpy_kron, 2000)
    print("MSEE step (4.8)-(4.11), update + propagate + next prediction covariance")
    print(f"  hrc KroneckerMsee (V ⊗ Q + EEᵀ, O(n_f^2))  {t_kron * 1e6:9.2f} us")
    print(f"  numpy, same Kronecker form                  {t_numpy_kron * 1e6:9.2f} us   ratio {t_numpy_kron / t_kron:7.1f}x")
    print(f"  hrc MseePropagator (blocks, O(n^2))         {t_msee * 1e6:9.2f} us")
    print(f"  numpy dense (O(n^3))                        {t_dense_msee * 1e6:9.2f} us   ratio {t_dense_msee / t_msee:7.1f}x (vs blocks), {t_dense_msee / t_kron:7.1f}x (vs Kronecker)")

    try:
        import torch
    except ImportError:
        print("torch not installed: predictor step skipped")
        return
    torch.set_num_threads(1)
    from hrc.prediction import SemiAdaptableNet, ShortTermPredictor

    traj = np.cumsum(rng.normal(size=(400, 3)) * 0.01, axis=0)
    net = SemiAdaptableNet.fit([traj], epochs=1)
    pred = ShortTermPredictor(net)
    pos = iter(range(10**9))
    t_step = timeit(lambda: pred.step(traj[next(pos) % 400], 0), 1000)
    blocks = ShortTermPredictor(net, msee="blocks")
    t_blocks = timeit(lambda: blocks.step(traj[next(pos) % 400], 0), 500)
    off = ShortTermPredictor(net, adapt=False)
    t_off = timeit(lambda: off.step(traj[next(pos) % 400], 0), 1000)

    s = torch.from_numpy(net.inputs(traj[[3, 2, 1]], 0))

    def torch_forward():
        with torch.no_grad():
            net(s)

    t_torch = timeit(torch_forward, 2000)
    print("Predictor step (features + RLS-PAA + MSEE + covariance)")
    print(f"  ShortTermPredictor.step            {t_step * 1e6:9.2f} us")
    print(f"  ShortTermPredictor.step msee=blocks {t_blocks * 1e6:8.2f} us")
    print(f"  ShortTermPredictor.step adapt=False {t_off * 1e6:8.2f} us")
    print(f"  peer: one torch forward pass alone {t_torch * 1e6:9.2f} us")


if __name__ == "__main__":
    main()
