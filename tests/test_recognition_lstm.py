"""Trajectory-type LSTM (§3.2.1): causal step = batch output, save/load, learning, bad input."""

from __future__ import annotations

import copy
import subprocess
import sys

import numpy as np
import pytest

import hrc

torch = pytest.importorskip("torch")
torch.set_num_threads(1)

from hrc.recognition import TrajectoryTypeClassifier  # noqa: E402


def _toy(n_seq=6, t=60, seed=0):
    """Sequences whose type follows features 0 and 44 (a learnable per-frame rule)."""
    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for _ in range(n_seq):
        x = rng.normal(size=(t, 45))
        y = np.where(x[:, 44] > 0.5, 2, (x[:, 0] > 0).astype(np.int64))
        xs.append(x)
        ys.append(y)
    return xs, ys


@pytest.fixture(scope="module")
def trained():
    xs, ys = _toy()
    clf = TrajectoryTypeClassifier(["a", "b", "c"], seed=1)
    clf.fit(xs, ys, epochs=2)
    return clf, xs


def test_step_equals_batch(trained):
    clf, xs = trained
    x = xs[0]
    batch = clf.predict_proba(x)  # torch nn.LSTM
    clf.reset()
    online = np.array([clf.step(v) for v in x])  # numpy cell, one frame at a time
    np.testing.assert_allclose(online, batch, atol=1e-10)
    np.testing.assert_allclose(online.sum(axis=1), 1.0, atol=1e-12)
    # Causal: the output at frame k does not depend on later frames.
    np.testing.assert_allclose(clf.predict_proba(x[:20]), batch[:20], atol=1e-12)


def test_save_load_round_trip(trained, tmp_path):
    clf, xs = trained
    path = clf.save(tmp_path / "clf")
    back = TrajectoryTypeClassifier.load(path)
    assert back.types == clf.types
    np.testing.assert_array_equal(back.predict_proba(xs[1]), clf.predict_proba(xs[1]))
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(3))
    with pytest.raises(hrc.FileReadError):
        TrajectoryTypeClassifier.load(bad)
    with pytest.raises(hrc.FileReadError):
        TrajectoryTypeClassifier.load(tmp_path / "missing.npz")


def test_it_learns():
    xs, ys = _toy(n_seq=20, t=80, seed=3)
    clf = TrajectoryTypeClassifier(["a", "b", "c"], seed=0)
    hist = clf.fit(xs, ys, epochs=6)
    assert hist[-1] < hist[0]
    xt, yt = _toy(n_seq=4, t=80, seed=9)
    acc = np.mean([np.mean(clf.predict(x) == y) for x, y in zip(xt, yt)])
    chance = max(np.mean(np.concatenate(yt) == k) for k in range(3))
    assert acc > chance + 0.1


def test_bad_input(trained):
    clf, xs = trained
    with pytest.raises(hrc.ShapeError):
        clf.step(np.zeros(44))
    with pytest.raises(hrc.NonFiniteError):
        clf.step(np.full(45, np.nan))
    with pytest.raises(hrc.ShapeError):
        clf.predict(np.zeros((5, 40)))
    with pytest.raises(hrc.EmptyInputError):
        clf.predict(np.zeros((0, 45)))
    with pytest.raises(hrc.InvalidArgumentError):
        TrajectoryTypeClassifier(["a", "b"]).step(np.zeros(45))
    with pytest.raises(hrc.InvalidArgumentError):
        TrajectoryTypeClassifier(["a", "b"]).fit([np.zeros((3, 45))], [np.array([0, 1, 2])],
                                                 epochs=1)
    with pytest.raises(hrc.ShapeError):
        TrajectoryTypeClassifier(["a", "b"]).fit([np.zeros((3, 45))], [np.array([0, 1])])
    with pytest.raises(hrc.InvalidArgumentError):
        TrajectoryTypeClassifier(["a", "a"])


def test_import_hrc_does_not_import_torch():
    code = ("import sys, hrc, hrc.recognition; "
            "assert 'torch' not in sys.modules, 'torch imported'")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_failed_fit_changes_nothing(trained):
    """lr = inf trained to NaN weights silently, a diverging fit kept them (or, failing half
    way, left the classifier untrained with the new normalization); now each is an error and
    the classifier keeps its weights, normalization and history."""
    clf, xs = trained
    _, ys = _toy()
    before = (clf.predict_proba(xs[0]), clf.mean.copy(), clf.std.copy(), list(clf.history))
    for lr, error in ((float("inf"), hrc.InvalidArgumentError), (1e37, hrc.NumericalError),
                      (1e38, hrc.NumericalError)):
        with pytest.raises(error, match="lr|diverged|failed"):
            clf.fit(xs, ys, epochs=3, lr=lr)
        np.testing.assert_array_equal(clf.predict_proba(xs[0]), before[0])
        np.testing.assert_array_equal(clf.mean, before[1])
        np.testing.assert_array_equal(clf.std, before[2])
        assert clf.history == before[3]
    # Features whose spread overflows float64 standardized every feature to 0 silently.
    with pytest.raises(hrc.NumericalError, match="overflows"):
        clf.fit([x * 1e200 for x in xs], ys, epochs=1)
    np.testing.assert_array_equal(clf.predict_proba(xs[0]), before[0])


