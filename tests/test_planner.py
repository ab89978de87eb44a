"""The separation planner (§6.5), the baselines and the simulated subjects (§6.6)."""

from __future__ import annotations

from itertools import product

import numpy as np
import pytest

import hrc
from hrc.planning.baselines import (
    AnticipatoryPolicy,
    OursPolicy,
    RandomPolicy,
    ShortestTimePolicy,
    durations_of,
    learned_precedence,
)
from hrc.planning.separation import TaskState
from hrc.planning.tasks import ROBOT_FORBIDDEN, SCENARIOS, demonstrations, desktop_actions, desktop_model
from hrc.sim.task_subjects import make_subjects, run_trial
from _task_trees import deep_nesting

CAP = set(range(1, 10)) - {7}


def planner() -> hrc.SeparationPlanner:
    model = hrc.TaskModel.from_demonstrations(demonstrations(desktop_model()), objects=desktop_actions())
    return hrc.SeparationPlanner(model, human_capability=range(1, 10), robot_capability=CAP)


def test_horizon_of_fig_6_5_reading() -> None:
    p = planner()
    hz = p.horizon({"done": [], "human_action": 1, "human_remaining": 0.5})
    assert hz.human_chain == (1, 2)
    assert hz.t_o == pytest.approx(0.5 + desktop_actions()[2].human_time)
    assert set(hz.subtasks) == {(3, 4), (5, 6), (8, 9)}
    # Closing the hood shares the hood with the labels: no parallel subtask remains.
    hz = p.horizon(TaskState(frozenset({1, 2, 3, 4, 5, 6}), 7, 1.0))
    assert hz.subtasks == ()
    assert p.plan(TaskState(frozenset({1, 2, 3, 4, 5, 6}), 7, 1.0)) is None
    # Labelling: the hood is held, the motherboard subtasks are parallel, close hood is not.
    hz = p.horizon(TaskState(frozenset(), 8, 0.3))
    assert set(hz.subtasks) == {(1, 2), (3, 4), (5, 6)}


def brute_makespan(t1, t2, t_o, forbid_robot) -> float:
    best = np.inf
    for x in product([False, True], repeat=len(t1)):
        if any(not x[k] for k in forbid_robot):
            continue
        h = t_o + sum(a for a, xi in zip(t1, x) if xi)
        r = sum(b for b, xi in zip(t2, x) if not xi)
        best = min(best, max(h, r))
    return best


def test_plans_are_valid_and_optimal_over_reachable_states() -> None:
    """Over random reachable states: the robot's action is enabled, robot-capable, shares no
    object with the human's chain, and the horizon's assignment is optimal (brute force)."""
    p = planner()
    truth = desktop_model()
    acts = desktop_actions()
    rng = np.random.default_rng(4)
    plans = truth.plans()
    for _ in range(300):
        plan = plans[int(rng.integers(len(plans)))]
        k = int(rng.integers(0, 9))
        done = frozenset(plan[:k])
        human = plan[k]
        st = TaskState(done, human, float(rng.uniform(0, 1)))
        hz = p.horizon(st)
        t, x_h = p.solve(hz)
        t1 = [sum(acts[a].human_time for a in u) for u in hz.subtasks]
        t2 = [sum(acts[a].robot_time for a in u) for u in hz.subtasks]
        fr = [j for j, u in enumerate(hz.subtasks) if not set(u) <= CAP]
        assert t == pytest.approx(brute_makespan(t1, t2, hz.t_o, fr))
        a = p.plan(st)
        if a is not None:
            assert a in CAP and a not in done and a != human
            assert truth.enabled(a, done)
            assert acts[a].object not in {acts[b].object for b in hz.human_chain}


def test_plan_rejects_bad_state() -> None:
    p = planner()
    with pytest.raises(hrc.HrcError):
        p.plan({"done": [42]})
    with pytest.raises(hrc.HrcError):
        p.plan({"human": 1})
    with pytest.raises(hrc.HrcError):
        p.plan({"done": 3})
    with pytest.raises(hrc.HrcError):
        p.plan({"human_action": 1, "human_remaining": float("nan")})
    with pytest.raises(hrc.HrcError):
        p.plan(42)
    with pytest.raises(hrc.HrcError):
        hrc.SeparationPlanner(p.model, robot_capability=[99])
    with pytest.raises(hrc.InvalidArgumentError, match="robot_capability"):
        hrc.SeparationPlanner(p.model, robot_capability=["close hood"])



