"""The three tasks of §6.6.1: the desktop assembly of Fig. 6.2/6.4 and the two book-shelving
tasks of Fig. 6.5/6.6 (ten books).

Each task is its actions (motion, object, nominal human and robot times) and its ground-truth
model as a nested string; :func:`demonstrations` enumerates every plan the ground truth allows
(the complete demonstration set Ξ of §6.4).

Desktop assembly (chapter 6, *not* the chapter-3 task of :mod:`hrc.sim.desktop_task`): actions
1-9 of Fig. 6.4. The root is independent over "assemble main body" and "apply labels to hood";
the motherboard node is parallel over CPU fan, memory and cables; "close hood" follows it
(§6.2). We read "close hood" (7) and "apply label" (9) as sharing the object *hood*, which is
why the root is independent but not parallel ("they cannot be executed in parallel if close
hood is in progress").

Book shelving: Fig. 6.6 is not in the text, so the shelf layout is ours, chosen to match the two
descriptions of §6.6.1 with ten books on three layers (4 + 3 + 3):

- scenario 1, bottom to top: layer 1 before layer 2 before layer 3, and inside layer 1 the left
  compartment has two small stacked layers (book 1 below book 2), as does the left of layer 3
  (8 below 9); books side by side on one layer are parallel;
- scenario 2, left to right within each layer, no vertical order: the three layers are
  parallel, each sequential.

Times are nominal (s); the simulated subjects draw their own around them. The robot's are
"manually set" as in §6.6.3, a little slower than a person's.
"""

from __future__ import annotations

from typing import Callable

from hrc.planning.task_model import Action, TaskModel, require_model

DESKTOP_NESTED = "i(s(p(s(1,2),s(3,4),s(5,6)),7),s(8,9))"
SHELF1_NESTED = "s(p(s(1,2),3,4),p(5,6,7),p(s(8,9),10))"
SHELF2_NESTED = "p(s(1,2,3,4),s(5,6,7),s(8,9,10))"


def desktop_actions() -> dict[int, Action]:
    """Actions 1-9 of Fig. 6.4 with nominal human and robot completion times (s)."""
    rows = [
        (1, "obtain", "CPU fan", 1.2, 1.5),
        (2, "insert", "CPU fan", 1.8, 2.1),
        (3, "obtain", "memory", 1.0, 1.3),
        (4, "insert", "memory", 1.5, 1.8),
        (5, "obtain", "tape", 1.0, 1.3),
        (6, "wrap", "cables", 2.0, 2.4),
        (7, "close", "hood", 1.5, 2.0),
        (8, "obtain", "label", 1.0, 1.2),
        (9, "apply label to", "hood", 1.4, 1.7),
    ]
    return {a: Action(a, m, o, h, r) for a, m, o, h, r in rows}


def shelf_actions() -> dict[int, Action]:
    """Ten shelving actions, one per book."""
    return {b: Action(b, "shelve", f"book {b}", 2.0, 2.3) for b in range(1, 11)}


def desktop_model() -> TaskModel:
    """The ground-truth model of Fig. 6.2."""
    return TaskModel.from_nested(DESKTOP_NESTED, desktop_actions())


def shelf1_model() -> TaskModel:
    """The ground truth of book-shelving scenario 1 (Fig. 6.5 left)."""
    return TaskModel.from_nested(SHELF1_NESTED, shelf_actions())


def shelf2_model() -> TaskModel:
    """The ground truth of book-shelving scenario 2 (Fig. 6.5 right)."""
    return TaskModel.from_nested(SHELF2_NESTED, shelf_actions())


#: Scenario name -> ground-truth model factory.
SCENARIOS: dict[str, Callable[[], TaskModel]] = {
    "desktop_assembly": desktop_model,
    "book_shelving_1": shelf1_model,
    "book_shelving_2": shelf2_model,
}

#: §6.6.7: the robot cannot close the hood.
ROBOT_FORBIDDEN: dict[str, frozenset[int]] = {
    "desktop_assembly": frozenset({7}),
    "book_shelving_1": frozenset(),
    "book_shelving_2": frozenset(),
}


def demonstrations(model: TaskModel) -> list[tuple[int, ...]]:
    """The complete demonstration set: every plan of ``model``, in a fixed order."""
    return require_model(model).plans()
