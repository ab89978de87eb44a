"""The robot planners compared in §6.6.5, as policies of :func:`hrc.sim.task_subjects.run_trial`.

- :class:`OursPolicy` — the separation planner (§6.5) on the model learned by Algorithm 4 from
  the (possibly incomplete) demonstrations.
- :class:`RandomPolicy` (M1) — a single-level plan library (the demonstrations): the plans
  best aligned with what was executed so far are the human's likely plans; the robot takes,
  uniformly at random, one of their next actions (waiting for it if it is not enabled yet).
- :class:`AnticipatoryPolicy` (M2) — anticipatory planning after ref. [44]: an MDP over
  execution states learned from the demonstrations (precedences and a habit model of the
  human), its robot policy learned by tabular Q-learning against the habit model, and at run
  time the predicted human action is a mixture of the human's optimal action and habit with a
  ratio estimated online from the human's observed choices; the robot avoids the predicted
  action. Ref. [44] is not reproduced in the book; this is our reading, with hyperparameters
  fixed (learning rate 0.2, discount 0.95, exploration 0.2) instead of grid search.
- :class:`ShortestTimePolicy` (M3) — minimizes the predicted completion time of the whole
  remaining task on the ground-truth model (§6.6.5: it does not rely on demonstrations); it
  uses neither the parallel relations nor the human's habit of finishing a sequential
  subtask. The MILP (6.1) cannot hold the precedences of the whole task, so the prediction is a
  precedence-respecting rollout (see the class).
"""

from __future__ import annotations

from collections import defaultdict
from typing import Iterable, Mapping, Optional, Sequence

import numpy as np

from hrc._arrays import integer
from hrc._core import InvalidArgumentError, UnknownNameError
from hrc.planning.separation import SeparationPlanner, TaskState, _action_set
from hrc.planning.task_model import TaskModel, _validate
from hrc.sim.task_subjects import SimView


def _demos(demos: Sequence[Sequence[int]]) -> list[tuple[int, ...]]:
    """The demonstrations checked as Algorithm 4 checks them: at least one, each a complete
    plan (every action once, the same actions in all) of integer action ids.

    Raises
    ------
    EmptyInputError, ShapeError, InvalidArgumentError, UnknownNameError
        As :meth:`TaskModel.from_demonstrations`, the message naming ``demos``.
    """
    return _validate(demos, "demos")


def _capability(cap: Iterable[int], known: Iterable[int]) -> set[int]:
    """``robot_capability`` as a set of known integer action ids (as the separation planner
    checks it): an unknown id is an UnknownNameError rather than an action never chosen."""
    out = _action_set(cap, "robot_capability")
    bad = sorted(out - set(known))
    if bad:
        raise UnknownNameError(f"robot_capability: unknown action(s) {bad}; expected ids in {sorted(known)}")
    return out