@pytest.mark.parametrize("bad, error, msg", [
    pytest.param(None, hrc.InvalidArgumentError, r"horizon: expected an hrc.planning.Horizon .*got NoneType", id="none"),
    pytest.param({"subtasks": ((3, 4),)}, hrc.InvalidArgumentError, r"horizon: expected an hrc.planning.Horizon .*got dict", id="dict"),
    pytest.param(("chain", None), hrc.InvalidArgumentError, r"horizon.subtasks: expected a tuple of subtasks", id="subtasks-none"),
    pytest.param(("chain", (5,)), hrc.InvalidArgumentError, r"horizon.subtasks: expected a tuple of subtasks", id="subtask-int"),
    pytest.param(("chain", ("34",)), hrc.InvalidArgumentError, r"horizon.subtasks\[0\]: expected an integer action id .*'3'", id="subtask-text"),
    pytest.param(("chain", ((3, 4.5),)), hrc.InvalidArgumentError, r"horizon.subtasks\[0\]: .*4.5", id="non-integral"),
    pytest.param(("chain", ((3, 4), (99,))), hrc.UnknownNameError, r"horizon.subtasks: unknown action\(s\) \[99\]", id="unknown"),
])
def test_solve_checks_its_horizon(bad, error, msg) -> None:
    """solve(None) and a Horizon with subtasks=None raised AttributeError/TypeError, an
    unknown action a KeyError from the action table."""
    from hrc.planning import Horizon

    p = planner()
    if isinstance(bad, tuple):
        bad = Horizon((), 0.5, bad[1])
    with pytest.raises(error, match=msg):
        p.solve(bad)


def test_solve_of_an_equal_horizon_built_by_hand() -> None:
    """A horizon built by hand, with numpy or integral-float ids, is solved as the planner's
    own (the brute-force optimum is the oracle)."""
    from hrc.planning import Horizon

    p = planner()
    hz = p.horizon({"done": [], "human_action": 1, "human_remaining": 0.5})
    t, x = p.solve(hz)
    by_hand = Horizon(hz.human_chain, hz.t_o, tuple(tuple(np.asarray(u, dtype=float)) for u in hz.subtasks))
    assert p.solve(by_hand) == (t, x)
    acts = desktop_actions()
    t1 = [sum(acts[a].human_time for a in u) for u in hz.subtasks]
    t2 = [sum(acts[a].robot_time for a in u) for u in hz.subtasks]
    fr = [j for j, u in enumerate(hz.subtasks) if not set(u) <= CAP]
    assert t == pytest.approx(brute_makespan(t1, t2, hz.t_o, fr))


@pytest.mark.parametrize("bad", [None, "i(1,2)", {1: "a"}])
def test_the_planners_need_a_task_model(bad) -> None:
    """Each read ``model.actions`` (or ``.plans``) first: an AttributeError."""
    for make in (lambda m: hrc.SeparationPlanner(m), lambda m: OursPolicy(m, CAP),
                 lambda m: ShortestTimePolicy(m, CAP), durations_of, demonstrations):
        with pytest.raises(hrc.InvalidArgumentError, match=f"model: expected an hrc.TaskModel, got {type(bad).__name__}"):
            make(bad)


def test_overflowing_times_raise() -> None:
    """Times that add up past f64's range used to give a makespan of inf."""
    from hrc.planning.task_model import Action, TaskModel

    acts = {a: Action(a, "m", f"o{a}", 1e308, 1e308) for a in (1, 2, 3)}
    p = hrc.SeparationPlanner(TaskModel.from_nested("p(1,2,3)", acts))
    with pytest.raises(hrc.InvalidArgumentError, match="range"):
        p.plan({})
    t, x = hrc.solve_separation([1e300, 1e300], [1e300, 1e300], 0.0)
    assert t == 1e300 and x[0] != x[1]


def test_learned_precedence_from_complete_demos_matches_model() -> None:
    truth = desktop_model()
    pre = learned_precedence(demonstrations(truth))
    acts = sorted(truth.actions)
    for a in acts:
        assert pre[a] == {b for b in acts if truth.req(a)[acts.index(b)]}


