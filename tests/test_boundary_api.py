"""Arguments of the wrong kind at public functions that failed deep inside, with a bare
AttributeError or TypeError (or numpy's UFuncTypeError), or were taken silently: each must now
raise hrc's error, whose message starts with the argument's name, and give on valid input what
it gave before (compared with a copy of the old code, or with canonical input)."""

from __future__ import annotations

import re
import types

import numpy as np
import pytest

import hrc
from hrc import EmptyInputError, InvalidArgumentError, NonFiniteError, ShapeError, UnknownNameError


# ----------------------------------------------------------------------------- min_jerk
@pytest.mark.parametrize("bad, cls, msg", [
    pytest.param(None, ShapeError, "tau: expected real numbers .*got None", id="None"),
    pytest.param("x", ShapeError, "tau: expected real numbers, got str", id="str"),
    pytest.param(["0.1", "0.2"], ShapeError, "tau: expected real numbers", id="text-list"),
    pytest.param(np.array([0.1, 0.2]) + 1e-3j, ShapeError, "tau: expected real numbers", id="complex"),
    pytest.param([[0.1, 0.2], [0.3]], ShapeError, "tau: expected real numbers", id="ragged"),
    pytest.param(np.ma.masked_array([0.1, 0.2], mask=[0, 1]), ShapeError, "tau: masked values", id="masked"),
    pytest.param(np.nan, NonFiniteError, "tau: expected numbers that are not NaN .*got 1 NaN", id="nan"),
    pytest.param([0.2, np.nan, 0.5, np.nan], NonFiniteError, "tau: .*got 2 NaN", id="nan-list"),
])
def test_min_jerk_shape_refuses_what_is_not_real(bad, cls, msg):
    """shape(None) was numpy's TypeError "'>=' not supported", shape("x") a UFuncTypeError,
    complex input a profile of complex numbers and NaN a NaN profile."""
    from hrc.prediction import min_jerk

    with pytest.raises(cls, match=msg):
        min_jerk.shape(bad)


def _old_shape(tau):
    """``min_jerk.shape`` before the checks."""
    tau = np.clip(tau, 0.0, 1.0)
    return tau**3 * (10 - 15 * tau + 6 * tau**2)


@pytest.mark.parametrize("tau", [
    pytest.param(0.5, id="float"), pytest.param(2, id="int"), pytest.param(-1.0, id="negative"),
    pytest.param(np.float64(0.3), id="np.float64"), pytest.param(np.float32(0.3), id="np.float32"),
    pytest.param(np.inf, id="inf"), pytest.param(-np.inf, id="-inf"),
    pytest.param([0.0, 0.25, 1.0, 1.5], id="list"), pytest.param([0, 1, 2], id="int-list"),
    pytest.param(np.linspace(-0.2, 1.2, 15), id="array"), pytest.param(np.linspace(0, 1, 7, dtype=np.float32), id="float32"),
    pytest.param(np.arange(6).reshape(2, 3) / 5.0, id="2-D"), pytest.param(np.array(0.7), id="0-d"),
    pytest.param(np.array([], dtype=float), id="empty"),
])
def test_min_jerk_shape_valid_input_unchanged(tau):
    from hrc.prediction import min_jerk

    got, want = min_jerk.shape(tau), _old_shape(tau)
    assert type(got) is type(want) and np.asarray(got).dtype == np.asarray(want).dtype
    assert np.array_equal(got, want)


def test_min_jerk_predict_refuses_a_step_of_too_many_points():
    """dt = 1e-300 was numpy's "Maximum allowed size exceeded" from np.arange (a smaller step,
    gigabytes of points)."""
    from hrc.prediction import min_jerk

    g = np.array([0.3, -0.1, 0.05])
    t = np.linspace(0.0, 0.5, 16)
    x = min_jerk.shape(t / 0.9)[:, None] * g
    with pytest.raises(InvalidArgumentError, match=r"dt: a step of 1e-300 s to T = .* points, at most 1000000"):
        min_jerk.predict(t, x, g, 1e-300)
    times, pos, T = min_jerk.predict(t, x, g, 1e-5)  # about 4e4 points: as before
    ref = np.arange(t[-1] + 1e-5, max(T, t[-1] + 1e-5) + 1e-12, 1e-5)
    assert np.array_equal(times, ref)
    assert np.array_equal(pos, x[0] + _old_shape(ref / T)[:, None] * (g - x[0]))


