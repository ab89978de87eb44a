"""hrc.dtw / hrc.oedtw / hrc.OpenEndDtw against dtw-python (the oracle, run inside the tests)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hrc

dtwpy = pytest.importorskip("dtw", reason="dtw-python is the oracle of these tests (extra 'test')")

PATTERNS = ["symmetric1", "symmetric2", "asymmetric"]


def oracle(lm: np.ndarray, step: str, open_end: bool, window: int | None = None):
    """dtw-python on a local cost matrix; None when it finds no path."""
    kwargs = {}
    if window is not None:
        kwargs = {"window_type": "sakoechiba", "window_args": {"window_size": window}}
    try:
        return dtwpy.dtw(lm, step_pattern=step, open_end=open_end, **kwargs)
    except ValueError:
        return None


def oracle_distance(al, step: str) -> float:
    # symmetric1 is not normalizable: dtw-python's normalized distance is NaN, hrc reports raw.
    return al.distance if step == "symmetric1" else al.normalizedDistance


def local_costs(q: np.ndarray, r: np.ndarray, kind: str) -> np.ndarray:
    if kind == "labels":
        return (q[:, None] != r[None, :]).astype(float)
    if kind == "scalar":
        return np.abs(q[:, None] - r[None, :])
    return np.linalg.norm(q[:, None, :] - r[None, :, :], axis=2)


def path_cost(lm: np.ndarray, path: np.ndarray, step: str) -> float:
    """The weighted local cost along a warping path: symmetric2 weighs diagonal steps by 2."""
    total = lm[path[0, 0], path[0, 1]]
    for (i0, j0), (i1, j1) in zip(path[:-1], path[1:]):
        diagonal = i1 - i0 == 1 and j1 - j0 == 1
        total += (2.0 if step == "symmetric2" and diagonal else 1.0) * lm[i1, j1]
    return float(total)


def random_pair(rng: np.random.Generator, kind: str):
    n, m = int(rng.integers(1, 25)), int(rng.integers(1, 25))
    if kind == "scalar":
        return rng.normal(size=n), rng.normal(size=m)
    if kind == "vector":
        d = int(rng.integers(1, 4))
        return rng.normal(size=(n, d)), rng.normal(size=(m, d))
    return rng.integers(0, 4, size=n), rng.integers(0, 4, size=m)


@pytest.mark.parametrize("kind", ["scalar", "vector", "labels"])
@pytest.mark.parametrize("step", PATTERNS)
def test_matches_dtw_python_on_random_cases(kind: str, step: str) -> None:
    rng = np.random.default_rng(abs(hash((kind, step))) % 2**32)
    metric = "mismatch" if kind == "labels" else None
    checked = 0
    for _ in range(120):
        q, r = random_pair(rng, kind)
        lm = local_costs(q, r, kind)
        for open_end in (False, True):
            fn = hrc.oedtw if open_end else hrc.dtw
            if open_end and step == "symmetric1":
                continue  # dtw-python refuses it; checked against truncations below
            want = oracle(lm, step, open_end)
            if want is None:
                with pytest.raises(hrc.InfeasibleError):
                    fn(q, r, step_pattern=step, metric=metric)
                continue
            got = fn(q, r, step_pattern=step, metric=metric, path=True)
            assert got.distance == pytest.approx(oracle_distance(want, step), rel=1e-9, abs=1e-9)
            assert got.end == (want.jmin if open_end else len(r) - 1)
            if kind != "labels":  # labels tie often; the path is unique only for floats
                np.testing.assert_array_equal(got.path[:, 0], want.index1)
                np.testing.assert_array_equal(got.path[:, 1], want.index2)
            assert path_cost(lm, got.path, step) == pytest.approx(got.raw, rel=1e-9, abs=1e-12)
            checked += 1
    assert checked >= 100


@pytest.mark.parametrize("step", PATTERNS)
def test_open_end_is_the_best_truncated_reference(step: str) -> None:
    """D_OE(A, R) = min_j D_DTW(A, R^j) (dissertation §3.2.3), with dtw-python on each R^j;
    this also pins down symmetric1's open end, which dtw-python does not offer."""
    rng = np.random.default_rng(7)
    for _ in range(60):
        q, r = rng.normal(size=int(rng.integers(1, 12))), rng.normal(size=int(rng.integers(1, 12)))
        got = hrc.oedtw(q, r, step_pattern=step)
        values = []
        for j in range(1, len(r) + 1):
            al = oracle(np.abs(q[:, None] - r[None, :j]), step, open_end=False)
            values.append(math.inf if al is None else oracle_distance(al, step))
        assert got.distance == pytest.approx(min(values), rel=1e-9, abs=1e-12)
        assert got.end == int(np.argmin(values))
        row = np.where(np.isfinite(values), values, np.nan)
        np.testing.assert_allclose(got.row, row, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("step", PATTERNS)
def test_sakoe_chiba_window_matches_dtw_python(step: str) -> None:
    rng = np.random.default_rng(11)
    for _ in range(80):
        q, r = rng.normal(size=int(rng.integers(1, 20))), rng.normal(size=int(rng.integers(1, 20)))
        w = int(rng.integers(0, 6))
        lm = np.abs(q[:, None] - r[None, :])
        for open_end in (False, True):
            if open_end and step == "symmetric1":
                continue
            want = oracle(lm, step, open_end, window=w)
            fn = hrc.oedtw if open_end else hrc.dtw
            if want is None or not math.isfinite(want.distance):
                with pytest.raises(hrc.InfeasibleError):
                    fn(q, r, step_pattern=step, window=w)
                continue
            got = fn(q, r, step_pattern=step, window=w)
            assert got.distance == pytest.approx(oracle_distance(want, step), rel=1e-9)
            if open_end:
                assert got.end == want.jmin


def test_precomputed_cost_matrix_matches_dtw_python() -> None:
    rng = np.random.default_rng(3)
    for step in PATTERNS:
        lm = rng.random((9, 13))
        for open_end in (False, True):
            if open_end and step == "symmetric1":
                continue
            want = oracle(lm, step, open_end)
            fn = hrc.oedtw if open_end else hrc.dtw
            if want is None:
                continue
            got = fn(lm, step_pattern=step, metric="precomputed")
            assert got.distance == pytest.approx(oracle_distance(want, step), rel=1e-9)


def test_hand_computed_symmetric2() -> None:
    # d = |q_i - r_j| for q = [0, 1], r = [0, 2, 1]: rows [0 2 1] and [1 1 0].
    # g row 0: 0, 2, 3; row 1: 1, min(0+2, 1+1, 2+1) = 2, min(2+0, 2+0, 3+0) = 2.
    res = hrc.dtw([0.0, 1.0], [0.0, 2.0, 1.0])
    assert res.raw == 2.0 and res.distance == pytest.approx(2 / 5) and res.end == 2
    oe = hrc.oedtw([0.0, 1.0], [0.0, 2.0, 1.0])
    np.testing.assert_allclose(oe.row, [1 / 3, 2 / 4, 2 / 5])
    assert oe.end == 0 and oe.distance == pytest.approx(1 / 3)


def test_hand_computed_asymmetric_and_labels() -> None:
    # asymmetric: every step advances the query; first row holds g[0,0] only.
    res = hrc.oedtw([1.0, 2.0], [1.0, 5.0, 2.0], step_pattern="asymmetric")
    # g[1,:] = d + min(g[0,j], g[0,j-1], g[0,j-2]) = [1+0, 3+0, 0+0] -> normalized by n = 2.
    np.testing.assert_allclose(res.row, [0.5, 1.5, 0.0])
    assert res.end == 2 and res.distance == 0.0
    # A query repeating the reference's prefix matches it at zero cost.
    lab = hrc.oedtw([4, 4, 7, 7, 7], [4, 7, 1, 2], metric="mismatch")
    assert lab.distance == 0.0 and lab.end == 1


def test_ties_go_to_the_smallest_end_index() -> None:
    res = hrc.oedtw([3], [3, 3, 3], metric="mismatch", step_pattern="asymmetric")
    assert res.end == 0


KINDS = {
    "scalar": lambda rng, n: rng.normal(size=n),
    "vector": lambda rng, n: rng.normal(size=(n, 3)),
    "labels": lambda rng, n: rng.integers(0, 3, size=n),
}


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("step", PATTERNS)
def test_streaming_equals_batch_at_every_prefix(kind: str, step: str) -> None:
    rng = np.random.default_rng(5)
    metric = "mismatch" if kind == "labels" else None
    for window in (None, 4):
        q, r = KINDS[kind](rng, 40), KINDS[kind](rng, 17)
        stream = hrc.OpenEndDtw(r, step_pattern=step, metric=metric, window=window)
        accepted = 0
        for k in range(1, len(q) + 1):
            try:
                got = stream.push(q[k - 1])
            except hrc.InfeasibleError:
                with pytest.raises(hrc.InfeasibleError):
                    hrc.oedtw(q[:k], r, step_pattern=step, metric=metric, window=window)
                break
            want = hrc.oedtw(q[:k], r, step_pattern=step, metric=metric, window=window)
            assert got.distance == want.distance  # exactly, not approximately
            assert got.raw == want.raw and got.end == want.end
            np.testing.assert_array_equal(got.row, want.row)
            accepted = k
        assert len(stream) == accepted
        stream.reset()
        assert len(stream) == 0


@pytest.mark.parametrize("step", PATTERNS)
def test_streaming_refuses_an_overflowing_prefix_where_batch_does(step: str) -> None:
    # Before, pushes of ~1e307 went on past the batch's overflow bound until cells of the row
    # overflowed to inf and read as unreachable (NaN in the row), then InfeasibleError.
    r = np.array([0.0, 1.0, 2.0])
    stream = hrc.OpenEndDtw(r, step_pattern=step)
    q = np.full(40, 1e307)
    for k in range(1, len(q) + 1):
        try:
            want = hrc.oedtw(q[:k], r, step_pattern=step)
        except hrc.NumericalError as batch_error:
            with pytest.raises(hrc.NumericalError, match="overflow") as info:
                stream.push(q[k - 1])
            assert str(info.value) == str(batch_error)
            break
        got = stream.push(q[k - 1])
        np.testing.assert_array_equal(got.row, want.row)
    else:
        pytest.fail("the batch bound was never reached")
    assert len(stream) == k - 1


def test_a_refused_overflowing_push_changes_nothing() -> None:
    r = np.array([0.0, 1.0, 2.0, 1.5])
    hit, clean = hrc.OpenEndDtw(r), hrc.OpenEndDtw(r)
    hit.push(0.5), clean.push(0.5)
    with pytest.raises(hrc.NumericalError, match="overflow"):
        hit.push(np.finfo(float).max)
    for x in (1.5, 2.0):
        a, b = hit.push(x), clean.push(x)
        assert (a.distance, a.raw, a.end) == (b.distance, b.raw, b.end)
        np.testing.assert_array_equal(a.row, b.row)
    want = hrc.oedtw([0.5, 1.5, 2.0], r)
    assert (a.distance, a.end) == (want.distance, want.end)


def test_streaming_rejects_bad_samples_without_changing_state() -> None:
    stream = hrc.OpenEndDtw(np.zeros((5, 2)))
    stream.push([0.0, 0.0])
    with pytest.raises(hrc.ShapeError):
        stream.push([1.0, 2.0, 3.0])
    with pytest.raises(hrc.NonFiniteError):
        stream.push([np.nan, 0.0])
    assert len(stream) == 1
    labels = hrc.OpenEndDtw([1, 2, 3], metric="mismatch")
    with pytest.raises(hrc.ShapeError):
        labels.push("a")
    scalar = hrc.OpenEndDtw([1.0, 2.0])
    with pytest.raises(hrc.ShapeError):
        scalar.push([1.0, 2.0])


@pytest.mark.parametrize(
    "call, error, words",
    [
        (lambda: hrc.dtw([], [1.0]), hrc.EmptyInputError, "query"),
        (lambda: hrc.dtw([1.0], []), hrc.EmptyInputError, "reference"),
        (lambda: hrc.dtw([1.0, np.nan], [1.0]), hrc.NonFiniteError, "finite"),
        (lambda: hrc.oedtw([1.0], [np.inf]), hrc.NonFiniteError, "finite"),
        (lambda: hrc.dtw(np.zeros((3, 2)), np.zeros((3, 3))), hrc.ShapeError, "dimension"),
        (lambda: hrc.dtw(np.zeros(3), np.zeros((3, 3))), hrc.InvalidArgumentError, "kind"),
        (lambda: hrc.dtw(np.zeros((2, 2, 2)), [1.0]), hrc.ShapeError, "dimension"),
        (lambda: hrc.dtw([0.0, 0.0], np.zeros(4), step_pattern="asymmetric"), hrc.InfeasibleError, r"2 \* query length - 1"),
        (lambda: hrc.dtw([1.0], [1.0], step_pattern="symmetricP05"), hrc.UnknownNameError, "symmetric2"),
        (lambda: hrc.dtw([1.0], [1.0], metric="cosine"), hrc.UnknownNameError, "mismatch"),
        (lambda: hrc.dtw([1.5, 2.0], [1, 2], metric="mismatch"), hrc.ShapeError, "integer labels"),
        (lambda: hrc.dtw([1.0], [1.0], window=-1), hrc.InvalidArgumentError, "window"),
        (lambda: hrc.dtw(np.zeros((2, 2)), [1.0], metric="precomputed"), hrc.InvalidArgumentError, "reference=None"),
        (lambda: hrc.dtw([1.0]), hrc.ShapeError, "reference"),
        (lambda: hrc.dtw(["a"], ["b"]), hrc.ShapeError, "real numbers, got list of <U1 values"),
        (lambda: hrc.dtw(np.arange(10.0), np.arange(2.0), window=1), hrc.InfeasibleError, "window"),
        (lambda: hrc.OpenEndDtw([]), hrc.EmptyInputError, "reference"),
        (lambda: hrc.OpenEndDtw(np.zeros((2, 2)), metric="precomputed"), hrc.InvalidArgumentError, "precomputed"),
        (lambda: hrc.dtw(np.array([[1.0, -0.5]]), metric="precomputed"), hrc.InvalidArgumentError, "non-negative"),
        (lambda: hrc.dtw(np.full((2, 3), 1e308), metric="precomputed"), hrc.NumericalError, "overflow"),
        (lambda: hrc.oedtw([1e308, -1e308], [-1e308]), hrc.NumericalError, "overflow"),
        (lambda: hrc.OpenEndDtw([-1e308]).push(1e308), hrc.NumericalError, "overflow"),
        # The distance fits in f64 but the squares summed on the way do not.
        (lambda: hrc.oedtw(np.full((2, 2), 1e200), np.zeros((3, 2))), hrc.NumericalError, "overflow"),
        (lambda: hrc.OpenEndDtw(np.zeros((3, 2))).push([1e200, 0.0]), hrc.NumericalError, "overflow"),
        # Windows that are not integers were a TypeError, huge negative ones an OverflowError.
        (lambda: hrc.dtw([1.0], [1.0], window=1.5), hrc.InvalidArgumentError, "half-width"),
        (lambda: hrc.dtw([1.0], [1.0], window="2"), hrc.InvalidArgumentError, "half-width"),
        (lambda: hrc.OpenEndDtw([1.0], window=-(2**70)), hrc.InvalidArgumentError, "half-width"),
    ],
)
def test_bad_input_raises_a_clear_value_error(call, error, words) -> None:
    with pytest.raises(error, match=words) as info:
        call()
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, hrc.HrcError)


