"""M3, :class:`ShortestTimePolicy`, against a plain copy of its first construction and
rollout as the oracle.

The oracle builds every action's requisite and successor sets and the critical paths by a
search over them, O(m^2) for a chain; it re-sorts the pending events and scans every action
for the enabled ones at each event, O(m^2) per rollout. The policy must compute the same
critical paths, choose the same actions and predict the same completion times, to the last
bit, on random task models and states.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

import hrc
from hrc.planning.baselines import ShortestTimePolicy
from hrc.planning.task_model import Action, TaskModel
from hrc.sim.task_subjects import SimView


# ---------------------------------------------------------------- the oracle
class OracleConstruction:
    """``ShortestTimePolicy.__init__`` as first written (kept verbatim but for the class):
    requisites from ``model.req``, successors from them, the critical paths by a depth-first
    search over the successors."""

    def __init__(self, model: TaskModel, robot_capability) -> None:
        from hrc.planning.baselines import _capability

        self.model = model
        self.cap = _capability(robot_capability, model.actions)
        acts = sorted(model.actions)  # the order of model.req's indicator
        req = {a: {b for b, r in zip(acts, model.req(a)) if r} for a in acts}
        self.req = req
        self.succ = {a: [b for b in acts if a in req[b]] for a in acts}
        self.crit = self._critical_paths(acts)
        self._key = {a: (-self.crit[a], a) for a in acts}  # heap order: max crit, then min id

    def _critical_paths(self, acts: list[int]) -> dict[int, float]:
        crit: dict[int, float] = {}
        for start in acts:
            stack = [start]
            while stack:
                a = stack[-1]
                if a in crit:
                    stack.pop()
                    continue
                todo = [b for b in self.succ[a] if b not in crit]
                if todo:
                    stack.extend(todo)
                    continue
                x = self.model.actions[a]
                crit[a] = min(x.human_time, x.robot_time) + max((crit[b] for b in self.succ[a]), default=0.0)
                stack.pop()
        return {a: crit[a] for a in acts}


def assert_same_construction(policy: ShortestTimePolicy, oracle: OracleConstruction, what: object) -> None:
    """The policy's critical paths and heap keys are the oracle's, to the bit and in the same
    (ascending id) order, and so are its requisite and successor sets (built on demand)."""
    assert list(policy.crit.items()) == list(oracle.crit.items()), what
    assert all(np.float64(policy.crit[a]).tobytes() == np.float64(oracle.crit[a]).tobytes() for a in oracle.crit), what
    assert list(policy._key.items()) == list(oracle._key.items()), what
    assert policy.cap == oracle.cap, what
    assert policy.req == oracle.req and policy.succ == oracle.succ, what


def oracle_rollout(
    policy: OracleConstruction, done: set[int], human: Optional[tuple[int, float]], robot: tuple[int, float]
) -> float:
    """``ShortestTimePolicy._rollout`` as first written (kept verbatim but for ``self``)."""
    acts = policy.model.actions
    done = set(done)
    taken = set(done) | {robot[0]} | ({human[0]} if human else set())
    free_h = human[1] if human else 0.0
    free_r = robot[1]
    pending = [(free_h, "h", human[0] if human else None), (free_r, "r", robot[0])]
    end = max(free_h, free_r)
    while pending:
        pending.sort(key=lambda e: e[0])
        t, who, a = pending.pop(0)
        if a is not None:
            done.add(a)
        end = max(end, t)
        opts = [
            b for b in acts
            if b not in taken and policy.req[b] <= done and (who == "h" or b in policy.cap)
        ]
        if opts:
            b = max(opts, key=lambda x: (policy.crit[x], -x))
            taken.add(b)
            dur = acts[b].human_time if who == "h" else acts[b].robot_time
            pending.append((t + dur, who, b))
        elif len(taken) < len(acts) and any(p[2] is not None for p in pending):
            nxt = min(p[0] for p in pending)
            pending.append((nxt, who, None))
    return end


def oracle_choose(policy: OracleConstruction, view: SimView) -> tuple[Optional[int], list[tuple[int, tuple, float]]]:
    """``ShortestTimePolicy.choose`` as first written, and every candidate's rollout
    (action, robot argument, predicted end)."""
    done = set(view.done)
    h = view.human_action
    after = done | ({h} if h is not None else set())
    opts = [
        a for a in policy.model.actions
        if a in policy.cap and a not in done and a != h and policy.req[a] <= after
    ]
    if not opts:
        return None, []
    human = (h, view.human_remaining) if h is not None else None
    best, best_t = None, float("inf")
    scored = []
    for a in sorted(opts):
        start = 0.0 if policy.req[a] <= done else view.human_remaining
        robot = (a, start + policy.model.actions[a].robot_time)
        t = oracle_rollout(policy, done, human, robot)
        scored.append((a, robot, t))
        if t < best_t - 1e-12:
            best, best_t = a, t
    return best, scored


# ---------------------------------------------------------------- random models and states
TIMES = (0.0, 0.5, 1.0, 1.0, 1.5, 2.0, 3.0)  # few values: ties of times and critical paths


def random_nested(rng: np.random.Generator, ids: list[int], depth: int = 0) -> str:
    """A random nesting of ``ids`` (in the given order) in s/i/p nodes of 1-4 children."""
    if len(ids) == 1 and rng.random() < 0.9:
        return str(ids[0])
    k = int(rng.integers(1, min(4, len(ids)) + 1)) if depth < 6 else len(ids)
    cuts = sorted(rng.choice(np.arange(1, len(ids)), size=k - 1, replace=False).tolist()) if k > 1 else []
    parts = np.split(np.array(ids), cuts)
    rel = "sip"[int(rng.integers(3))]
    return f"{rel}({','.join(random_nested(rng, p.tolist(), depth + 1) for p in parts)})"


def random_time(rng: np.random.Generator) -> float:
    return float(TIMES[int(rng.integers(len(TIMES)))]) if rng.random() < 0.7 else float(rng.uniform(0, 3))


def random_model(rng: np.random.Generator, m: int) -> TaskModel:
    ids = rng.permutation(np.arange(1, m + 1)).tolist()  # ids not in tree order: id ties matter
    acts = {a: Action(a, "m", f"o{a}", random_time(rng), random_time(rng)) for a in ids}
    return TaskModel.from_nested(random_nested(rng, ids), acts)


def random_view(rng: np.random.Generator, model: TaskModel, policy: OracleConstruction) -> SimView:
    """A reachable state (a prefix of a plan, the human busy with an enabled action or idle),
    or with probability 0.2 an arbitrary one (any done set, any human action)."""
    acts = sorted(model.actions)
    if rng.random() < 0.2:
        done = {a for a in acts if rng.random() < 0.4}
        rest = [a for a in acts if a not in done]
        h = int(rng.choice(rest)) if rest and rng.random() < 0.7 else None
    else:
        done = set()
        for _ in range(int(rng.integers(0, len(acts)))):
            ready = [a for a in acts if a not in done and policy.req[a] <= done]
            done.add(int(rng.choice(ready)))
        ready = [a for a in acts if a not in done and policy.req[a] <= done]
        h = int(rng.choice(ready)) if ready and rng.random() < 0.7 else None
    remaining = random_time(rng) if h is not None else 0.0
    return SimView(model, frozenset(done), tuple(sorted(done)), h, remaining, (), 0.0)


def test_choose_and_rollouts_match_the_oracle_on_random_models() -> None:
    """Critical paths, chosen actions and every candidate's predicted completion time,
    exactly, over random models (s/i/p nesting, ids out of tree order, times with ties and
    zeros), capabilities and states (busy or idle human, reachable or arbitrary)."""
    rng = np.random.default_rng(61)
    compared = chosen = 0
    for n in range(300):
        m = int(rng.integers(1, 13)) if n % 25 else int(rng.integers(30, 61))
        model = random_model(rng, m)
        cap = {a for a in model.actions if rng.random() < 0.75} if rng.random() < 0.8 else set(model.actions)
        policy = ShortestTimePolicy(model, cap)
        oracle = OracleConstruction(model, cap)
        assert_same_construction(policy, oracle, model.nested())
        for _ in range(4):
            view = random_view(rng, model, oracle)
            best, scored = oracle_choose(oracle, view)
            assert policy.choose(view) == best, (model.nested(), sorted(cap), view)
            human = (view.human_action, view.human_remaining) if view.human_action is not None else None
            for a, robot, t in scored:
                assert policy._rollout(set(view.done), human, robot) == t, (model.nested(), view, a)
                compared += 1
            chosen += best is not None
    assert compared > 1500 and chosen > 600


def test_choose_on_the_desktop_task_matches_the_oracle() -> None:
    """The ground truth of §6.6 over every reachable state, human idle or busy."""
    from hrc.planning.tasks import desktop_model

    model = desktop_model()
    policy = ShortestTimePolicy(model, set(range(1, 10)) - {7})
    oracle = OracleConstruction(model, set(range(1, 10)) - {7})
    assert_same_construction(policy, oracle, "desktop")
    seen = set()
    for plan in model.plans():
        for k in range(len(plan) + 1):
            for h in (None, *plan[k : k + 1]):
                for remaining in (0.0, 0.4, 1.0):
                    key = (frozenset(plan[:k]), h, remaining if h is not None else 0.0)
                    if key in seen:
                        continue
                    seen.add(key)
                    view = SimView(model, key[0], plan[:k], h, key[2], (), 0.0)
                    assert policy.choose(view) == oracle_choose(oracle, view)[0], key
    assert len(seen) > 100


def test_choose_with_nothing_to_do() -> None:
    """No capability, every capable action done or taken, or none enabled even once the
    human is done: None, as the oracle."""
    acts = {a: Action(a, "m", f"o{a}") for a in (1, 2)}
    model = hrc.TaskModel.from_nested("s(1,2)", acts)
    for cap, done, h in (((), (), None), ({1, 2}, (1, 2), None), ({2}, (), None), ({1}, (1,), 2)):
        policy = ShortestTimePolicy(model, cap)
        view = SimView(model, frozenset(done), tuple(done), h, 0.5 if h else 0.0, (), 0.0)
        assert policy.choose(view) is None and oracle_choose(OracleConstruction(model, cap), view)[0] is None


def test_choose_matches_the_oracle_on_wide_long_and_deep_models() -> None:
    """Shapes the random models rarely reach: a wide parallel node, a long chain, a chain of
    alternating s/p nodes 120 deep and two parallel blocks in sequence, all with tied times."""
    rng = np.random.default_rng(62)

    def alternating(ids: list[int]) -> str:
        out = str(ids[-1])
        for k, a in enumerate(reversed(ids[:-1])):
            out = f"{'sp'[k % 2]}({a},{out})"
        return out

    def blocks(ids: list[int]) -> str:
        half = len(ids) // 2
        return f"s(p({','.join(map(str, ids[:half]))}),p({','.join(map(str, ids[half:]))}))"

    shapes = {
        "wide": lambda ids: f"p({','.join(map(str, ids))})",
        "long": lambda ids: f"s({','.join(map(str, ids))})",
        "deep": alternating,
        "blocks": blocks,
    }
    for name, shape in shapes.items():
        m = 80 if name != "deep" else 121
        ids = rng.permutation(np.arange(1, m + 1)).tolist()
        acts = {a: Action(a, "m", f"o{a}", random_time(rng), random_time(rng)) for a in ids}
        model = TaskModel.from_nested(shape(ids), acts)
        cap = {a for a in ids if rng.random() < 0.8}
        policy = ShortestTimePolicy(model, cap)
        oracle = OracleConstruction(model, cap)
        assert_same_construction(policy, oracle, name)
        for _ in range(3):
            view = random_view(rng, model, oracle)
            assert policy.choose(view) == oracle_choose(oracle, view)[0], (name, view)


# ---------------------------------------------------------------- interchangeable candidates
LIKE_TIMES = (1.0, 2.0, 1, 0.0)  # few values (1 and 1.0 differ in type only): many like actions


def like_model(rng: np.random.Generator, m: int) -> TaskModel:
    """A random model whose actions mostly share their times: wide i/p nodes of like
    siblings, out of id order, under s/i/p nodes."""
    ids = rng.permutation(np.arange(1, m + 1)).tolist()
    pair = [(LIKE_TIMES[int(rng.integers(len(LIKE_TIMES)))], LIKE_TIMES[int(rng.integers(len(LIKE_TIMES)))]) for _ in range(2)]
    acts = {a: Action(a, "m", f"o{a}", *pair[int(rng.random() < 0.25)]) for a in ids}
    if rng.random() < 0.3:
        text = random_nested(rng, ids)
    else:  # blocks of parallel/independent siblings in a sequence or a parallel node
        cuts = sorted(rng.choice(np.arange(1, m), size=min(3, m - 1), replace=False).tolist()) if m > 1 else []
        parts = [p.tolist() for p in np.split(np.array(ids), cuts)]
        blocks = ["ip"[int(rng.integers(2))] + "(" + ",".join(map(str, p)) + ")" for p in parts]
        text = "sp"[int(rng.integers(2))] + "(" + ",".join(blocks) + ")"
    return TaskModel.from_nested(text, acts)


def test_candidates_of_a_run_end_alike_and_choose_matches_the_oracle() -> None:
    """``choose`` scores one rollout per run of interchangeable candidates (``_runs``): the
    claim, that the old algorithm's rollouts of every candidate of a run end at the same
    time to the bit, checked on the oracle's rollouts; and the choice is the oracle's, on
    models of like actions (few times, wide i/p nodes) with random capabilities and states."""
    rng = np.random.default_rng(63)
    shared = chosen = 0
    for n in range(250):
        m = int(rng.integers(2, 20)) if n % 10 else int(rng.integers(30, 45))
        model = like_model(rng, m)
        cap = set(model.actions) if rng.random() < 0.5 else {a for a in model.actions if rng.random() < 0.7}
        policy = ShortestTimePolicy(model, cap)
        oracle = OracleConstruction(model, cap)
        for _ in range(4):
            view = random_view(rng, model, oracle)
            best, scored = oracle_choose(oracle, view)
            assert policy.choose(view) == best, (model.nested(), sorted(cap), view)
            chosen += best is not None
            h = view.human_action
            run = policy._runs(set(view.done) | ({h} if h is not None else set()))
            ends: dict[int, float] = {}
            for a, _, t in scored:
                if run[a] in ends:
                    assert np.float64(ends[run[a]]).tobytes() == np.float64(t).tobytes(), (model.nested(), view, a)
                    shared += 1
                ends.setdefault(run[a], t)
    assert shared > 500 and chosen > 700


def test_choose_scores_one_rollout_per_run() -> None:
    """A parallel node of like actions is one rollout (it was one per candidate: 2000
    rollouts, 9 s, at 2000 actions); like actions split by one of other times are three runs,
    and children of a sequential node are never shared."""
    def rollouts(text: str, times, cap=None, done=()) -> tuple[int, Optional[int]]:
        ids = sorted(int(x) for x in text.replace("(", ",").replace(")", ",").split(",") if x.isdigit())
        model = TaskModel.from_nested(text, {a: Action(a, "m", f"o{a}", *times(a)) for a in ids})
        policy = ShortestTimePolicy(model, set(ids) if cap is None else cap)
        calls = []
        run = policy._rollout
        policy._rollout = lambda *args: calls.append(args[2][0]) or run(*args)  # type: ignore[method-assign]
        view = SimView(model, frozenset(done), tuple(done), None, 0.0, (), 0.0)
        got = policy.choose(view)
        assert got == oracle_choose(OracleConstruction(model, policy.cap), view)[0]
        return len(calls), got

    wide = f"p({','.join(map(str, range(1, 81)))})"
    assert rollouts(wide, lambda a: (2.0, 2.3)) == (1, 1)
    assert rollouts(wide, lambda a: (2.0, 2.0 if a != 40 else 2.5)) == (3, 1)  # 1-39, 40, 41-80
    assert rollouts(wide, lambda a: (1.0 + a % 2, 2.0))[0] == 2  # crit 2 (odd ids) first, then 1
    assert rollouts(wide, lambda a: (2.0 + a % 2, 2.0))[0] == 80  # crit 2, times alternating: no run
    assert rollouts(wide, lambda a: (2.0, 2.3), cap=set(range(1, 81, 2)))[0] == 40  # split by capability
    assert rollouts("s(p(1,2,3,4),p(5,6,7))", lambda a: (1.0, 1.0), done=(1, 3)) == (1, 2)
    assert rollouts("i(s(1,2),s(3,4),p(5,6))", lambda a: (1.0, 1.0))[0] == 3  # 1, 3, and 5-6
