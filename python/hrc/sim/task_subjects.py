"""Simulated subjects for the chapter-6 planner comparison (§6.6.3-6.6.6).

The book's six people dragged objects with a mouse; here six simulated people, each with

- their own action durations (a personal speed factor times a personal jitter per action
  around the task's nominal times, and a small trial-to-trial noise),
- their own plan preference (a preferred plan of the task, followed with probability
  ``1 - deviation``, otherwise a random enabled action),
- the habit the book builds on (§6.4.1, H2): after an action, finish the sequential subtask
  it belongs to before anything else,
- a reaction to the robot: when the chosen action is the one the robot is doing, or its object
  is the one the robot is handling, the subject notices it beforehand with probability
  ``attention`` and picks another; otherwise the subject reaches for it: a conflict (after
  which the subject has noticed and picks another).

Conflicts (§6.6.6, "the percentage of robot actions that conflict with the human's"): a robot
action conflicts when the robot reaches for the object the human is handling, when the human
reaches for the object the robot is handling, or when the human takes the action the robot had
committed to and was waiting for. Every conflict costs the agent(s) involved ``t_conflict``
seconds of hesitation; a robot that conflicts abandons its action and plans again.

:func:`run_trial` simulates one trial and returns its completion time (the timer starts when
the human starts the first action) and the conflict counts.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import Any, Optional, Protocol

import numpy as np

from hrc import InvalidArgumentError, UnknownNameError
from hrc._arrays import count, finite_setting, generator, instance
from hrc.planning.task_model import TaskModel


@dataclass(frozen=True)
class SimView:
    """What a robot policy sees when it chooses."""

    model: TaskModel  # the ground truth, used only for `enabled` checks by the simulator
    done: frozenset[int]
    started: tuple[int, ...]  # actions started so far (both agents), in start order
    human_action: Optional[int]
    human_remaining: float
    human_history: tuple[int, ...]
    time: float


class RobotPolicy(Protocol):
    """A robot planner in the simulation: M1, M2, M3 or ours."""

    name: str

    def reset(self, rng: np.random.Generator) -> None: ...

    def choose(self, view: SimView) -> Optional[int]: ...


@dataclass
class Subject:
    """One simulated person."""

    name: str
    speed: float
    jitter: dict[int, float]
    preferred: tuple[int, ...]
    deviation: float
    attention: float
    noise: float = 0.08

    def __post_init__(self) -> None:
        """Checks a hand-built subject as :func:`make_subjects` draws one (a negative noise
        failed inside a trial as numpy's "scale < 0", a deviation of 2 ran as if it were 1).
        Whether ``jitter`` and ``preferred`` cover a model's actions, ``run_trial`` checks.

        Raises
        ------
        hrc.InvalidArgumentError
            ``name`` not a str; ``speed`` or a ``jitter`` factor not finite and > 0;
            ``deviation`` or ``attention`` not in [0, 1]; ``noise`` not finite and >= 0;
            ``jitter`` not a dict action id -> factor; ``preferred`` not a sequence of action
            ids (integers; a bool is refused).
        hrc.ShapeError
            A number that is not one real number (a bool, text).
        """
        if not isinstance(self.name, str):
            raise InvalidArgumentError(f"Subject.name: expected a str, got {type(self.name).__name__}")
        for what, bound in (("speed", "> 0"), ("deviation", "in [0, 1]"), ("attention", "in [0, 1]"),
                            ("noise", ">= 0")):
            setattr(self, what, finite_setting(getattr(self, what), f"Subject.{what}", bound))
        if not isinstance(self.jitter, dict):
            raise InvalidArgumentError(f"Subject.jitter: expected a dict action id -> duration factor, got "
                                       f"{type(self.jitter).__name__}")
        self.jitter = {count(a, "Subject.jitter key", None): finite_setting(f, f"Subject.jitter[{a!r}]", "> 0")
                       for a, f in self.jitter.items()}
        if isinstance(self.preferred, (str, bytes)) or not hasattr(self.preferred, "__iter__"):
            raise InvalidArgumentError(f"Subject.preferred: expected a sequence of action ids, got "
                                       f"{type(self.preferred).__name__}")
        self.preferred = tuple(count(a, f"Subject.preferred[{i}]", None) for i, a in enumerate(self.preferred))

    def duration(self, model: TaskModel, a: int, rng: np.random.Generator) -> float:
        """How long this subject takes for action ``a`` of ``model`` this time (s): its nominal
        human time times the subject's speed and jitter, times a lognormal trial noise.

        Raises
        ------
        hrc.InvalidArgumentError
            ``model`` not an :class:`hrc.TaskModel`, ``a`` not an integer action id (a bool
            is refused), ``rng`` not a numpy Generator (None failed on its first draw).
        hrc.UnknownNameError
            ``a`` not an action of ``model``, or one the subject has no duration factor for
            (a KeyError before).
        """
        instance(model, TaskModel, "model")
        generator(rng)
        _action_id(a, model.actions, "a")
        if a not in self.jitter:
            raise UnknownNameError(f"a: subject {self.name!r} has no duration factor for action {a}; expected a "
                                   "subject of make_subjects(model, rng)")
        return model.actions[a].human_time * self.speed * self.jitter[a] * float(np.exp(rng.normal(0.0, self.noise)))

    def choose(
        self,
        model: TaskModel,
        done: set[int],
        last: Optional[int],
        unavailable: set[int],
        rng: np.random.Generator,
    ) -> Optional[int]:
        cands = [a for a in model.actions if a not in done and a not in unavailable and model.enabled(a, done)]
        if not cands:
            return None
        if last is not None:
            p = model.parent(last)
            if p is not None and model.relation(p) == "s":
                kids = model.children(p)
                nxt = kids[kids.index(last) + 1] if kids.index(last) + 1 < len(kids) else None
                if nxt is not None and nxt in cands:
                    return nxt
        if rng.random() < self.deviation:
            return int(rng.choice(cands))
        rank = {a: k for k, a in enumerate(self.preferred)}
        return min(cands, key=lambda a: rank[a])


def make_subjects(model: TaskModel, rng: np.random.Generator, n: int = 6) -> list[Subject]:
    """``n`` simulated people for ``model`` (six in §6.6.3).

    Raises
    ------
    hrc.InvalidArgumentError
        ``model`` not an :class:`hrc.TaskModel`, ``rng`` not a numpy Generator, ``n`` not an
        integer >= 0 (a bool is refused).
    """
    instance(model, TaskModel, "model")
    generator(rng)
    n = count(n, "n", 0)
    plans = model.plans()
    subjects = []
    for k in range(n):
        subjects.append(
            Subject(
                name=f"subject {k + 1}",
                speed=float(rng.uniform(0.8, 1.25)),
                jitter={a: float(np.exp(rng.normal(0.0, 0.12))) for a in model.actions},
                preferred=plans[int(rng.integers(len(plans)))],
                deviation=float(rng.uniform(0.05, 0.25)),
                attention=float(rng.uniform(0.75, 0.95)),
            )
        )
    return subjects


def _action_id(a: Any, actions: Any, what: str) -> None:
    """Raise unless ``a`` is an integer id (not a bool) of ``actions`` (a dict by id):
    ``hrc.InvalidArgumentError`` for what is no integer (a str, a list: a TypeError in the
    lookup), ``hrc.UnknownNameError`` for an id the model does not have."""
    if isinstance(a, (bool, np.bool_)):
        raise InvalidArgumentError(f"{what}: expected an integer action id, got bool {a!r}")
    try:
        operator.index(a)
    except TypeError:
        raise InvalidArgumentError(f"{what}: expected an integer action id, got {a!r:.40} "
                                   f"({type(a).__name__})") from None
    if a not in actions:
        raise UnknownNameError(f"{what}: unknown action {a}; expected one of {sorted(actions)}")


def _robot_action(r_action: Optional[int], r_mode: str) -> int:
    """The action a busy, waiting or backing-off robot holds (it always holds one)."""
    if r_action is None:
        raise RuntimeError(f"internal error: the simulated robot is {r_mode!r} without an action")
    return r_action


@dataclass
class TrialResult:
    completion_time: float
    robot_actions: int
    conflicts: int
    human_actions: list[int] = field(default_factory=list)
    robot_done: list[int] = field(default_factory=list)


def _capability(cap: Any, model: TaskModel) -> set[int]:
    """``robot_capability`` as a set of the model's integer action ids.

    Raises ``hrc.InvalidArgumentError`` for what is not an iterable of integer ids (a bool, a
    str or 1.5 is not an id), ``hrc.UnknownNameError`` for an id the model does not have.
    """
    if isinstance(cap, (str, bytes, bytearray)):
        raise InvalidArgumentError(f"robot_capability: expected an iterable of integer action ids, got "
                                   f"{type(cap).__name__} {cap!r:.40}")
    try:
        items = list(cap)
    except TypeError:
        raise InvalidArgumentError(f"robot_capability: expected an iterable of integer action ids or None, got "
                                   f"{type(cap).__name__}") from None
    out = set()
    for a in items:
        try:
            if isinstance(a, (bool, np.bool_)):
                raise TypeError
            out.add(operator.index(a))
        except TypeError:
            raise InvalidArgumentError(f"robot_capability: expected integer action ids, got {a!r:.40} "
                                       f"({type(a).__name__})") from None
    bad = sorted(out - set(model.actions))
    if bad:
        raise UnknownNameError(f"robot_capability: unknown action(s) {bad}; expected ids in {sorted(model.actions)}")
    return out


def _check_subject(subject: Any, model: TaskModel) -> None:
    """Raise ``hrc.InvalidArgumentError`` unless ``subject`` is a :class:`Subject` with a
    duration factor and a plan rank for every action of ``model``."""
    instance(subject, Subject, "subject", "an hrc.sim.task_subjects.Subject")
    for what, table in (("jitter", subject.jitter), ("preferred", subject.preferred)):
        try:
            missing = sorted(set(model.actions) - set(table))
        except TypeError:  # not a collection (of hashable ids)
            missing = sorted(model.actions)
        if missing:
            raise InvalidArgumentError(f"subject: its {what} lacks action(s) {missing} of the model; expected a "
                                       "subject of make_subjects(model, rng)")


def run_trial(
    model: TaskModel,
    subject: Subject,
    policy: RobotPolicy,
    rng: np.random.Generator,
    *,
    robot_capability: Optional[set[int]] = None,
    t_conflict: float = 1.0,
    max_time: float = 600.0,
) -> TrialResult:
    """Simulate one collaborative trial of ``model`` (the ground truth) with ``subject``.

    Raises
    ------
    hrc.InvalidArgumentError
        ``model`` not an :class:`hrc.TaskModel`; ``subject`` not a :class:`Subject` of the
        model's actions; ``policy`` without ``reset(rng)`` and ``choose(view)``; ``rng`` not
        a numpy Generator; ``robot_capability`` not None or an iterable of integer action
        ids; ``t_conflict`` negative or ``max_time`` not > 0 (or either not finite).
    hrc.ShapeError
        ``t_conflict`` or ``max_time`` not one real number (a bool, text, an array).
    hrc.UnknownNameError
        ``robot_capability`` naming an action the model does not have.
    hrc.InvalidArgumentError, hrc.UnknownNameError
        During the trial: the policy's ``choose(view)`` returned what is not None or an
        action id of the model (UnknownNameError for an unknown id), or an action that is
        done, already started or not in ``robot_capability`` (was a RuntimeError; a list
        was a TypeError).
    """
    instance(model, TaskModel, "model")
    _check_subject(subject, model)
    if not all(callable(getattr(policy, m, None)) for m in ("reset", "choose")):
        raise InvalidArgumentError(f"policy: expected a RobotPolicy (an object with reset(rng) and "
                                   f"choose(view)), got {type(policy).__name__}")
    generator(rng)
    t_conflict = finite_setting(t_conflict, "t_conflict", ">= 0")
    max_time = finite_setting(max_time, "max_time", "> 0")
    acts = model.actions
    cap = set(acts) if robot_capability is None else _capability(robot_capability, model)
    obj = {a: acts[a].object for a in acts}
    done: set[int] = set()
    started: list[int] = []
    history: list[int] = []
    robot_done: list[int] = []
    policy.reset(rng)
    # Human: (action, end) or None; blocked until `h_block`.
    human: Optional[tuple[int, float]] = None
    h_block = 0.0
    h_last: Optional[int] = None
    # Robot: mode in {"idle", "busy", "wait", "backoff"}.
    r_mode, r_until = "idle", 0.0
    r_action: Optional[int] = None  # set whenever r_mode is "busy", "wait" or "backoff"
    r_conflicted = False
    commitments = conflicts = 0
    t = 0.0
    eps = 1e-9
    for _ in range(10_000):
        if human is not None and human[1] <= t + eps:
            done.add(human[0])
            h_last = human[0]
            human = None
        if r_mode == "busy" and r_until <= t + eps:
            finished = _robot_action(r_action, r_mode)
            done.add(finished)
            robot_done.append(finished)
            r_mode, r_action = "idle", None
        if r_mode == "backoff" and r_until <= t + eps:
            r_mode, r_action = "idle", None
        if len(done) == len(acts):
            break
        # The human decides first; the robot observes what the human started.
        if human is None and h_block <= t + eps:
            unavailable: set[int] = set()
            while True:
                a = subject.choose(model, done, h_last, unavailable, rng)
                if a is None:
                    break
                if r_mode == "busy" and (a == r_action or obj[a] == obj[_robot_action(r_action, r_mode)]):
                    if rng.random() < subject.attention:
                        unavailable.add(a)
                        continue
                    conflicts += 0 if r_conflicted else 1
                    r_conflicted = True
                    h_block = t + t_conflict
                    break
                if r_mode == "wait" and (a == r_action or obj[a] == obj[_robot_action(r_action, r_mode)]):
                    conflicts += 0 if r_conflicted else 1
                    r_mode, r_until = "backoff", t + t_conflict
                human = (a, t + subject.duration(model, a, rng))
                started.append(a)
                history.append(a)
                break
        if r_mode == "wait":
            a = _robot_action(r_action, r_mode)
            if a in done or (human is not None and human[0] == a):
                r_mode, r_action = "idle", None
            elif model.enabled(a, done) and (human is None or obj[human[0]] != obj[a]):
                r_mode, r_until = "busy", t + acts[a].robot_time
                started.append(a)
        if r_mode == "idle":
            view = SimView(
                model,
                frozenset(done),
                tuple(started),
                None if human is None else human[0],
                0.0 if human is None else human[1] - t,
                tuple(history),
                t,
            )
            a = policy.choose(view)
            if a is not None:
                who = f"policy {getattr(policy, 'name', type(policy).__name__)!s:.40}"
                _action_id(a, acts, f"{who}: choose(view)")  # an id at all, and the model's
                if a in done or a not in cap or a in started:
                    why = ("is done" if a in done else "is not one the robot can do (robot_capability)"
                           if a not in cap else "has already started")
                    raise InvalidArgumentError(f"{who}: choose(view) returned action {a}, which {why}; expected None "
                                               "or an enabled, unstarted action the robot can do")
                commitments += 1
                r_action, r_conflicted = a, False
                if human is not None and obj[human[0]] == obj[a]:
                    conflicts += 1
                    r_conflicted = True
                    r_mode, r_until = "backoff", t + t_conflict
                elif model.enabled(a, done):
                    r_mode, r_until = "busy", t + acts[a].robot_time
                    started.append(a)
                else:
                    r_mode = "wait"
        times = []
        if human is not None:
            times.append(human[1])
        if h_block > t + eps:
            times.append(h_block)
        if r_mode in ("busy", "backoff"):
            times.append(r_until)
        if not times:
            raise RuntimeError(f"simulation stalled at t={t:.2f} s with {sorted(done)} done")
        t = min(times)
        if t > max_time:
            break
    return TrialResult(t, commitments, conflicts, history, robot_done)
