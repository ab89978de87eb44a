"""The desktop-assembly task of chapters 2-3 (§2.2 footnote, §3.3.1).

Three unordered subtasks, each done by one fixed action sequence; their six orders are the six
plans of the plan library. Human actions H1-H9 and robot actions R1-R3 are those of the §2.2
footnote:

==== ========================= ==================== ============
id   action                    trajectory type      object
==== ========================= ==================== ============
H1   fetching the CPU fan      fetching             cpu_fan
H2   receiving screwdriver A   receiving            screwdriver_a
H3   screwing the CPU fan      screwing             cpu_fan
H4   fetching the system fan   fetching             system_fan
H5   receiving screwdriver B   receiving            screwdriver_b
H6   screwing the system fan   screwing             system_fan
H7   taping the cables         taping               cables
H8   receiving scissors        receiving            scissors
H9   cutting the tape          taping               tape
==== ========================= ==================== ============

The book names four trajectory types for this task (screwing, fetching, receiving, taping,
§3.3.5) but does not say which type "cutting the tape" is; we read it as the end of the taping
motion, on the object *tape*. The robot's R1-R3 deliver screwdriver A, screwdriver B and the
scissors, each needed by the receiving action of its subtask.

An action is the pair {trajectory type, object}; :func:`action_label` numbers every pair (also
the pairs no plan holds, which a misclassified type produces) so that plan inference can
compare labels by 0/1 mismatch.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations
from typing import Any

TRAJECTORY_TYPES: tuple[str, ...] = ("fetching", "screwing", "receiving", "taping")
OBJECTS: tuple[str, ...] = (
    "cpu_fan",
    "system_fan",
    "cables",
    "tape",
    "screwdriver_a",
    "screwdriver_b",
    "scissors",
)


@dataclass(frozen=True)
class Action:
    """A human action: a trajectory type acting on an object."""

    name: str
    description: str
    trajectory_type: str
    obj: str

    @property
    def label(self) -> int:
        return action_label(self.trajectory_type, self.obj)


HUMAN_ACTIONS: dict[str, Action] = {
    a.name: a
    for a in (
        Action("H1", "fetching the CPU fan", "fetching", "cpu_fan"),
        Action("H2", "receiving screwdriver A", "receiving", "screwdriver_a"),
        Action("H3", "screwing the CPU fan", "screwing", "cpu_fan"),
        Action("H4", "fetching the system fan", "fetching", "system_fan"),
        Action("H5", "receiving screwdriver B", "receiving", "screwdriver_b"),
        Action("H6", "screwing the system fan", "screwing", "system_fan"),
        Action("H7", "taping the cables", "taping", "cables"),
        Action("H8", "receiving scissors", "receiving", "scissors"),
        Action("H9", "cutting the tape", "taping", "tape"),
    )
}

ROBOT_ACTIONS: dict[str, str] = {
    "R1": "delivering screwdriver A",
    "R2": "delivering screwdriver B",
    "R3": "delivering scissors",
}


@dataclass(frozen=True)
class Subtask:
    """A subtask: its human action sequence and the robot action that serves it."""

    name: str
    human: tuple[str, ...]
    robot: str


SUBTASKS: dict[str, Subtask] = {
    s.name: s
    for s in (
        Subtask("cpu_fan", ("H1", "H2", "H3"), "R1"),
        Subtask("system_fan", ("H4", "H5", "H6"), "R2"),
        Subtask("cables", ("H7", "H8", "H9"), "R3"),
    )
}


def action_label(trajectory_type: str, obj: str) -> int:
    """The integer label of the action {trajectory_type, obj}.

    Raises
    ------
    hrc.UnknownNameError
        For a trajectory type or object the task does not know (or not a str).
    """
    from hrc import UnknownNameError

    if not isinstance(trajectory_type, str) or trajectory_type not in TRAJECTORY_TYPES:
        raise UnknownNameError(
            f"trajectory_type: unknown trajectory type {trajectory_type!r}; expected one of: "
            + ", ".join(TRAJECTORY_TYPES)
        )
    if not isinstance(obj, str) or obj not in OBJECTS:
        raise UnknownNameError(f"obj: unknown object {obj!r}; expected one of: " + ", ".join(OBJECTS))
    return TRAJECTORY_TYPES.index(trajectory_type) * len(OBJECTS) + OBJECTS.index(obj)


def _names(seq: Any, what: str, expected: str) -> tuple[Any, ...]:
    """``seq`` as a tuple, refusing text (``"H1"`` would be read as the ids ``H`` and ``1``)
    and what is not a sequence (raises ``hrc.InvalidArgumentError``)."""
    from hrc import InvalidArgumentError

    if isinstance(seq, (str, bytes, bytearray)):
        raise InvalidArgumentError(f"{what}: expected a sequence of {expected}, got {type(seq).__name__} "
                                   f"{seq!r:.40} (text is not split into names)")
    try:
        return tuple(seq)
    except TypeError:
        raise InvalidArgumentError(f"{what}: expected a sequence of {expected}, got {type(seq).__name__}") from None


def plan_name(order: tuple[str, ...]) -> str:
    """The name of the plan doing the subtasks in ``order``, e.g. ``cpu_fan>system_fan>cables``.

    Raises
    ------
    hrc.InvalidArgumentError
        ``order`` not a sequence (a str is refused, not split) or not every subtask once.
    hrc.UnknownNameError
        An element of ``order`` that is not a subtask of :data:`SUBTASKS`.
    """
    from hrc import InvalidArgumentError, UnknownNameError

    names = _names(order, "order", "subtask names (e.g. ('cpu_fan', 'system_fan', 'cables'))")
    for i, s in enumerate(names):
        if not isinstance(s, str) or s not in SUBTASKS:
            raise UnknownNameError(f"order[{i}]: unknown subtask {s!r}; expected one of: " + ", ".join(SUBTASKS))
    if sorted(names) != sorted(SUBTASKS):
        raise InvalidArgumentError(f"order: expected each subtask ({', '.join(SUBTASKS)}) once, got {names}")
    return ">".join(names)


def _all_plans() -> dict[str, tuple[str, ...]]:
    out: dict[str, tuple[str, ...]] = {}
    for order in permutations(SUBTASKS):  # plan_name's own checks are not needed for these
        out[">".join(order)] = tuple(h for s in order for h in SUBTASKS[s].human)
    return out


# built once: the per-frame scoring of a trial asks for the plans at every frame
_PLANS = _all_plans()


def plans() -> dict[str, tuple[str, ...]]:
    """The six plans: plan name -> human action ids in order (a new dict, the caller's own)."""
    return dict(_PLANS)


def plan_library_dict() -> dict[str, list[int]]:
    """The plan library as hrc.PlanLibrary takes it: plan name -> action labels."""
    return {name: [HUMAN_ACTIONS[h].label for h in seq] for name, seq in plans().items()}


def robot_actions_after(plan: str, j: int) -> list[str]:
    """The robot actions still to do when the person is at reference index ``j`` of ``plan``.

    A subtask's robot action is pending while its receiving action lies at or after ``j``: the
    tool must be delivered before the person can take it (Algorithm 1, nextActionSequence).
    Pass ``j = -1`` for a task not yet begun.

    Raises
    ------
    hrc.UnknownNameError
        For an unknown plan name (or not a str).
    hrc.InvalidArgumentError
        ``j`` not an integer >= -1 (a bool is refused).
    """
    from hrc import UnknownNameError

    table = plans()
    if not isinstance(plan, str) or plan not in table:
        raise UnknownNameError(f"plan: unknown plan {plan!r}; expected one of: " + ", ".join(table))
    if type(j) is not int or j < -1:  # the per-observation path: an int passes with two tests
        from hrc._arrays import count

        j = count(j, "j", -1)
    seq = table[plan]
    pending = []
    for s in plan.split(">"):
        sub = SUBTASKS[s]
        receiving = next(h for h in sub.human if HUMAN_ACTIONS[h].trajectory_type == "receiving")
        if seq.index(receiving) >= j:
            pending.append(sub.robot)
    return pending


def consistent_plans(done: tuple[str, ...]) -> set[str]:
    """The plans whose action sequence begins with the action ids ``done`` (§3.3.3: an estimate
    is correct when it is one of the plans consistent with the actions so far).

    Raises
    ------
    hrc.InvalidArgumentError
        ``done`` not a sequence of action ids (a str is refused, not split into characters).
    hrc.UnknownNameError
        An element of ``done`` that is not an action id of :data:`HUMAN_ACTIONS` (or not a
        str: a row of a 2-D array was compared elementwise, numpy's ambiguous truth value).
    """
    # a tuple (as Trial.consistent_plans passes per frame) needs no conversion
    prefix = done if type(done) is tuple else _names(done, "done", "action ids (e.g. ('H1', 'H2'))")
    bad = next((i for i, a in enumerate(prefix) if not isinstance(a, str)), None)
    if bad is not None:  # before the comparison below, which reads an array elementwise
        from hrc import UnknownNameError

        raise UnknownNameError(f"done[{bad}]: unknown action {prefix[bad]!r:.40} ({type(prefix[bad]).__name__}); "
                               f"expected one of: {', '.join(HUMAN_ACTIONS)} (a str)")
    out = {name for name, seq in _PLANS.items() if seq[: len(prefix)] == prefix}
    if not out:  # only then can an element be unknown: the consistent path checks nothing more
        from hrc import UnknownNameError

        for i, a in enumerate(prefix):
            if not isinstance(a, str) or a not in HUMAN_ACTIONS:
                raise UnknownNameError(f"done[{i}]: unknown action {a!r}; expected one of: "
                                       + ", ".join(HUMAN_ACTIONS))
    return out
