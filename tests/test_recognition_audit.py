"""Regression tests of the recognition audit: the corrected action of a tied plan, negative
action labels, a lookahead over another library, PlanFollower's arguments, argument types of
the target filter and the LSTM, and an LSTM cell that overflows.

The pipeline runs on stubs (no training): a classifier and an object filter that read a
scripted (type, object) per frame, so a frame's action is exactly the one scripted.
"""

from __future__ import annotations

import warnings
from collections import deque

import numpy as np
import pytest

import hrc
from hrc.planning.plan_following import PlanFollower
from hrc.recognition import Pipeline, TargetEstimator, TrajectoryTypeClassifier, transition_models
from hrc.sim import desktop_task as task
from hrc.sim.workcell import default_workcell

TYPES, OBJECTS = task.TRAJECTORY_TYPES, task.OBJECTS
LIB = task.plan_library_dict()
H = {k: (a.trajectory_type, a.obj) for k, a in task.HUMAN_ACTIONS.items()}
BETA = 20.0


# ----------------------------------------------------------------------------- stubs
def _weights(n_types: int, hidden: int = 2, n_in: int = 45) -> dict[str, np.ndarray]:
    return {"w_ih": np.zeros((4 * hidden, n_in)), "w_hh": np.zeros((4 * hidden, hidden)),
            "b": np.zeros(4 * hidden), "w_fc": np.zeros((n_types, hidden)), "b_fc": np.zeros(n_types)}


def _stub_classifier(types=TYPES) -> TrajectoryTypeClassifier:
    """A "trained" classifier with zero weights (uniform output), for the constructors."""
    clf = TrajectoryTypeClassifier(types, hidden=2)
    clf._weights = _weights(len(types))
    return clf


class _Script:
    """The (type, object) the stubs read on each frame, in order."""

    def __init__(self, pairs, p: float = 0.97) -> None:
        self.pairs, self.p, self.k = list(pairs), p, 0

    def probabilities(self, names, which: int) -> np.ndarray:
        out = np.full(len(names), (1.0 - self.p) / (len(names) - 1))
        out[names.index(self.pairs[self.k][which])] = self.p
        return out


class _ScriptedClassifier(TrajectoryTypeClassifier):
    """The LSTM stubbed: its one-frame cell returns the script's type."""

    def __init__(self, script: _Script) -> None:
        super().__init__(TYPES, hidden=2)
        self._weights = _weights(len(TYPES))
        self.script = script

    def _cell(self, v):
        return self.script.probabilities(TYPES, 0), (np.zeros(2), np.zeros(2))


class _ScriptedEstimator(TargetEstimator):
    """The object filter stubbed: its update returns the script's object (and advances it)."""

    def __init__(self, script: _Script) -> None:
        super().__init__(TYPES, OBJECTS, values={m: "constant" for m in TYPES})
        self.script = script

    def _update(self, mi, h, pos, dt):
        self.belief = self.script.probabilities(OBJECTS, 1)
        self.script.k += 1
        return self.belief.copy()


def _scripted_pipeline(pairs, shift: int = 0, **kwargs):
    """A Pipeline over the desktop library (labels + ``shift``) on the stubs."""
    script = _Script(pairs)
    library = hrc.PlanLibrary({g: [a + shift for a in seq] for g, seq in LIB.items()})
    look = kwargs.pop("lookahead", True)
    return Pipeline(_ScriptedClassifier(script), _ScriptedEstimator(script),
                    hrc.PlanRecognizer(library, beta=BETA), lambda m, o: task.action_label(m, o) + shift,
                    object_positions=default_workcell().object_positions({}, {}),
                    lookahead=hrc.PlanRecognizer(library, beta=BETA) if look else None, **kwargs)


def _frames(pipe: Pipeline, n: int):
    """n valid frames through step() (the stubs decide type and object), one estimate at a
    time: the pipeline's state is that frame's when each is yielded."""
    kp, hand = np.zeros((21, 2)), np.array([0.3, 0.0, 0.1])
    for k in range(n):
        yield pipe.step(kp, hand, 0.1 * k)


def _run(pipe: Pipeline, n: int) -> list:
    return list(_frames(pipe, n))


def _fresh(seq, library=LIB) -> hrc.PlanRecognizer:
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(library), beta=BETA)
    for a in seq:
        rec.update(a)
    return rec


def _label(*ids) -> list[int]:
    return [task.action_label(*H[i]) for i in ids]


