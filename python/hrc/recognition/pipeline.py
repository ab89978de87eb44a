"""The per-frame plan-recognition pipeline of Fig. 3.1 and Algorithm 1 (lines 3-11).

frame -> features x_k (§3.2.1) -> trajectory type m_k (LSTM) -> target object o_k (Bayes
filter, §3.2.2) -> action a_k = {m_k, o_k} -> plan posterior P(g | a_1:k) (OE-DTW, §3.2.3) ->
corrected action a_k^post (§3.2.4), one :meth:`Pipeline.step` per frame.

What the plan recognizer receives (``plan_input``):

- ``"segments"`` (default): the sequence of *actions*, as the plan library holds them (one
  element per action, §3.2.3): the per-frame action is debounced by a majority vote over the
  last ``window`` frames (an action is accepted once it holds at least ``majority`` of them),
  and each newly accepted action is one observation. With a ``lookahead`` recognizer, the estimate does not wait for the window: while the
  majority of the last ``lookahead_window`` frames (at least ``lookahead_majority`` of them)
  is an action other than the last accepted one, the plan is read from the accepted
  sequence *plus* that candidate (a second recognizer replays them; nothing is committed),
  so a real change of action shows within a fraction of a second while a brief spurious one
  never enters the committed sequence;
- ``"frames"``: the action of every frame, the literal action trajectory a_1:k of
  Algorithm 1 (line 10). Open-end DTW absorbs the repetitions, but a long misclassified run
  (a transition movement) weighs in proportion to its duration, and passing over reference
  actions costs only one frame each, so early runs pull the estimate towards plans that begin
  with them; the full experiment reports both readings.

In ``"segments"`` a frame votes for no action when the LSTM or the object filter is unsure
(``min_type_probability``, ``min_object_probability``) and, by ``off_library``, when its action
is in no plan. Equal plan posteriors (common after one misread action) go to a plan whose
corrected action R(j*) (§3.2.4) is the action just observed, then to the library's order; the
corrected action is always the chosen plan's own R(j*), read at that plan's match end j*.
:meth:`Pipeline.plan_step` runs the plan stage alone on recorded estimates (for calibration).

A lost hand (non-finite keypoints or hand position, or a non-finite time stamp: see
:mod:`hrc.recognition.features`) holds the last estimate: nothing is updated, and the
returned :class:`Estimate` has ``valid=False``.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Callable, Mapping, Optional, Union

import numpy as np
from numpy.typing import ArrayLike

from hrc._arrays import MAX_COORDINATE, check_magnitude, count, instance, integer, real_array, real_number
from hrc._arrays import setting as _setting
from hrc._core import (
    InvalidArgumentError,
    NonFiniteError,
    PlanRecognizer,
    ShapeError,
    UnknownNameError,
)
from hrc._types import StepPatternName
from hrc.recognition.features import FEATURE_SIZE, FeatureStream, check_frame
from hrc.recognition.lstm import TrajectoryTypeClassifier
from hrc.recognition.target import TargetEstimator, check_positions
from hrc.sim.workcell import WorkCell


def _check_lookahead(recognizer: PlanRecognizer, lookahead: Optional[PlanRecognizer]) -> None:
    """Refuse a lookahead recognizer that would not read the plans as ``recognizer`` does:
    over another library its plan names are not the pipeline's (a KeyError in ``_pick``, or
    a plan of the other library as the estimate), with another beta, prior or step pattern its
    posterior is not the committed one's continuation.

    Raises
    ------
    hrc.InvalidArgumentError
        ``lookahead`` is ``recognizer``, or differs from it in plan names, their order, a
        plan's sequence, beta, prior or step pattern.
    """
    if lookahead is None:
        return
    if lookahead is recognizer:
        raise InvalidArgumentError("lookahead: expected a second hrc.PlanRecognizer, got the "
                                   "pipeline's recognizer itself (the lookahead is reset and "
                                   "replayed, which would lose the committed sequence)")
    mine, its = recognizer.library, lookahead.library
    if mine.names != its.names:
        raise InvalidArgumentError(f"lookahead: its library's plans {its.names} differ from the "
                                   f"recognizer's {mine.names} (names and order must be the same)")
    for g in mine.names:
        if mine[g] != its[g]:
            raise InvalidArgumentError(f"lookahead: plan {g!r} is {its[g]} in its library, "
                                       f"{mine[g]} in the recognizer's")
    if lookahead.beta != recognizer.beta:
        raise InvalidArgumentError(f"lookahead: beta {lookahead.beta} differs from the "
                                   f"recognizer's {recognizer.beta}")
    if lookahead.step_pattern != recognizer.step_pattern:
        raise InvalidArgumentError(f"lookahead: step pattern {lookahead.step_pattern!r} differs "
                                   f"from the recognizer's {recognizer.step_pattern!r}")
    # Weights given at other scales normalize to the same prior up to rounding.
    if not all(math.isclose(lookahead.prior[g], p, rel_tol=1e-12, abs_tol=1e-300)
               for g, p in recognizer.prior.items()):
        raise InvalidArgumentError(f"lookahead: prior {lookahead.prior} differs from the "
                                   f"recognizer's {recognizer.prior}")


@dataclass(frozen=True)
class Estimate:
    """What the pipeline believes after one frame.

    Attributes
    ----------
    t
        The frame's time stamp (s).
    valid
        False when the frame was a lost hand and the previous estimate is held.
    trajectory_type
        Most probable type m_k (None before the first valid frame).
    type_probabilities
        (n_m,) LSTM output.
    obj
        Most probable target object o_k (None before the first valid frame).
    object_probabilities
        (n_o,) Bayes-filter belief.
    action
        The action label of {m_k, o_k} (None before the first valid frame).
    plan
        Most probable plan g*.
    plan_probabilities
        Plan -> P(g | a_1:k).
    corrected_action
        a_k^post = R*(j*) (§3.2.4) of ``plan``: the library's action of that plan at its match
        end j*, also when ``plan`` won a tie (None before the first valid frame).
    """

    t: float
    valid: bool
    trajectory_type: Optional[str]
    type_probabilities: np.ndarray
    obj: Optional[str]
    object_probabilities: np.ndarray
    action: Optional[int]
    plan: str
    plan_probabilities: dict[str, float]
    corrected_action: Optional[int]


class Pipeline:
    """frames -> type -> object -> action -> plan -> corrected action.

    Parameters
    ----------
    classifier
        A trained :class:`TrajectoryTypeClassifier`.
    estimator
        A :class:`TargetEstimator` whose ``types`` are the classifier's.
    recognizer
        An ``hrc.PlanRecognizer`` over the action labels ``action_label`` produces.
    action_label
        (type name, object name) -> integer action label.
    object_positions
        (n_o, 3) initial object positions (m), or None (then every frame must give them).
    plan_input
        ``"segments"`` or ``"frames"`` (see the module docstring).
    window, majority
        Debouncing of ``"segments"``: frames voted over, and the share an action needs.
    lookahead
        Optional second ``hrc.PlanRecognizer`` over the same library (same beta and step
        pattern) for the tentative estimate of ``"segments"``; None disables it. Its library
        (plan names, their order and sequences) and beta are checked; its step pattern and
        prior cannot be read back from a recognizer, so they are the caller's to match. It is
        reset and replayed whenever a candidate shows, so it cannot be ``recognizer`` itself.
    lookahead_window, lookahead_majority
        The tentative candidate's vote.
    min_object_probability, min_type_probability
        In ``"segments"``, a frame whose most probable object (type) has less than this
        probability votes for no action.
    off_library
        In ``"segments"``, what a frame votes for when its action {m_k, o_k} is in no plan of
        the library (e.g. screwing a screwdriver): the task has no such action, so it is a
        misreading, and as an observation it can only cost the plans a mismatch (§3.2.3: a
        plan is a sequence of the library's actions). ``"keep"``: the action as read;
        ``"drop"``: no action; ``"object"``: the library's action on the same object when
        there is exactly one (the object then decides the action, as the hierarchy of §3.2
        has it: a tool is only ever received, the cables only taped), else no action.

    Raises
    ------
    hrc.InvalidArgumentError
        The classifier and the estimator disagree on the types, the classifier is
        untrained or does not read the pipeline's 45 features; ``window`` or
        ``lookahead_window`` not an integer >= 1 (2.5 is not truncated), a share or
        probability out of range; a part of the wrong class; ``lookahead`` over another
        library (other plans, order or sequences) or beta than ``recognizer``, or
        ``recognizer`` itself.
    hrc.ShapeError
        ``majority``, ``lookahead_majority``, ``min_object_probability`` or
        ``min_type_probability`` not one real number (a bool, text, an array).
    """

    def __init__(
        self,
        classifier: TrajectoryTypeClassifier,
        estimator: TargetEstimator,
        recognizer: PlanRecognizer,
        action_label: Callable[[str, str], int],
        *,
        object_positions: Optional[np.ndarray] = None,
        plan_input: str = "segments",
        window: int = 15,
        majority: float = 0.6,
        lookahead: Optional[PlanRecognizer] = None,
        lookahead_window: int = 10,
        lookahead_majority: float = 0.7,
        min_object_probability: float = 0.0,
        min_type_probability: float = 0.0,
        off_library: str = "keep",
    ) -> None:
        instance(classifier, TrajectoryTypeClassifier, "classifier", "an hrc.recognition.TrajectoryTypeClassifier")
        instance(estimator, TargetEstimator, "estimator", "an hrc.recognition.TargetEstimator")
        instance(recognizer, PlanRecognizer, "recognizer")
        instance(lookahead, PlanRecognizer, "lookahead", optional=True)
        _check_lookahead(recognizer, lookahead)
        if not callable(action_label):
            raise InvalidArgumentError(f"action_label: expected a function (type name, object "
                                       f"name) -> integer action label, got {type(action_label).__name__}")
        if plan_input not in ("segments", "frames"):
            raise UnknownNameError(
                f"unknown plan_input '{plan_input}'; expected 'segments' or 'frames'"
            )
        window = integer(window, "window", 1)
        lookahead_window = integer(lookahead_window, "lookahead_window", 1)
        majority, lookahead_majority = _setting(majority, "majority"), _setting(lookahead_majority, "lookahead_majority")
        min_object_probability = _setting(min_object_probability, "min_object_probability")
        min_type_probability = _setting(min_type_probability, "min_type_probability")
        if not (0.0 < majority <= 1.0):
            raise InvalidArgumentError("window must be >= 1 and majority in (0, 1]")
        self.plan_input = plan_input
        self.window = window
        self._needed = max(1, int(np.ceil(majority * window)))
        if not (0.0 < lookahead_majority <= 1.0):
            raise InvalidArgumentError(
                "lookahead_window must be >= 1 and lookahead_majority in (0, 1]"
            )
        if not (0.0 <= min_object_probability < 1.0):
            raise InvalidArgumentError("min_object_probability must lie in [0, 1)")
        self.min_object_probability = float(min_object_probability)
        if not (0.0 <= min_type_probability < 1.0):
            raise InvalidArgumentError("min_type_probability must lie in [0, 1)")
        self.min_type_probability = float(min_type_probability)
        if off_library not in ("keep", "drop", "object"):
            raise UnknownNameError(
                f"unknown off_library '{off_library}'; expected 'keep', 'drop' or 'object'")
        self.off_library = off_library
        self._plans = recognizer.library.to_dict()
        self.lookahead = lookahead
        self.lookahead_window = lookahead_window
        self._look_needed = max(1, int(np.ceil(lookahead_majority * lookahead_window)))

        if tuple(classifier.types) != tuple(estimator.types):
            raise InvalidArgumentError(
                f"classifier types {classifier.types} differ from the estimator's "
                f"{estimator.types}"
            )
        if not classifier.trained:
            raise InvalidArgumentError("the classifier is not trained: fit() or load() it")
        if classifier.input_size != FEATURE_SIZE:
            raise InvalidArgumentError(
                f"the classifier reads {classifier.input_size} features, the pipeline gives "
                f"{FEATURE_SIZE} (keypoint velocities and the hand position)"
            )
        self.classifier = classifier
        self.estimator = estimator
        self.recognizer = recognizer
        self.action_label = action_label
        self._labels = np.array(
            # checked: integers (not bools, text or 2.5), as the plan library's labels are
            [[count(action_label(m, o), f"action_label({m!r}, {o!r})", None) for o in estimator.objects]
             for m in estimator.types],
            dtype=np.int64,
        )
        self._vote_for = self._votes_for(off_library)
        self._initial_positions = (
            None if object_positions is None else self._check_positions(object_positions)
        )
        self.reset()

    def _votes_for(self, off_library: str) -> np.ndarray:
        """What each (m, o) votes for in "segments" (see ``off_library``): an (n_m, n_o)
        object array of labels (Python ints), None for no vote. None, not a number, marks
        "no vote": every integer, negative ones too, can be a plan library's label."""
        in_library = frozenset(a for seq in self._plans.values() for a in seq)
        vote_for = self._labels.astype(object)
        for mi in range(self._labels.shape[0]):
            for oi in range(self._labels.shape[1]):
                if self._labels[mi, oi] in in_library or off_library == "keep":
                    continue
                same_object = {int(a) for a in self._labels[:, oi] if a in in_library}
                vote_for[mi, oi] = same_object.pop() if (
                    off_library == "object" and len(same_object) == 1) else None
        return vote_for

    @classmethod
    def desktop_task(
        cls,
        classifier: TrajectoryTypeClassifier,
        *,
        plan_beta: float = 20.0,
        object_beta: float = 2.0,
        cell: Optional[WorkCell] = None,
        plan_input: str = "segments",
        fps: float = 30.0,
        window: Optional[int] = None,
        majority: float = 0.6,
        object_rule: str = "persist",
        step_pattern: StepPatternName = "symmetric2",
        lookahead: bool = True,
        lookahead_window: Optional[int] = None,
        lookahead_majority: float = 0.7,
        min_object_probability: float = 0.5,
        min_type_probability: float = 0.0,
        off_library: str = "keep",
    ) -> "Pipeline":
        """The pipeline of the desktop-assembly task (§3.3.1) with the work cell's layout.

        Value functions: cosine for fetching and receiving (reaches), sine for taping (the
        book's winding), distance for screwing; see :mod:`hrc.recognition.target`. The
        defaults (β = 2 for the objects, the "persist" object transition, a majority window of
        2 s (``window`` frames, default round(2 fps)) and 60 %, a lookahead of 0.2 s
        (``lookahead_window``, default round(0.2 fps)) and 70 %) were chosen on simulated
        development subjects (other seeds), never on the subjects the experiment evaluates.
        ``min_type_probability``, ``min_object_probability``, ``off_library``, ``window``,
        ``lookahead_window`` and ``step_pattern`` are described on :class:`Pipeline`; the
        Table 3.2 experiment chooses them by a stated rule on validation subjects of the
        training population (:func:`hrc.experiments.pr_subjects.calibrate`).

        Parameters
        ----------
        classifier
            A trained :class:`TrajectoryTypeClassifier` over the task's trajectory types
            (:data:`hrc.sim.desktop_task.TRAJECTORY_TYPES`, in that order) reading 45 features.
        plan_beta
            β of the plan likelihood ``exp(-β · D_OE)`` (§3.2.3; the book gives no value),
            > 0, of the recognizer and of its lookahead (default 20).
        object_beta
            β of the Boltzmann likelihood (eq. 3.3) of :class:`TargetEstimator`, > 0
            (default 2).
        cell
            The work cell whose object interaction points (m) start the pipeline
            (``cell.object_positions({}, {})``: nothing acted on or delivered yet); None
            (default): :func:`hrc.sim.workcell.default_workcell`.
        plan_input
            ``"segments"`` (default) or ``"frames"``: see the module docstring.
        fps
            The frame rate (Hz) the default windows are counted in, in (0, 1e4]; read (and
            checked) only when ``window`` or ``lookahead_window`` is None. Default 30.
        window
            Debouncing window (frames, >= 1); None (default): ``max(1, round(2 · fps))``.
        majority
            Share of ``window`` an action needs, in (0, 1] (default 0.6).
        object_rule
            The object transition of :func:`transition_models`, ``"persist"`` (default) or
            ``"figure"``.
        step_pattern
            DTW step pattern of the open-end matching (``"symmetric1"``, ``"symmetric2"``,
            the default, or ``"asymmetric"``).
        lookahead
            True (default): a second ``hrc.PlanRecognizer`` over the same library, beta and
            step pattern gives the tentative estimate of ``"segments"``; False: none.
        lookahead_window
            The tentative candidate's window (frames, >= 1); None (default):
            ``max(1, round(0.2 · fps))``.
        lookahead_majority
            Share of ``lookahead_window`` the candidate needs, in (0, 1] (default 0.7).
        min_object_probability, min_type_probability
            In [0, 1) (defaults 0.5 and 0): see :class:`Pipeline`.
        off_library
            ``"keep"`` (default), ``"drop"`` or ``"object"``: see :class:`Pipeline`.

        Returns
        -------
        Pipeline
            Over the task's plan library (:func:`hrc.sim.desktop_task.plan_library_dict`)
            and action labels (:func:`hrc.sim.desktop_task.action_label`), reset.

        Raises
        ------
        hrc.InvalidArgumentError
            ``cell`` not an ``hrc.sim.workcell.WorkCell`` or None; ``fps`` not in (0, 1e4];
            ``plan_beta`` not finite and > 0 (``hrc.PlanRecognizer``); and as
            :class:`Pipeline` and :class:`TargetEstimator`.
        hrc.ShapeError, hrc.UnknownNameError
            As :class:`Pipeline` (a numeric setting that is not one real number; an unknown
            ``plan_input`` or ``off_library``); an unknown ``step_pattern`` or
            ``object_rule``.
        """
        from hrc import PlanLibrary, PlanRecognizer
        from hrc.sim import desktop_task as task
        from hrc.sim.workcell import default_workcell

        instance(cell, WorkCell, "cell", "an hrc.sim.workcell.WorkCell", optional=True)
        cell = default_workcell() if cell is None else cell
        compatible: dict[str, list[str]] = {m: [] for m in task.TRAJECTORY_TYPES}
        for a in task.HUMAN_ACTIONS.values():
            compatible[a.trajectory_type].append(a.obj)
        # A reach on the table may head for any object the person's own hand goes to: the
        # fans, and the cables and tape (taping begins with a reach to them, which the LSTM
        # reads as fetching; restricted to the fans, that reach was forced onto a fan and
        # voted for a fan's subtask). The book's Fig. 3.4 lets fetching act on every object;
        # we leave out the tools, which the robot hands over and the person never reaches
        # for in the tool area: with them, a reach to a fan in line with the tool area was
        # read as fetching a tool (chosen on development subjects, other seeds).
        handed_over = set(compatible["receiving"])
        compatible["fetching"] = [o for o in task.OBJECTS if o not in handed_over]
        estimator = TargetEstimator(
            task.TRAJECTORY_TYPES,
            task.OBJECTS,
            values={"fetching": "cosine", "screwing": "distance", "receiving": "cosine",
                    "taping": "sine"},
            compatible=compatible,
            beta=object_beta,
            rule=object_rule,
        )
        if window is None or lookahead_window is None:  # fps is read only for these defaults
            fps = _setting(fps, "fps")
            if not 0 < fps <= 1e4:
                raise InvalidArgumentError(f"fps: expected a frame rate in (0, 10000] Hz, got {fps}")
        if window is None:
            window = max(1, round(2.0 * fps))
        if lookahead_window is None:
            lookahead_window = max(1, round(0.2 * fps))
        library = PlanLibrary(task.plan_library_dict())
        recognizer = PlanRecognizer(library, beta=plan_beta, step_pattern=step_pattern)
        shadow = PlanRecognizer(library, beta=plan_beta, step_pattern=step_pattern) \
            if lookahead else None
        return cls(classifier, estimator, recognizer, task.action_label,
                   object_positions=cell.object_positions({}, {}), plan_input=plan_input,
                   window=window, majority=majority, lookahead=shadow,
                   lookahead_window=lookahead_window, lookahead_majority=lookahead_majority,
                   min_object_probability=min_object_probability,
                   min_type_probability=min_type_probability, off_library=off_library)

    # ---------------------------------------------------------------- state
    def reset(self) -> None:
        """Start a new recording: every stage forgets its state."""
        self.classifier.reset()
        self.estimator.reset()
        self.recognizer.reset()
        self.features = FeatureStream()
        self._positions = None if self._initial_positions is None else \
            self._initial_positions.copy()
        self._last: Optional[Estimate] = None
        self._t_prev: Optional[float] = None
        # Votes are labels, None for "no vote" (see _votes_for).
        self._votes: deque[Optional[int]] = deque()
        self._counts: dict[Optional[int], int] = {}
        self._accepted: Optional[int] = None
        self._sequence: list[int] = []
        self._recent: deque[Optional[int]] = deque()
        self._recent_counts: dict[Optional[int], int] = {}
        self._look_key: Optional[tuple[int, int]] = None
        self._look_post: dict[str, float] = {}
        self._look_corrected: Optional[int] = None
        self._corrected: Optional[int] = None
        self._committed_corrected: Optional[int] = None
        self._post: dict[str, float] = self.recognizer.posterior
        self._committed_pick = self._plan = max(self._post, key=self._post.__getitem__)
        self._look_pick = self._plan

    def _check_positions(self, positions: np.ndarray) -> np.ndarray:
        return check_positions(positions, len(self.estimator.objects), "objects").copy()

    def _new_positions(
        self, objects: Union[None, np.ndarray, Mapping[str, ArrayLike]]
    ) -> np.ndarray:
        """The object positions after this frame's ``objects``, checked but not committed."""
        if objects is None:
            if self._positions is None:
                raise InvalidArgumentError(
                    "no object positions: pass objects= to step() or object_positions= to "
                    "the constructor"
                )
            return self._positions
        if isinstance(objects, Mapping):
            if self._positions is None:
                raise InvalidArgumentError(
                    "objects given by name need initial positions of every object"
                )
            new = self._positions.copy()
            for name, p in objects.items():
                if name not in self.estimator.objects:
                    raise UnknownNameError(
                        f"unknown object '{name}'; expected one of: "
                        + ", ".join(self.estimator.objects)
                    )
                q = real_array(p, f"objects['{name}']")
                if q.shape != (3,):
                    raise ShapeError(f"objects['{name}']: expected a (3,) position, got {q.shape}")
                if not np.isfinite(q).all():
                    raise NonFiniteError(f"objects['{name}']: position must be finite")
                check_magnitude(q, MAX_COORDINATE, f"objects['{name}']", "m")
                new[self.estimator.objects.index(name)] = q
            return new
        return self._check_positions(objects)

    def _held(self, t: float) -> Estimate:
        if self._last is not None:
            return Estimate(**{**self._last.__dict__, "t": t, "valid": False})
        nm = len(self.estimator.types)
        post = self.recognizer.posterior
        return Estimate(
            t=t, valid=False, trajectory_type=None, type_probabilities=np.full(nm, 1.0 / nm),
            obj=None, object_probabilities=self.estimator.belief.copy(), action=None,
            plan=max(post, key=post.__getitem__), plan_probabilities=post, corrected_action=None,
        )

    @staticmethod
    def _push(votes: deque, counts: dict, action: Optional[int], size: int) -> None:
        votes.append(action)
        counts[action] = counts.get(action, 0) + 1
        if len(votes) > size:
            counts[votes.popleft()] -= 1

    def _vote(self, action: Optional[int]) -> dict[str, float]:
        """Debounce the per-frame action (None: no vote); update the recognizer on a newly
        accepted one, and the tentative estimate (see the module docstring)."""
        self._push(self._votes, self._counts, action, self.window)
        if action is not None and action != self._accepted and self._counts[action] >= self._needed:
            self._accepted = action
            self._sequence.append(action)
            self._post = self.recognizer.update(action)
            self._committed_pick, self._committed_corrected = \
                self._pick(self._post, self.recognizer, action)
        self._plan, self._corrected = self._committed_pick, self._committed_corrected
        if self.lookahead is None:
            return self._post
        self._push(self._recent, self._recent_counts, action, self.lookahead_window)
        if (action is None or action == self._accepted
                or self._recent_counts[action] < self._look_needed):
            return self._post
        return self._tentative(action)

    def _tentative(self, action: int) -> dict[str, float]:
        """The estimate from the accepted sequence plus the candidate ``action``, replayed on
        the lookahead recognizer once per (sequence, candidate)."""
        assert self.lookahead is not None
        key = (len(self._sequence), action)
        if key != self._look_key:
            self.lookahead.reset()
            for a in self._sequence:
                self.lookahead.update(a)
            self._look_post = self.lookahead.update(action)
            self._look_pick, self._look_corrected = \
                self._pick(self._look_post, self.lookahead, action)
            self._look_key = key
        self._plan, self._corrected = self._look_pick, self._look_corrected
        return self._look_post

    def _pick(self, post: dict[str, float], recognizer: PlanRecognizer,
              last: int) -> tuple[str, int]:
        """g* = argmax P(g | a_1:k), ties going to a plan that explains the last action, and
        g*'s corrected action a^post = R_g*(j*) (§3.2.4).

        Equal posteriors are common with a misread action in the sequence (e.g. [fetching the
        system fan, taping the cables] is one mismatch from both the plans that begin with the
        system fan and those that begin with the cables); among them we prefer a plan whose
        corrected action R(j*) is the action just observed, i.e. the one that explains what
        the person is doing now; then the library's order. The corrected action is read from
        g* itself: ``recognizer.corrected_action()`` breaks ties by library order alone, so
        it can belong to another plan than g*.
        """
        top = max(post.values())
        tied = [g for g, p in post.items() if p >= top * (1.0 - 1e-9)]
        ends = {g: self._plans[g][self._match_end(recognizer, g)] for g in tied}
        if len(tied) > 1:
            for g in tied:
                if ends[g] == last:
                    return g, last
        return tied[0], ends[tied[0]]

    @staticmethod
    def _match_end(recognizer: PlanRecognizer, plan: str) -> int:
        """j* of ``plan``; ``_pick`` runs after an update, so there is one."""
        j = recognizer.match_end(plan)
        assert j is not None
        return j

    @property
    def plan(self) -> str:
        """The current plan estimate g* (what :meth:`step` returns as ``plan``)."""
        return self._plan

    def plan_step(self, m: int, o: int, type_probability: float,
                  object_probability: float) -> dict[str, float]:
        """The plan stage alone (Algorithm 1, lines 9-11) for one valid frame.

        :meth:`step` calls it after the LSTM and the object filter; replaying recorded
        (m_k, o_k) estimates through it on a reset pipeline gives exactly what :meth:`step`
        would, which is how the debouncing parameters are calibrated cheaply.

        Parameters
        ----------
        m, o
            Indices of the most probable type and object of the frame.
        type_probability, object_probability
            Their probabilities. In ``"segments"``, a frame whose type is less probable than
            ``min_type_probability`` (the LSTM is unsure, as on the random and transition
            movements of the §3.3.5 footnote) or whose object is less probable than
            ``min_object_probability`` (a tie, e.g. a hand resting between the fans, which
            argmax would give to the first object in the list) votes for no action.

        Returns
        -------
        dict
            Plan -> P(g | a_1:k) after the frame; :attr:`plan` is updated too.

        Raises
        ------
        hrc.UnknownNameError
            ``m`` or ``o`` outside the estimator's types or objects.
        hrc.InvalidArgumentError
            ``m`` or ``o`` not an integer (1.7 is not truncated); a probability outside
            [0, 1] or not finite.
        hrc.ShapeError
            A probability that is not one real number.
        """
        nm, no = self._labels.shape
        m = integer(m, "plan_step: type index m", None)
        o = integer(o, "plan_step: object index o", None)
        if not (0 <= m < nm and 0 <= o < no):
            raise UnknownNameError(
                f"plan_step: type index {m} / object index {o} outside [0, {nm}) / [0, {no})")
        probabilities = []
        for name, v in (("type_probability", type_probability),
                        ("object_probability", object_probability)):
            v = real_number(v, f"plan_step: {name}")
            if not (0.0 <= v <= 1.0):
                raise InvalidArgumentError(f"plan_step: {name} must lie in [0, 1], got {v}")
            probabilities.append(v)
        return self._plan_stage(m, o, *probabilities)

    def _plan_stage(self, m: int, o: int, type_probability: float,
                    object_probability: float) -> dict[str, float]:
        action = int(self._labels[m, o])
        if self.plan_input == "frames":
            post = self.recognizer.update(action)
            self._plan, self._corrected = self._pick(post, self.recognizer, action)
            return post
        decided = object_probability >= self.min_object_probability and \
            type_probability >= self.min_type_probability
        return self._vote(self._vote_for[m, o] if decided else None)

    # ---------------------------------------------------------------- the frame
    def step(
        self,
        keypoints: np.ndarray,
        hand: np.ndarray,
        t: float,
        objects: Union[None, np.ndarray, Mapping[str, ArrayLike]] = None,
    ) -> Estimate:
        """Process one frame.

        Parameters
        ----------
        keypoints
            (21, 2) finger keypoints in the image (px); NaN for a lost hand.
        hand
            (3,) right-hand position in the world frame (m); NaN for a lost hand.
        t
            Time stamp (s), after the last valid frame's; a non-finite one is a lost frame.
        objects
            Object positions now: (n_o, 3) in the estimator's order, or a dict of the objects
            that moved (name -> (3,)); None keeps the last ones.

        Returns
        -------
        Estimate
            This frame's estimate; for a lost frame the previous one held, with this ``t``
            and ``valid=False`` (the object positions given are still taken).

        Raises
        ------
        hrc.ShapeError
            Keypoints not (21, 2), hand not (3,), object positions of the wrong shape, or
            input that is not real numbers.
        hrc.UnknownNameError
            An object name the estimator does not know.
        hrc.NonFiniteError, hrc.InvalidArgumentError
            Non-finite object positions; time not increasing; no object positions known; a
            coordinate beyond a sane bound (``MAX_PIXEL`` px, ``MAX_COORDINATE`` m) or a
            keypoint velocity that overflows (see :mod:`hrc.recognition.features`).
        hrc.NumericalError
            A feature so large that the classifier's activations overflow.

        A refused frame changes nothing: every stage is computed before any is committed.
        """
        kp, h = check_frame(keypoints, hand)
        positions = self._new_positions(objects)
        t = real_number(t, "t")
        x = self.features._feature(kp, h, t)
        if x is None:
            self._positions = positions
            return self._held(t)
        p_type, cell = self.classifier._cell(x)
        # Nothing below can refuse the frame: commit it.
        self._positions = positions
        self.features._advance(kp, t)
        self.classifier._h, self.classifier._c = cell
        dt = 1.0 / 30.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        m = int(np.argmax(p_type))
        # The frame and the positions are validated above: the filter's checked entry is
        # skipped on this per-frame path.
        p_obj = self.estimator._update(m, h, self._positions, dt)
        o = int(np.argmax(p_obj))
        action = int(self._labels[m, o])
        post = self._plan_stage(m, o, float(p_type[m]), float(p_obj[o]))
        plan = self._plan
        est = Estimate(
            t=t,
            valid=True,
            trajectory_type=self.estimator.types[m],
            type_probabilities=p_type,
            obj=self.estimator.objects[o],
            object_probabilities=p_obj,
            action=action,
            plan=plan,
            plan_probabilities=post,
            corrected_action=self._corrected,
        )
        self._last = est
        return est