def _unit(x: float, what: str, *, low_open: bool = False) -> float:
    """A probability-like hyperparameter in [0, 1] ((0, 1] if ``low_open``)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        v = float("nan")
    ok = 0.0 < v <= 1.0 if low_open else 0.0 <= v <= 1.0
    if not ok:  # NaN fails both comparisons
        raise InvalidArgumentError(f"invalid {what}: expected a number in {'(0, 1]' if low_open else '[0, 1]'}, got {x}")
    return x


class OursPolicy:
    """The separation planner on a learned model."""

    name = "ours"

    def __init__(self, model: TaskModel, robot_capability: Iterable[int]) -> None:
        self.planner = SeparationPlanner(model, robot_capability=robot_capability)

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def choose(self, view: SimView) -> Optional[int]:
        return self.planner.plan(TaskState(view.done, view.human_action, view.human_remaining))


class RandomPolicy:
    """M1: random next action of the best-aligned demonstrated plans."""

    name = "random"

    def __init__(self, demos: Sequence[Sequence[int]], robot_capability: Iterable[int]) -> None:
        self.demos = _demos(demos)
        self.cap = _capability(robot_capability, self.demos[0])
        self.rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def choose(self, view: SimView) -> Optional[int]:
        started = set(view.started)
        n = len(view.started)
        # Alignment: how many of the plan's first n actions have been executed.
        scores = [len(set(d[:n]) & started) for d in self.demos]
        top = max(scores)
        nxt = set()
        for d, s in zip(self.demos, scores):
            if s == top:
                a = next((x for x in d if x not in started), None)
                if a is not None and a in self.cap:
                    nxt.add(a)
        if not nxt:
            return None
        return int(self.rng.choice(sorted(nxt)))


def learned_precedence(demos: Sequence[Sequence[int]]) -> dict[int, set[int]]:
    """b precedes a in every demonstration -> b is a requisite of a (what demos show).

    Raises
    ------
    HrcError
        Unless ``demos`` are at least one complete plan, every action once and the same
        actions in all (see :meth:`TaskModel.from_demonstrations`).
    """
    demos = _demos(demos)
    acts = set(demos[0])
    pos = [{a: k for k, a in enumerate(d)} for d in demos]
    return {a: {b for b in acts if b != a and all(p[b] < p[a] for p in pos)} for a in acts}


class AnticipatoryPolicy:
    """M2: Q-learning on an MDP learned from demonstrations, with the human-habit ratio.

    Parameters
    ----------
    demos
        Complete plans (see :func:`learned_precedence`).
    durations
        Action id -> (human time, robot time) (s), finite and >= 0, for every demonstrated
        action (:func:`durations_of`).
    robot_capability
        The actions the robot may take, among the demonstrated ones.
    episodes
        Q-learning episodes (>= 0).
    alpha, gamma, explore
        Learning rate in (0, 1], discount and exploration probability in [0, 1].
    seed
        Seed of the training's generator (anything ``numpy.random.default_rng`` takes, e.g. an
        integer >= 0).

    Raises
    ------
    HrcError
        On any argument outside the above.
    """

    name = "anticipatory"
    #: Cost (s) of taking the action the human is predicted to take.
    CONFLICT_COST = 5.0

    def __init__(
        self,
        demos: Sequence[Sequence[int]],
        durations: Mapping[int, tuple[float, float]],
        robot_capability: Iterable[int],
        *,
        episodes: int = 400,
        alpha: float = 0.2,
        gamma: float = 0.95,
        explore: float = 0.2,
        seed: int = 0,
    ) -> None:
        self.demos = _demos(demos)
        self.pre = learned_precedence(self.demos)
        self.dur = _durations(durations, self.demos[0])
        self.cap = _capability(robot_capability, self.demos[0])
        self.acts = sorted(self.pre)
        self.q: dict[tuple[frozenset[int], Optional[int]], dict[int, float]] = defaultdict(dict)
        episodes = integer(episodes, "episodes", 0)
        alpha = _unit(alpha, "alpha (learning rate)", low_open=True)
        gamma = _unit(gamma, "gamma (discount)")
        explore = _unit(explore, "explore (exploration probability)")
        try:
            self.rng = np.random.default_rng(seed)
        except (TypeError, ValueError):
            raise InvalidArgumentError(f"invalid seed: expected an integer >= 0, got {seed!r}") from None
        self._train(episodes, alpha, gamma, explore)
        self.hits = 0
        self.seen = 0
        self._last_history: tuple[int, ...] = ()

    # ---- the learned MDP
    def feasible(self, done: frozenset[int], busy: set[int]) -> list[int]:
        return [a for a in self.acts if a not in done and a not in busy and self.pre[a] <= done]

    def habit(self, done: frozenset[int], busy: set[int]) -> Optional[int]:
        """The human's habitual next action: the most frequent next action of the
        demonstrations consistent with ``done``; else the earliest on average."""
        counts: dict[int, int] = defaultdict(int)
        k = len(done)
        if k >= len(self.acts):
            return None
        for d in self.demos:
            if set(d[:k]) == done and d[k] not in busy:
                counts[d[k]] += 1
        cands = self.feasible(done, busy)
        if counts:
            return max(counts, key=lambda a: (counts[a], -a))
        if not cands:
            return None
        mean_pos = {a: np.mean([d.index(a) for d in self.demos]) for a in cands}
        return min(cands, key=lambda a: mean_pos[a])

    def _train(self, episodes: int, alpha: float, gamma: float, explore: float) -> None:
        rng = self.rng
        for _ in range(episodes):
            done: frozenset[int] = frozenset()
            h = self.habit(done, set())
            h_end = self.dur[h][0] if h is not None else 0.0
            t = 0.0
            while len(done) < len(self.acts):
                state = (done, h)
                opts = [a for a in self.feasible(done, {h} if h is not None else set()) if a in self.cap]
                if not opts:
                    # The robot waits for the human's action to finish.
                    if h is None:
                        break
                    t = h_end
                    done = done | {h}
                    h = self.habit(done, set())
                    h_end = t + (self.dur[h][0] if h is not None else 0.0)
                    continue
                qs = self.q[state]
                t0 = t
                a = int(rng.choice(opts)) if rng.random() < explore else max(opts, key=lambda x: qs.get(x, 0.0))
                r_end = t + self.dur[a][1]
                # Advance the human until the robot is done; the human follows habits.
                while h is not None and h_end <= r_end:
                    done = done | {h}
                    t = h_end
                    h = self.habit(done, {a})
                    h_end = t + (self.dur[h][0] if h is not None else 0.0)
                done = done | {a}
                reward = -(r_end - t0)
                t = r_end
                if h is None:
                    h = self.habit(done, set())
                    h_end = t + (self.dur[h][0] if h is not None else 0.0)
                nxt = (done, h)
                future = max(self.q[nxt].values(), default=0.0)
                qs[a] = qs.get(a, 0.0) + alpha * (reward + gamma * future - qs.get(a, 0.0))

    # ---- run time
    def reset(self, rng: np.random.Generator) -> None:
        self.hits = 0
        self.seen = 0
        self._last_history = ()

    def _observe(self, view: SimView) -> None:
        """Update the habit ratio with the human actions started since the last call: a hit
        when the habit model predicted the action from the actions started before it."""
        new = view.human_history[len(self._last_history) :]
        for a in new:
            before = frozenset(view.started[: view.started.index(a)])
            self.hits += int(self.habit(before, set()) == a)
            self.seen += 1
        self._last_history = view.human_history

    def choose(self, view: SimView) -> Optional[int]:
        self._observe(view)
        done = frozenset(view.done)
        busy = set(view.started) - done
        opts = [a for a in self.feasible(done, busy) if a in self.cap]
        if not opts:
            return None
        qs = self.q.get((done, view.human_action), {})
        # Predicted next human action: habit with ratio rho, else the human's "optimal" (the
        # best-valued action); the robot leaves it to the human.
        rho = (self.hits + 1.0) / (self.seen + 2.0)
        nxt_done = done | ({view.human_action} if view.human_action is not None else set())
        habit = self.habit(frozenset(nxt_done), busy)
        best = max(opts, key=lambda x: qs.get(x, 0.0))
        # The predicted human action is penalized by CONFLICT_COST seconds times its probability.
        penalty = {a: rho * (a == habit) + (1 - rho) * (a == best and len(opts) > 1) for a in opts}
        return max(opts, key=lambda x: qs.get(x, 0.0) - self.CONFLICT_COST * penalty[x])


class ShortestTimePolicy:
    """M3: the robot action that minimizes the predicted completion time of the whole
    remaining task, on the ground-truth model.

    Each candidate (an enabled action, or one enabled once the human's current action ends,
    which the robot then waits for) is scored by a rollout of the rest of the task with the
    nominal times, in which both agents take, when free, the enabled action with the longest
    chain of actions depending on it (critical path first). Neither the parallel relations nor
    the human's habit of finishing a sequential subtask enter the score.
    """

    name = "shortest_time"

    def __init__(self, model: TaskModel, robot_capability: Iterable[int]) -> None:
        self.model = model
        self.cap = _capability(robot_capability, model.actions)
        acts = sorted(model.actions)  # the order of model.req's indicator
        req = {a: {b for b, r in zip(acts, model.req(a)) if r} for a in acts}
        self.req = req
        self.succ = {a: [b for b in acts if a in req[b]] for a in acts}
        self.crit = self._critical_paths(acts)

    def _critical_paths(self, acts: list[int]) -> dict[int, float]:
        """The longest chain of (shorter-agent) times from each action through the actions
        depending on it: ``crit(a) = t(a) + max over successors b of crit(b)``. Depth-first
        with an explicit stack: a recursion was as deep as the longest chain (RecursionError
        for a sequential node of ~400 actions)."""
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

    def reset(self, rng: np.random.Generator) -> None:
        pass

    def _rollout(self, done: set[int], human: Optional[tuple[int, float]], robot: tuple[int, float]) -> float:
        acts = self.model.actions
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
                if b not in taken and self.req[b] <= done and (who == "h" or b in self.cap)
            ]
            if opts:
                b = max(opts, key=lambda x: (self.crit[x], -x))
                taken.add(b)
                dur = acts[b].human_time if who == "h" else acts[b].robot_time
                pending.append((t + dur, who, b))
            elif len(taken) < len(acts) and any(p[2] is not None for p in pending):
                # Idle until the other agent finishes something.
                nxt = min(p[0] for p in pending)
                pending.append((nxt, who, None))
        return end

    def choose(self, view: SimView) -> Optional[int]:
        done = set(view.done)
        h = view.human_action
        after = done | ({h} if h is not None else set())
        opts = [
            a for a in self.model.actions
            if a in self.cap and a not in done and a != h and self.req[a] <= after
        ]
        if not opts:
            return None
        human = (h, view.human_remaining) if h is not None else None
        best, best_t = None, float("inf")
        for a in sorted(opts):
            start = 0.0 if self.req[a] <= done else view.human_remaining
            t = self._rollout(done, human, (a, start + self.model.actions[a].robot_time))
            if t < best_t - 1e-12:
                best, best_t = a, t
        return best


def _durations(durations: Mapping[int, tuple[float, float]], acts: Iterable[int]) -> dict[int, tuple[float, float]]:
    """``durations`` checked: a finite (human, robot) pair >= 0 s for every action of ``acts``,
    copied into a dict (the caller's mapping may change later)."""
    if not hasattr(durations, "keys"):
        raise InvalidArgumentError(f"durations: expected a dict action id -> (human time, robot time), got {type(durations).__name__}")
    missing = sorted(a for a in acts if a not in durations)
    if missing:
        raise UnknownNameError(
            f"durations: no entry for action(s) {missing}; expected (human time, robot time) for "
            f"every demonstrated action"
        )
    for a in acts:
        d = durations[a]
        try:
            ok = len(d) == 2 and all(np.isfinite(x) and x >= 0 for x in d)
        except TypeError:
            ok = False
        if not ok:
            raise InvalidArgumentError(f"durations[{a}]: expected (human time, robot time), finite and >= 0 s, got {d!r}")
    return {a: (float(durations[a][0]), float(durations[a][1])) for a in acts}


def durations_of(model: TaskModel) -> dict[int, tuple[float, float]]:
    return {a: (x.human_time, x.robot_time) for a, x in model.actions.items()}


__all__ = [
    "OursPolicy",
    "RandomPolicy",
    "AnticipatoryPolicy",
    "ShortestTimePolicy",
    "learned_precedence",
    "durations_of",
]