# ----------------------------------------------------------------------------- 1: corrected action
_STREAMS = {
    # The auditor's: a misread fetch of the system fan, then taping the cables: a tie of the
    # system-fan-first and the cables-first plans (the picked plan is cables-first).
    "auditor": [H["H4"]] * 4 + [H["H7"]] * 4,
    "fans": [H["H1"]] * 5 + [H["H4"]] * 5 + [H["H7"]] * 3,
    "cpu_then_tape": [H["H1"]] * 4 + [H["H7"]] * 4 + [H["H2"]] * 4,
}


def _random_stream(seed: int, n: int = 40) -> list:
    rng = np.random.default_rng(seed)
    ids = list(H)
    out: list = []
    while len(out) < n:
        out += [H[ids[rng.integers(len(ids))]]] * int(rng.integers(1, 6))
    return out[:n]


def _streams():
    yield from _STREAMS.items()
    for seed in range(4):
        yield f"random{seed}", _random_stream(seed)


def _candidates(pipe: Pipeline, plan_input: str, frames_so_far: list[int]):
    """The action sequences the estimate can have been read from: every frame's action
    ("frames"); the accepted sequence, or it plus one candidate ("segments" lookahead)."""
    if plan_input == "frames":
        return [frames_so_far]
    return [pipe._sequence] + [pipe._sequence + [a] for a in set(frames_so_far)]


def _oracle_corrected(est, seqs):
    """R(j*) of est.plan (the library entry at its match end) on the fresh recognizer whose
    posterior is the estimate's; None if no candidate sequence gives that posterior."""
    for seq in seqs:
        if not seq:
            continue
        rec = _fresh(seq)
        if rec.posterior == pytest.approx(est.plan_probabilities, rel=1e-12, abs=1e-15):
            return LIB[est.plan][rec.match_end(est.plan)], rec
    return None, None


@pytest.mark.parametrize("plan_input,lookahead", [("segments", True), ("segments", False), ("frames", False)])
def test_corrected_action_is_the_picked_plans_library_entry(plan_input, lookahead):
    """Estimate.corrected_action was recognizer.corrected_action() (ties in library order),
    while Estimate.plan broke ties towards the plan explaining the last action: on the
    auditor's stream plan 'cables>cpu_fan>system_fan' came with corrected action 1, that
    plan's R(j*) being 23. Oracle: the library entry of Estimate.plan at its match end, on a
    fresh recognizer fed the same actions, on every frame."""
    ties = checked = 0
    for name, pairs in _streams():
        pipe = _scripted_pipeline(pairs, plan_input=plan_input, window=4, majority=0.75,
                                  lookahead=lookahead, lookahead_window=2, lookahead_majority=1.0)
        seen: list[int] = []
        for k, est in enumerate(_frames(pipe, len(pairs))):
            seen.append(task.action_label(*pairs[k]))
            assert est.valid and est.action == seen[-1]
            if est.corrected_action is None:
                assert plan_input == "segments" and not pipe._sequence
                continue
            want, rec = _oracle_corrected(est, _candidates(pipe, plan_input, seen))
            assert rec is not None, (name, k)
            assert est.corrected_action == want, (name, k, est.plan)
            post = rec.posterior
            top = max(post.values())
            assert post[est.plan] >= top * (1 - 1e-9)  # the plan is an argmax
            ties += sum(p >= top * (1 - 1e-9) for p in post.values()) > 1
            checked += 1
    assert checked > 50 and ties > 5  # tie cases were exercised


def test_the_auditors_stream_gives_the_cables_plan_and_its_own_action():
    pipe = _scripted_pipeline(_STREAMS["auditor"], window=4, majority=0.75, lookahead=False)
    est = _run(pipe, 8)[-1]
    assert est.plan == "cables>cpu_fan>system_fan"
    assert est.corrected_action == LIB[est.plan][pipe.recognizer.match_end(est.plan)] == _label("H7")[0] == 23
    assert pipe.recognizer.corrected_action() == 1  # the recognizer's own, another plan's


def test_plan_step_corrected_action_is_the_picked_plans_entry():
    """The plan stage alone (plan_step, used for calibration) gives the same."""
    pipe = _scripted_pipeline([], window=4, majority=0.75, lookahead=False)
    for pair in _STREAMS["auditor"]:
        pipe.plan_step(TYPES.index(pair[0]), OBJECTS.index(pair[1]), 0.99, 0.99)
    assert pipe.plan == "cables>cpu_fan>system_fan"
    assert pipe._corrected == LIB[pipe.plan][pipe.recognizer.match_end(pipe.plan)] == 23