def test_load_rejects_malformed_files(trained, tmp_path):
    """Malformed metadata escaped as AttributeError/TypeError; NaN weights or a zero std
    loaded and gave NaN probabilities."""
    import json

    clf, xs = trained
    good = dict(np.load(clf.save(tmp_path / "good.npz")))
    meta = json.loads(str(good["meta"]))

    def write(name, **changes):
        path = tmp_path / name
        np.savez(path, **{**good, **changes})
        return path

    cases = {
        "list.npz": {"meta": np.array(json.dumps([1, 2]))},
        "hidden.npz": {"meta": np.array(json.dumps({**meta, "hidden": "50"}))},
        "types.npz": {"meta": np.array(json.dumps({**meta, "types": "ab"}))},
        "nan.npz": {"w_hh": np.full_like(good["w_hh"], np.nan)},
        "std.npz": {"std": np.zeros_like(good["std"])},
    }
    for name, changes in cases.items():
        with pytest.raises(hrc.FileReadError):
            TrajectoryTypeClassifier.load(write(name, **changes))
    back = TrajectoryTypeClassifier.load(write("same.npz"))
    np.testing.assert_array_equal(back.predict_proba(xs[0]), clf.predict_proba(xs[0]))


def test_bad_arrays_and_non_integer_sizes_are_refused(trained):
    """str, ragged and complex input gave numpy's errors or lost the imaginary part; 2.5
    hidden units were truncated to 2, a negative seed failed only inside fit."""
    clf, xs = trained
    for bad in ("abc", [[0.0] * 45, [0.0] * 44], np.zeros((3, 45)) + 1j):
        with pytest.raises(hrc.ShapeError):
            clf.predict(bad)
    for bad in (np.zeros(45) + 1j, "a" * 45, np.array(["0"] * 45)):
        with pytest.raises(hrc.ShapeError):
            clf.step(bad)
    for kwargs in ({"hidden": 2.5}, {"hidden": 0}, {"input_size": 45.0}, {"seed": 0.5},
                   {"seed": -1}, {"seed": 2**64}):
        with pytest.raises(hrc.InvalidArgumentError):
            TrajectoryTypeClassifier(["a", "b"], **kwargs)
    assert TrajectoryTypeClassifier(["a", "b"], hidden=np.int64(3)).hidden == 3
    for kwargs in ({"epochs": 1.5}, {"batch_size": 2.5}, {"lr": 0.01 + 0j}):
        with pytest.raises((hrc.InvalidArgumentError, hrc.ShapeError)):
            TrajectoryTypeClassifier(["a", "b"]).fit(xs[:1], [np.zeros(60, int)], **kwargs)


def test_sizes_beyond_the_limit_are_refused(trained, tmp_path):
    """hidden=2**62 raised numpy's ValueError ("array is too big"), 2**40 its MemoryError."""
    import json

    limit = TrajectoryTypeClassifier.MAX_SIZE
    assert limit >= 50 * 20  # far beyond the book's 50 units and 45 features
    for kwargs in ({"hidden": 2**62}, {"hidden": 2**40}, {"hidden": limit + 1},
                   {"input_size": 2**62}, {"input_size": limit + 1}):
        with pytest.raises(hrc.InvalidArgumentError, match=rf"in \[1, {limit}\]"):
            TrajectoryTypeClassifier(["a", "b"], **kwargs)
    c = TrajectoryTypeClassifier(["a", "b"], hidden=limit, input_size=limit)
    assert (c.hidden, c.input_size) == (limit, limit)
    # A file that claims such a size is not a classifier file.
    clf, _ = trained
    good = dict(np.load(clf.save(tmp_path / "good.npz")))
    meta = json.loads(str(good["meta"]))
    np.savez(tmp_path / "huge.npz", **{**good, "meta": np.array(json.dumps({**meta, "hidden": 2**62}))})
    with pytest.raises(hrc.FileReadError, match="hidden"):
        TrajectoryTypeClassifier.load(tmp_path / "huge.npz")


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning", "ignore:invalid value encountered:RuntimeWarning")
def test_a_feature_that_overflows_the_cell_is_refused_and_changes_nothing(trained):
    """Input weights +-2 on two features of 1e308: inf - inf in the input product, NaN
    probabilities returned (and the NaN state kept) before."""
    clf, xs = trained
    clf = copy.deepcopy(clf)
    clf._weights["w_ih"][:, 0], clf._weights["w_ih"][:, 1] = 2.0, -2.0
    clf.mean[:2], clf.std[:2] = 0.0, 1.0
    clf._folded = None
    huge = np.zeros(45)
    huge[:2] = 1e308
    clf.reset()
    clf.step(xs[0][0])
    h, c = clf._h.copy(), clf._c.copy()
    with pytest.raises(hrc.NumericalError, match="overflow"):
        clf.step(huge)
    np.testing.assert_array_equal(clf._h, h)
    np.testing.assert_array_equal(clf._c, c)
    with pytest.raises(hrc.NumericalError, match="overflow"):
        clf.predict_proba(huge[None])