@pytest.mark.parametrize("scenario", list(SCENARIOS))
def test_every_planner_finishes_every_trial(scenario: str) -> None:
    truth = SCENARIOS[scenario]()
    demos = demonstrations(truth)
    cap = set(truth.actions) - ROBOT_FORBIDDEN[scenario]
    model = hrc.TaskModel.from_demonstrations(demos, objects=truth.actions)
    policies = [
        OursPolicy(model, cap),
        RandomPolicy(demos, cap),
        AnticipatoryPolicy(demos, durations_of(truth), cap, episodes=50),
        ShortestTimePolicy(truth, cap),
    ]
    subjects = make_subjects(truth, np.random.default_rng(0))
    alone = sum(x.human_time for x in truth.actions.values())
    for pol in policies:
        for s in subjects[:3]:
            r = run_trial(truth, s, pol, np.random.default_rng(1), robot_capability=cap)
            assert sorted(r.human_actions + r.robot_done) == sorted(truth.actions)
            assert not set(r.robot_done) - cap
            assert 0 <= r.conflicts <= r.robot_actions
            assert 0 < r.completion_time < 3 * alone


def test_a_robot_that_helps_beats_working_alone() -> None:
    """With a robot doing parallel subtasks, the task finishes sooner than the subject alone."""
    truth = desktop_model()
    model = hrc.TaskModel.from_demonstrations(demonstrations(truth), objects=truth.actions)

    class Idle:
        name = "idle"

        def reset(self, rng):
            pass

        def choose(self, view):
            return None

    subjects = make_subjects(truth, np.random.default_rng(2))
    t_ours = np.mean([run_trial(truth, s, OursPolicy(model, CAP), np.random.default_rng(k),
                                robot_capability=CAP).completion_time for k, s in enumerate(subjects)])
    t_idle = np.mean([run_trial(truth, s, Idle(), np.random.default_rng(k),
                                robot_capability=CAP).completion_time for k, s in enumerate(subjects)])
    assert t_ours < 0.85 * t_idle


def test_state_ids_are_not_truncated() -> None:
    """done=[1.5] used to be read as action 1, a silently different state."""
    p = planner()
    for bad in ({"done": [1.5]}, {"human_action": 2.5}, {"done": ["1"]}):
        with pytest.raises(hrc.InvalidArgumentError):
            p.plan(bad)
    assert p.plan({"done": [1.0, np.int64(2)]}) == p.plan({"done": [1, 2]})


@pytest.mark.parametrize("bad", [1.5, float("nan"), float("inf"), -float("inf"), True, np.bool_(False), "1"])
@pytest.mark.parametrize("field", ["done", "human_action", "robot_action", "robot_capability"])
def test_non_integral_ids_are_refused_with_their_field_and_value(field: str, bad: object) -> None:
    """inf escaped as int()'s OverflowError, True was read as action 1, and the message did
    not say which value was wrong. Integral floats (a state from a float array) stay ids."""
    p = planner()
    with pytest.raises(hrc.InvalidArgumentError, match=rf"{field}: expected an integer action id.*got {bad!r}"):
        if field == "robot_capability":
            hrc.SeparationPlanner(p.model, robot_capability=[2, bad])
        else:
            p.plan({field: [bad]} if field == "done" else {field: bad})
    floats = {"done": np.array([1.0, 2.0]), "human_action": np.float64(3.0), "human_remaining": 0.5}
    ints = {"done": [1, 2], "human_action": 3, "human_remaining": 0.5}
    assert p.plan(floats) == p.plan(ints)


@pytest.mark.parametrize("field", ["done", "human_action", "robot_action"])
@pytest.mark.parametrize("bad", [1.5, float("inf"), True, "2"])
def test_a_task_state_built_directly_checks_its_ids(field: str, bad: object) -> None:
    """Only TaskState.coerce (the dict path) checked ids; a TaskState built directly carried
    1.5 or True into the planner."""
    with pytest.raises(hrc.InvalidArgumentError, match=rf"state.{field}: expected an integer action id"):
        TaskState(**{field: [bad] if field == "done" else bad})
    direct = TaskState(done={1.0, 2}, human_action=np.int64(3), human_remaining=0.5)
    assert direct == TaskState.coerce({"done": [1, 2], "human_action": 3, "human_remaining": 0.5})
    assert planner().plan(direct) == planner().plan({"done": [1, 2], "human_action": 3, "human_remaining": 0.5})