@pytest.mark.parametrize("plan_input", ["segments", "frames"])
def test_without_a_tie_the_corrected_action_is_the_recognizers_as_before(plan_input):
    """Valid input, no tie: the argmax is unique, and its R(j*) is what
    recognizer.corrected_action() gave before."""
    for _, pairs in _streams():
        pipe = _scripted_pipeline(pairs, plan_input=plan_input, window=4, majority=0.75, lookahead=False)
        for est in _frames(pipe, len(pairs)):
            post = pipe.recognizer.posterior
            top = sorted(post.values())[-2:]
            if pipe.recognizer.steps and top[0] < top[1] * (1 - 1e-9):
                assert est.plan == max(post, key=post.get)
                assert est.corrected_action == pipe.recognizer.corrected_action()


# ----------------------------------------------------------------------------- 2: negative labels
def _plan_stage_run(pipe: Pipeline, rng_seed: int):
    """The plan stage on a stream with undecided frames (low probabilities): the posterior,
    plan and corrected action after every frame."""
    rng = np.random.default_rng(rng_seed)
    out = []
    for pair in _random_stream(rng_seed, 60):
        p_obj = 0.3 if rng.random() < 0.15 else 0.95  # below min_object_probability: no vote
        post = pipe.plan_step(TYPES.index(pair[0]), OBJECTS.index(pair[1]), 0.9, p_obj)
        out.append((dict(post), pipe.plan, pipe._corrected))
    return out


@pytest.mark.parametrize("shift", [-1, -100])
@pytest.mark.parametrize("off_library", ["keep", "drop", "object"])
@pytest.mark.parametrize("lookahead", [True, False])
def test_negative_labels_reach_the_recognizer(shift, off_library, lookahead):
    """"segments" read a vote of -1 as "no vote" and any action < 0 as none: with labels
    shifted below zero the recognizer saw nothing (steps 0). Oracle: the unshifted run; the
    shifted one must give the same steps, posteriors and plans, corrected actions shifted."""
    kw = dict(window=4, majority=0.75, lookahead=lookahead, lookahead_window=2,
              min_object_probability=0.5, off_library=off_library)
    ref, shifted = _scripted_pipeline([], **kw), _scripted_pipeline([], shift=shift, **kw)
    for seed in range(3):
        ref.reset()
        shifted.reset()
        a, b = _plan_stage_run(ref, seed), _plan_stage_run(shifted, seed)
        assert shifted.recognizer.steps == ref.recognizer.steps > 0
        assert shifted._sequence == [s + shift for s in ref._sequence]
        for (post_a, plan_a, corr_a), (post_b, plan_b, corr_b) in zip(a, b):
            assert post_b == post_a and plan_b == plan_a
            assert corr_b == (None if corr_a is None else corr_a + shift)


def test_unshifted_segments_equal_an_independent_debouncer():
    """Valid input as before: the committed posterior is a fresh recognizer's on the actions
    a majority vote over the last ``window`` frames accepts (undecided frames vote for none)."""
    pipe = _scripted_pipeline([], window=4, majority=0.75, lookahead=False, min_object_probability=0.5)
    rng = np.random.default_rng(7)
    votes: deque = deque(maxlen=4)
    accepted: list[int] = []
    for pair in _random_stream(7, 80):
        decided = rng.random() > 0.15
        post = pipe.plan_step(TYPES.index(pair[0]), OBJECTS.index(pair[1]), 0.9, 0.95 if decided else 0.2)
        a = task.action_label(*pair) if decided else None
        votes.append(a)
        if a is not None and (not accepted or accepted[-1] != a) and votes.count(a) >= 3:
            accepted.append(a)
        assert pipe._sequence == accepted
        assert post == (_fresh(accepted).posterior if accepted else pipe.recognizer.posterior)


def test_no_vote_is_none_not_a_label():
    pipe = _scripted_pipeline([], shift=-100, off_library="drop")
    m, o = TYPES.index("fetching"), OBJECTS.index("tape")  # in no plan: dropped
    assert pipe._vote_for[m, o] is None
    assert pipe._vote_for[TYPES.index("fetching"), OBJECTS.index("cpu_fan")] == _label("H1")[0] - 100


# ----------------------------------------------------------------------------- 3: lookahead library
def _parts():
    script = _Script([])
    return dict(classifier=_ScriptedClassifier(script), estimator=_ScriptedEstimator(script),
                recognizer=hrc.PlanRecognizer(hrc.PlanLibrary(LIB), beta=BETA), action_label=task.action_label,
                object_positions=default_workcell().object_positions({}, {}))