# ----------------------------------------------------------------------------- learn_prior
def _model(n_axes=3):
    return hrc.SigmaLognormal(np.array([[[0.2, -0.05, -1.0, 0.3], [0.02, -0.03, -0.5, 0.2],
                                         [0.01, -0.04, -0.2, 0.15]]] * n_axes))


def _action(T=0.9, k=28, g=(0.3, 0.2, 0.1)):
    t = np.linspace(0.0, T, k)
    s = t / T
    return t, (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * np.array(g)


def _trials():
    return [_action(), _action(1.0, 31, (0.28, 0.22, 0.12)), _action(0.8, 25)]


def test_learn_prior_names_a_model_that_is_not_one():
    """learn_prior(None, None) was "object of type 'NoneType' has no len()"; a model of the wrong
    class with trials, the adapter's "settings: a value of the wrong type"."""
    from hrc.prediction.long_term import learn_prior

    for bad, got in ((None, "NoneType"), ("x", "str"), (object(), "object")):
        with pytest.raises(InvalidArgumentError, match=f"model: expected a three-axis hrc.SigmaLognormal, got {got}"):
            learn_prior(bad, _trials())
    with pytest.raises(InvalidArgumentError, match="model: expected a three-axis hrc.SigmaLognormal, got NoneType"):
        learn_prior(None, None)


@pytest.mark.parametrize("bad, got", [
    pytest.param(None, "NoneType", id="None"), pytest.param("ab", "str", id="str"),
    pytest.param(5, "int", id="int"), pytest.param((tr for tr in [0, 1]), "generator", id="generator"),
    pytest.param(np.zeros((2, 2)), "ndarray", id="ndarray"),
])
def test_learn_prior_refuses_trials_that_are_not_a_list(bad, got):
    from hrc.prediction.long_term import learn_prior

    with pytest.raises(ShapeError, match=f"trials: expected a list of \\(t, x\\) training trials, got {got}"):
        learn_prior(_model(), bad)


def test_learn_prior_names_the_trial_that_is_wrong():
    """A trial that was not a pair failed to unpack (TypeError, ValueError); a trial's array
    errors named "t" or "x", not which trial."""
    from hrc.prediction.long_term import learn_prior

    m = _model()
    good = _action()
    t, x = good
    for trial, msg in (
        (None, r"trials\[1\]: expected a \(t, x\) pair, got NoneType"),
        (3.0, r"trials\[1\]: expected a \(t, x\) pair, got float"),
        ((t, x, t), r"trials\[1\]: expected a \(t, x\) pair, got tuple of length 3"),
        ([t], r"trials\[1\]: expected a \(t, x\) pair, got list of length 1"),
        ((None, x), r"trials\[1\] t: expected shape \(T,\) with T >= 2 \(time stamps, s\), got \(\)"),
        ((t[:1], x[:1]), r"trials\[1\] t: expected shape \(T,\) with T >= 2"),
        ((t, x[:, :2]), r"trials\[1\] x: expected shape \(28, 3\) \(positions, m\), got \(28, 2\)"),
        ((t, None), r"trials\[1\] x: expected shape \(28, 3\)"),
        (("x", x), r"trials\[1\] t: expected real numbers, got str"),
        ((t, x + 1e-3j), r"trials\[1\] x: expected real numbers"),
    ):
        with pytest.raises(ShapeError, match=msg):
            learn_prior(m, [good, trial])
    bad = x.copy()
    bad[3, 1] = np.nan
    with pytest.raises(NonFiniteError, match=r"trials\[1\] x must be finite"):
        learn_prior(m, [good, (t, bad)])
    with pytest.raises(NonFiniteError, match=r"trials\[0\] t must be finite"):
        learn_prior(m, [(np.r_[t[:-1], np.inf], x), good])
    with pytest.raises(InvalidArgumentError, match=r"trials\[2\] t: time must be strictly increasing"):
        learn_prior(m, [good, good, (t[::-1], x)])


def test_learn_prior_keeps_its_other_refusals():
    from hrc.prediction.long_term import learn_prior

    with pytest.raises(EmptyInputError, match=r"trials: expected at least 2 training trials \(t, x\), got 1"):
        learn_prior(_model(), [_action()])
    with pytest.raises(InvalidArgumentError, match="settings: expected a dict of hrc.LognormalAdapter keyword arguments or None, got str"):
        learn_prior(_model(), _trials(), "x")
    with pytest.raises(InvalidArgumentError, match="settings: unknown setting"):
        learn_prior(_model(), _trials(), {"gama": 1.0})


def test_learn_prior_refuses_a_model_of_another_number_of_axes():
    """It was the core's ShapeError, then (with the adapter's settings check) a "settings: a
    value of the wrong type" naming the model only in its text."""
    from hrc.prediction.long_term import learn_prior

    for n in (1, 2):
        with pytest.raises(InvalidArgumentError, match=f"model: expected a three-axis hrc.SigmaLognormal, got one of {n} axes"):
            learn_prior(_model(n), _trials())


def _old_learn_prior(model, trials, settings=None):
    """``learn_prior`` before the checks."""
    from hrc.prediction.long_term import fit_beta

    fits = [fit_beta(model, t, x, settings) for t, x in trials]
    betas = np.array([b for b, _ in fits])
    res = np.concatenate([r for _, r in fits])
    n3 = betas.shape[2]
    ident = np.tile([1.0, 0.0, 1.0], n3 // 3)
    out = np.empty((3, n3, n3))
    for k in range(3):
        d = betas[:, k, :] - ident
        cov = d.T @ d / len(trials)
        cov += 1e-6 * max(float(np.diag(cov).max()), 1e-12) * np.eye(n3)
        r = float(np.mean(res[:, k] ** 2))
        info = r * np.linalg.inv(cov)
        out[k] = 0.5 * (info + info.T)
    return out


def test_learn_prior_valid_input_unchanged():
    from hrc.prediction.long_term import learn_prior

    m, trials = _model(), _trials()
    want = _old_learn_prior(m, trials)
    assert np.all(np.isfinite(want))
    assert np.array_equal(learn_prior(m, trials), want)
    assert np.array_equal(learn_prior(m, tuple(trials)), want)
    assert np.array_equal(learn_prior(m, [[t.tolist(), x.tolist()] for t, x in trials]), want)
    assert np.array_equal(learn_prior(m, [(t.astype(np.float32), x) for t, x in trials]),
                          _old_learn_prior(m, [(t.astype(np.float32), x) for t, x in trials]))
    s = {"gamma": (1.0, 1.0, 0.02)}
    assert np.array_equal(learn_prior(m, trials, s), _old_learn_prior(m, trials, s))


# ----------------------------------------------------------------------------- features
def _frame(V=None):
    rng = np.random.default_rng(3)
    if V is None:
        return rng.random((21, 2)) * 640, rng.random(3)
    return rng.random((V, 21, 2)) * 640, rng.random((V, 3))


@pytest.mark.parametrize("bad, msg", [
    pytest.param(None, "expected real numbers .*got None", id="None"),
    pytest.param("x", "expected real numbers, got str", id="str"),
    pytest.param(np.zeros((21, 2)) + 1e-3j, "expected real numbers", id="complex"),
    pytest.param([[0.1, 0.2], [0.3]], "expected real numbers", id="ragged"),
])
def test_check_bounds_refuses_what_is_not_real(bad, msg):
    """check_bounds(None, None) was "bad operand type for abs()", "x" numpy's UFuncTypeError."""
    from hrc.recognition.features import check_bounds

    kp, h = _frame()
    with pytest.raises(ShapeError, match=f"kp: {msg}"):
        check_bounds(bad, h)
    with pytest.raises(ShapeError, match=f"h: {msg}"):
        check_bounds(kp, bad)
    with pytest.raises(ShapeError, match="kp: "):
        check_bounds(None, None)


def test_check_bounds_refuses_shapes_and_nan():
    """Any shape was taken, and a NaN (the maximum of the magnitudes was NaN) hid every other
    coordinate from the bound."""
    from hrc.recognition.features import check_bounds

    kp, h = _frame()
    for bad in (kp[:20], kp.T, kp.reshape(-1)[:40], kp[None, None]):
        with pytest.raises(ShapeError, match=r"kp: expected the keypoints \(px\) of a frame, \(21, 2\) or \(42,\), or of V frames"):
            check_bounds(bad, h)
    with pytest.raises(ShapeError, match=r"h: expected shape \(3,\) \(a hand position in m per keypoint frame\), got \(2,\)"):
        check_bounds(kp, h[:2])
    kv, hv = _frame(5)
    with pytest.raises(ShapeError, match=r"h: expected shape \(5, 3\) .*got \(3,\)"):
        check_bounds(kv, h)
    with pytest.raises(ShapeError, match=r"h: expected shape \(3,\) .*got \(5, 3\)"):
        check_bounds(kp, hv)
    bad = kp.copy()
    bad[0, 0], bad[4, 1] = np.nan, 2e6
    with pytest.raises(NonFiniteError, match="kp: expected coordinates of frames that give a feature, got 1 NaN"):
        check_bounds(bad, h)
    with pytest.raises(NonFiniteError, match="h: expected coordinates of frames that give a feature, got 3 NaN"):
        check_bounds(kp, np.full(3, np.nan))


def test_check_bounds_names_its_arguments_beyond_the_bounds():
    """Beyond the bounds the check refused as before, as "keypoints" and "hand" (the stream's
    names; check_bounds' arguments are kp and h)."""
    from hrc.recognition.features import check_bounds

    kp, h = _frame()
    big = kp.copy()
    big[3, 1] = 2e6
    with pytest.raises(InvalidArgumentError, match=r"kp: a coordinate of 2e\+06 px is beyond 1e\+06 px"):
        check_bounds(big, h)
    with pytest.raises(InvalidArgumentError, match=r"kp: a coordinate of inf px is beyond"):
        check_bounds(np.where(big > 1e6, np.inf, big), h)
    with pytest.raises(InvalidArgumentError, match=r"h: a coordinate of 2e\+04 m is beyond 10000 m"):
        check_bounds(kp, [0.0, 2e4, 0.0])


def test_check_bounds_valid_input_unchanged():
    from hrc.recognition.features import MAX_PIXEL, check_bounds

    kp, h = _frame()
    kv, hv = _frame(4)
    edge = np.full((21, 2), MAX_PIXEL)
    for args in ((kp, h), (kp.reshape(-1), h), (kp.tolist(), h.tolist()), (kv, hv), (kv.reshape(4, -1), hv),
                 (np.zeros((0, 21, 2)), np.zeros((0, 3))), (edge, np.full(3, -1e4)),
                 (kp.astype(np.float32), h.astype(int)), (np.zeros((21, 2), dtype=int), (0, 0, 0))):
        assert check_bounds(*args) is None


def test_feature_stream_and_sequence_features_refuse_what_is_not_real():
    """Checked already (None, text and wrong shapes are ShapeErrors naming the argument; NaN is
    a lost frame): kept."""
    from hrc.recognition import FeatureStream, sequence_features

    kp, h = _frame()
    for bad, msg in ((None, "got shape \\(\\)"), ("x", "expected real numbers, got str"), (kp[:20], "got shape \\(20, 2\\)")):
        with pytest.raises(ShapeError, match=f"keypoints: .*{msg}"):
            FeatureStream().step(bad, h, 0.0)
    for bad in (None, "x", h[:2]):
        with pytest.raises(ShapeError, match="hand: "):
            FeatureStream().step(kp, bad, 0.0)
    for bad in (None, "x", [0.0, 1.0]):
        with pytest.raises(ShapeError, match="t: expected"):
            FeatureStream().step(kp, h, bad)
    assert FeatureStream().step(np.full((21, 2), np.nan), h, 0.0) is None
    kv, hv = _frame(3)
    t = np.array([0.0, 0.1, 0.2])
    for args, name in (((None, hv, t), "keypoints"), (("x", hv, t), "keypoints"), ((kv, None, t), "hand and t"),
                       ((kv, hv, "x"), "t"), ((kv, hv[:2], t), "hand and t")):
        with pytest.raises(ShapeError, match=f"{name}: "):
            sequence_features(*args)
    big = kv.copy()
    big[1, 0, 0] = 2e6
    with pytest.raises(InvalidArgumentError, match="keypoints: a coordinate of 2e\\+06 px is beyond"):
        sequence_features(big, hv, t)
    fs = FeatureStream()
    fs.step(kv[0], hv[0], 0.0)
    with pytest.raises(InvalidArgumentError, match="hand: a coordinate of 2e\\+04 m is beyond"):
        fs.step(kv[1], [0.0, 2e4, 0.0], 0.1)


def test_feature_stream_and_sequence_features_valid_input_unchanged():
    from hrc.recognition import FeatureStream, sequence_features

    kv, hv = _frame(6)
    t = np.arange(6) * 0.05
    kv[2, 3, 0] = np.nan  # a lost frame
    feats, valid = sequence_features(kv, hv, t)
    assert valid.tolist() == [True, True, False, True, True, True]
    want = [np.r_[np.zeros(42), hv[0]]]
    prev = 0
    for k in (1, 3, 4, 5):
        want.append(np.r_[((kv[k] - kv[prev]) / (t[k] - t[prev])).reshape(-1), hv[k]])
        prev = k
    assert np.array_equal(feats, np.array(want))
    fs = FeatureStream()
    stream = [fs.step(kv[k].tolist(), tuple(hv[k]), np.float64(t[k])) for k in range(6)]
    assert stream[2] is None
    assert np.array_equal(np.array([x for x in stream if x is not None]), feats)


# ----------------------------------------------------------------------------- separation
def _desktop():
    from hrc.planning.tasks import demonstrations, desktop_actions, desktop_model

    return hrc.TaskModel.from_demonstrations(demonstrations(desktop_model()), objects=desktop_actions())


@pytest.mark.parametrize("name", ["human_chain", "enabled_subtasks"])
def test_separation_helpers_refuse_a_model_or_state_of_the_wrong_kind(name):
    """Both were AttributeError "'NoneType' object has no attribute 'human_action'" (and
    'root', 'parent' for a model of the wrong class)."""
    from hrc.planning import separation
    from hrc.planning.separation import TaskState

    f = getattr(separation, name)
    model = _desktop()
    for bad, got in ((None, "NoneType"), ("x", "str"), (model.nested(), "str"), ({1: 2}, "dict")):
        with pytest.raises(InvalidArgumentError, match=f"model: expected an hrc.TaskModel, got {got}"):
            f(bad, TaskState(frozenset(), 1))
    with pytest.raises(InvalidArgumentError, match="model: expected an hrc.TaskModel, got NoneType"):
        f(None, None)
    for bad, got in ((None, "NoneType"), ("x", "str"), ([1, 2], "list"), (3, "int")):
        with pytest.raises(InvalidArgumentError, match=f"state: expected a TaskState or a dict, got {got}"):
            f(model, bad)
    with pytest.raises(UnknownNameError, match=r"unknown state key\(s\) \['human'\]"):
        f(model, {"human": 1})
    with pytest.raises(InvalidArgumentError, match="state.human_action: expected an integer action id"):
        f(model, {"human_action": "1"})


@pytest.mark.parametrize("name", ["human_chain", "enabled_subtasks"])
def test_separation_helpers_refuse_a_state_of_another_model(name):
    """An unknown action was ignored (enabled_subtasks) or TaskModel.parent's error (human_chain)."""
    from hrc.planning import separation
    from hrc.planning.separation import TaskState

    f = getattr(separation, name)
    model = _desktop()
    for st, what in ((TaskState(frozenset(), 99), "human_action"), (TaskState(frozenset({1, 42, 99}), 3), "done"),
                     (TaskState(frozenset(), 1, 0.0, 99), "robot_action")):
        with pytest.raises(UnknownNameError, match=rf"state.{what}: unknown action\(s\) \[{42 if what == 'done' else 99}(, 99)?\]; expected ids in \[1, 2, 3, 4, 5, 6, 7, 8, 9\]"):
            f(model, st)
    with pytest.raises(UnknownNameError, match=r"state.human_action: unknown action\(s\) \[10\]"):
        f(model, TaskState(frozenset(), 10))  # the root entry's id: not an action


def test_enabled_subtasks_refuses_an_exclude_that_is_not_actions():
    """exclude=None was "'NoneType' object is not iterable"; True was taken as action 1, text
    and unknown ids were ignored."""
    from hrc.planning.separation import TaskState, enabled_subtasks

    model = _desktop()
    st = TaskState(frozenset(), None)
    for bad, msg in ((None, "expected an iterable of integer action ids, got None"),
                     (3, "expected an iterable of integer action ids, got 3"),
                     ([True], r"expected an integer action id .*got True \(bool\)"),
                     ("12", r"expected an integer action id .*got '1' \(str\)"),
                     ([1.5], r"expected an integer action id .*got 1.5 \(float\)"),
                     ([None], r"expected an integer action id .*got None \(NoneType\)")):
        with pytest.raises(InvalidArgumentError, match=f"exclude: {msg}"):
            enabled_subtasks(model, st, bad)
    with pytest.raises(UnknownNameError, match=r"exclude: unknown action\(s\) \[0, 99\]; expected ids in \[1, 2"):
        enabled_subtasks(model, st, [99, 0, 1])


def _old_human_chain(model, state):
    """``separation.human_chain`` before the checks."""
    a = state.human_action
    if a is None:
        return ()
    p = model.parent(a)
    if p is not None and model.relation(p) == "s" and all(model.is_atom(c) for c in model.children(p)):
        kids = model.children(p)
        rest = [c for c in kids[kids.index(a) + 1 :] if c not in state.done and c != state.robot_action]
        return (a, *rest)
    return (a,)


def _old_enabled_subtasks(model, state, exclude=()):
    """``separation.enabled_subtasks`` before the checks."""
    busy = set(exclude) | {x for x in (state.human_action, state.robot_action) if x is not None}
    done = state.done
    order, stack = [], [model.root]
    while stack:
        node = stack.pop()
        order.append(node)
        stack.extend(model.children(node))
    finished = {}
    for node in reversed(order):
        finished[node] = node in done if model.is_atom(node) else all(finished[c] for c in model.children(node))
    out = []
    stack = [model.root]
    while stack:
        node = stack.pop()
        if finished[node]:
            continue
        if model.is_atom(node):
            if node not in busy:
                out.append((node,))
            continue
        kids = model.children(node)
        if model.relation(node) != "s":
            stack.extend(reversed(kids))
        elif all(model.is_atom(c) for c in kids):
            rest = tuple(c for c in kids if c not in done)
            if not any(c in busy for c in rest):
                out.append(rest)
        else:
            stack.append(next(c for c in kids if not finished[c]))
    return out


def test_separation_helpers_valid_input_unchanged():
    from hrc.planning.separation import SeparationPlanner, TaskState, enabled_subtasks, human_chain
    from hrc.planning.task_model import Action

    rng = np.random.default_rng(7)
    models = [_desktop()] + [hrc.TaskModel.from_nested(n, {a: Action(a, "m", f"o{a % 3}") for a in range(1, 8)})
                             for n in ("s(1,2,3,4,5,6,7)", "p(s(1,2),s(3,4),i(5,6,7))", "i(s(1,p(2,3)),s(4,5,6),7)")]
    compared = 0
    for model in models:
        ids = sorted(model.actions)
        for _ in range(40):
            done = frozenset(a for a in ids if rng.random() < 0.4)
            rest = [a for a in ids if a not in done]
            human, robot = (int(rng.choice(rest)) if rest and rng.random() < 0.7 else None for _ in range(2))
            robot = robot if robot != human else None
            st = TaskState(done, human, 0.5, robot)
            chain = _old_human_chain(model, st)
            assert human_chain(model, st) == chain
            ex = [a for a in rest if rng.random() < 0.2]
            want = _old_enabled_subtasks(model, st, ex)
            for exclude in (ex, tuple(ex), set(ex), np.array(ex, dtype=int), [float(a) for a in ex],
                            [np.int64(a) for a in ex], (a for a in ex)):
                assert enabled_subtasks(model, st, exclude) == want
            assert enabled_subtasks(model, st) == _old_enabled_subtasks(model, st)
            assert enabled_subtasks(model, st, chain) == _old_enabled_subtasks(model, st, chain)
            compared += 1
    assert compared == 160
    # The planner's horizon, which calls both with a checked state: unchanged.
    p = SeparationPlanner(models[0])
    hz = p.horizon({"done": [], "human_action": 1, "human_remaining": 0.5})
    assert hz.human_chain == (1, 2) and set(hz.subtasks) == {(3, 4), (5, 6), (8, 9)}


def test_separation_helpers_take_a_state_dict_as_the_planner_does():
    """A dict of TaskState's fields (what SeparationPlanner.horizon takes) was an
    AttributeError; it is now read by TaskState.coerce, checked as there."""
    from hrc.planning.separation import TaskState, enabled_subtasks, human_chain

    model = _desktop()
    as_dict = {"done": [1, 3], "human_action": 2, "human_remaining": 0.5, "robot_action": 4}
    st = TaskState(frozenset({1, 3}), 2, 0.5, 4)
    assert human_chain(model, as_dict) == _old_human_chain(model, st) == (2,)
    assert enabled_subtasks(model, as_dict, [2]) == _old_enabled_subtasks(model, st, [2])
    assert enabled_subtasks(model, {"done": [1, 2]}) == _old_enabled_subtasks(model, TaskState(frozenset({1, 2})))


# ----------------------------------------------------------------------------- TaskModel
def _acts(ids=(1, 2, 3)):
    from hrc.planning.task_model import Action

    return {a: Action(a, "m", f"o{a}") for a in ids}


def test_task_model_constructor_refuses_arguments_of_the_wrong_kind():
    """TaskModel(None, None, None) was AttributeError "'NoneType' object has no attribute
    'items'"; a table of tuples AttributeError 'relation', an unhashable id or root a
    TypeError, a generator of rows a model without its table."""
    from hrc.planning.task_model import Entry, TaskModel

    acts = _acts()
    row = Entry(4, "p", (1, 2, 3))
    with pytest.raises(InvalidArgumentError, match=r"actions: expected a dict of action id -> hrc.planning.Action, got NoneType"):
        TaskModel(None, None, None)
    with pytest.raises(InvalidArgumentError, match="actions: expected a dict .*got list"):
        TaskModel(list(acts.values()), [row], 4)
    with pytest.raises(EmptyInputError, match="actions is empty: expected the actions of the model"):
        TaskModel({}, [], 1)
    for bad, got in ((None, "NoneType"), ((r for r in [row]), "generator"), (row, "Entry"), ({4: row}, "dict")):
        with pytest.raises(InvalidArgumentError, match=f"table: expected a list of hrc.planning.Entry rows, got {got}"):
            TaskModel(acts, bad, 4)
    with pytest.raises(InvalidArgumentError, match=r"table\[0\]: expected an hrc.planning.Entry\(id, relation, children\), got tuple"):
        TaskModel(acts, [(4, "p", (1, 2, 3))], 4)
    with pytest.raises(InvalidArgumentError, match=r"table\[1\]: expected an hrc.planning.Entry.*got NoneType"):
        TaskModel(acts, [Entry(4, "s", (1, 2)), None], 5)
    for bad in (True, "4", 4.5, None, [4]):
        with pytest.raises(InvalidArgumentError, match=r"table\[0\].id: expected an integer \(the meta-action's id\), got "
                           + re.escape(f"{bad!r} ({type(bad).__name__})")):
            TaskModel(acts, [Entry(bad, "p", (1, 2, 3))], 4)
    for bad, got in ((5, "5 \\(int\\)"), (None, "None"), ("123", "'123' \\(str\\)"), (np.array([1, 2, 3]), "array"),
                     ({1, 2, 3}, "\\{1, 2, 3\\} \\(set\\)"), ((c for c in (1, 2, 3)), "<generator")):
        with pytest.raises(InvalidArgumentError, match=f"table\\[0\\].children: expected a tuple of action or entry ids, got {got}"):
            TaskModel(acts, [Entry(4, "p", bad)], 4)
    for kids, msg in (((True, 2, 3), r"got True \(bool\) at index 0"), ((1, [2], 3), r"got \[2\] \(list\) at index 1"),
                      ((1, 2, 2.5), r"got 2.5 \(float\) at index 2"), ((1, "2", 3), r"got '2' \(str\) at index 1")):
        with pytest.raises(InvalidArgumentError, match=r"table\[1\].children: expected integer action or entry ids, " + msg):
            TaskModel(acts, [Entry(5, "s", (4,)), Entry(4, "p", kids)], 5)
    for bad in (None, True, "4", 4.5, [4], np.nan):
        with pytest.raises(InvalidArgumentError, match=r"root: expected the integer id of the root node \(an entry or an action\), got"):
            TaskModel(acts, [row], bad)
    with pytest.raises(InvalidArgumentError, match="root: .*got True"):
        TaskModel(_acts((1,)), [], True)
    for bad in ("x", None, 1.5, True, -1):
        with pytest.raises(InvalidArgumentError, match="fallbacks: expected an integer >= 0"):
            TaskModel(acts, [row], 4, bad)


def test_task_model_constructor_keeps_its_other_refusals():
    from hrc.planning.task_model import Action, Entry, TaskModel

    acts = _acts()
    with pytest.raises(InvalidArgumentError, match=r"actions\[1\]: expected an Action, got str"):
        TaskModel({1: "o1", 2: acts[2], 3: acts[3]}, [Entry(4, "p", (1, 2, 3))], 4)
    with pytest.raises(InvalidArgumentError, match="expected each action under its own id"):
        TaskModel({1: acts[2], 2: acts[1], 3: acts[3]}, [Entry(4, "p", (1, 2, 3))], 4)
    with pytest.raises(UnknownNameError, match="table entry 4: child 7 is neither an action nor an entry"):
        TaskModel(acts, [Entry(4, "p", (1, 2, 7))], 4)
    with pytest.raises(UnknownNameError, match="root 9 is neither an action nor a table entry"):
        TaskModel(acts, [Entry(4, "p", (1, 2, 3))], 9)
    with pytest.raises(InvalidArgumentError, match="table entry 4: relation 'x'"):
        TaskModel(acts, [Entry(4, "x", (1, 2, 3))], 4)
    with pytest.raises(InvalidArgumentError, match="table entry 4 has no children"):
        TaskModel(acts, [Entry(4, "p", ())], 4)
    with pytest.raises(InvalidArgumentError, match="node 1 occurs twice in entry 4"):
        TaskModel(acts, [Entry(4, "p", (1, 1, 2, 3))], 4)
    with pytest.raises(InvalidArgumentError, match="Action 'x': id is the action's number"):
        TaskModel({"x": Action("x", "m", "o")}, [], "x")


def test_task_model_constructor_valid_input_unchanged():
    """Ids kept as given (numpy integers, integral floats), children as a list, a table as a
    tuple, a mapping that is not a dict, a numpy fallbacks: the model the constructor made."""
    from hrc.planning.task_model import Entry, TaskModel

    acts = _acts()
    cases = [
        ([Entry(4, "p", (1, 2, 3))], 4, 0),
        ([Entry(4, "p", [1, 2, 3])], 4, 0),
        ((Entry(5, "s", (1, 2)), Entry(4, "i", (5, 3))), 4, 1),
        ([Entry(np.int64(5), "s", (np.int64(1), 2.0)), Entry(4, "p", (np.int64(5), 3))], 4, np.int64(2)),
        ([Entry(5, "s", (1, 2)), Entry(4.0, "p", (5, 3))], 4.0, 0),
        ([Entry(5.0, "s", (3, 1)), Entry(4, "s", (2, 5))], np.int64(4), 0),
    ]
    for table, root, fallbacks in cases:
        for actions in (acts, types.MappingProxyType(acts)):
            m = TaskModel(actions, table, root, fallbacks)
            assert m.actions is actions and m.table is table and m.root is root and m.fallbacks is fallbacks
            assert m._parent == {c: e.id for e in table for c in e.children}
            assert list(m._parent) == [c for e in table for c in e.children]
            assert m._children == {e.id: e.children for e in table}
            assert m._order == [1, 2, 3]
    m = TaskModel(acts, [Entry(5, "s", (1, 2)), Entry(4, "i", (5, 3))], 4)
    assert m.nested() == "i(s(1,2),3)" and m.plans() == [(1, 2, 3), (3, 1, 2)]
    assert TaskModel(_acts((7,)), [], 7).plans() == [(7,)]
    assert TaskModel(_acts((7,)), (), np.int64(7)).nested() == "7"


def test_task_model_classmethods_unchanged():
    """from_nested and from_demonstrations build through the constructor: same tables."""
    from hrc.planning.task_model import Entry, TaskModel

    acts = _acts(range(1, 8))
    m = TaskModel.from_nested("i(s(1,p(2,3)),s(4,5,6),7)", acts)
    assert m.table == [Entry(8, "p", (2, 3)), Entry(9, "s", (1, 8)), Entry(10, "s", (4, 5, 6)), Entry(11, "i", (9, 10, 7))]
    assert m.root == 11 and m.fallbacks == 0
    d = TaskModel.from_demonstrations([[1, 2, 3, 4], [3, 4, 1, 2]])
    assert d.nested() == "p(s(1,2),s(3,4))" and d.root == 7 and d.fallbacks == 0
    n = 2000
    chain = TaskModel.from_nested("s(" + ",".join(map(str, range(1, n + 1))) + ")", _acts(range(1, n + 1)))
    assert chain.table == [Entry(n + 1, "s", tuple(range(1, n + 1)))]
    assert chain.plans() == [tuple(range(1, n + 1))]
    assert [chain.parent(a) for a in (1, n)] == [n + 1, n + 1]