def test_baselines_refuse_bad_demonstrations_and_arguments() -> None:
    """Empty demonstrations, demonstrations of other actions and bad hyperparameters used to
    fail with a bare IndexError/KeyError/ValueError (RandomPolicy([]) only at its first
    choose); each is now an hrc error naming what is wrong, raised by the constructor."""
    truth = desktop_model()
    demos = demonstrations(truth)
    dur = durations_of(truth)
    with pytest.raises(hrc.EmptyInputError, match="demos is empty"):
        learned_precedence([])
    with pytest.raises(hrc.EmptyInputError, match="demos"):
        RandomPolicy([], CAP)
    with pytest.raises(hrc.EmptyInputError, match="demos"):
        AnticipatoryPolicy([], dur, CAP)
    with pytest.raises(hrc.UnknownNameError, match=r"demos\[1\].*\[4\]"):
        learned_precedence([[1, 2, 3], [1, 2, 4]])
    with pytest.raises(hrc.InvalidArgumentError, match="repeated"):
        learned_precedence([[1, 2, 2]])
    # An action the durations do not cover, a capability outside the task.
    with pytest.raises(hrc.UnknownNameError, match=r"durations.*\[99\]"):
        AnticipatoryPolicy([list(d) + [99] for d in demos], dur, CAP, episodes=1)
    for pol in (lambda c: RandomPolicy(demos, c), lambda c: ShortestTimePolicy(truth, c),
                lambda c: AnticipatoryPolicy(demos, dur, c, episodes=1)):
        with pytest.raises(hrc.UnknownNameError, match="robot_capability"):
            pol(CAP | {42})
        with pytest.raises(hrc.InvalidArgumentError, match="robot_capability"):
            pol({1.5})
    bad = [
        dict(episodes=-1), dict(episodes=2.5), dict(alpha=0.0), dict(alpha=float("nan")),
        dict(gamma=1.5), dict(explore=-0.1), dict(explore="a"), dict(seed=-1),
    ]
    for kw in bad:
        with pytest.raises(hrc.InvalidArgumentError, match=next(iter(kw))):
            AnticipatoryPolicy(demos, dur, CAP, **{"episodes": 1, **kw})
    for d in ({**dur, 1: (float("nan"), 1.0)}, {**dur, 1: 3.0}, {**dur, 2: (1.0, -1.0)}):
        with pytest.raises(hrc.InvalidArgumentError, match="durations"):
            AnticipatoryPolicy(demos, d, CAP, episodes=1)
    # Valid input as before: numpy ids and a list capability give the same policy.
    a = AnticipatoryPolicy(demos, dur, CAP, episodes=20, seed=3)
    b = AnticipatoryPolicy([np.array(d) for d in demos], dur, sorted(CAP), episodes=20, seed=3)
    assert a.q == b.q and learned_precedence(demos) == learned_precedence(np.array(demos))


def test_task_state_checks_human_remaining_like_the_dict_route() -> None:
    """TaskState(…, human_remaining=-1) was silently planned as 0 and NaN/inf gave t_o = NaN/inf
    (only the dict route was checked). One rule now holds for both routes: rounding just below
    0 (within the simulation's 1e-9 s event tolerance) reads as 0, anything else is refused."""
    from hrc.planning.separation import REMAINING_TOLERANCE

    p = planner()
    for bad in (-1.0, -2 * REMAINING_TOLERANCE, float("nan"), float("inf"), "x"):
        with pytest.raises(hrc.InvalidArgumentError, match="human_remaining"):
            TaskState(frozenset(), 1, bad)
        with pytest.raises(hrc.InvalidArgumentError, match="human_remaining"):
            p.plan({"human_action": 1, "human_remaining": bad})
    # Oracle: the same state ending now (0 s left).
    at_end = p.horizon(TaskState(frozenset(), 1, 0.0))
    for tiny in (-1e-12, -REMAINING_TOLERANCE):
        st = TaskState(frozenset(), 1, tiny)
        assert st.human_remaining == 0.0
        assert p.horizon(st) == at_end == p.horizon({"human_action": 1, "human_remaining": tiny})
    assert TaskState(frozenset(), 1, np.float64(0.25)) == TaskState(frozenset(), 1, 0.25)