@pytest.mark.parametrize("library,beta,match", [
    ({"cpu_fan>system_fan>cables": LIB["cpu_fan>system_fan>cables"], "other": [1, 2]}, BETA, "plans"),
    ({**LIB, "cables>system_fan>cpu_fan": [0, 1, 2]}, BETA, "plan 'cables>system_fan>cpu_fan' is"),
    (dict(reversed(list(LIB.items()))), BETA, "order"),
    (LIB, 5.0, "beta 5.0 differs"),
])
def test_a_lookahead_over_another_library_is_refused(library, beta, match):
    """A lookahead over another library gave a KeyError in the tie-break or a plan name of
    the other library as the estimate; with another beta, a posterior that is not the
    committed one's continuation."""
    parts = _parts()
    with pytest.raises(hrc.InvalidArgumentError, match=f"lookahead: .*{match}"):
        Pipeline(**parts, lookahead=hrc.PlanRecognizer(hrc.PlanLibrary(library), beta=beta))


@pytest.mark.parametrize("kwargs,match", [
    (dict(step_pattern="asymmetric"), "step pattern 'asymmetric' differs from the recognizer's 'symmetric2'"),
    (dict(prior=[3.0] + [1.0] * (len(LIB) - 1)), "prior .* differs"),
])
def test_a_lookahead_with_another_step_pattern_or_prior_is_refused(kwargs, match):
    """Another step pattern or prior makes the lookahead's posterior a different model's, not
    the committed one's continuation; both could not be read back before."""
    parts = _parts()
    with pytest.raises(hrc.InvalidArgumentError, match=f"lookahead: {match}"):
        Pipeline(**parts, lookahead=hrc.PlanRecognizer(hrc.PlanLibrary(LIB), beta=BETA, **kwargs))


def test_a_prior_given_at_another_scale_is_the_same_lookahead():
    """Valid input: weights (1, 2, ...) and (10, 20, ...) are one prior once normalized."""
    weights = np.arange(1.0, len(LIB) + 1)
    parts = _parts()
    parts["recognizer"] = hrc.PlanRecognizer(hrc.PlanLibrary(LIB), beta=BETA, prior=list(weights))
    look = hrc.PlanRecognizer(hrc.PlanLibrary(LIB), beta=BETA, prior=list(weights * 10.0 / 3.0))
    Pipeline(**parts, lookahead=look)
    assert look.prior == pytest.approx(dict(zip(LIB, weights / weights.sum())), rel=1e-12)


def test_the_recognizer_itself_is_not_a_lookahead():
    parts = _parts()
    with pytest.raises(hrc.InvalidArgumentError, match="lookahead: expected a second"):
        Pipeline(**parts, lookahead=parts["recognizer"])


def test_an_equal_library_is_accepted_and_gives_the_default_pipelines_estimates():
    """Valid input: an equal library built separately (another PlanLibrary object) is the same
    lookahead as desktop_task's."""
    pairs = _STREAMS["fans"]
    a = _scripted_pipeline(pairs, window=4, majority=0.75, lookahead_window=2)
    script = _Script(pairs)
    b = Pipeline(_ScriptedClassifier(script), _ScriptedEstimator(script),
                 hrc.PlanRecognizer(hrc.PlanLibrary(LIB), beta=BETA), task.action_label,
                 object_positions=default_workcell().object_positions({}, {}), window=4, majority=0.75,
                 lookahead=hrc.PlanRecognizer(hrc.PlanLibrary(dict(LIB)), beta=np.float64(BETA)),
                 lookahead_window=2)
    for ea, eb in zip(_run(a, len(pairs)), _run(b, len(pairs))):
        assert (ea.plan, ea.corrected_action, ea.plan_probabilities) == (eb.plan, eb.corrected_action,
                                                                         eb.plan_probabilities)


# ----------------------------------------------------------------------------- 4: PlanFollower
def _recognizer():
    return hrc.PlanRecognizer(hrc.PlanLibrary(LIB), beta=BETA)


@pytest.mark.parametrize("threshold", ["0.7", None, np.array([0.7, 0.8]), [0.7], True])
def test_plan_follower_threshold_must_be_one_number(threshold):
    """'0.7' and None raised TypeError in the comparison, an array its ambiguous truth."""
    with pytest.raises(hrc.ShapeError, match="threshold: expected"):
        PlanFollower(_recognizer(), task.robot_actions_after, threshold=threshold)


@pytest.mark.parametrize("threshold", [0.0, 1.0, 1.5, float("nan"), float("inf")])
def test_plan_follower_threshold_must_be_a_probability(threshold):
    with pytest.raises(hrc.InvalidArgumentError, match="threshold"):
        PlanFollower(_recognizer(), task.robot_actions_after, threshold=threshold)


