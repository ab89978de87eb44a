"""The separation planner (§6.5): plan over the planning horizon with the MILP (6.1), receding.

The planning horizon is (1) the sequential subtask the human is conducting, assigned whole to
the human, and (2) the not-yet-executed subtasks parallel to it. Readings of §6.5:

- The human's current sequential subtask is the rest of the chain of atomic actions the human's
  current action belongs to (its parent, when that parent is sequential over actions); its
  remaining time is ``t_o`` = what is left of the current action plus the human's times of the
  rest of the chain. When the parent is not sequential, it is the current action alone.
- The candidate subtasks are the lowest-level subtasks that are enabled now: a sequential node
  over actions is one subtask (its not-yet-executed rest), a sequential node over composite
  children offers only its first unfinished child, and independent/parallel nodes offer each of
  their children. A candidate is in the horizon when it shares no object of interaction with
  the human's current subtask, i.e. it is parallel to it (§6.2). Parallelism is judged on
  objects at the action level, so that "apply labels to hood" stays parallel to installing the
  CPU fan although the root node is only independent (it is not parallel to "close hood").
- ``t1``, ``t2`` are sums of the actions' human and robot times (the *attribute*); a subtask
  holding an action outside ``C_h`` (``C_r``) is forbidden to the human (robot).
- The robot's next action is the first action of the longest (robot time) subtask the optimum
  assigns to it — the order within its share leaves the horizon's makespan unchanged, and
  longest-first leaves the short ones to balance the later plans; ties go to the first in tree
  order. With none, the robot waits (None). It plans again when it is free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Mapping, Optional, Union

import numpy as np

from hrc._arrays import instance
from hrc._core import InfeasibleError, InvalidArgumentError, UnknownNameError, solve_separation
from hrc.planning.task_model import TaskModel, require_model


def _action_id(a: object, what: str = "action id") -> int:
    """An integer action id. An integral float (2.0) is read as that integer: a state may come
    from a float array. A non-integral (1.5) or non-finite number, a bool (True == 1, but not
    an id) or a string is an InvalidArgumentError naming ``what`` and the value, instead of
    being truncated or parsed by ``int`` (or escaping as its OverflowError).

    Raises
    ------
    hrc.InvalidArgumentError
        ``a`` is not an integer or an integral float.
    """
    try:
        i = int(a)  # type: ignore[call-overload]
        ok = not isinstance(a, (str, bytes, bytearray, bool, np.bool_)) and bool(i == a)
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise InvalidArgumentError(
            f"{what}: expected an integer action id (an integral float such as 2.0 is read as "
            f"2), got {a!r} ({type(a).__name__})"
        )
    return i


#: How far (s) below 0 a remaining time may be and still read as 0: the simulation's event
#: tolerance (``hrc.sim.task_subjects.run_trial`` ends an action within 1e-9 s of its end), so
#: an end time minus the current time that rounds just below 0 means "ending now", while a
#: larger negative value is a caller's error, not rounding.
REMAINING_TOLERANCE = 1e-9


@dataclass(frozen=True)
class TaskState:
    """The execution state the planner sees.

    Attributes
    ----------
    done
        Executed actions (the execution indicator ``s``).
    human_action
        The action the human is doing, or None.
    human_remaining
        What is left of it (s): a finite time >= 0. A value within :data:`REMAINING_TOLERANCE`
        below 0 (an end time minus the current time, rounded) is stored as 0; a smaller or a
        non-finite one, text or a bool raises InvalidArgumentError.
    robot_action
        The action the robot is doing, or None (the planner is called when it is free).
    """

    done: frozenset[int] = frozenset()
    human_action: Optional[int] = None
    human_remaining: float = 0.0
    robot_action: Optional[int] = None

    def __post_init__(self) -> None:
        # Checked here, not only in coerce: a TaskState built directly reaches the planner too.
        try:
            done = frozenset(_action_id(a, "state.done") for a in self.done)
        except TypeError:  # not iterable
            raise InvalidArgumentError(
                f"state.done: expected an iterable of integer action ids, got {self.done!r}"
            ) from None
        object.__setattr__(self, "done", done)
        for name in ("human_action", "robot_action"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _action_id(value, f"state.{name}"))
        v = self.human_remaining
        try:  # text and a bool are not times ("1.5" is not read as 1.5, True not as 1 s)
            if isinstance(v, (str, bytes, bytearray, bool, np.bool_)):
                raise TypeError
            r = float(v)
        except (TypeError, ValueError, OverflowError):
            raise InvalidArgumentError(
                f"state.human_remaining: expected a time (s), got {v!r:.40} ({type(v).__name__})"
            ) from None
        if not (np.isfinite(r) and r >= -REMAINING_TOLERANCE):
            raise InvalidArgumentError(f"state.human_remaining must be a finite time >= 0 s, got {r}")
        object.__setattr__(self, "human_remaining", max(r, 0.0))

    @classmethod
    def coerce(cls, state: Union["TaskState", Mapping[str, object]]) -> "TaskState":
        """``state`` as a :class:`TaskState` (what the planner's methods accept).

        Parameters
        ----------
        state
            A :class:`TaskState`, returned as is, or a mapping of some of its fields
            (``done``, ``human_action``, ``human_remaining``, ``robot_action``; the others
            take their defaults), e.g. ``{"done": [1, 2], "human_action": 3}``.

        Returns
        -------
        TaskState
            The state, its fields checked and normalized (see the class attributes).

        Raises
        ------
        hrc.UnknownNameError
            A mapping with another key.
        hrc.InvalidArgumentError
            ``state`` neither a :class:`TaskState` nor a mapping; a field of the wrong kind
            (see the class attributes).
        """
        if isinstance(state, TaskState):
            return state
        if isinstance(state, Mapping):
            unknown = set(state) - {"done", "human_action", "human_remaining", "robot_action"}
            if unknown:
                raise UnknownNameError(
                    f"unknown state key(s) {sorted(unknown)}; expected: done, human_action, "
                    "human_remaining, robot_action"
                )
            return cls(**state)  # type: ignore[arg-type]  # __post_init__ checks every field
        raise InvalidArgumentError(f"state: expected a TaskState or a dict, got {type(state).__name__}")


@dataclass(frozen=True)
class Horizon:
    """A planning horizon: the human's chain, its remaining time and the candidate subtasks.

    Attributes
    ----------
    human_chain
        The human's current sequential subtask (:func:`human_chain`): the current action
        first, then the rest of its chain; ``()`` when the human is idle.
    t_o
        Its remaining time (s): what is left of the current action plus the human's times of
        the rest of the chain; 0 when idle (``t_o`` of the MILP (6.1)).
    subtasks
        The candidate subtasks, each a tuple of action ids (see the module docstring).

    Not checked on its own: :meth:`SeparationPlanner.solve` checks the subtasks, and
    :func:`hrc.solve_separation` ``t_o``.
    """

    human_chain: tuple[int, ...]
    t_o: float
    subtasks: tuple[tuple[int, ...], ...]


def _model_and_state(model: object, state: object) -> tuple[TaskModel, TaskState]:
    """The ``model`` and ``state`` of :func:`human_chain` and :func:`enabled_subtasks`,
    and of :meth:`SeparationPlanner.horizon`, checked: the model, :meth:`TaskState.coerce`,
    the actions of the state known to the model."""
    m = model if type(model) is TaskModel else require_model(model)
    st = state if type(state) is TaskState else TaskState.coerce(state)  # type: ignore[arg-type]  # coerce refuses other classes
    acts = m.actions
    h, r = st.human_action, st.robot_action
    # A set difference with the dict is O(len(done)), at C speed (the planner calls this).
    if (h is None or h in acts) and (r is None or r in acts) and not st.done.difference(acts):
        return m, st
    for what, ids in (("done", st.done), ("human_action", (h,)), ("robot_action", (r,))):
        bad = {x for x in ids if x is not None and x not in acts}
        if bad:
            raise UnknownNameError(f"state.{what}: unknown action(s) {sorted(bad)}; expected ids in {sorted(acts)}")
    return m, st


def human_chain(model: TaskModel, state: Union[TaskState, Mapping[str, object]]) -> tuple[int, ...]:
    """The human's current sequential subtask: current action and the rest of its chain.

    ``state`` is a :class:`TaskState` or a dict of its fields (as for
    :meth:`SeparationPlanner.horizon`).

    Raises
    ------
    hrc.InvalidArgumentError
        ``model`` not a :class:`hrc.TaskModel`; ``state`` not a :class:`TaskState` or a dict
        of its fields, or a field of the wrong kind (see :class:`TaskState`).
    hrc.UnknownNameError
        ``state`` naming an action the model does not have, or a state dict with another key.
    """
    return _human_chain(*_model_and_state(model, state))


def _human_chain(model: TaskModel, state: TaskState) -> tuple[int, ...]:
    """:func:`human_chain` of a checked model and state."""
    a = state.human_action
    if a is None:
        return ()
    p = model.parent(a)
    if p is not None and model.relation(p) == "s" and all(model.is_atom(c) for c in model.children(p)):
        kids = model.children(p)
        rest = [c for c in kids[kids.index(a) + 1 :] if c not in state.done and c != state.robot_action]
        return (a, *rest)
    return (a,)


def enabled_subtasks(model: TaskModel, state: Union[TaskState, Mapping[str, object]], exclude: Iterable[int] = ()) -> list[tuple[int, ...]]:
    """The lowest-level enabled subtasks not yet executed (see the module docstring), in tree
    order. Which nodes are finished (all their actions done) is found bottom-up once, then a
    walk from the root with an explicit stack (it was a recursion, RecursionError ~500
    levels deep) reads it: O(n) for n nodes (every node visited had checked its actions,
    O(m·depth)).

    ``state`` is a :class:`TaskState` or a dict of its fields (as for
    :meth:`SeparationPlanner.horizon`); ``exclude``, actions of the model also taken as busy
    (the human's chain), an iterable of integer action ids.

    Raises
    ------
    hrc.InvalidArgumentError
        ``model`` not a :class:`hrc.TaskModel`; ``state`` not a :class:`TaskState` or a dict
        of its fields, or a field of the wrong kind (see :class:`TaskState`); ``exclude``
        not an iterable of integer action ids.
    hrc.UnknownNameError
        ``state`` or ``exclude`` naming an action the model does not have, or a state dict
        with another key.
    """
    m, st = _model_and_state(model, state)
    if type(exclude) is tuple and all(type(a) is int for a in exclude):  # the planner's chain
        excluded = set(exclude)
    else:
        excluded = _action_set(exclude, "exclude")
    unknown = excluded.difference(m.actions)
    if unknown:
        raise UnknownNameError(f"exclude: unknown action(s) {sorted(unknown)}; expected ids in {sorted(m.actions)}")
    return _enabled_subtasks(m, st, excluded)


def _enabled_subtasks(model: TaskModel, state: TaskState, exclude: set[int]) -> list[tuple[int, ...]]:
    """:func:`enabled_subtasks` of a checked model, state and set of excluded actions."""
    busy = exclude | {x for x in (state.human_action, state.robot_action) if x is not None}
    done = state.done
    order, stack = [], [model.root]
    while stack:  # pre-order: a node before its descendants
        node = stack.pop()
        order.append(node)
        stack.extend(model.children(node))
    finished: dict[int, bool] = {}
    for node in reversed(order):
        finished[node] = node in done if model.is_atom(node) else all(finished[c] for c in model.children(node))
    out: list[tuple[int, ...]] = []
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
            stack.extend(reversed(kids))  # each child, left to right
        elif all(model.is_atom(c) for c in kids):
            rest = tuple(c for c in kids if c not in done)
            if not any(c in busy for c in rest):
                out.append(rest)
        else:  # only the first unfinished child
            stack.append(next(c for c in kids if not finished[c]))
    return out


def _action_set(ids: Iterable[int], what: str) -> set[int]:
    try:
        return {_action_id(a, what) for a in ids}
    except TypeError:  # not iterable (a bad id is an InvalidArgumentError naming it)
        raise InvalidArgumentError(f"{what}: expected an iterable of integer action ids, got {ids!r}") from None


class SeparationPlanner:
    """The human-aware separation planner of §6.5.

    Parameters
    ----------
    model
        The sequential/parallel task model (its actions carry the human and robot times).
    human_capability, robot_capability
        The action sets ``C_h`` and ``C_r``; None means every action. Together they must
        cover every action of the model: the MILP (6.1) assigns each subtask whole to one
        agent, so an action neither can do leaves the task unfinishable.

    Notes
    -----
    A horizon is solved exactly by :func:`hrc.solve_separation`, which takes at most 40
    subtasks that both agents can do (meet in the middle: 2 × 2^20 partial sums); a horizon
    with more raises its InvalidArgumentError. Subtasks only one agent can do do not count.

    Raises
    ------
    hrc.InvalidArgumentError
        ``model`` not a :class:`hrc.TaskModel`; a capability not an iterable of integer
        action ids; an action in neither capability.
    hrc.UnknownNameError
        A capability naming an action the model does not have.
    """

    def __init__(
        self,
        model: TaskModel,
        *,
        human_capability: Optional[Iterable[int]] = None,
        robot_capability: Optional[Iterable[int]] = None,
    ) -> None:
        self.model = require_model(model)
        every = set(model.actions)
        self.human_capability = every if human_capability is None else _action_set(human_capability, "human_capability")
        self.robot_capability = every if robot_capability is None else _action_set(robot_capability, "robot_capability")
        for name, cap in (("human_capability", self.human_capability), ("robot_capability", self.robot_capability)):
            bad = sorted(cap - every)
            if bad:
                raise UnknownNameError(f"{name}: unknown action(s) {bad}; expected ids in {sorted(every)}")
        nobody = sorted(every - self.human_capability - self.robot_capability)
        if nobody:
            raise InvalidArgumentError(
                f"action(s) {nobody} in neither human_capability nor robot_capability; expected "
                "every action of the model in at least one (C_h ∪ C_r covers the task)"
            )

    def horizon(self, state: Union[TaskState, Mapping[str, object]]) -> Horizon:
        """The planning horizon of ``state`` (§6.5, Fig. 6.5).

        Parameters
        ----------
        state
            A :class:`TaskState` or a mapping of its fields (:meth:`TaskState.coerce`).

        Returns
        -------
        Horizon
            The human's chain and ``t_o``, and the enabled subtasks (:func:`enabled_subtasks`,
            the chain's actions taken as busy) that share no object of interaction with the
            chain, in tree order. Capabilities do not filter them: :meth:`solve` reads them.

        Raises
        ------
        hrc.InvalidArgumentError
            ``state`` not a :class:`TaskState` or a mapping of its fields, or a field of the
            wrong kind (see :class:`TaskState`).
        hrc.UnknownNameError
            ``state`` naming an action the model does not have, or a mapping with another
            key.
        """
        _, st = _model_and_state(self.model, state)
        chain = _human_chain(self.model, st)  # checked above
        acts = self.model.actions
        t_o = (max(st.human_remaining, 0.0) + sum(acts[a].human_time for a in chain[1:])) if chain else 0.0
        held = {acts[a].object for a in chain}
        subtasks = tuple(
            u for u in _enabled_subtasks(self.model, st, set(chain)) if not ({acts[a].object for a in u} & held)
        )
        return Horizon(chain, t_o, subtasks)

    def solve(self, horizon: Horizon) -> tuple[float, list[bool]]:
        """The MILP (6.1) over a horizon: completion time and the human's assignment (True:
        the human's) of each of ``horizon.subtasks``.

        Parameters
        ----------
        horizon
            A :class:`Horizon`, usually from :meth:`horizon`. Each subtask's ``t1`` (``t2``)
            is the sum of its actions' ``human_time`` (``robot_time``); a subtask with an
            action outside ``C_h`` (``C_r``) is forbidden to the human (robot).
            ``human_chain`` is not read.

        Returns
        -------
        (t, x_h)
            ``t`` (s), the optimal completion time of the horizon,
            ``max(t_o + Σ_{x_h} t1, Σ_{not x_h} t2)``; ``x_h``, a list of bool, one per
            subtask (True: the human's, False: the robot's). No subtasks: ``(t_o, [])``.

        Raises
        ------
        hrc.InvalidArgumentError
            ``horizon`` not a :class:`Horizon`, its subtasks not sequences of integer action
            ids; ``horizon.t_o`` negative; more than 40 subtasks both agents can do (see the
            class notes).
        hrc.UnknownNameError
            A subtask naming an action the model does not have.
        hrc.ShapeError, hrc.NonFiniteError
            ``horizon.t_o`` not one finite number (from :func:`hrc.solve_separation`).
        hrc.InfeasibleError
            A subtask holding an action outside ``C_h`` and another outside ``C_r``: (6.1)
            gives each subtask whole to one agent, and neither can do this one.
        """
        return self._solve(self._checked(horizon))

    def _checked(self, horizon: Horizon) -> Horizon:
        """``horizon`` with its subtasks read as tuples of known action ids."""
        instance(horizon, Horizon, "horizon", "an hrc.planning.Horizon (from SeparationPlanner.horizon)")
        try:
            subtasks = tuple(tuple(_action_id(a, f"horizon.subtasks[{k}]") for a in u)
                             for k, u in enumerate(horizon.subtasks))
        except TypeError:  # not iterable (a bad id is an InvalidArgumentError naming it)
            raise InvalidArgumentError("horizon.subtasks: expected a tuple of subtasks, each a "
                                       "tuple of integer action ids") from None
        unknown = sorted({a for u in subtasks for a in u} - set(self.model.actions))
        if unknown:
            raise UnknownNameError(f"horizon.subtasks: unknown action(s) {unknown}; expected ids "
                                   f"in {sorted(self.model.actions)}")
        return Horizon(horizon.human_chain, horizon.t_o, subtasks)

    def _solve(self, horizon: Horizon) -> tuple[float, list[bool]]:
        """:meth:`solve` of a checked horizon (the one :meth:`horizon` made, in :meth:`plan`)."""
        acts = self.model.actions
        t1 = [sum(acts[a].human_time for a in u) for u in horizon.subtasks]
        t2 = [sum(acts[a].robot_time for a in u) for u in horizon.subtasks]
        fh = [k for k, u in enumerate(horizon.subtasks) if not set(u) <= self.human_capability]
        fr = [k for k, u in enumerate(horizon.subtasks) if not set(u) <= self.robot_capability]
        both = sorted(set(fh) & set(fr))
        if both:  # the constructor's cover check leaves only subtasks that mix the two
            u = horizon.subtasks[both[0]]
            raise InfeasibleError(
                f"subtask {list(u)} holds actions {sorted(set(u) - self.human_capability)} outside "
                f"human_capability and {sorted(set(u) - self.robot_capability)} outside "
                "robot_capability: the MILP (6.1) gives a subtask whole to one agent"
            )
        return solve_separation(t1, t2, horizon.t_o, forbid_human=fh, forbid_robot=fr)

    def plan(self, state: Union[TaskState, Mapping[str, object]]) -> Optional[int]:
        """The robot's next action for ``state``, or None to wait (receding horizon).

        Parameters
        ----------
        state
            A :class:`TaskState` or a mapping of its fields (:meth:`TaskState.coerce`), taken
            when the robot is free.

        Returns
        -------
        int or None
            The first action of the longest (robot time) subtask the optimum of :meth:`solve`
            gives the robot (ties: the first in tree order); None when the horizon is empty
            or every subtask goes to the human.

        Raises
        ------
        hrc.HrcError
            As :meth:`horizon` (the state) and :meth:`solve` (a subtask neither agent can do
            whole; more than 40 subtasks both can do, see the class notes).
        """
        hz = self.horizon(state)
        if not hz.subtasks:
            return None
        _, x_h = self._solve(hz)
        acts = self.model.actions
        mine = [u for u, to_human in zip(hz.subtasks, x_h) if not to_human and set(u) <= self.robot_capability]
        if not mine:
            return None
        # Longest processing time first: the order within the robot's share does not change the
        # horizon's makespan; starting the longest leaves the short ones to balance later plans.
        return max(mine, key=lambda u: sum(acts[a].robot_time for a in u))[0]