@pytest.mark.parametrize("relation", ["s", "p"])
def test_shortest_time_policy_on_a_long_flat_task(relation: str) -> None:
    """The critical paths were a recursion as deep as the longest chain (RecursionError from a
    sequential node of ~350 actions, after a minute: every action's requisites were also
    rebuilt once per other action). Oracle: a chain's critical path from action k is the
    sum of the shorter agent's times from k on; with no precedence, the action's own."""
    from hrc.planning.task_model import Action, Entry
    from hrc.sim.task_subjects import SimView

    n = 2000
    acts = {a: Action(a, "m", f"o{a}", human_time=1.0 + a % 3, robot_time=2.0) for a in range(1, n + 1)}
    model = hrc.TaskModel(acts, [Entry(n + 1, relation, tuple(range(1, n + 1)))], n + 1)
    policy = ShortestTimePolicy(model, set(acts))
    own = np.array([min(acts[a].human_time, acts[a].robot_time) for a in range(1, n + 1)])
    want = np.cumsum(own[::-1])[::-1] if relation == "s" else own  # integers: exact sums
    np.testing.assert_array_equal([policy.crit[a] for a in range(1, n + 1)], want)
    if relation == "s":  # only the first action is enabled
        view = SimView(model, frozenset(), (), None, 0.0, (), 0.0)
        assert policy.choose(view) == 1


def recursive_enabled_subtasks(model, state, exclude=()) -> list[tuple[int, ...]]:
    """``hrc.planning.separation.enabled_subtasks`` as first written, the oracle."""
    busy = set(exclude) | {x for x in (state.human_action, state.robot_action) if x is not None}
    done = state.done

    def walk(node: int) -> list[tuple[int, ...]]:
        atoms = model.atoms(node)
        if all(a in done for a in atoms):
            return []
        if model.is_atom(node):
            return [] if node in busy else [(node,)]
        kids = model.children(node)
        if model.relation(node) == "s":
            if all(model.is_atom(c) for c in kids):
                rest = tuple(c for c in kids if c not in done)
                return [] if any(c in busy for c in rest) else [rest]
            first = next(c for c in kids if not all(a in done for a in model.atoms(c)))
            return walk(first)
        return [u for c in kids for u in walk(c)]

    return walk(model.root)


def random_nesting(rng: np.random.Generator, ids: list[int], depth: int = 0) -> str:
    if len(ids) == 1 and rng.random() < 0.85:
        return str(ids[0])
    k = int(rng.integers(1, min(4, len(ids)) + 1)) if depth < 6 else len(ids)
    cuts = sorted(rng.choice(np.arange(1, len(ids)), size=k - 1, replace=False).tolist()) if k > 1 else []
    parts = [ids[a:b] for a, b in zip([0, *cuts], [*cuts, len(ids)])]
    return f"{'sip'[int(rng.integers(3))]}({','.join(random_nesting(rng, p, depth + 1) for p in parts)})"


def test_enabled_subtasks_match_the_recursive_definition() -> None:
    """Same subtasks in the same order over random models and states (done sets, a busy
    human, robot and excluded actions)."""
    from hrc.planning.separation import enabled_subtasks
    from hrc.planning.task_model import Action

    rng = np.random.default_rng(31)
    nonempty = 0
    for _ in range(300):
        m = int(rng.integers(1, 16))
        ids = rng.permutation(np.arange(1, m + 1)).tolist()
        model = hrc.TaskModel.from_nested(random_nesting(rng, ids), {a: Action(a, "m", f"o{a}") for a in ids})
        for _ in range(4):
            done = frozenset(a for a in ids if rng.random() < 0.4)
            rest = [a for a in ids if a not in done]
            human, robot = (int(rng.choice(rest)) if rest and rng.random() < 0.6 else None for _ in range(2))
            st = TaskState(done, human, 0.5, robot if robot != human else None)
            exclude = [a for a in rest if rng.random() < 0.1]
            got = enabled_subtasks(model, st, exclude)
            assert got == recursive_enabled_subtasks(model, st, exclude), (model.nested(), st, exclude)
            nonempty += bool(got)
    assert nonempty > 600