def test_plan_follower_parts_are_checked_at_construction():
    """A recognizer of None failed on the first observe() (AttributeError), so did a
    robot_actions_after that is not a function (TypeError)."""
    with pytest.raises(hrc.InvalidArgumentError, match="recognizer: expected an hrc.PlanRecognizer, got NoneType"):
        PlanFollower(None, task.robot_actions_after)
    with pytest.raises(hrc.InvalidArgumentError, match="recognizer: expected an hrc.PlanRecognizer, got PlanLibrary"):
        PlanFollower(hrc.PlanLibrary(LIB), task.robot_actions_after)
    with pytest.raises(hrc.InvalidArgumentError, match="robot_actions_after: expected a function"):
        PlanFollower(_recognizer(), {"plan": ["R1"]})
    with pytest.raises(hrc.InvalidArgumentError, match="completed: expected a set"):
        PlanFollower(_recognizer(), task.robot_actions_after, completed=["R1"])
    with pytest.raises(hrc.InvalidArgumentError, match="buffer: expected a list"):
        PlanFollower(_recognizer(), task.robot_actions_after, buffer="R1")
    with pytest.raises(hrc.InvalidArgumentError, match="doing: expected a robot action name"):
        PlanFollower(_recognizer(), task.robot_actions_after, doing=1)


_THRESHOLDS = (0.7, np.float64(0.7), np.array(0.7))


def test_plan_follower_valid_thresholds_decide_as_before():
    """0.7 as a Python float, a numpy float or a 0-d array: the same decisions."""
    stream = _label("H1", "H1", "H2", "H4", "H4", "H7", "H7", "H5", "H3", "H8")
    runs = []
    for threshold in _THRESHOLDS:
        f = PlanFollower(_recognizer(), task.robot_actions_after, threshold=threshold)
        runs.append([f.observe(a) for a in stream])
    assert runs[0] == runs[1] == runs[2]
    assert any(d.buffer for d in runs[0])


def test_plan_follower_keeps_the_checked_threshold_as_a_float():
    for threshold in _THRESHOLDS:
        f = PlanFollower(_recognizer(), task.robot_actions_after, threshold=threshold)
        assert type(f.threshold) is float and f.threshold == 0.7


def test_plan_follower_finishes_only_what_the_robot_is_doing():
    """finished() of another action (or of a list: a TypeError in set.add) left the buffer
    and doing inconsistent: the completed action stayed what the robot was doing."""
    f = PlanFollower(_recognizer(), task.robot_actions_after)
    with pytest.raises(hrc.InvalidArgumentError, match=r"finished: expected the action the robot is doing \(None\)"):
        f.finished("R1")
    d = None
    for a in _label("H1", "H1", "H2"):
        d = f.observe(a)
    assert d is not None and d.doing is not None
    for wrong in ("no such action", ["R1"], None):
        with pytest.raises(hrc.InvalidArgumentError, match="finished: expected the action the robot is doing"):
            f.finished(wrong)
    assert f.doing == d.doing and not f.completed  # nothing changed
    nxt = f.finished(d.doing)
    assert d.doing in f.completed and nxt == (f.buffer[0] if f.buffer else None)


@pytest.mark.parametrize("returned", [None, "R1", [1, 2], {"R1"}])
def test_plan_follower_refuses_a_wrong_robot_actions_after_result(returned):
    """None raised a TypeError, "R1" was read as the actions R and 1, a set lost its order."""
    f = PlanFollower(_recognizer(), lambda plan, j: returned)
    with pytest.raises(hrc.InvalidArgumentError, match="robot_actions_after.*expected a list of robot action names"):
        f.observe(_label("H1")[0])


def test_plan_follower_accepts_a_tuple_of_actions():
    """Valid input: the same decisions from a tuple as from the list."""
    stream = _label("H1", "H1", "H2", "H4", "H4", "H7")
    a = PlanFollower(_recognizer(), task.robot_actions_after)
    b = PlanFollower(_recognizer(), lambda plan, j: tuple(task.robot_actions_after(plan, j)))
    assert [a.observe(x) for x in stream] == [b.observe(x) for x in stream]


