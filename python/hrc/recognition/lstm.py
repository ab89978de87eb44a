"""Trajectory-type classification with an LSTM (§3.2.1, Fig. 3.2, §3.3.4).

One LSTM layer of 50 units reads x_k = {w_k, h_k} in R^45 (42 keypoint velocities, 3 hand
coordinates) and a fully connected layer maps its output to the n_m trajectory types at every
frame (sequence-to-sequence classification, as MATLAB's ``lstmLayer(..., 'OutputMode',
'sequence')`` + ``fullyConnectedLayer`` + ``softmaxLayer``). Training as §3.3.4: mini-batches
of 10 sequences, initial learning rate 0.01, 15 epochs. The solver is Adam (MATLAB's
``trainingOptions('adam')``; the book names no solver), with the gradient norm clipped to 1.

Features are standardized with the training set's mean and standard deviation (stored with the
weights; MATLAB's ``sequenceInputLayer`` normalization).

torch trains the network and runs :meth:`predict` (the batch path); :meth:`step`, the causal
one-frame-at-a-time path used online, is a float64 numpy implementation of the same cell (torch's
gate order i, f, g, o), so loading and running a trained model needs no torch, and the online
step costs a few microseconds.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Optional, Sequence, Union

import numpy as np

from hrc._arrays import file_path, integer, real_array, real_number, reject_bool
from hrc._core import (
    EmptyInputError,
    FileReadError,
    InvalidArgumentError,
    NonFiniteError,
    NumericalError,
    ShapeError,
)
from hrc.recognition.features import FEATURE_SIZE


_FLOAT32_MAX = float(np.finfo(np.float32).max)
_SEED_LIMIT = 2**64  # torch.manual_seed takes 64 bits


def _check_list(x: object, what: str, kind: str) -> None:
    """Refuse what is not a sized sequence where a list of ``kind`` is expected: None or a
    generator failed on ``len()`` with Python's TypeError (as in
    ``hrc._arrays.training_trials``; an array of sequences is a sequence of them).

    Raises
    ------
    hrc.ShapeError
        ``x`` None, a str or bytes, or without a length (a generator, a number).
    """
    if isinstance(x, (str, bytes, bytearray)) or not (hasattr(x, "__len__") and hasattr(x, "__iter__")):
        raise ShapeError(f"{what}: expected a list of {kind}, got {type(x).__name__}")


def _npz_path(path: object) -> Path:
    """``path`` as a Path ending in ``.npz`` (np.savez appends it anyway).

    Raises
    ------
    hrc.FileReadError
        ``path`` not a str or an ``os.PathLike`` of a str (None, bytes, a number), as
        :meth:`TrajectoryTypeClassifier.load` and the Rust bindings refuse it, or with no
        file name ("", "/").
    """
    file_path(path, "path")
    out = Path(path)  # type: ignore[arg-type]  # file_path checked it
    if not out.name:  # "" or "/": with_suffix raised pathlib's ValueError
        raise FileReadError(f"path: expected a file name, got {str(path)!r}")
    return out if out.suffix == ".npz" else out.with_suffix(".npz")


def _check_sequence(x: np.ndarray, name: str, width: int) -> np.ndarray:
    a = real_array(x, name)
    if a.ndim != 2 or a.shape[1] != width:
        raise ShapeError(f"{name}: expected a (T, {width}) feature sequence, got shape {a.shape}")
    if a.shape[0] == 0:
        raise EmptyInputError(f"{name}: empty sequence")
    if not np.isfinite(a).all():
        raise NonFiniteError(f"{name}: features must be finite (drop lost-hand frames first)")
    return a


_OVERFLOW = ("{what}: the LSTM's activations overflow float64 on these features; they must be "
             "of a sane magnitude (keypoint velocities in px/s, hand positions in m)")


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 0.5 * (1.0 + np.tanh(0.5 * x))


class TrajectoryTypeClassifier:
    """The per-frame trajectory-type LSTM.

    Parameters
    ----------
    types
        Names of the n_m trajectory types (output order).
    hidden
        LSTM units (50 in §3.3.4).
    input_size
        Feature size (45 = 42 keypoint velocities + 3 hand coordinates).
    seed
        Seed of the weight initialization and the mini-batch shuffling, in [0, 2**64).

    Raises
    ------
    hrc.InvalidArgumentError
        Fewer than two distinct types; ``hidden`` or ``input_size`` not an integer in
        [1, ``MAX_SIZE``], or ``seed`` not an integer in range (2.5 is not truncated; a bool
        is not read as 0 or 1).
    """

    #: The largest ``hidden`` and ``input_size`` accepted: 80 times the book's 50 units and 45
    #: features, yet each weight matrix (4 hidden x input_size, 4 hidden x hidden) stays within
    #: 2**26 float64 (512 MiB). A larger size is a typo, and it failed inside numpy or torch
    #: (MemoryError, "array is too big") instead of with a message.
    MAX_SIZE = 4096

    def __init__(
        self,
        types: Sequence[str],
        *,
        hidden: int = 50,
        input_size: int = FEATURE_SIZE,
        seed: int = 0,
    ) -> None:
        if isinstance(types, (str, bytes)) or not hasattr(types, "__iter__"):  # "ab" was read as ("a", "b")
            raise InvalidArgumentError(f"types: expected a sequence of trajectory type names, got "
                                       f"{type(types).__name__} {types!r:.40}")
        types = tuple(str(t) for t in types)
        if len(types) < 2 or len(set(types)) != len(types):
            raise InvalidArgumentError(
                f"types: expected at least two distinct trajectory type names, got {types}"
            )
        self.types = types
        self.hidden = integer(hidden, "hidden", 1, self.MAX_SIZE)
        self.input_size = integer(input_size, "input_size", 1, self.MAX_SIZE)
        self.seed = integer(seed, "seed", 0)
        if self.seed >= _SEED_LIMIT:
            raise InvalidArgumentError(f"seed: expected an integer below 2**64, got {seed}")
        self.mean = np.zeros(self.input_size)
        self.std = np.ones(self.input_size)
        self._weights: Optional[dict[str, np.ndarray]] = None
        self._folded: Optional[tuple[np.ndarray, np.ndarray]] = None
        self.history: list[float] = []
        self.reset()

    # ---------------------------------------------------------------- state
    @property
    def n_types(self) -> int:
        """n_m, the number of trajectory types (``len(types)``, the size of the output)."""
        return len(self.types)

    @property
    def trained(self) -> bool:
        """Whether the classifier has weights (from :meth:`fit` or :meth:`load`): the
        inference methods and :meth:`save` refuse an untrained one."""
        return self._weights is not None

    def reset(self) -> None:
        """Forget the online state (start of a new recording)."""
        self._h = np.zeros(self.hidden)
        self._c = np.zeros(self.hidden)

    def _require_trained(self) -> dict[str, np.ndarray]:
        if self._weights is None:
            raise InvalidArgumentError(
                "the classifier has no weights: call fit() or load() first"
            )
        return self._weights

    # ---------------------------------------------------------------- torch model
    def _module(self):  # noqa: ANN202 - torch types are optional
        from hrc._extras import require

        torch = require("torch")

        class _Net(torch.nn.Module):
            def __init__(self, n_in: int, n_h: int, n_out: int) -> None:
                super().__init__()
                self.lstm = torch.nn.LSTM(n_in, n_h, batch_first=True)
                self.fc = torch.nn.Linear(n_h, n_out)

            def forward(self, x):  # (B, T, n_in) -> (B, T, n_out) logits
                y, _ = self.lstm(x)
                return self.fc(y)

        torch.manual_seed(self.seed)
        net = _Net(self.input_size, self.hidden, self.n_types)
        if self._weights is not None:
            w = self._weights
            with torch.no_grad():
                net.lstm.weight_ih_l0.copy_(torch.as_tensor(w["w_ih"]))
                net.lstm.weight_hh_l0.copy_(torch.as_tensor(w["w_hh"]))
                net.lstm.bias_ih_l0.copy_(torch.as_tensor(w["b"]))
                net.lstm.bias_hh_l0.zero_()
                net.fc.weight.copy_(torch.as_tensor(w["w_fc"]))
                net.fc.bias.copy_(torch.as_tensor(w["b_fc"]))
        return torch, net

    def fit(
        self,
        sequences: Sequence[np.ndarray],
        labels: Sequence[np.ndarray],
        *,
        epochs: int = 15,
        batch_size: int = 10,
        lr: float = 0.01,
    ) -> list[float]:
        """Train on labelled sequences (§3.3.4: batch 10, learning rate 0.01, 15 epochs).

        Parameters
        ----------
        sequences
            (T_i, input_size) finite feature sequences (45 wide by default; lengths may
            differ: shorter ones are padded and the padding is masked out of the loss,
            which a causal LSTM makes exact).
        labels
            (T_i,) integer type indices per frame, in [0, n_m), one array per sequence (not
            bools).
        epochs
            Passes over the training set, an integer >= 1 (default 15, §3.3.4).
        batch_size
            Sequences per mini-batch, an integer >= 1 (default 10, §3.3.4); the order is
            shuffled every epoch from ``seed``.
        lr
            Adam's learning rate, in (0, float32 max] (default 0.01, §3.3.4's initial
            learning rate; kept constant).

        Returns
        -------
        list of float
            Mean training cross-entropy per frame (nats), one per epoch (also kept in
            ``history``). Training starts from the initialization of ``seed`` with the
            features standardized on these sequences: a second fit does not continue the
            first.

        Raises
        ------
        hrc.ShapeError, hrc.EmptyInputError, hrc.NonFiniteError, hrc.InvalidArgumentError
            Mismatched lengths, no sequences, non-finite features, labels out of range, or
            epochs/batch_size not positive integers, lr not positive (or infinite).
        hrc.ShapeError
            ``sequences`` or ``labels`` not a sized sequence (None, a str, a generator: pass
            ``list(...)``).
        hrc.NumericalError
            Features whose spread overflows float64, or training that diverged to non-finite
            weights. A failed fit leaves the classifier as it was.
        """

        _check_list(sequences, "fit: sequences", f"(T, {self.input_size}) feature sequences")
        _check_list(labels, "fit: labels", "(T,) integer label sequences")
        if len(sequences) == 0:
            raise EmptyInputError("fit: no training sequences")
        if len(sequences) != len(labels):
            raise ShapeError(
                f"fit: {len(sequences)} sequences but {len(labels)} label sequences"
            )
        epochs = integer(epochs, "fit: epochs", 1)
        batch_size = integer(batch_size, "fit: batch_size", 1)
        lr = real_number(lr, "fit: lr")
        # The network trains in float32: a larger lr cannot even be applied.
        if not 0 < lr <= _FLOAT32_MAX:
            raise InvalidArgumentError(
                f"fit: lr must be positive and at most {_FLOAT32_MAX:.3g}, got {lr}"
            )
        xs = [_check_sequence(x, f"sequences[{i}]", self.input_size) for i, x in
              enumerate(sequences)]
        ys = []
        for i, (x, y) in enumerate(zip(xs, labels)):
            reject_bool(y, f"labels[{i}]", f"({x.shape[0]},) integers")
            y = np.asarray(y)
            if y.shape != (x.shape[0],) or not np.issubdtype(y.dtype, np.integer):
                raise ShapeError(
                    f"labels[{i}]: expected ({x.shape[0]},) integers, got {y.shape} {y.dtype}"
                )
            if y.min() < 0 or y.max() >= self.n_types:
                raise InvalidArgumentError(
                    f"labels[{i}]: type indices must lie in [0, {self.n_types}), got "
                    f"[{y.min()}, {y.max()}]"
                )
            ys.append(y.astype(np.int64))
        allx = np.concatenate(xs)
        with np.errstate(over="ignore", invalid="ignore"):
            mean, std = allx.mean(axis=0), allx.std(axis=0)
        if not (np.isfinite(mean).all() and np.isfinite(std).all()):
            raise NumericalError(
                "fit: the features' mean or spread overflows float64; scale the features down"
            )
        # Restored if training fails, so that a failed fit changes nothing.
        saved = (self.mean, self.std, self._weights, self._folded, self.history)
        self.mean = mean
        self.std = np.where(std > 1e-9, std, 1.0)
        self._weights = None
        self._folded = None
        try:
            self._train(xs, ys, epochs, batch_size, lr)
        except BaseException as err:
            self.mean, self.std, self._weights, self._folded, self.history = saved
            if isinstance(err, RuntimeError):  # torch's overflow of float32 in a step
                raise NumericalError(f"fit: training failed: {err}") from err
            raise
        self.reset()
        return list(self.history)

    def _train(self, xs: list[np.ndarray], ys: list[np.ndarray], epochs: int,
               batch_size: int, lr: float) -> None:
        """The training loop of :meth:`fit` on validated input; sets the weights and history."""
        torch, net = self._module()
        opt = torch.optim.Adam(net.parameters(), lr=lr)
        loss_fn = torch.nn.CrossEntropyLoss(reduction="sum")
        rng = np.random.default_rng(self.seed)
        norm = [((x - self.mean) / self.std).astype(np.float32) for x in xs]
        self.history = []
        for _ in range(epochs):
            order = rng.permutation(len(norm))
            total, frames = 0.0, 0
            for start in range(0, len(order), batch_size):
                idx = order[start : start + batch_size]
                tmax = max(norm[i].shape[0] for i in idx)
                xb = np.zeros((len(idx), tmax, self.input_size), dtype=np.float32)
                yb = np.full((len(idx), tmax), -100, dtype=np.int64)  # -100: ignored
                for j, i in enumerate(idx):
                    xb[j, : norm[i].shape[0]] = norm[i]
                    yb[j, : ys[i].shape[0]] = ys[i]
                logits = net(torch.from_numpy(xb))
                target = torch.from_numpy(yb)
                loss = loss_fn(logits.reshape(-1, self.n_types), target.reshape(-1))
                count = int((yb >= 0).sum())
                opt.zero_grad()
                (loss / count).backward()
                torch.nn.utils.clip_grad_norm_(net.parameters(), 1.0)
                opt.step()
                total += float(loss.detach())
                frames += count
            self.history.append(total / frames)
        weights = {
            "w_ih": net.lstm.weight_ih_l0.detach().double().numpy().copy(),
            "w_hh": net.lstm.weight_hh_l0.detach().double().numpy().copy(),
            "b": (net.lstm.bias_ih_l0 + net.lstm.bias_hh_l0).detach().double().numpy().copy(),
            "w_fc": net.fc.weight.detach().double().numpy().copy(),
            "b_fc": net.fc.bias.detach().double().numpy().copy(),
        }
        if not (np.isfinite(self.history).all() and
                all(np.isfinite(w).all() for w in weights.values())):
            raise NumericalError(
                "fit: training diverged (non-finite loss or weights); lower lr or scale the "
                "features"
            )
        self._weights = weights

    # ---------------------------------------------------------------- inference
    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """(T, n_m) per-frame type probabilities of a whole sequence (torch, batch path).

        Each row depends only on the frames up to it (causal), and equals what
        :meth:`step` returns frame by frame from a reset state.

        Parameters
        ----------
        x
            (T, input_size) finite features (45: :mod:`hrc.recognition.features`), T >= 1,
            unstandardized (the stored training mean and deviation are applied).

        Returns
        -------
        numpy.ndarray
            (T, n_m) float64, each row summing to 1, columns in ``types`` order. The online
            state (:meth:`step`) is not touched.

        Raises
        ------
        hrc.ShapeError, hrc.EmptyInputError, hrc.NonFiniteError, hrc.InvalidArgumentError
            Bad sequence, or an untrained classifier.
        hrc.NumericalError
            Features so large that the network's activations overflow: a frame whose input
            pre-activations overflow float64, as :meth:`step` refuses it.
        """
        w = self._require_trained()
        a = _check_sequence(x, "x", self.input_size)
        w_in, b = self._fold(w)
        with np.errstate(over="ignore", invalid="ignore"):  # refused below, not warned
            z_in = a @ w_in.T + b
        if not np.isfinite(z_in).all():
            raise NumericalError(_OVERFLOW.format(what="x"))
        torch, net = self._module()
        net = net.double()
        with torch.no_grad():
            z = torch.from_numpy(((a - self.mean) / self.std)[None])
            p = torch.softmax(net(z)[0], dim=-1)
        p = p.numpy()
        if not np.isfinite(p).all():
            raise NumericalError(_OVERFLOW.format(what="x"))
        return p

    def predict(self, x: np.ndarray) -> np.ndarray:
        """(T,) most probable type index per frame.

        Parameters
        ----------
        x
            (T, input_size) features, as for :meth:`predict_proba`.

        Returns
        -------
        numpy.ndarray
            (T,) int64 indices into ``types`` (ties: the first).

        Raises
        ------
        hrc.HrcError
            As :meth:`predict_proba`.
        """
        return np.argmax(self.predict_proba(x), axis=1)

    def step(self, x: np.ndarray) -> np.ndarray:
        """Advance the online state by one frame; return the (n_m,) type probabilities.

        Parameters
        ----------
        x
            One (input_size,) finite feature (45: :class:`hrc.recognition.FeatureStream`),
            unstandardized.

        Returns
        -------
        numpy.ndarray
            (n_m,) float64 probabilities summing to 1, in ``types`` order.

        Raises
        ------
        hrc.ShapeError, hrc.NonFiniteError, hrc.InvalidArgumentError
            A feature not of size 45, not real, non-finite, or an untrained classifier.
        hrc.NumericalError
            A feature so large that the cell's activations overflow: a pre-activation that
            is not finite in float64 (its saturated gates would hide that the sum is lost).

        A rejected frame leaves the state unchanged.
        """

        self._require_trained()
        v = real_array(x, "x")
        if v.shape != (self.input_size,):
            raise ShapeError(f"x: expected a ({self.input_size},) feature, got shape {v.shape}")
        if not np.isfinite(v).all():
            raise NonFiniteError("x: the feature must be finite (a lost hand gives no feature)")
        p, state = self._cell(v)
        self._h, self._c = state
        return p

    def _cell(self, v: np.ndarray) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
        """One step of the cell on a checked (input_size,) finite feature, not committed:
        the probabilities and the new (h, c) (the pipeline commits every stage at once)."""
        w = self._require_trained()
        w_in, b = self._fold(w)
        # An overflowing product gave inf (tanh and the sigmoid saturate it into finite,
        # meaningless probabilities) or NaN: refuse either. One sum tests every entry (it is
        # inf or NaN if one is; it overflows only for pre-activations near 1e306, which are
        # overflow too). No errstate on the per-frame path (2 µs a frame), so such a frame
        # shows numpy's overflow warning before the NumericalError.
        z = w_in @ v + w["w_hh"] @ self._h + b
        if not math.isfinite(z.sum()):
            raise NumericalError(_OVERFLOW.format(what="x"))
        n = self.hidden
        sg = _sigmoid(z)
        g = np.tanh(z[2 * n : 3 * n])
        c = sg[n : 2 * n] * self._c + sg[:n] * g
        h = sg[3 * n :] * np.tanh(c)
        logits = w["w_fc"] @ h + w["b_fc"]  # finite: |h| < 1
        e = np.exp(logits - logits.max())
        return e / e.sum(), (h, c)

    def _fold(self, w: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The input weights and bias with the standardization folded in, made once."""
        if self._folded is None:
            w_in = w["w_ih"] / self.std
            self._folded = (w_in, w["b"] - w_in @ self.mean)
        return self._folded

    # ---------------------------------------------------------------- persistence
    def save(self, path: Union[str, Path]) -> Path:
        """Write the weights, normalization and type names to an ``.npz`` file (no pickle).

        Parameters
        ----------
        path
            The file: a str or an ``os.PathLike`` of a str; a suffix other than ``.npz`` is
            replaced by it. An existing file is overwritten.

        Returns
        -------
        pathlib.Path
            The file written: ``path``, its suffix replaced by ``.npz`` if it had another.

        Raises
        ------
        hrc.InvalidArgumentError
            An untrained classifier.
        hrc.FileReadError
            ``path`` not a str or an ``os.PathLike`` of a str, or a file that cannot be
            written (a missing folder, no permission): hrc's one file error, as
            :meth:`load` raises.
        """
        w = self._require_trained()
        out = _npz_path(path)
        meta = {"types": list(self.types), "hidden": self.hidden, "input_size": self.input_size,
                "seed": self.seed, "format": "hrc.TrajectoryTypeClassifier/1"}
        try:
            # numpy's stub types savez's allow_pickle: bool beside **kwds, and mypy matches **w against it
            np.savez(out, meta=np.array(json.dumps(meta)), mean=self.mean, std=self.std, **w)  # type: ignore[arg-type]
        except OSError as err:
            raise FileReadError(f"cannot write a trajectory-type classifier to {out}: {err}") from err
        return out

    @classmethod
    def load(cls, path: Union[str, Path]) -> "TrajectoryTypeClassifier":
        """Read a classifier written by :meth:`save`.

        Parameters
        ----------
        path
            The ``.npz`` file (a str or an ``os.PathLike``), read as given: no suffix is
            added.

        Returns
        -------
        TrajectoryTypeClassifier
            A trained classifier with the stored types, sizes, seed, normalization and
            weights, its online state reset (``history`` is not stored: empty).

        Raises
        ------
        hrc.FileReadError
            Missing, unreadable or not a classifier file: malformed metadata, arrays of the
            wrong shape, non-finite weights or a non-positive standard deviation.
        """

        try:
            with np.load(Path(path), allow_pickle=False) as data:
                meta = json.loads(str(data["meta"]))
                if not isinstance(meta, dict) or \
                        meta.get("format") != "hrc.TrajectoryTypeClassifier/1":
                    raise KeyError("format")
                arrays = {k: data[k].astype(float) for k in
                          ("mean", "std", "w_ih", "w_hh", "b", "w_fc", "b_fc")}
            sizes = [meta[k] for k in ("hidden", "input_size", "seed")]
            if not (isinstance(meta["types"], list) and
                    all(type(v) is int for v in sizes)):
                raise ValueError("metadata: types must be a list, hidden/input_size/seed ints")
            out = cls(meta["types"], hidden=meta["hidden"], input_size=meta["input_size"],
                      seed=meta["seed"])
        except (OSError, KeyError, ValueError, TypeError) as err:
            raise FileReadError(f"cannot read a trajectory-type classifier from {path}: {err}") \
                from err
        n, h, d = out.n_types, out.hidden, out.input_size
        shapes = {"mean": (d,), "std": (d,), "w_ih": (4 * h, d), "w_hh": (4 * h, h),
                  "b": (4 * h,), "w_fc": (n, h), "b_fc": (n,)}
        for k, s in shapes.items():
            if arrays[k].shape != s:
                raise FileReadError(f"{path}: array '{k}' has shape {arrays[k].shape}, expected {s}")
            if not np.isfinite(arrays[k]).all():
                raise FileReadError(f"{path}: array '{k}' holds NaN or infinite values")
        if not (arrays["std"] > 0).all():
            raise FileReadError(f"{path}: array 'std' must be positive (it divides the features)")
        out.mean, out.std = arrays.pop("mean"), arrays.pop("std")
        out._weights = arrays
        out._folded = None
        return out