def iterative_enabled_subtasks(model, state, exclude=()) -> list[tuple[int, ...]]:
    """``enabled_subtasks`` as it was before it was made O(n) (a walk checking every visited
    node's actions, O(m·depth)): the oracle at any depth."""
    busy = set(exclude) | {x for x in (state.human_action, state.robot_action) if x is not None}
    done = state.done
    out: list[tuple[int, ...]] = []
    stack = [model.root]
    while stack:
        node = stack.pop()
        if all(a in done for a in model.atoms(node)):
            continue
        if model.is_atom(node):
            if node not in busy:
                out.append((node,))
            continue
        kids = model.children(node)
        if model.relation(node) != "s":
            stack.extend(reversed(kids))  # each child, left to right
        elif all(model.is_atom(c) for c in kids):
            rest = tuple(c for c in kids if c not in done)
            if not any(c in busy for c in rest):
                out.append(rest)
        else:  # only the first unfinished child
            stack.append(next(c for c in kids if not all(a in done for a in model.atoms(c))))
    return out


def test_enabled_subtasks_match_the_previous_implementation() -> None:
    """Same subtasks in the same order as the O(m·depth) walk on larger random models and on
    models 300 and 1100 deep (s/i/p nodes over an action and the rest on either side), in
    states along a plan and arbitrary ones (done sets, busy human and robot, exclusions)."""
    from hrc.planning.separation import enabled_subtasks
    from hrc.planning.task_model import Action

    rng = np.random.default_rng(33)
    models = []
    for _ in range(60):
        ids = rng.permutation(np.arange(1, int(rng.integers(10, 61)) + 1)).tolist()
        models.append(hrc.TaskModel.from_nested(random_nesting(rng, ids), {a: Action(a, "m", f"o{a}") for a in ids}))
    for depth in (300, 1100):
        ids = rng.permutation(np.arange(1, depth + 2)).tolist()
        models.append(hrc.TaskModel.from_nested(deep_nesting(rng, ids), {a: Action(a, "m", f"o{a}") for a in ids}))
    def random_plan(model) -> list[int]:
        """The actions in tree order, the children of each i/p node shuffled: a plan."""
        plan, stack = [], [model.root]
        while stack:
            node = stack.pop()
            kids = list(model.children(node))
            if model.relation(node) in ("i", "p"):
                rng.shuffle(kids)
            stack.extend(reversed(kids))
            plan += [node] if model.is_atom(node) else []
        return plan

    nonempty = 0
    for model in models:
        ids = sorted(model.actions)
        for k in range(6):
            if k % 2:
                plan = random_plan(model)
                done = frozenset(plan[: int(rng.integers(0, len(plan) + 1))])
            else:
                done = frozenset(a for a in ids if rng.random() < rng.random())
            rest = [a for a in ids if a not in done]
            human, robot = (int(rng.choice(rest)) if rest and rng.random() < 0.6 else None for _ in range(2))
            st = TaskState(done, human, 0.5, robot if robot != human else None)
            exclude = [a for a in rest if rng.random() < 0.05]
            got = enabled_subtasks(model, st, exclude)
            assert got == iterative_enabled_subtasks(model, st, exclude), (model.nested(), st, exclude)
            nonempty += bool(got)
    assert nonempty > 250


def test_the_separation_planner_on_a_model_deeper_than_the_recursion_limit() -> None:
    """enabled_subtasks walked the tree by a recursion: RecursionError ~500 levels deep.
    Oracle: on s(1, s(2, ... s(n-1, n))) only the next action is enabled, so it is the plan."""
    import sys

    from hrc.planning.task_model import Action, Entry

    n = sys.getrecursionlimit() + 200
    acts = {a: Action(a, "m", f"o{a}") for a in range(1, n + 1)}
    table, child = [], n
    for a in range(n - 1, 0, -1):
        table.append(Entry(n + len(table) + 1, "s", (a, child)))
        child = table[-1].id
    p = hrc.SeparationPlanner(hrc.TaskModel(acts, table, child))
    assert p.plan(TaskState(frozenset(), None, 0.0)) == 1
    assert p.plan(TaskState(frozenset(range(1, n - 1)), None, 0.0)) == n - 1
    assert p.horizon(TaskState(frozenset(range(1, 4)), 4, 0.5)).subtasks == ()  # 5 waits for 4
