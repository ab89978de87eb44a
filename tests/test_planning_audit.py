"""Task model and planner: the learned model is a function of the demonstration *set*, the
planner refuses what (6.1) cannot plan, and its arguments are checked (found by an audit)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import hrc
from hrc.planning import Action, Entry, SeparationPlanner, TaskModel, TaskState, learn_table
from hrc.planning.baselines import AnticipatoryPolicy, durations_of
from hrc.planning.tasks import demonstrations, desktop_model


# ---------------------------------------------------------------- Algorithm 4 and Ξ as a set
@pytest.mark.parametrize("demos", [
    [[1, 2, 3, 4], [2, 1, 4, 3], [3, 4, 2, 1]],
    [[5, 1, 3, 2, 4], [2, 4, 1, 5, 3], [5, 1, 3, 4, 2]],
])
def test_the_learned_model_does_not_depend_on_the_order_of_the_demonstrations(demos) -> None:
    """Two equally long reversed matches: the first pair in the order given was kept, so a
    reordering learned a model with another plan set (12 plans against 8 for the second)."""
    models = {TaskModel.from_demonstrations([list(d) for d in p]).nested()
              for p in itertools.permutations(demos)}
    assert len(models) == 1
    model = TaskModel.from_demonstrations(demos)
    assert {tuple(d) for d in demos} <= set(model.plans())  # every demonstration stays a plan


def test_random_incomplete_demonstration_sets_learn_one_model_in_any_order() -> None:
    """The property on random subsets of random models' plans (incomplete sets are where ties
    occur): every order of the same set learns the same model."""
    rng = np.random.default_rng(7)
    relations = "sip"
    checked = 0
    for _ in range(150):
        n = int(rng.integers(3, 7))
        ids = [int(a) for a in rng.permutation(np.arange(1, n + 1))]
        text = str(ids[0])
        for a in ids[1:]:  # a random binary tree over the actions
            rel = relations[int(rng.integers(3))]
            text = f"{rel}({text},{a})" if rng.random() < 0.5 else f"{rel}({a},{text})"
        truth = TaskModel.from_nested(text, {a: Action(a, "m", f"o{a}") for a in ids})
        plans = truth.plans()
        if len(plans) < 3:
            continue
        pick = rng.choice(len(plans), size=int(rng.integers(2, min(len(plans), 5) + 1)), replace=False)
        demos = [list(plans[k]) for k in pick]
        try:
            first = TaskModel.from_demonstrations(demos).nested()
        except hrc.InvalidArgumentError:  # not a sequential/parallel task: then in every order
            for k in range(3):
                with pytest.raises(hrc.InvalidArgumentError):
                    TaskModel.from_demonstrations([demos[j] for j in rng.permutation(len(demos))])
            continue
        for _ in range(3):
            assert TaskModel.from_demonstrations([demos[j] for j in rng.permutation(len(demos))]).nested() == first
        checked += 1
    assert checked > 50


def test_nested_writes_integral_float_ids_as_the_digits_from_nested_reads() -> None:
    acts = {1.0: Action(1.0, "m", "o1"), 2: Action(2, "m", "o2")}
    model = TaskModel(acts, [Entry(3, "s", (1.0, 2))], 3)
    assert model.nested() == "s(1,2)"
    assert TaskModel.from_nested(model.nested(), acts).plans() == model.plans() == [(1, 2)]


# ---------------------------------------------------------------- arguments of Algorithm 4
@pytest.mark.parametrize("actions", ["x", [1, 2], None])
def test_from_nested_refuses_actions_that_are_not_a_mapping(actions) -> None:
    """'x' and a list raised AttributeError ('str' object has no attribute 'items')."""
    with pytest.raises(hrc.InvalidArgumentError, match="actions: expected a dict of action id"):
        TaskModel.from_nested("s(1,2)", actions)


@pytest.mark.parametrize("call, match", [
    (lambda: TaskModel.from_demonstrations([[1, 2], [2, 1]], objects="ab"), "objects: expected a dict"),
    (lambda: TaskModel.from_demonstrations([[1, 2], [2, 1]], objects=5), "objects: expected a dict"),
    (lambda: TaskModel.from_demonstrations([[1, 2], [2, 1]], objects={1: 5, 2: "b"}),
     r"objects\[1\]: expected a str .* or an hrc.planning.Action, got 5"),
    (lambda: learn_table([[1, 2], [2, 1]], None), "objects: expected a dict"),
    (lambda: learn_table([[1, 2], [2, 1]], {1: ["a"], 2: "b"}), r"objects\[1\]: expected a str"),
    (lambda: learn_table([[1, 2], [2, 1]], {1: "a", 2: "b"}, trace=5), "trace: expected a list"),
    (lambda: Action(1, "m", ["x"]), "Action 1: object is a name; expected a str, got \\['x'\\]"),
    (lambda: Action(1, None, "o"), "Action 1: motion is a name; expected a str, got None"),
    (lambda: Action(1, "m", "o", human_time=True), "Action 1: human_time .* got True"),
    (lambda: Action(1, "m", "o", robot_time=np.bool_(False)), "Action 1: robot_time .* got"),
])
def test_algorithm4_arguments_of_the_wrong_kind_are_hrc_errors(call, match) -> None:
    with pytest.raises(hrc.InvalidArgumentError, match=match):
        call()


def test_algorithm4_valid_arguments_learn_as_before() -> None:
    """Objects as str values or as Actions learn the same model; a trace list is filled."""
    demos = demonstrations(desktop_model())
    truth = desktop_model()
    by_action = TaskModel.from_demonstrations(demos, objects=truth.actions)
    by_name = TaskModel.from_demonstrations(demos, objects={a: x.object for a, x in truth.actions.items()})
    assert by_action.nested() == by_name.nested() == truth.nested()
    trace: list = []
    learn_table(demos, {a: x.object for a, x in truth.actions.items()}, trace)
    assert trace and all(isinstance(e, Entry) for e, _ in trace)


# ---------------------------------------------------------------- the planner and (6.1)
def _two_actions() -> TaskModel:
    return TaskModel.from_nested("p(1,2)", {1: Action(1, "a", "x", 2.0, 2.0), 2: Action(2, "b", "y", 3.0, 3.0)})


def test_capabilities_must_cover_every_action() -> None:
    """Nobody could do action 2: the planner solved the rest and gave 2 to the human."""
    with pytest.raises(hrc.InvalidArgumentError, match=r"action\(s\) \[2\] in neither human_capability nor robot_capability"):
        SeparationPlanner(_two_actions(), human_capability=[1], robot_capability=[1])
    SeparationPlanner(_two_actions(), human_capability=[1], robot_capability=[2])  # covered


def test_a_subtask_neither_agent_can_do_whole_is_infeasible_as_in_the_milp() -> None:
    """A sequential subtask holding a human-only and a robot-only action: (6.1) has no
    assignment, as hrc.solve_separation (the oracle) says for the same data."""
    acts = {a: Action(a, "m", f"o{a}", 1.0, 1.0) for a in (1, 2, 3)}
    model = TaskModel.from_nested("p(s(1,2),3)", acts)
    planner = SeparationPlanner(model, human_capability=[1, 3], robot_capability=[2, 3])
    horizon = planner.horizon({})
    assert (1, 2) in horizon.subtasks
    k = horizon.subtasks.index((1, 2))
    with pytest.raises(hrc.InfeasibleError):
        hrc.solve_separation([2.0, 1.0], [2.0, 1.0], 0.0, forbid_human=[k], forbid_robot=[k])
    with pytest.raises(hrc.InfeasibleError, match=r"subtask \[1, 2\] holds actions \[2\] outside human_capability and \[1\] outside robot_capability"):
        planner.solve(horizon)
    with pytest.raises(hrc.InfeasibleError):
        planner.plan({})


def test_the_planners_time_is_the_makespan_of_its_assignment() -> None:
    """Property of every answer: the time returned is what the assignment takes."""
    model = desktop_model()
    planner = SeparationPlanner(model, robot_capability=[a for a in model.actions if a != 7])
    for state in ({}, {"done": [1], "human_action": 2, "human_remaining": 0.5}):
        hz = planner.horizon(state)
        t, x_h = planner.solve(hz)
        acts = model.actions
        human = hz.t_o + sum(acts[a].human_time for u, h in zip(hz.subtasks, x_h) if h for a in u)
        robot = sum(acts[a].robot_time for u, h in zip(hz.subtasks, x_h) if not h for a in u)
        assert t == pytest.approx(max(human, robot), rel=1e-12)


@pytest.mark.parametrize("value", [True, np.bool_(True), "1.5", None, [1.0]])
def test_task_state_remaining_time_must_be_a_number(value) -> None:
    with pytest.raises(hrc.InvalidArgumentError, match="state.human_remaining: expected a time"):
        TaskState(human_action=1, human_remaining=value)


def test_task_state_remaining_time_valid_numbers_are_stored_as_floats() -> None:
    for value in (1.5, 2, np.float32(0.25), np.int64(3)):
        r = TaskState(human_action=1, human_remaining=value).human_remaining
        assert type(r) is float and r == float(value)


# ---------------------------------------------------------------- M2's hyperparameters
def _policy(**kw):
    m = desktop_model()
    return AnticipatoryPolicy(demonstrations(m), durations_of(m), [a for a in m.actions if a != 7], episodes=5, **kw)


@pytest.mark.parametrize("kw", [{"alpha": "0.5"}, {"gamma": "0.9"}, {"explore": True}, {"alpha": np.bool_(True)},
                                {"gamma": None}])
def test_anticipatory_hyperparameters_must_be_numbers(kw) -> None:
    with pytest.raises(hrc.InvalidArgumentError, match="invalid (alpha|gamma|explore)"):
        _policy(**kw)


def test_anticipatory_durations_refuse_a_bool_time() -> None:
    m = desktop_model()
    dur = durations_of(m)
    dur[1] = (True, 1.0)
    with pytest.raises(hrc.InvalidArgumentError, match=r"durations\[1\]"):
        AnticipatoryPolicy(demonstrations(m), dur, [a for a in m.actions if a != 7], episodes=5)


def test_anticipatory_numpy_hyperparameters_train_as_python_floats() -> None:
    a = _policy(alpha=0.2, gamma=0.95, explore=0.2, seed=3)
    b = _policy(alpha=np.float64(0.2), gamma=np.float64(0.95), explore=np.float64(0.2), seed=3)
    assert dict(a.q) == dict(b.q)
