"""A simulated desktop-assembly work cell: a person doing a plan, a robot delivering tools.

The book's Fig. 3.5 experiment in simulation. The person performs the nine actions of their
plan, each for a duration drawn per trial; a receiving action (H2, H5, H8) cannot start before
the robot has delivered its tool, so the person waits at the hand-over point (and is perceived
as "receiving" meanwhile). The robot delivers one tool at a time; abandoning a delivery under way
costs the time already spent, capped at ``recover_s``, to put the tool back. Perception gives one
action label per frame: the true object and a trajectory type classified with the book's
true-positive rates (:func:`hrc.sim.action_sequences.classify`).

Robot policies (``scheme``), as the book's "plan recognition = 0 / 1 / 2":

- ``"none"``: reactive; the robot learns which tool a subtask needs when the person finishes the
  subtask's first action (H1, H4, H7: the "key actions" of §2.2);
- ``"perfect"``: the true plan is given; the robot delivers its tools in the plan's order;
- ``"ours"``: Algorithm 1 on the online plan posterior (:class:`hrc.planning.plan_following.PlanFollower`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

import hrc
from hrc._arrays import finite_setting, generator, instance
from hrc.planning.plan_following import PlanFollower
from hrc.sim import action_sequences, desktop_task

SCHEMES = ("none", "perfect", "ours")

#: Duration ranges (s) of the person's actions per trajectory type; "receiving" is the hand-over
#: itself once the tool is there.
HUMAN_DURATION_S: dict[str, tuple[float, float]] = {
    "fetching": (3.0, 5.0),
    "receiving": (1.0, 2.0),
    "screwing": (8.0, 12.0),
    "taping": (5.0, 8.0),
}


@dataclass(frozen=True)
class CellConfig:
    """Parameters of the simulated cell (seconds unless said otherwise).

    Raises
    ------
    hrc.ShapeError
        A setting not one real number (a bool, text, an array).
    hrc.InvalidArgumentError
        ``frame_rate`` or ``beta`` not finite and > 0, ``recover_s`` not finite and >= 0,
        ``deliver_s`` not two finite durations 0 <= low <= high, ``threshold`` outside
        [0, 1], ``delta_pct`` not finite.
    """

    frame_rate: float = 30.0
    deliver_s: tuple[float, float] = (6.0, 8.0)
    recover_s: float = 3.0
    threshold: float = 0.7
    beta: float = 20.0
    delta_pct: float = 0.0

    def __post_init__(self) -> None:
        for name, bound in (("frame_rate", "> 0"), ("recover_s", ">= 0"), ("threshold", ">= 0"), ("beta", "> 0"),
                            ("delta_pct", None)):
            object.__setattr__(self, name, finite_setting(getattr(self, name), name, bound))
        if self.threshold > 1.0:
            raise hrc.InvalidArgumentError(f"threshold: expected a posterior probability in [0, 1], got {self.threshold}")
        pair = self.deliver_s
        if not (isinstance(pair, (tuple, list)) and len(pair) == 2):
            raise hrc.InvalidArgumentError(f"deliver_s: expected two durations (low, high) in s, got {pair!r:.60}")
        lo, hi = (finite_setting(v, "deliver_s", ">= 0") for v in pair)
        if lo > hi:
            raise hrc.InvalidArgumentError(f"deliver_s: expected low <= high, got ({lo}, {hi})")
        object.__setattr__(self, "deliver_s", (lo, hi))


@dataclass(frozen=True)
class Outcome:
    """One simulated task: completion time, the person's waiting time, robot switches."""

    completion_s: float
    waiting_s: float
    switches: int


def _key_action_subtask(name: str) -> Optional[str]:
    for sub in desktop_task.SUBTASKS.values():
        if sub.human[0] == name:
            return sub.name
    return None


def _tool_of(action: str) -> Optional[str]:
    """The robot action that a receiving action needs (None for other actions)."""
    for sub in desktop_task.SUBTASKS.values():
        if action in sub.human and desktop_task.HUMAN_ACTIONS[action].trajectory_type == "receiving":
            return sub.robot
    return None


