"""Short-term prediction of the hand (ch. 4): the semi-adaptable network, its online
last-layer adaptation by RLS-PAA with MSEE propagation (Algorithm 2), and the baselines.

Readings of the dissertation, beyond those documented in :mod:`hrc._core` (``RlsPaa``):

* **Input and output coordinates (4.2).** ``s_k = [x*(k), a, 1]`` holds the past ``N``
  positions in the world frame. The network is fed the same information after a fixed
  invertible linear map, ``[p(k), p(k−1) − p(k), …, p(k−N+1) − p(k)]``, standardized with the
  training statistics; the first layer is linear, so this changes the conditioning of
  training, not the functions the network can represent. By default the output is the
  future positions relative to ``p(k)``: ``x(k+1) = 1_M ⊗ p(k) + Φ_k θ`` (a fixed skip
  connection, not in (4.3)), so RLS-PAA adapts ``θ`` on the displacement
  ``x(k+1) − 1_M ⊗ p(k)``; a network trained on a part of the workspace then carries over
  to the rest of it. ``output="position"`` is (4.3) as written, ``x(k+1) = Φ_k θ``: the
  last layer gives world-frame positions (its targets centred and scaled by an affine map
  folded back into ``θ``), and the network has to learn the identity part of the motion
  itself (``hrc reproduce short-term`` runs Table 4.2 with it, as the paper did).
* **Features.** ``φ = [max(0, U s_k), 1]`` (``n_h + 1 = 41``): the constant 1 inside ``s_k``
  is the hidden layer's bias, the trailing 1 is the last layer's bias, as in §4.4.3 (369 = 9·41
  adapted parameters).
* **Var(w) (4.8).** Algorithm 2 lists it as a variable but gives no estimator. Here it is the
  exponentially weighted mean (factor ``noise_memory``) of ``e eᵀ − Φ X_θ̃θ̃ Φᵀ`` with its
  eigenvalues floored at ``noise_floor`` (:class:`hrc.NoiseEstimator`), where ``e`` is the
  error of the prediction actually issued M steps earlier, ``x̃(k+1−M|k−M)`` of (4.5) (made
  with θ̂_{k−M}), and ``Φ X_θ̃θ̃ Φᵀ`` the parameter part of (4.8) issued with it: by (4.8) that
  error's second moment is exactly ``Φ_{k−M} X_θ̃θ̃(k−M) Φ_{k−M}ᵀ + Var(w)``. (The error
  recomputed with the current θ̂ at update time, which drives (4.6), has already seen M − 1
  more updates and understates the issued error.) Before the first measurement the estimate
  is ``σ̂² I`` with ``σ̂²`` the mean squared residual of the offline fit on its training
  windows (§4.3.1), the one estimate of the noise of (4.1) there is at that point (Algorithm 2
  gives no initial Var(w)); the EWMA then forgets it at the rate ``noise_memory``. An
  in-sample residual understates the out-of-sample error (on CMU by 2.5×, on a motion the
  network never saw by 20×), so where a held-out stream exists ``noise_init`` should be the
  (3M × 3M) second moment of the offline network's errors on it (``hrc reproduce
  short-term`` does that with its validation stream).
* **Trial start.** Until a trial has N samples the past window is padded with its first
  sample, so that a prediction is issued from the first sample on. A padded window is not a
  sample of (4.1) (it shows a hand at rest, whatever the hand does), so the delayed update
  skips it: neither (4.6)–(4.7) nor Var(w) sees its error, for RLS-PAA and the identifier
  alike. (Adapting on them pulled the model towards a standing start at every trial: on the
  TV data it made RLS-PAA worse than its offline network.)
* **Initial gain.** ``init_gain`` defaults to Algorithm 2's 1000, but the meaning of
  ``F₀ = δ I`` depends on the scale of the features (the gain's dynamics depend on φ alone):
  with these O(1) ReLU features δ = 1000 is unregularized least squares on nearly collinear
  features and overfits its first samples; ``hrc reproduce short-term`` therefore chooses δ on
  a validation stream and reports δ = 1000 beside it.
* **Trace guard.** :class:`hrc.RlsPaa` bounds tr P against wind-up, by default at the
  initial trace ``n_f·δ``. With forgetting, the steady state of (4.7), P ≈ (1 − λ1)
  E[φφᵀ]⁻¹, does not depend on F₀, so for a small δ that bound binds at every step and turns
  (4.7) into a constant-trace algorithm whose level δ sets, and λ1 stops mattering (an
  independent review found exactly this in ``hrc reproduce short-term``, where δ is chosen
  on validation). The predictor therefore puts the guard at the trace of Algorithm 2's
  F₀ = 1000 I for every δ (``max_trace``): δ is then only the initial gain of (4.7), and the
  guard acts only where it is meant to, on directions the data stop exciting.
* **Identifier-based baseline [78].** Plain per-sample gradient descent (SGD, no momentum) on
  every weight, on the same delayed (input, measured future) pairs as RLS-PAA.
* **MSEE form (4.8)–(4.11): the default reading, ``msee="rls"``.** The literal propagation,
  δθ (the mean of the last n_w parameter changes) standing in for the true drift Δθ inside
  (4.10)–(4.11), fails on real data (``hrc reproduce short-term``, calibration section):
  the changes dθ = K e of RLS are mostly estimation noise, whose expectation is zero, so
  (4.10) integrates noise into a rank-one bias (ΦE[θ̃])(ΦE[θ̃])ᵀ pointing where the data do
  not excite the features, and subtracting it inside the Var(w) estimate drives Var(w) to
  its floor (coverage 0.08 on CMU_cross). The sound reading treats the drift of (4.9) as
  the zero-mean random walk that forgetting already models: with Δθ zero mean, (4.10) gives
  E[θ̃] = 0, and (4.11) becomes the Joseph form plus Cov(Δθ). Started from
  ``X_θ̃θ̃(0) = Var(w) ⊗ F₀`` (F₀ read as the prior covariance of θ̃ in units of the noise
  variance, the RLS interpretation of the gain), the Joseph form with λ1 = 1 is exactly
  ``X_θ̃θ̃ = Var(w) ⊗ P`` at every step (``P'= A P Aᵀ + g gᵀ``, ``A = I − gφᵀ``); with
  λ1 < 1, P's inflation by 1/λ1 is the Cov(Δθ) of the random walk forgetting assumes (P⁻¹
  is the exponentially weighted information, ``P'⁻¹ = λ1 P⁻¹ + φφᵀ``). So (4.8) reads
  ``X_x̃x̃(k+1|k) = (1 + φ_kᵀ P φ_k) Var(w)``, the classical RLS predictive MSEE, with P
  the current gain (after the last delayed update). Var(w) is then the EWMA of the
  normalized issued errors ``e eᵀ / (1 + φᵀPφ)`` (P as at issue time): unbiased under
  (4.8), and a scalar normalization cannot push Var(w) to its floor the way the matrix
  subtraction does. Cost O(n_f²) per step (one quadratic form). The trace guard of P
  (:class:`hrc.RlsPaa`) bounds the parameter part too.
  The literal reading is kept: ``msee="kronecker"`` keeps ``X_θ̃θ̃ = Var(w) ⊗ Q +
  E[θ̃]E[θ̃]ᵀ`` with Q, E propagated by (4.10)–(4.11) from Algorithm 2's ``X_θ̃θ̃ = 0``
  (:class:`hrc.KroneckerMsee`; exact when Var(w) is constant) and Var(w) from
  ``e eᵀ − Φ X_θ̃θ̃ Φᵀ``; ``msee="blocks"`` (:class:`hrc.MseePropagator`) instead feeds each
  step's estimate into (4.11) as if the noise variance itself changed with time
  (O((3M·n_f)²) per step).
* **Evaluation with the offline network alone** (``adapt=False``): no update, ``X_θ̃θ̃ = 0``;
  the covariance is the Var(w) estimate from the errors, so it is still calibrated.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING, Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

from hrc import (HrcError, InvalidArgumentError, KroneckerMsee, MseePropagator, NoiseEstimator, NumericalError,
                 RlsPaa, ShapeError)
from hrc._arrays import MAX_COORDINATE, check_magnitude, count, flag, integer, reject_bool
from hrc._arrays import setting as _setting
from hrc._arrays import real_array as _real_array
from hrc._extras import require

#: Algorithm 2's initial gain δ (F₀ = δ I): the predictor's default, and ``n_f`` times it its
#: trace guard.
PAPER_INIT_GAIN = 1000.0

#: The largest action label accepted in magnitude (labels are small integers).
MAX_ACTION = 1e6

if TYPE_CHECKING:  # the checker reads torch's own types; at run time it is an optional extra
    import torch
    from torch import nn
else:
    torch = require("torch")
    nn = torch.nn


def _check_coordinates(p: np.ndarray, what: str) -> None:
    if not np.all(np.isfinite(p)):
        raise InvalidArgumentError(f"{what}: positions must be finite")
    check_magnitude(p, MAX_COORDINATE, what, "m")


def _check_net(net: Any) -> None:
    if not isinstance(net, SemiAdaptableNet):
        raise HrcError(f"net: expected a trained hrc.prediction.SemiAdaptableNet, got {type(net).__name__}")


def _check_action(action: Any, what: str = "action") -> float:
    # the per-step fast path (a Python bool is an int, but not an action label)
    if isinstance(action, (int, float, np.integer, np.floating)) and not isinstance(action, bool):
        a = float(action)
        if abs(a) <= MAX_ACTION:  # False for NaN too
            return a
    reject_bool(action, what, "a number (the action label)")
    arr = _real_array(action, what)
    if arr.shape != ():
        raise ShapeError(f"{what}: expected one number, got shape {arr.shape}")
    if not (np.isfinite(arr) and abs(arr) <= MAX_ACTION):
        raise InvalidArgumentError(f"{what} must be finite and at most {MAX_ACTION:g} in magnitude, got {action}")
    return float(arr)


def _check_positions(p: npt.ArrayLike, what: str) -> np.ndarray:
    p = _real_array(p, what)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ShapeError(f"{what}: expected a (T, 3) array of positions, got shape {p.shape}")
    _check_coordinates(p, what)
    return p


def _encode(past: np.ndarray) -> np.ndarray:
    """``past`` (..., N, 3), newest first -> [p(k), p(k−i) − p(k)] (..., 3N)."""
    rel = past.copy()
    rel[..., 1:, :] -= past[..., :1, :]
    return rel.reshape(*past.shape[:-2], -1)


#: The longest window :func:`windows` accepts: its empty result (0, N, 3) must be an array
#: numpy can describe (N · 3 · 8 bytes below 2**63).
MAX_WINDOW_SAMPLES = np.iinfo(np.intp).max // 24


def windows(traj: np.ndarray, past: int, future: int) -> tuple[np.ndarray, np.ndarray]:
    """All (past, future) windows of a trajectory: ``past`` (K, N, 3) newest first and
    ``future`` (K, M, 3), for every k with ``N − 1 ≤ k ≤ T − 1 − M`` (none, K = 0, for a
    trajectory shorter than N + M).

    Parameters
    ----------
    traj
        (T, 3) positions (m), oldest first.
    past, future
        N and M, integers >= 1.

    Returns
    -------
    past, future
        (K, N, 3) and (K, M, 3) float64 windows, ``K = max(0, T − N − M + 1)``:
        ``past[k, i] = traj[k + N − 1 − i]``, ``future[k, j] = traj[k + N + j]``.

    Raises
    ------
    hrc.ShapeError
        ``traj`` not real numbers or not of shape (T, 3).
    hrc.InvalidArgumentError
        Positions not finite or beyond ``MAX_COORDINATE`` m; ``past`` (N) or ``future`` (M)
        not an integer in [1, :data:`MAX_WINDOW_SAMPLES`] (a bool, 2.5 or text is refused,
        not truncated).
    """
    traj = _check_positions(traj, "trajectory")
    past, future = count(past, "past", 1), count(future, "future", 1)
    for v, name in ((past, "past"), (future, "future")):
        if v > MAX_WINDOW_SAMPLES:  # np.zeros((0, N, 3)) raised numpy's "array is too big"
            raise InvalidArgumentError(f"{name}: expected at most {MAX_WINDOW_SAMPLES} samples per window, got {v}")
    t = traj.shape[0]
    ks = np.arange(past - 1, t - future)
    if ks.size == 0:
        return np.zeros((0, past, 3)), np.zeros((0, future, 3))
    p = np.stack([traj[ks - i] for i in range(past)], axis=1)
    f = np.stack([traj[ks + 1 + j] for j in range(future)], axis=1)
    return p, f


class SemiAdaptableNet(nn.Module):
    """The network (4.2): ``s_k`` (3N + 2) -> ReLU hidden layer (n_h = 40) -> 3M outputs.

    Parameters
    ----------
    past, future
        N and M (§4.4.3: both 3).
    hidden
        n_h (40).
    output
        ``"displacement"`` (default): the last layer gives the future positions relative to
        ``p(k)``, ``x(k+1) = 1_M ⊗ p(k) + Φ_k θ`` (a fixed skip connection; module notes).
        ``"position"``: the last layer gives the future positions themselves in the world
        frame, ``x(k+1) = Φ_k θ``, as (4.3) and §4.4.3 write the model.

    Raises
    ------
    hrc.InvalidArgumentError
        ``past``, ``future`` not integers in [1, ``MAX_WINDOW``] or ``hidden`` not one in
        [1, ``MAX_HIDDEN``] (2.5 is not truncated; a bool is not read as 0 or 1).
    hrc.UnknownNameError
        An unknown ``output``.
    """

    OUTPUTS = ("displacement", "position")
    #: The widest hidden layer accepted (a larger one is a typo, not a network to allocate).
    MAX_HIDDEN = 1 << 16
    #: The most past (N) and future (M) samples accepted: 85 times the book's 3, and with
    #: MAX_HIDDEN neurons both layers stay within 2**27 float64 (1 GiB). Beyond, the
    #: network failed inside torch (TypeError, RuntimeError of its allocator).
    MAX_WINDOW = 256

    # Buffers made by register_buffer in __init__ (declared so they read as tensors, not as
    # nn.Module.__getattr__'s Tensor | Module).
    in_mean: torch.Tensor
    in_std: torch.Tensor
    out_scale: torch.Tensor
    relative: torch.Tensor
    out_offset: torch.Tensor
    residual_var: torch.Tensor

    def __init__(self, past: int = 3, future: int = 3, hidden: int = 40, output: str = "displacement") -> None:
        super().__init__()
        past = integer(past, "past", 1, self.MAX_WINDOW)
        future = integer(future, "future", 1, self.MAX_WINDOW)
        hidden = integer(hidden, "hidden", 1, self.MAX_HIDDEN)
        if output not in self.OUTPUTS:
            from hrc import UnknownNameError

            raise UnknownNameError(f"unknown output '{output}'; expected one of: {', '.join(self.OUTPUTS)}")
        self.past, self.future, self.hidden = past, future, hidden
        self.hidden_layer = nn.Linear(3 * past + 2, hidden, bias=False)  # the 1 in s_k is the bias
        self.out = nn.Linear(hidden, 3 * future)
        self.register_buffer("in_mean", torch.zeros(3 * past, dtype=torch.float64))
        self.register_buffer("in_std", torch.ones(3 * past, dtype=torch.float64))
        self.register_buffer("out_scale", torch.ones((), dtype=torch.float64))
        # 1: outputs relative to p(k) (the skip connection); 0: world-frame positions
        self.register_buffer("relative", torch.full((), float(output == "displacement"), dtype=torch.float64))
        # the training targets' mean (m), taken out before scaling: zero for displacements
        self.register_buffer("out_offset", torch.zeros(3 * future, dtype=torch.float64))
        # mean squared training residual per output (m²), set by fit: the prior of Var(w)
        self.register_buffer("residual_var", torch.full((), 1e-4, dtype=torch.float64))
        self.double()

    # -- inputs --------------------------------------------------------------------------
    def inputs(self, past: npt.ArrayLike, action: npt.ArrayLike) -> np.ndarray:
        """``s_k`` (..., 3N + 2) from past positions (..., N, 3), newest first, and the action
        labels (one number, or one per window: broadcast to ``past.shape[:-2]``).

        Parameters
        ----------
        past
            (..., N, 3) past positions (m), newest first.
        action
            The action label a of (4.2): one number, or an array broadcastable to the windows
            ``past.shape[:-2]``.

        Returns
        -------
        numpy.ndarray
            (..., 3N + 2) float64: the encoded window ``[p(k), p(k−i) − p(k)]`` standardized
            with the training statistics (module notes), then ``a`` and the constant 1.

        Raises
        ------
        hrc.ShapeError
            ``past`` or ``action`` not real numbers (complex, text, ragged or masked values;
            bools as labels), ``past`` not of shape (..., N, 3), ``action`` not broadcastable
            to its windows.
        hrc.InvalidArgumentError
            Positions not finite or beyond ``MAX_COORDINATE`` m; labels not finite or beyond
            ``MAX_ACTION`` in magnitude.
        """
        p = _real_array(past, "past")
        if p.ndim < 2 or p.shape[-2:] != (self.past, 3):
            raise ShapeError(f"past: expected shape (..., {self.past}, 3), {self.past} positions (m) per window, "
                             f"newest first, got {p.shape}")
        _check_coordinates(p, "past")
        reject_bool(action, "action", "numbers (the action labels)")
        a = _real_array(action, "action")
        if not (np.all(np.isfinite(a)) and np.all(np.abs(a) <= MAX_ACTION)):
            raise InvalidArgumentError(f"action must be finite and at most {MAX_ACTION:g} in magnitude, got {action!r:.60}")
        try:
            np.broadcast_to(a, p.shape[:-2])
        except ValueError:
            raise ShapeError(f"action: expected one label or labels broadcastable to the windows' shape "
                             f"{p.shape[:-2]}, got shape {a.shape}") from None
        return self._inputs(p, a)

    def _inputs(self, past: np.ndarray, action: np.ndarray | float) -> np.ndarray:
        """:meth:`inputs` of checked arguments (the training and per-step paths)."""
        x = (_encode(np.asarray(past, dtype=float)) - self.in_mean.numpy()) / self.in_std.numpy()
        a = np.broadcast_to(np.asarray(action, dtype=float), x.shape[:-1])[..., None]
        return np.concatenate([x, a, np.ones_like(a)], axis=-1)

    def features(self, s: "torch.Tensor") -> "torch.Tensor":
        """``max(0, g(U, s))``, the fixed features of the last layer.

        Parameters
        ----------
        s
            (..., 3N + 2) float64 tensor of inputs ``s_k`` (from :meth:`inputs`).

        Returns
        -------
        torch.Tensor
            (..., n_h) hidden activations (without the last layer's constant 1). Not
            checked: torch's own errors for a wrong shape or dtype.
        """
        return torch.relu(self.hidden_layer(s))

    def forward(self, s: "torch.Tensor") -> "torch.Tensor":
        """Scaled outputs ``(x − r·1 ⊗ p(k) − out_offset) / out_scale`` (…, 3M), r = 1 for
        ``output="displacement"``, 0 for ``"position"``.

        Parameters
        ----------
        s
            (..., 3N + 2) float64 tensor of inputs ``s_k`` (from :meth:`inputs`).

        Returns
        -------
        torch.Tensor
            (..., 3M) scaled outputs, ordered p(k+1)x, p(k+1)y, p(k+1)z, p(k+2)x, …; use
            :meth:`predict` for positions in m. Not checked, as :meth:`features`.
        """
        return self.out(self.features(s))

    @property
    def output(self) -> str:
        """``"displacement"`` or ``"position"`` (the class notes)."""
        return "displacement" if float(self.relative) == 1.0 else "position"

    def origin(self, p: npt.ArrayLike) -> np.ndarray:
        """The skip term's ``p(k)`` for positions ``p`` (..., 3): ``p`` itself for displacement
        outputs, zero for positions.

        Parameters
        ----------
        p
            (..., 3) positions (m).

        Returns
        -------
        numpy.ndarray
            (..., 3) float64: ``p`` (``output="displacement"``) or zeros (``"position"``).

        Raises
        ------
        hrc.ShapeError
            ``p`` not real numbers (complex, text, ragged or masked values) or not of shape
            (..., 3).
        hrc.InvalidArgumentError
            Positions not finite or beyond ``MAX_COORDINATE`` m.
        """
        q = _real_array(p, "p")
        if q.ndim < 1 or q.shape[-1] != 3:
            raise ShapeError(f"p: expected shape (..., 3), positions in m, got {q.shape}")
        _check_coordinates(q, "p")
        return self._origin(q)

    def _origin(self, p: np.ndarray) -> np.ndarray:
        """:meth:`origin` of checked positions."""
        return np.asarray(p, dtype=float) * float(self.relative)

    # -- frozen numpy view for the online loop ---------------------------------------------
    def numpy_layers(self) -> tuple[np.ndarray, np.ndarray]:
        """``U`` (n_h, 3N + 2) and the last layer in metres ``θ`` (3M, n_h + 1) = [W | b]
        (the output offset folded into b).

        Returns
        -------
        U, theta
            float64 copies: ``U`` acts on the standardized inputs of :meth:`inputs`;
            ``θ`` maps ``φ = [max(0, U s), 1]`` to the displacements (or positions) in m.
        """
        u = self.hidden_layer.weight.detach().numpy().copy()
        w = self.out.weight.detach().numpy() * float(self.out_scale)
        b = self.out.bias.detach().numpy() * float(self.out_scale) + self.out_offset.numpy()
        return u, np.concatenate([w, b[:, None]], axis=1)

    def predict(self, past: np.ndarray, action: float) -> np.ndarray:
        """Future positions (M, 3) from past positions (N, 3), newest first.

        Parameters
        ----------
        past
            (N, 3) past positions (m), newest first.
        action
            The action label: one finite number, at most ``MAX_ACTION`` in magnitude.

        Returns
        -------
        numpy.ndarray
            (M, 3) float64 predicted positions ``p(k+1) … p(k+M)`` in m, world frame.

        Raises
        ------
        hrc.ShapeError
            ``past`` not real numbers or not (N, 3); ``action`` not one number (a bool,
            text, an array).
        hrc.InvalidArgumentError
            Positions not finite or beyond ``MAX_COORDINATE`` m; an action label not finite
            or beyond ``MAX_ACTION``.
        """
        past = _check_positions(past, "past")
        if past.shape[0] != self.past:
            raise ShapeError(f"past: expected {self.past} positions (N, 3), got shape {past.shape}")
        action = _check_action(action)
        s = torch.from_numpy(self._inputs(past, action))
        with torch.no_grad():
            d = self(s).numpy() * float(self.out_scale) + self.out_offset.numpy()
        return self._origin(np.asarray(past)[0]) + d.reshape(self.future, 3)

    # -- training --------------------------------------------------------------------------
    @classmethod
    def fit(
        cls,
        trajectories: Sequence[np.ndarray],
        *,
        actions: Optional[Sequence[int]] = None,
        past: int = 3,
        future: int = 3,
        hidden: int = 40,
        epochs: int = 100,
        lr: float = 1e-3,
        batch_size: Optional[int] = 32,
        seed: int = 0,
        output: str = "displacement",
    ) -> "SemiAdaptableNet":
        """Train a network offline (§4.3.1, §4.4.3: L2 loss, Adam, lr 1e-3, 100 epochs).

        The paper gives no batch size (nor the optimizer: MATLAB's ``lr`` parameter, on the
        platform of §4.4.4, belongs to its gradient-descent trainers; Adam is used here at that
        lr). ``batch_size=None`` is full-batch training, one step per epoch, the batch mode in
        which MATLAB's ``train`` trains a static network: ``hrc reproduce short-term`` reports
        it beside its minibatch networks. With minibatches of 32 (the default here), 100
        epochs are thousands of steps and the network converges.

        Parameters
        ----------
        trajectories
            A list (or tuple) of (T, 3) arrays of positions (m); each gives its
            ``T − N − M + 1`` windows (:func:`windows`), none if shorter than N + M.
        actions
            The action label a of (4.2) of each trajectory, one finite number per trajectory
            (a list, tuple or array); None (default): 0 for every one.
        past, future
            N and M of the network (§4.4.3: 3 and 3, the defaults); see the class.
        hidden
            n_h, the hidden layer's width (default 40, §4.4.3).
        epochs
            Passes over the training windows, an integer >= 1 (default 100, §4.4.3).
        lr
            Adam's learning rate, positive and finite (default 1e-3, §4.4.3).
        batch_size
            Windows per step, an integer >= 1 (default 32; not in the paper), or None for
            the full batch (one step per epoch).
        seed
            Seeds the initialization and the batch order, in [0, 2**63).
        output
            ``"displacement"`` (default) or ``"position"`` (the class notes). Position targets
            are centred on their training mean before scaling (an affine map of the last
            layer: the same functions, better conditioned).

        Returns
        -------
        SemiAdaptableNet
            The trained network, float64, with its input statistics, output scale and offset,
            and ``residual_var`` (the mean squared training residual, m², the prior of
            Var(w); module notes) set.

        Raises
        ------
        hrc.InvalidArgumentError
            ``past``, ``future``, ``hidden`` as in the class; ``epochs``, ``batch_size`` not
            integers >= 1 (``batch_size`` may be None), ``seed`` not one in range, ``lr`` not
            positive and finite; positions not finite or beyond ``MAX_COORDINATE`` m, an
            action label not finite or beyond ``MAX_ACTION``.
        hrc.UnknownNameError
            An unknown ``output``.
        hrc.EmptyInputError, hrc.ShapeError, hrc.NumericalError
            No trajectory or training window; ``trajectories`` not a list or tuple, a
            trajectory not (T, 3), mismatched ``actions``, ``lr`` not one number; or training
            diverged.
        """
        if not isinstance(trajectories, (list, tuple)):
            raise ShapeError(f"trajectories: expected a list of (T, 3) arrays, got {type(trajectories).__name__}")
        if len(trajectories) == 0:
            from hrc import EmptyInputError

            raise EmptyInputError("trajectories is empty: expected at least one (T, 3) array")
        if actions is not None and not isinstance(actions, (list, tuple, np.ndarray)):
            raise ShapeError(f"actions: expected a list of {len(trajectories)} labels, got {type(actions).__name__}")
        if actions is not None and len(actions) != len(trajectories):
            raise ShapeError(f"actions: expected {len(trajectories)} labels, got {len(actions)}")
        lr = _setting(lr, "lr")
        if not (np.isfinite(lr) and lr > 0):
            raise InvalidArgumentError(f"lr must be positive and finite, got {lr}")
        seed = integer(seed, "seed", 0, 2**63 - 1)  # torch seeds are int64
        # the network first: its constructor checks past, future, hidden and output
        torch.manual_seed(seed)
        net = cls(past, future, hidden, output)
        epochs = integer(epochs, "epochs", 1)
        if batch_size is not None:
            batch_size = integer(batch_size, "batch_size (or None for the full batch)", 1)
        labels = [_check_action(a, "actions") for a in actions] if actions is not None else [0] * len(trajectories)
        ps, fs, acts = [], [], []
        for traj, label in zip(trajectories, labels):
            p, f = windows(traj, past, future)
            ps.append(p)
            fs.append(f)
            acts.append(np.full(len(p), float(label)))
        p, f, a = np.concatenate(ps), np.concatenate(fs), np.concatenate(acts)
        if len(p) == 0:
            from hrc import EmptyInputError

            raise EmptyInputError(
                f"no training window: every trajectory needs at least past + future = {past + future} samples"
            )
        enc = _encode(p)
        net.in_mean.copy_(torch.from_numpy(enc.mean(axis=0)))
        net.in_std.copy_(torch.from_numpy(np.maximum(enc.std(axis=0), 1e-6)))
        disp = (f - net._origin(p[:, :1, :])).reshape(len(p), -1)
        if output == "position":
            offset = disp.mean(axis=0)
            net.out_offset.copy_(torch.from_numpy(offset))
            disp = disp - offset
        net.out_scale.fill_(float(max(disp.std(), 1e-6)))
        x = torch.from_numpy(net._inputs(p, a))
        y = torch.from_numpy(disp / float(net.out_scale))
        opt = torch.optim.Adam(net.parameters(), lr=lr)
        gen = torch.Generator().manual_seed(seed)
        if batch_size is None:
            batch_size = len(x)
        for _ in range(epochs):
            order = torch.randperm(len(x), generator=gen)
            for i in range(0, len(x), batch_size):
                idx = order[i : i + batch_size]
                opt.zero_grad()
                loss = torch.mean((net(x[idx]) - y[idx]) ** 2)
                loss.backward()
                opt.step()
        with torch.no_grad():
            res = (net(x) - y).numpy() * float(net.out_scale)
        if not (np.all(np.isfinite(res)) and all(bool(torch.isfinite(w).all()) for w in net.parameters())):
            raise NumericalError("training diverged: the network's weights or residuals are not finite (lr too large?)")
        net.residual_var.fill_(float(max(np.mean(res * res), 1e-12)))
        return net


def _noise_init(noise_init: Any, n: int) -> float | np.ndarray:
    """``noise_init`` as NoiseEstimator takes it: one variance (m²) or an (n, n) matrix. The
    values (finite, >= 0; a matrix symmetric and positive semi-definite, to 1e-9) are the
    estimator's to check (``hrc.NoiseEstimator``: "invalid noise init"); the shape is checked
    here, where the error can say (3M, 3M)."""
    given = _real_array(noise_init, "noise_init")
    if given.ndim == 0:
        return float(given)
    if given.shape != (n, n):
        raise ShapeError(f"noise_init: expected one variance or a ({n}, {n}) covariance (3M, 3M) in m², "
                         f"got shape {given.shape}")
    return given


class _History:
    """The last N positions (newest first) and the M pending predictions of the delayed update."""

    def __init__(self, past: int, future: int) -> None:
        self.past, self.future = past, future
        self._buf = np.empty((max(past, future), 3))
        self._count = 0
        self.pending: deque[Any] = deque()

    def push(self, p: np.ndarray) -> np.ndarray:
        buf = self._buf
        if self._count == 0:
            buf[:] = p  # pad a fresh trial with its first sample
        else:
            buf[1:] = buf[:-1].copy()
            buf[0] = p
        self._count += 1
        return buf[: self.past].copy()

    def save(self) -> tuple[np.ndarray, int, deque[Any]]:
        return self._buf.copy(), self._count, self.pending.copy()

    def restore(self, saved: tuple[np.ndarray, int, deque[Any]]) -> None:
        self._buf, self._count, self.pending = saved

    def issue(self, stored: Any, origin: np.ndarray) -> None:
        """Keep what a prediction needs for its delayed update, and whether its input window
        held N real positions (the first N − 1 of a trial are padded)."""
        self.pending.append((stored, origin, self._count >= self.past))

    def target(self) -> Optional[tuple[Any, np.ndarray]]:
        """(what was stored with the prediction of M steps ago, its measured target: the
        future positions minus the origin issued with it, zero for a position network);
        None until M steps have passed, and for a prediction made from a padded window."""
        if len(self.pending) < self.future:
            return None
        stored, origin, full = self.pending.popleft()
        if not full:
            return None
        recent = self._buf[: self.future][::-1]  # p(k−M+1) … p(k)
        return stored, (recent - origin).ravel()


def _check_step(position: Any, action: Any) -> tuple[np.ndarray, float]:
    p = _real_array(position, "position")
    if p.shape != (3,):
        raise ShapeError(f"position: expected 3 values (m), got shape {p.shape}")
    x, y, z = p.tolist()  # scalar checks: a numpy reduction costs µs per call here
    if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE and abs(z) <= MAX_COORDINATE):
        _check_coordinates(p, "position")  # False for NaN too: this raises the precise message
    return p, _check_action(action)


class _Transactional:
    """The failure policy of the online predictors' ``step``. Bad input is refused before
    anything changes. A numerical failure inside a step (possible only for extreme settings,
    such as an initial gain near the float limit or a diverging step size) restores the
    position history if the adapted model was not touched yet, so the step never happened;
    once the model was updated, the predictor refuses every later step (its model and its
    history would disagree) and says so."""

    _hist: _History  # set by each subclass's __init__
    _failed: Optional[str] = None
    _touched = False

    def _guarded(self, body: Any, *args: Any) -> Any:
        if self._failed is not None:
            raise NumericalError(f"this predictor failed at an earlier step ({self._failed}): create a new one")
        saved = self._hist.save()
        self._touched = False
        try:
            return body(*args)
        except HrcError as e:
            if self._touched:
                self._failed = str(e)
            else:
                self._hist.restore(saved)
            raise


class ShortTermPredictor(_Transactional):
    """Algorithm 2: the semi-adaptable network with RLS-PAA on its last layer and MSEE.

    Parameters
    ----------
    net
        A trained :class:`SemiAdaptableNet` (its hidden layer is frozen; a copy of its last
        layer is adapted).
    past, future
        N and M: integers that must match the network's.
    forgetting
        λ1 of (4.7) (Algorithm 2: 0.998); λ2 = 1.
    adapt
        False: the offline network alone (no update; covariance = the Var(w) estimate).
    init_gain
        F₀ = init_gain · I (Algorithm 2: 1000).
    max_trace
        The wind-up guard of :class:`hrc.RlsPaa`: P is scaled down whenever tr P exceeds it.
        Default ``n_f · 1000``, the trace of Algorithm 2's F₀, whatever ``init_gain`` is (module
        notes, "Trace guard").
    window
        n_w, the number of parameter changes averaged into δθ: an integer >= 1 (read by the
        "kronecker" and "blocks" forms; the "rls" form has no δθ).
    theta0
        Initial last layer (3M, n_h + 1) in metres, flat (3M·(n_h + 1),), or one number for
        every parameter (Fig. 4.3 starts from 10); the network's own by default.
    noise_memory, noise_init, noise_floor
        The Var(w) estimator: EWMA factor, initial value (m²: a float >= 0, times I, or a
        symmetric positive semi-definite (3M, 3M) matrix such as the second moment of the
        offline network's errors on a held-out stream; default: the network's mean squared
        training residual ``net.residual_var`` times I), eigenvalue floor (m²).
    noise_subtract
        True: Var(w) from the issued errors with their parameter part removed (``msee="rls"``:
        ``e eᵀ / (1 + φᵀPφ)``; the literal forms: ``e eᵀ − Φ X_θ̃θ̃ Φᵀ``). False: from ``e eᵀ``
        alone, i.e. the Var(w) estimate is the whole MSEE of the issued predictions and (4.8)
        adds the parameter part a second time (a conservative diagnostic, not the paper's).
    msee
        "rls" (default: ``X_θ̃θ̃ = Var(w) ⊗ P``, E[θ̃] = 0), "kronecker" or "blocks" (the
        literal propagation of (4.10)–(4.11) with δθ; module notes).
    covariance_scale
        κ > 0: the covariance issued is ``κ X_x̃x̃`` (not in the paper: a calibration of the
        ellipsoids' shape on held-out data, :func:`hrc.prediction.calibration.covariance_scale`);
        the internal Var(w) estimate and the mean do not depend on it. Default 1.

    Raises
    ------
    hrc.HrcError
        ``net`` not a :class:`SemiAdaptableNet`.
    hrc.ShapeError
        ``theta0`` or ``noise_init`` not real numbers (complex, text, ragged or masked
        values), or not of a shape named above; ``forgetting``, ``init_gain``, ``max_trace``,
        ``noise_memory``, ``noise_floor`` or ``covariance_scale`` not one real number (a bool,
        text, an array).
    hrc.InvalidArgumentError, hrc.NonFiniteError
        Settings out of range; ``past`` or ``future`` not integers >= 1 (checked before they
        are compared with the network's); ``adapt`` or ``noise_subtract`` not True or False;
        a ``noise_init`` that is negative or not finite, or a matrix one that is not
        symmetric (to 1e-9 of its largest entry) or not positive semi-definite (an
        eigenvalue below −1e-9 times the largest in magnitude): ``InvalidArgumentError``
        (``NonFiniteError`` for a matrix entry that is not finite), from
        :class:`hrc.NoiseEstimator`.
    hrc.UnknownNameError
        An unknown ``msee`` form.
    """

    def __init__(
        self,
        net: SemiAdaptableNet,
        *,
        past: int = 3,
        future: int = 3,
        forgetting: float = 0.998,
        adapt: bool = True,
        init_gain: float = PAPER_INIT_GAIN,
        max_trace: Optional[float] = None,
        window: int = 10,
        theta0: Optional[npt.ArrayLike] = None,
        noise_memory: float = 0.98,
        noise_init: Optional[float | np.ndarray] = None,
        noise_floor: float = 1e-8,
        noise_subtract: bool = True,
        msee: str = "rls",
        covariance_scale: float = 1.0,
    ) -> None:
        _check_net(net)
        forgetting, init_gain = _setting(forgetting, "forgetting"), _setting(init_gain, "init_gain")
        if max_trace is not None:
            max_trace = _setting(max_trace, "max_trace")
        noise_memory, noise_floor = _setting(noise_memory, "noise_memory"), _setting(noise_floor, "noise_floor")
        covariance_scale = _setting(covariance_scale, "covariance_scale")
        adapt, noise_subtract = flag(adapt, "adapt"), flag(noise_subtract, "noise_subtract")
        if not (np.isfinite(covariance_scale) and covariance_scale > 0):
            raise InvalidArgumentError(f"covariance_scale must be positive and finite, got {covariance_scale}")
        self.covariance_scale = float(covariance_scale)
        if msee not in ("rls", "kronecker", "blocks"):
            from hrc import UnknownNameError

            raise UnknownNameError(f"unknown msee form '{msee}'; expected one of: rls, kronecker, blocks")
        # integers first: past='3' was reported as "(3, 3) do not match the network's (3, 3)"
        past, future = count(past, "past", 1), count(future, "future", 1)
        if (past, future) != (net.past, net.future):
            raise InvalidArgumentError(
                f"past/future ({past}, {future}) do not match the network's ({net.past}, {net.future})"
            )
        self.net = net
        self.past, self.future, self.adapt = past, future, adapt
        window = integer(window, "window", 1)  # checked even where the "rls" form ignores it
        self._u, theta = net.numpy_layers()
        self._mean, self._std = net.in_mean.numpy().copy(), net.in_std.numpy().copy()
        if theta0 is not None:
            given = _real_array(theta0, "theta0")
            if given.ndim == 0:  # one value for every parameter (Fig. 4.3 starts from 10)
                given = np.full(theta.shape, float(given))
            if given.size != theta.size or given.ndim > 2 or (given.ndim == 2 and given.shape != theta.shape):
                raise ShapeError(f"theta0: expected one number, shape {theta.shape} (3M, n_h + 1) or "
                                 f"{theta.size} values, got shape {given.shape}")
            theta = given.reshape(theta.shape).copy()
        n_out, n_f = theta.shape
        if max_trace is None:
            max_trace = n_f * PAPER_INIT_GAIN
        self.rls = RlsPaa(n_f, n_out, forgetting=forgetting, init_gain=init_gain, theta0=theta,
                          max_trace=max_trace)
        self._rls_form = msee == "rls"
        if self._rls_form:
            self.msee: Any = None  # X_θ̃θ̃ = Var(w) ⊗ P: nothing beyond the gain to propagate
        else:
            form = KroneckerMsee if msee == "kronecker" else MseePropagator
            self.msee = form(n_f, n_out, window=window)
        if noise_init is None:
            noise_init = float(net.residual_var)
        else:
            noise_init = _noise_init(noise_init, n_out)
        self.noise = NoiseEstimator(n_out, memory=noise_memory, init=noise_init, floor=noise_floor)
        self._noise_subtract = noise_subtract
        self._hist = _History(past, future)
        self._noise = self.noise.value  # Var(w), eigenvalues floored
        # The encoding, the standardization and U folded into one affine map of the raw past
        # positions (the same function, one matvec per step): U s = W vec(past) + a·u_a + c.
        d = 3 * past
        enc = _encode(np.eye(d).reshape(d, past, 3)).T  # enc(x) = enc @ x, (3N, 3N)
        ux = self._u[:, :d] / self._std
        self._w = np.ascontiguousarray(ux @ enc)
        self._ua = self._u[:, d].copy()
        self._c = self._u[:, d + 1] - ux @ self._mean
        self._n_f = n_f
        self._finite = np.empty((n_out, n_out), dtype=bool)  # the finiteness test's buffer
        self._relative = float(net.relative)  # net.origin's factor, read once off the hot path

    def features(self, past: npt.ArrayLike, action: float) -> np.ndarray:
        """φ_k = [max(0, U s_k), 1] (n_h + 1) of the past positions ``past`` (N, 3), newest
        first, and the action label.

        Parameters
        ----------
        past
            (N, 3) past positions (m), newest first.
        action
            The action label: one finite number.

        Returns
        -------
        numpy.ndarray
            (n_h + 1,) float64 features, the last one the constant 1.

        Raises
        ------
        hrc.ShapeError
            ``past`` not real numbers (complex, text, ragged or masked values) or not of shape
            (N, 3); ``action`` not one number (a bool, text, an array).
        hrc.InvalidArgumentError
            Positions not finite or beyond ``MAX_COORDINATE`` m; an action label not finite or
            beyond ``MAX_ACTION`` in magnitude.
        """
        p = _check_positions(past, "past")
        if p.shape[0] != self.past:
            raise ShapeError(f"past: expected {self.past} positions (N, 3), newest first, got shape {p.shape}")
        return self._features(p, _check_action(action))

    def _features(self, past: np.ndarray, action: float) -> np.ndarray:
        """:meth:`features` of checked arguments (the per-step path)."""
        phi = np.empty(self._n_f)
        h = self._w @ past.ravel()
        h += action * self._ua
        h += self._c
        np.maximum(h, 0.0, out=phi[:-1])
        phi[-1] = 1.0
        return phi

    def new_trial(self) -> None:
        """Forget the position history and pending predictions (keep the adapted model)."""
        self._hist = _History(self.past, self.future)

    def step(self, position: Any, action: Any) -> tuple[np.ndarray, np.ndarray]:
        """Observe p(k) and the action label; return ``x̂(k+1|k)`` as (M, 3) and
        ``X_x̃x̃(k+1|k)`` (3M, 3M), ordered p(k+1)x, p(k+1)y, p(k+1)z, p(k+2)x, …

        With ``adapt``, the prediction issued M steps ago is paired with the measured
        positions and the last layer updated by RLS-PAA (4.6)–(4.7) before this prediction
        (Algorithm 2; not for predictions from a padded window, module notes).

        Parameters
        ----------
        position
            p(k), the measured hand position (3,) in m.
        action
            The current action label: one finite number, at most ``MAX_ACTION`` in magnitude.

        Returns
        -------
        mean, covariance
            (M, 3) float64 predicted positions (m) and the (3M, 3M) float64 MSEE (m²),
            times ``covariance_scale``.

        Raises
        ------
        hrc.HrcError
            On a position that is not 3 finite values within ``MAX_COORDINATE`` of the origin,
            or an action that is not a finite number (nothing changes); ``NumericalError`` on
            an overflow inside the step (see the failure policy of ``_Transactional``).
        """
        p, a = _check_step(position, action)
        return self._guarded(self._step, p, a)

    def _step(self, p: np.ndarray, a: float) -> tuple[np.ndarray, np.ndarray]:
        past = self._hist.push(p)
        phi = self._features(past, a)
        ready = self._hist.target()
        if self._rls_form:
            return self._step_rls(p, phi, ready)
        pxp_next = None
        if ready is not None:
            (phi_old, issued, issued_pxp), target = ready
            if self.adapt:
                self.rls.update(phi_old, target)
                self._touched = True
                _, pxp_next = self.msee.propagate_predict(self.rls, phi_old, self._noise, phi)
            # Var(w) from the error of the prediction actually issued, x̃(k+1−M|k−M) of (4.5)
            # (made with θ̂_{k−M}), whose second moment is Φ X_θ̃θ̃(k−M) Φᵀ + Var(w) by (4.8)
            self._noise = self.noise.update(target - issued, issued_pxp if self._noise_subtract else None)
            self._touched = True
        disp = self.rls.predict(phi)
        origin = p * self._relative
        mean = origin + disp.reshape(self.future, 3)
        if not self.adapt:
            pxp_next = np.zeros_like(self._noise)
        elif pxp_next is None:
            pxp_next = self.msee.prediction_msee(phi, self._noise) - self._noise
        cov = self.covariance_scale * (pxp_next + self._noise)
        _ensure_finite_output(cov, self._finite)  # the mean is finite: RlsPaa.predict checks Φθ̂
        self._hist.issue((phi, disp, pxp_next), origin)
        return mean, cov

    def _step_rls(self, p: np.ndarray, phi: np.ndarray, ready: Any) -> tuple[np.ndarray, np.ndarray]:
        """``msee="rls"``: ``X_x̃x̃ = (1 + φᵀPφ) Var(w)`` (module notes), Var(w) the EWMA of
        the normalized issued errors ``e eᵀ / (1 + φᵀPφ)``."""
        if ready is not None:
            (phi_old, issued, issued_s), target = ready
            # Var(w) first: it does not depend on this update, and the error is where an
            # overflow would show (then nothing has changed yet)
            e = target - issued
            if self._noise_subtract:
                e = e / np.sqrt(1.0 + issued_s)
            self._noise = self.noise.update(e, None)
            self._touched = True
            if self.adapt:
                self.rls.update(phi_old, target)
        disp = self.rls.predict(phi)
        origin = p * self._relative
        mean = origin + disp.reshape(self.future, 3)
        s = float(phi @ self.rls.gain @ phi) if self.adapt else 0.0
        cov = (self.covariance_scale * (1.0 + s)) * self._noise
        _ensure_finite_output(cov, self._finite)  # the mean is finite: RlsPaa.predict checks Φθ̂
        self._hist.issue((phi, disp, s), origin)
        return mean, cov


def _ensure_finite_output(values: np.ndarray, out: Optional[np.ndarray] = None) -> None:
    """Raise if ``values`` holds an infinity or NaN; ``out``, a bool array of its shape, saves
    the test's allocation (about 1 µs: with it the test costs what the sum it replaced did,
    which printed numpy's "invalid value encountered in reduce" on +inf and −inf)."""
    if not np.isfinite(values, out=out).all():
        raise NumericalError(
            "the prediction or its covariance overflowed (an initial gain or noise prior near the float "
            "limit, or a diverging adaptation)"
        )


class IdentifierPredictor(_Transactional):
    """The identifier-based baseline of ref. [78] (§4.4.2): every weight of a copy of the
    network is adapted online by gradient descent on the squared error of the delayed
    prediction (one step of size ``lr`` per measurement, same pairing as RLS-PAA).

    Parameters
    ----------
    net
        A trained :class:`SemiAdaptableNet`; it is deep-copied, so the original is not
        changed. N and M are the network's.
    lr
        The SGD step size (no momentum), positive and finite (default 0.01; the paper gives
        none). The loss is the sum of squared errors of the scaled outputs, as in training.
    adapt
        False: the offline network alone, no update (True or False; default True).

    Raises
    ------
    hrc.HrcError
        ``net`` not a :class:`SemiAdaptableNet`.
    hrc.ShapeError
        ``lr`` not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``lr`` not positive and finite; ``adapt`` not True or False.
    """

    def __init__(self, net: SemiAdaptableNet, *, lr: float = 0.01, adapt: bool = True) -> None:
        import copy

        _check_net(net)
        lr, adapt = _setting(lr, "lr"), flag(adapt, "adapt")
        if not (lr > 0 and np.isfinite(lr)):
            raise InvalidArgumentError(f"lr must be positive, got {lr}")
        self.net = copy.deepcopy(net)
        self.past, self.future, self.adapt = net.past, net.future, adapt
        self.opt = torch.optim.SGD(self.net.parameters(), lr=lr)
        self._lr, self._updates = lr, 0  # for the message of a diverged prediction
        self.scale = float(net.out_scale)
        self.offset = net.out_offset.numpy().copy()
        self._relative = float(net.relative)  # net.origin's factor
        self._hist = _History(self.past, self.future)

    def new_trial(self) -> None:
        """Forget the position history and pending predictions (keep the adapted weights)."""
        self._hist = _History(self.past, self.future)

    def _fail_output(self) -> None:
        """Raise the NumericalError of a prediction that is not finite."""
        if self._updates:
            raise NumericalError("identifier-based adaptation: the predicted positions are no longer finite (the "
                                 f"weights diverged: the step size lr = {self._lr:g} is likely too large)")
        raise NumericalError("identifier-based predictor: the network's predicted positions are not finite "
                             "(no update yet: its weights or output scale overflow)")

    def step(self, position: Any, action: Any) -> np.ndarray:
        """Observe p(k); return the predicted future positions (M, 3).

        Parameters
        ----------
        position
            p(k), the measured hand position (3,) in m.
        action
            The current action label: one finite number, at most ``MAX_ACTION`` in magnitude.

        Returns
        -------
        numpy.ndarray
            (M, 3) float64 predicted positions ``p(k+1) … p(k+M)`` in m.

        Raises
        ------
        hrc.HrcError
            On bad input, as :meth:`ShortTermPredictor.step`; ``NumericalError`` when the
            gradient descent diverges (weights no longer finite: ``lr`` too large), after
            which the predictor refuses every later step.
        """
        p, a = _check_step(position, action)
        return self._guarded(self._step, p, a)

    def _step(self, p: np.ndarray, a: float) -> np.ndarray:
        past = self._hist.push(p)
        s = torch.from_numpy(self.net._inputs(past, a))
        ready = self._hist.target()
        if ready is not None and self.adapt:
            s_old, target = ready
            self.opt.zero_grad()
            loss = torch.sum((self.net(s_old) - torch.from_numpy((target - self.offset) / self.scale)) ** 2)
            if not torch.isfinite(loss):
                # the input is bounded, so it is the weights that diverged, in earlier steps
                self._touched = True
                raise NumericalError(f"identifier-based adaptation: the loss is {loss.item()} (diverged: lr too large?)")
            loss.backward()
            self.opt.step()
            self._touched = True
            self._updates += 1
        origin = p * self._relative
        with torch.no_grad():
            d = self.net(s).numpy() * self.scale + self.offset
        mean = origin + d.reshape(self.future, 3)
        if not np.isfinite(mean).all():  # not _ensure_finite_output: its RLS settings do not apply
            self._fail_output()
        self._hist.issue(s, origin)
        return mean