# ----------------------------------------------------------------------------- 5: argument types
@pytest.mark.parametrize("call,err,match", [
    (lambda: transition_models(["f"], ["a"], None), hrc.InvalidArgumentError, "compatible: expected a mapping"),
    (lambda: transition_models(["f", "g"], ["a", "b"], {"f": "ab"}), hrc.InvalidArgumentError,
     r"compatible\['f'\]: expected a sequence of names, got str 'ab'"),
    (lambda: transition_models(["f"], ["a"], {"f": None}), hrc.InvalidArgumentError, r"compatible\['f'\]"),
    (lambda: transition_models([1], ["a"], {}), hrc.InvalidArgumentError, r"types\[0\]: expected a name \(str\)"),
    (lambda: TargetEstimator(["f"], ["a"], values={"f": "cosine"}, compatible=["a"]), hrc.InvalidArgumentError,
     "compatible: expected a mapping"),
    (lambda: TargetEstimator(["f"], ["a"], values={"f": "cosine"}, compatible={"f": "a"}), hrc.InvalidArgumentError,
     r"compatible\['f'\]: expected a sequence of names"),
    (lambda: TargetEstimator(["f"], ["a"], values=None), hrc.InvalidArgumentError, "values: expected a mapping"),
    (lambda: TargetEstimator(["f"], ["a"], values=["cosine"]), hrc.InvalidArgumentError, "values: expected a mapping"),
    (lambda: TargetEstimator([["f"], ["s"]], ["a"], values={}), hrc.InvalidArgumentError,
     r"types\[0\]: expected a name \(str\), got list"),
    (lambda: TargetEstimator(["f"], ["a", None], values={"f": "cosine"}), hrc.InvalidArgumentError,
     r"objects\[1\]: expected a name \(str\), got NoneType"),
    (lambda: Pipeline.desktop_task(_stub_classifier(), cell=1), hrc.InvalidArgumentError,
     "cell: expected an hrc.sim.workcell.WorkCell or None, got int"),
])
def test_wrong_argument_types_are_hrc_errors(call, err, match):
    """Each raised AttributeError or TypeError (or read "ab" as the objects a and b)."""
    with pytest.raises(err, match=match):
        call()


@pytest.mark.parametrize("kwargs,err,match", [
    (dict(sigma=-1.0), hrc.InvalidArgumentError, r"sigma must lie in \(0, 0.5\), got -1.0"),
    (dict(sigma=float("nan")), hrc.InvalidArgumentError, "sigma must lie in"),
    (dict(sigma="0.01"), hrc.ShapeError, "sigma"),
    (dict(rule="nope"), hrc.UnknownNameError, "unknown rule 'nope'"),
    (dict(rule=["figure"]), hrc.InvalidArgumentError, r"rule: expected 'figure' or 'persist' \(str\), got list"),
])
def test_sigma_and_rule_are_checked_when_both_tables_are_given(kwargs, err, match):
    """With both tables given, sigma (which the experiments report) and rule went unchecked."""
    tm, q = _tables()
    with pytest.raises(err, match=match):
        TargetEstimator(["f", "g"], ["a", "b"], values={"f": "cosine", "g": "distance"},
                        type_given_object=tm, object_transition=q, **kwargs)


def test_transition_models_refuses_a_rule_that_is_not_text():
    with pytest.raises(hrc.InvalidArgumentError, match="rule: expected"):
        transition_models(["f"], ["a"], {"f": ["a"]}, rule=np.array(["figure", "persist"]))


_P2 = np.array([[0.5, 0.0, 0.0], [0.0, 0.5, 0.0]])


@pytest.mark.parametrize("args,err,match", [
    ((0, np.zeros(3), np.zeros(3), np.zeros(3), 0.03), hrc.ShapeError, r"positions: expected \(2, 3\)"),
    ((5, np.zeros(3), None, _P2, 0.05), hrc.UnknownNameError, r"index 5 outside \[0, 2\)"),
    (("x", np.zeros(3), None, _P2, 0.05), hrc.UnknownNameError, "unknown trajectory type 'x'"),
    ((0, "x", None, _P2, 0.05), hrc.ShapeError, "hand: expected real numbers"),
    ((0, [], None, _P2, 0.05), hrc.ShapeError, r"hand: expected a \(3,\) position"),
    ((0, np.zeros(3), [np.nan] * 3, _P2, 0.05), hrc.NonFiniteError, "hand_prev"),
    ((0, np.zeros(3), None, _P2, 0.0), hrc.InvalidArgumentError, "dt: expected a positive"),
    ((0, np.full(3, 1e5), None, _P2, 0.05), hrc.InvalidArgumentError, "hand: a coordinate of"),
])
def test_the_public_value_function_checks_its_arguments(args, err, match):
    """value() raised numpy's AxisError, IndexError, UFuncTypeError or a broadcast ValueError."""
    est = TargetEstimator(["f", "g"], ["a", "b"], values={"f": "cosine", "g": "distance"})
    with pytest.raises(err, match=match):
        est.value(*args)


def test_the_public_value_function_is_eq_3_3():
    """Closed forms: moving straight at object a (cosine 1) at full speed; the distance value
    is -|p - h| / d_ref."""
    est = TargetEstimator(["f", "g"], ["a", "b"], values={"f": "cosine", "g": "distance"}, v_ref=0.1)
    np.testing.assert_allclose(est.value("f", [0.01, 0, 0], [0.0, 0, 0], _P2, 0.05)[0], 1.0)
    np.testing.assert_allclose(est.value(1, [0.0, 0, 0], None, _P2, 0.05), -0.5 / est.d_ref * np.ones(2))