def run_task(plan: str, scheme: str, rng: np.random.Generator, cfg: CellConfig = CellConfig()) -> Outcome:
    """Simulate one execution of ``plan`` under a robot policy.

    Raises
    ------
    hrc.UnknownNameError
        For an unknown plan or scheme (or one that is not a str).
    hrc.InvalidArgumentError
        ``rng`` not a numpy Generator, ``cfg`` not a :class:`CellConfig`; a ``frame_rate``
        at which the run's time limit (20 times the longest durations of the plan's actions,
        plus 100 s) holds more than :data:`~hrc.sim.action_sequences.MAX_FRAMES` frames
        (frame_rate=1e300 never returned).
    """
    rng = generator(rng)
    instance(cfg, CellConfig, "cfg", "an hrc.sim.collaboration.CellConfig")
    plans = desktop_task.plans()
    if not isinstance(plan, str) or plan not in plans:
        raise hrc.UnknownNameError(f"plan: unknown plan {plan!r}; expected one of: " + ", ".join(plans))
    if not isinstance(scheme, str) or scheme not in SCHEMES:
        raise hrc.UnknownNameError(f"scheme: unknown scheme {scheme!r}; expected one of: " + ", ".join(SCHEMES))
    seq = plans[plan]
    # The loop runs one frame per dt up to `limit` below; bound it before any draw.
    most = (20 * sum(HUMAN_DURATION_S[desktop_task.HUMAN_ACTIONS[a].trajectory_type][1] for a in seq) + 100.0) \
        * cfg.frame_rate
    if not most <= action_sequences.MAX_FRAMES:
        raise hrc.InvalidArgumentError(f"cfg.frame_rate: {cfg.frame_rate:g} Hz gives up to {most:.3g} frames; expected "
                                       f"at most {action_sequences.MAX_FRAMES} (a frame rate up to "
                                       f"{cfg.frame_rate * action_sequences.MAX_FRAMES / most:.4g} Hz)")
    dt = 1.0 / cfg.frame_rate
    rates = action_sequences.shifted_rates(cfg.delta_pct)
    durations = [rng.uniform(*HUMAN_DURATION_S[desktop_task.HUMAN_ACTIONS[a].trajectory_type]) for a in seq]
    delivered: set[str] = set()
    follower: Optional[PlanFollower] = None  # the "ours" scheme's robot
    queue: list[str] = []
    if scheme == "ours":
        rec = hrc.PlanRecognizer(hrc.PlanLibrary(desktop_task.plan_library_dict()), beta=cfg.beta)
        follower = PlanFollower(rec, desktop_task.robot_actions_after, threshold=cfg.threshold)
    elif scheme == "perfect":
        queue = desktop_task.robot_actions_after(plan, -1)
    doing: Optional[str] = None
    progress = 0.0  # seconds spent on `doing`
    need = 0.0  # seconds `doing` takes
    blocked = 0.0  # seconds left putting a tool back
    switches = 0
    k, elapsed, waiting, t = 0, 0.0, 0.0, 0.0
    limit = 20 * sum(durations) + 100.0

    def start(action: Optional[str]) -> None:
        nonlocal doing, progress, need
        doing, progress = action, 0.0
        need = rng.uniform(*cfg.deliver_s) if action else 0.0

    while k < len(seq) and t < limit:
        name = seq[k]
        action = desktop_task.HUMAN_ACTIONS[name]
        tool = _tool_of(name)
        waiting_now = tool is not None and tool not in delivered
        # Perception of this frame (Algorithm 1 line 3-10): true object, noisy type.
        observed = desktop_task.action_label(action_sequences.classify(action.trajectory_type, rates, rng), action.obj)
        # Robot policy.
        if follower is not None:
            decision = follower.observe(observed)
            if decision.doing != doing:
                if doing is not None and progress > 0:
                    blocked = min(progress, cfg.recover_s)
                    switches += 1
                start(decision.doing)
        elif doing is None and queue:
            start(queue.pop(0))
        # Robot motion.
        if blocked > 0:
            blocked = max(0.0, blocked - dt)
        elif doing is not None:
            progress += dt
            if progress >= need:
                delivered.add(doing)
                finished = doing
                start(None)
                if follower is not None:
                    start(follower.finished(finished))
        # Person.
        if waiting_now:
            waiting += dt
        else:
            elapsed += dt
            if elapsed >= durations[k]:
                if scheme == "none":
                    sub = _key_action_subtask(name)
                    if sub is not None:
                        queue.append(desktop_task.SUBTASKS[sub].robot)
                k, elapsed = k + 1, 0.0
        t += dt
    return Outcome(completion_s=t, waiting_s=waiting, switches=switches)
