"""The robot's decision loop of Algorithm 1 (§3.3.2): act on the recognized plan.

Every frame the plan recognizer is updated with the perceived action (line 11); then

- if the most likely plan is prominent, ``P(g1 | a) > threshold``, the robot's buffer becomes
  the remaining robot actions of that plan (line 14);
- otherwise, if the two most likely plans agree on the robot's next action, the buffer becomes
  that action alone (lines 15-18); if they disagree, the robot keeps what it has and waits for
  more evidence (§3.3.2: "the Task planner will wait").

The pseudo-code of Algorithm 1 nests lines 15-19 under the threshold test of line 13; read so,
the second case of §3.3.2 (two candidate plans with similar probabilities) could never act, so
we take lines 15-19 as the ``else`` branch, as the text describes. A plan's remaining robot
actions are read at that plan's own match point j* (the posterior-corrected position of the
person in it, §3.2.4), less the actions the robot has already completed.

When the buffer's first action differs from what the robot is doing, the robot abandons
(recovers) its current action and switches (lines 21-26); when an action finishes, the robot
takes the next one in the buffer (lines 29-35).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import hrc
from hrc._arrays import finite_setting, instance

#: plan name, match index j* -> the robot actions the plan still needs, in order.
RobotActionsAfter = Callable[[str, int], list[str]]


@dataclass
class Decision:
    """What the loop decided this frame.

    Attributes
    ----------
    buffer
        The robot's action buffer after the update (RobotActionBuffer).
    doing
        The action the robot should be executing now (RobotIsDoing), or None.
    switched_from
        The action abandoned this frame (to be recovered), or None.
    best
        The two most likely plans with their probabilities.
    """

    buffer: list[str]
    doing: Optional[str]
    switched_from: Optional[str]
    best: list[tuple[str, float]]


@dataclass
class PlanFollower:
    """Algorithm 1's task-planning part, driven one perceived action per frame.

    Parameters
    ----------
    recognizer
        The plan recognizer (OE-DTW plan inference over the plan library).
    robot_actions_after
        Maps (plan, match index j*) to the robot actions that plan still needs.
    threshold
        Posterior above which the best plan is followed outright (the book uses 0.70 and
        reports the same results down to 0.58), in (0, 1); kept as a float.
    completed, buffer, doing
        The loop's state (robot actions done, RobotActionBuffer, RobotIsDoing); a new task
        starts with the defaults.

    Raises
    ------
    hrc.InvalidArgumentError
        ``recognizer`` not an ``hrc.PlanRecognizer``; ``robot_actions_after`` not callable;
        ``threshold`` not in (0, 1) or not finite; ``completed`` not a set, ``buffer`` not a
        list or ``doing`` neither a str nor None.
    hrc.ShapeError
        ``threshold`` not one real number (a bool, text, None, an array).
    """

    recognizer: hrc.PlanRecognizer
    robot_actions_after: RobotActionsAfter
    threshold: float = 0.7
    completed: set[str] = field(default_factory=set)
    buffer: list[str] = field(default_factory=list)
    doing: Optional[str] = None

    def __post_init__(self) -> None:
        # Checked here: a wrong argument failed on the first observe() (AttributeError,
        # TypeError) or in the threshold's comparison (TypeError, an array's ambiguous truth).
        instance(self.recognizer, hrc.PlanRecognizer, "recognizer")
        if not callable(self.robot_actions_after):
            raise hrc.InvalidArgumentError(
                "robot_actions_after: expected a function (plan name, match index j*) -> robot "
                f"actions, got {type(self.robot_actions_after).__name__}")
        threshold = finite_setting(self.threshold, "threshold")
        if not 0.0 < threshold < 1.0:
            raise hrc.InvalidArgumentError(
                f"invalid threshold: expected a probability in (0, 1), got {threshold}"
            )
        self.threshold = threshold
        instance(self.completed, set, "completed", "a set of robot action names")
        instance(self.buffer, list, "buffer", "a list of robot action names")
        instance(self.doing, str, "doing", "a robot action name (str)", optional=True)

    def _pending(self, plan: str) -> list[str]:
        j = self.recognizer.match_end(plan)
        todo = self.robot_actions_after(plan, -1 if j is None else j)
        # A wrong return value (None, one name, numbers) failed later as a TypeError, or was
        # read letter by letter as actions.
        if not isinstance(todo, (list, tuple)) or not all(isinstance(a, str) for a in todo):
            raise hrc.InvalidArgumentError(
                f"robot_actions_after({plan!r}, {j}): expected a list of robot action names "
                f"(str), got {todo!r}")
        return [a for a in todo if a not in self.completed]

    def observe(self, action: int) -> Decision:
        """Update with one perceived action label (Algorithm 1, lines 11-26).

        Raises
        ------
        hrc.InvalidArgumentError
            ``action`` not an integer label (the recognizer's check), or ``robot_actions_after``
            returned something other than a list of robot action names.
        """
        self.recognizer.update(action)
        best = self.recognizer.best(2)
        (g1, p1) = best[0]
        if p1 > self.threshold:
            self.buffer = self._pending(g1)
        elif len(best) > 1:
            next1, next2 = self._pending(g1)[:1], self._pending(best[1][0])[:1]
            if next1 and next1 == next2:
                self.buffer = next1
        switched = None
        if self.buffer and self.buffer[0] != self.doing:
            switched = self.doing
            self.doing = self.buffer[0]
        return Decision(list(self.buffer), self.doing, switched, best)

    def finished(self, action: str) -> Optional[str]:
        """The robot finished ``action``; return the next one to do, if any (lines 29-35).

        Raises
        ------
        hrc.InvalidArgumentError
            ``action`` is not the action the robot is doing (``doing``): lines 29-35 finish the
            current action, and any other would leave the buffer and ``doing`` inconsistent.
        """
        if not isinstance(action, str) or action != self.doing:
            raise hrc.InvalidArgumentError(
                f"finished: expected the action the robot is doing ({self.doing!r}), got {action!r}")
        self.completed.add(action)
        self.buffer = [a for a in self.buffer if a != action]
        self.doing = self.buffer[0] if self.buffer else None
        return self.doing

    def reset(self) -> None:
        """Start a new task."""
        self.recognizer.reset()
        self.completed.clear()
        self.buffer = []
        self.doing = None