def test_fuzzed_inputs_never_escape_as_anything_but_hrc_errors() -> None:
    hypothesis = pytest.importorskip("hypothesis")
    from hypothesis import given, settings
    from hypothesis import strategies as st
    from hypothesis.extra import numpy as hnp

    arrays = hnp.arrays(
        np.float64,
        hnp.array_shapes(min_dims=1, max_dims=3, min_side=0, max_side=6),
        elements=st.floats(allow_nan=True, allow_infinity=True, width=64),
    )

    @settings(max_examples=300, deadline=None)
    @given(arrays, arrays, st.sampled_from(PATTERNS + ["bogus"]), st.sampled_from([None, "mismatch", "precomputed"]),
           st.one_of(st.none(), st.integers(-2, 8)), st.booleans())
    def check(q, r, step, metric, window, open_end):
        fn = hrc.oedtw if open_end else hrc.dtw
        try:
            if metric == "precomputed":
                res = fn(q, step_pattern=step, metric=metric, window=window)
            else:
                res = fn(q, r, step_pattern=step, metric=metric, window=window, path=True)
        except hrc.HrcError:
            return
        assert math.isfinite(res.distance) and 0 <= res.end
        assert res.path is None or len(res.path) >= 1

    check()
    assert hypothesis.__version__


def test_windows_beyond_int64_are_no_window() -> None:
    """A half-width wider than any series (2**63 and up raised OverflowError) is no window."""
    rng = np.random.default_rng(5)
    q, r = rng.normal(size=9), rng.normal(size=14)
    for step in PATTERNS:
        want = hrc.oedtw(q, r, step_pattern=step)
        for w in (2**63, 2**200, np.uint64(2**64 - 1)):
            got = hrc.oedtw(q, r, step_pattern=step, window=w)
            assert (got.distance, got.end) == (want.distance, want.end)
            np.testing.assert_array_equal(got.row, want.row)
        stream = hrc.OpenEndDtw(r, step_pattern=step, window=2**100)
        for x in q:
            last = stream.push(float(x))
        assert (last.distance, last.end) == (want.distance, want.end)


def test_a_path_too_large_to_keep_is_an_error_not_an_abort() -> None:
    """path=True stores two n x m tables: 2**15 x (2**13 + 1) cells raised no error and the
    allocation of 2**15 x 2**15 aborted the process; now both are refused up front."""
    q, r = np.zeros(2**15), np.zeros(2**13 + 1)
    with pytest.raises(hrc.InvalidArgumentError, match="path=True"):
        hrc.dtw(q, r, path=True)
    with pytest.raises(hrc.InvalidArgumentError, match="path=True"):
        hrc.oedtw(q, q, path=True)
    assert hrc.oedtw(q, r).distance == 0.0  # without the path: O(m) memory