def _tables():
    return transition_models(["f", "g"], ["a", "b"], {"f": ["a"], "g": ["a", "b"]}, rule="figure")


def test_names_from_sequences_give_the_same_tables_as_before():
    """Valid input as before: names as lists or tuples; compatible's values as lists,
    tuples, sets or arrays; TargetEstimator reading a generator or numpy str arrays."""
    want = _tables()
    got = transition_models(("f", "g"), ("a", "b"), {"f": ("a",), "g": {"a", "b"}}, rule="figure")
    assert all(np.array_equal(x, y) for x, y in zip(got, want))
    got = transition_models(["f", "g"], ["a", "b"], {"f": np.array(["a"]), "g": ["b", "a"]}, rule="figure")
    assert all(np.array_equal(x, y) for x, y in zip(got, want))
    for types in ((x for x in ["f", "g"]), np.array(["f", "g"])):
        est = TargetEstimator(types, np.array(["a", "b"]), values={"f": "cosine", "g": "distance"},
                              compatible={"f": ("a",), "g": ["a", "b"]}, rule="figure")
        assert est.types == ("f", "g") and np.array_equal(est.object_transition, want[1])


def test_transition_models_reads_a_generator_of_names_as_target_estimator_does():
    """transition_models((x for x in ["f"]), ...) raised TypeError on len(), and numpy str
    arrays of names AttributeError on .index(): the names rule (_check_names) takes any
    iterable but a str, and TargetEstimator already read both."""
    for types, objects in (((x for x in ["f", "g"]), iter(["a", "b"])),
                           (np.array(["f", "g"]), np.array(["a", "b"]))):
        got = transition_models(types, objects, {"f": ["a"], "g": ["b", "a"]}, rule="figure")
        assert all(np.array_equal(x, y) for x, y in zip(got, _tables()))
    assert transition_models((x for x in ["f"]), ["a"], {})[0].shape == (1, 1, 1)


def test_desktop_task_cell_none_and_the_default_cell_are_the_same():
    clf = _stub_classifier()
    a, b = Pipeline.desktop_task(clf), Pipeline.desktop_task(clf, cell=default_workcell())
    np.testing.assert_array_equal(a._initial_positions, b._initial_positions)


def test_fit_refuses_what_is_not_a_list_of_sequences():
    """fit(None, None) and fit(generator, labels) raised TypeError on len(); refused before
    any training (torch is not needed to see it)."""
    clf = TrajectoryTypeClassifier(TYPES, hidden=2)
    seqs, labels = [np.zeros((3, 45))], [np.zeros(3, dtype=int)]
    for bad_x, bad_y, what in ((None, None, "sequences"), ((x for x in seqs), labels, "sequences"),
                               (seqs, (y for y in labels), "labels"), ("abc", labels, "sequences"),
                               (seqs, 3, "labels")):
        with pytest.raises(hrc.ShapeError, match=f"fit: {what}: expected a list of"):
            clf.fit(bad_x, bad_y)
    assert not clf.trained


def test_fit_reads_lists_tuples_and_arrays_of_sequences_as_before():
    """Valid input: a list, a tuple, or a (N, T, 45) array of sequences train the same."""
    pytest.importorskip("torch")
    rng = np.random.default_rng(0)
    x = rng.normal(size=(2, 5, 45))
    y = rng.integers(0, len(TYPES), (2, 5))
    weights = []
    for xs, ys in ((list(x), list(y)), (tuple(x), tuple(y)), (x, y)):
        clf = TrajectoryTypeClassifier(TYPES, hidden=2, seed=3)
        clf.fit(xs, ys, epochs=1)
        weights.append(clf._weights)
    for w in weights[1:]:
        assert all(np.array_equal(w[k], weights[0][k]) for k in w)


def test_save_path_errors_are_file_errors(tmp_path):
    """save(None) raised TypeError, a missing folder FileNotFoundError: load raises
    FileReadError for both, and so does save now."""
    clf = _stub_classifier()
    for bad in (None, 3, b"x.npz"):
        with pytest.raises(hrc.FileReadError, match=r"path: expected a file path \(a str or os.PathLike"):
            clf.save(bad)
    for bad in ("", "/"):  # no file name: pathlib's ValueError before
        with pytest.raises(hrc.FileReadError, match="path: expected a file name"):
            clf.save(bad)
    missing = tmp_path / "no_such_folder" / "x.npz"
    with pytest.raises(hrc.FileReadError, match="cannot write a trajectory-type classifier to .*no_such_folder"):
        clf.save(missing)
    assert not missing.parent.exists()
    with pytest.raises(hrc.FileReadError):
        TrajectoryTypeClassifier.load(missing)


def test_save_paths_as_before(tmp_path):
    """Valid input: a str or a Path, with or without the .npz suffix, written and read back."""
    clf = _stub_classifier()
    clf._weights = {k: v + 0.25 for k, v in clf._weights.items()}
    for path, want in ((str(tmp_path / "a"), tmp_path / "a.npz"), (tmp_path / "b.npz", tmp_path / "b.npz"),
                       (tmp_path / "c.bin", tmp_path / "c.npz")):
        assert clf.save(path) == want
        back = TrajectoryTypeClassifier.load(want)
        assert back.types == clf.types and all(np.array_equal(back._weights[k], clf._weights[k]) for k in clf._weights)


# ----------------------------------------------------------------------------- 6: LSTM overflow
def _positive_classifier(seed: int = 0) -> TrajectoryTypeClassifier:
    """Input weights of one sign: a feature of 1e308 overflows the input product to +inf
    (no NaN), which tanh and the sigmoid saturated into finite probabilities."""
    rng = np.random.default_rng(seed)
    clf = TrajectoryTypeClassifier(["a", "b", "c"], hidden=3)
    w = {"w_ih": np.abs(rng.normal(size=(12, 45))), "w_hh": rng.normal(size=(12, 3)),
         "b": rng.normal(size=12), "w_fc": rng.normal(size=(3, 3)), "b_fc": rng.normal(size=3)}
    # float32 values, as torch trains them (the batch path copies them into float32 tensors)
    clf._weights = {k: v.astype(np.float32).astype(float) for k, v in w.items()}
    return clf


def _oracle_cell(clf, v, h, c):
    """The LSTM cell of the module docstring (gates i, f, g, o), from the weights."""
    w, n = clf._weights, clf.hidden
    z = w["w_ih"] @ ((v - clf.mean) / clf.std) + w["w_hh"] @ h + w["b"]
    sig = 1.0 / (1.0 + np.exp(-z))
    c = sig[n:2 * n] * c + sig[:n] * np.tanh(z[2 * n:3 * n])
    h = sig[3 * n:] * np.tanh(c)
    logits = w["w_fc"] @ h + w["b_fc"]
    e = np.exp(logits - logits.max())
    return e / e.sum(), h, c


def test_an_overflowing_cell_is_a_numerical_error():
    """np.full(45, 1e308): the matmul overflowed to +inf and finite saturated probabilities
    came back, against the documented NumericalError. The per-frame path keeps no errstate
    (its cost), so numpy's overflow warning comes first."""
    clf = _positive_classifier()
    clf.step(np.full(45, 0.5))
    h, c = clf._h.copy(), clf._c.copy()
    with pytest.warns(RuntimeWarning, match="overflow"):
        with pytest.raises(hrc.NumericalError, match="overflow"):
            clf.step(np.full(45, 1e308))
    np.testing.assert_array_equal(clf._h, h)  # refused: the state is kept
    np.testing.assert_array_equal(clf._c, c)


def test_an_overflowing_sequence_is_a_numerical_error_in_the_batch_path_too():
    pytest.importorskip("torch")
    clf = _positive_classifier()
    x = np.vstack([np.full(45, 0.5), np.full(45, 1e308)])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(hrc.NumericalError, match="overflow"):
            clf.predict_proba(x)


def _large_stream() -> np.ndarray:
    rng = np.random.default_rng(2)
    return np.vstack([rng.normal(size=(6, 45)), np.full((2, 45), 1e200), rng.normal(size=(3, 45))])


def test_large_finite_activations_are_still_computed_as_before():
    """Valid input: step equals the cell computed from its weights, also for features large
    enough to saturate every gate while the pre-activations stay finite (1e200), without a
    warning: the criterion is an overflow, not a magnitude."""
    clf = _positive_classifier(1)
    h = c = np.zeros(3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for v in _large_stream():
            p = clf.step(v)
            want, h, c = _oracle_cell(clf, v, h, c)
            np.testing.assert_allclose(p, want, rtol=1e-12, atol=1e-15)
            np.testing.assert_allclose(clf._c, c, rtol=1e-12, atol=1e-15)


def test_large_finite_activations_batch_equals_step():
    pytest.importorskip("torch")
    clf = _positive_classifier(1)
    xs = _large_stream()
    online = np.array([clf.step(v) for v in xs])
    np.testing.assert_allclose(clf.predict_proba(xs), online, atol=1e-10)
