"""The sequential/parallel task model (§6.2) learned from demonstrations by Algorithm 4 (§6.4).

An action is ``a = [{motion, object}, attribute]`` (§6.2); the attributes kept here are the
human's and the robot's empirical completion times (s), used by the planner's MILP (6.1).
Nodes are sequential (``s``: children in order), independent (``i``: any order, one at a
time) or parallel (``p``: independent and sharing no object of interaction, so they may run
simultaneously).

Algorithm 4, as implemented (:func:`learn_table`):

1. ``findLCS(Ξ)``: the longest subsequence common to all sequences with consecutive positions
   (§6.4.1); if longer than 1 it becomes a sequential meta-action and ``refresh`` replaces it in
   every sequence, discarding repeated sequences.
2. For pairs ``{ξ_i, ξ_j}``: ``findLCS(reverse(ξ_i), ξ_j)`` (Theorem 1); a common part longer
   than 1 becomes an independent meta-action, and ``refresh`` replaces every consecutive window
   holding the same actions in any order.
3. Repeat until ``T`` is unchanged; then every ``i`` entry whose children share no object of
   interaction (compared across children: the actions *inside* one child, e.g. "obtain" and
   "insert CPU fan", naturally share theirs) becomes ``p``.

Readings where the algorithm is not specific:

- Order of the steps: step 1 is repeated until it finds nothing before each step 2 (the book
  alternates them; taking a reversed match while some sequential pairs are still atoms nests
  the children of one independent node wrongly, e.g. ``i(i(1,2),...)`` for the three
  motherboard subtasks).
- Ties: Ξ is a set, so the demonstrations are taken in sorted (lexicographic) order, and the
  learned model does not depend on the order they are listed in. The first longest substring
  in the first sequence is taken. In step 2 the longest reversed common part over *all*
  pairs is taken (one per pass; the first pair in that order on a tie), and only if its
  actions are a consecutive window of *every* sequence (the children of a node always are,
  §6.4.1); a shorter match from incomplete demonstrations would otherwise nest nodes
  wrongly.
- Stall (our extension, reported in :attr:`TaskModel.fallbacks`): when several sequences remain
  and neither rule applies (incomplete demonstrations without a reversed pair, e.g. three of
  the six orders of three subtasks), the largest set of actions that occupies a consecutive
  window in every sequence, in at least two different orders, becomes an independent node.
  Failing that, the demonstrations are not a sequential/parallel task and an error is raised.
- Complexity: actions are distinct within a demonstration, so ``findLCS`` is a linear scan of
  adjacencies, ``O(n·m)`` over all sequences and ``O(m)`` per pair, hence one pass of the
  loop is ``O(m·n²)``, within the ``O(m·n²·log m)`` of §6.4.5; the number of passes is
  bounded by the number of meta-actions.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from itertools import combinations, permutations, product
from typing import Any, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from hrc._arrays import count, instance, reject_bool
from hrc._core import EmptyInputError, InvalidArgumentError, ShapeError, UnknownNameError

RELATIONS = ("s", "i", "p")


def _action_id(v: object) -> Optional[int]:
    """``v`` as an action id (an int) if it is an integral number, else None.

    The rule for every action id read by this module (demonstrations, :class:`Action`,
    prod/req and the other indicators): a Python or numpy integer, or a number equal to an
    integer, such as 2.0 (the demonstrations always took those, as label arrays are often
    float). Not a bool (``int(True)`` is 1, see :func:`hrc._arrays.reject_bool`), not text
    (``int("12")`` is 12, and ``list("12")`` is actions 1 and 2), not 2.5 (``int`` truncates
    it to 2), NaN or inf.
    """
    if type(v) is int:  # the common case, first
        return v
    if isinstance(v, (bool, np.bool_, str, bytes, bytearray)):
        return None
    try:
        return operator.index(v)  # type: ignore[arg-type]
    except TypeError:
        pass
    try:
        i = int(v)  # type: ignore[call-overload]
    except (TypeError, ValueError, OverflowError):
        return None
    return i if i == v else None


@dataclass(frozen=True)
class Action:
    """An atomic action ``[{motion, object}, attribute]`` (§6.2).

    Attributes
    ----------
    id
        Its number (e.g. 1-9 of Fig. 6.4): an integer >= 0, kept as given (a Python or numpy
        integer, or an integral number such as 2.0, the ids the demonstrations take, see
        :func:`_action_id`). Not negative: :meth:`TaskModel.nested` writes ids as digits,
        which :meth:`TaskModel.from_nested` reads back. A bool, text, 2.5, NaN or a negative
        id is an InvalidArgumentError.
    motion, object
        The type of movement and the object of interaction: each a str (the object decides
        which independent nodes are parallel, by equality; another type is an
        InvalidArgumentError).
    human_time, robot_time
        Empirical completion times (s) of the human and of the robot (the attribute): each a
        finite real number >= 0, kept as given. They are durations, summed into the
        subtask times ``t1``, ``t2`` of the MILP (6.1), into the critical paths of M3 and
        into the simulated clock, so NaN (which no comparison orders), inf, a negative
        time, text or a bool (True is not 1 s) is an InvalidArgumentError here rather than a
        wrong plan later.
    """

    id: int
    motion: str
    object: str
    human_time: float = 1.0
    robot_time: float = 1.0

    def __post_init__(self) -> None:
        i = _action_id(self.id)
        if i is None or i < 0:
            raise InvalidArgumentError(
                f"Action {self.id!r}: id is the action's number; expected an integer >= 0 "
                f"(written as digits in a nested model), got {self.id!r} ({type(self.id).__name__})"
            )
        for name in ("motion", "object"):
            v = getattr(self, name)
            if not isinstance(v, str):
                raise InvalidArgumentError(
                    f"Action {self.id!r}: {name} is a name; expected a str, got {v!r:.40} ({type(v).__name__})"
                )
        for name in ("human_time", "robot_time"):
            v = getattr(self, name)
            try:
                ok = (not isinstance(v, (str, bytes, bytearray, bool, np.bool_))
                      and bool(np.isfinite(float(v)) and float(v) >= 0))
            except (TypeError, ValueError, OverflowError):
                ok = False
            if not ok:
                raise InvalidArgumentError(
                    f"Action {self.id!r}: {name} is an empirical completion time; expected a "
                    f"finite number of seconds >= 0, got {v!r}"
                )

    @property
    def name(self) -> str:
        """The label ``"motion object"``, e.g. ``"insert CPU fan"``, stripped: the object alone
        when ``motion`` is empty (as :meth:`TaskModel.from_demonstrations` makes actions from
        object names), "" when both are."""
        return f"{self.motion} {self.object}".strip()


@dataclass(frozen=True)
class Entry:
    """One row of the table ``T``: meta-action ``id`` aggregates ``children`` by ``relation``.

    Attributes
    ----------
    id
        The meta-action's integer id, distinct from every action id (Algorithm 4 numbers the
        entries from ``max(action ids) + 1``).
    relation
        ``"s"`` (sequential), ``"i"`` (independent) or ``"p"`` (parallel), §6.2.
    children
        Ids of the aggregated actions and entries, a tuple (in order for ``"s"``).

    An entry is not checked on its own: :class:`TaskModel` checks its table (see its Raises).
    """

    id: int
    relation: str
    children: tuple[int, ...]


# ---------------------------------------------------------------- longest common substring
def _has_common(seqs: Sequence[tuple[int, ...]], length: int) -> Optional[tuple[int, ...]]:
    """A window of ``length`` common to all ``seqs`` (first in ``seqs[0]``), else None."""
    common: Optional[set[tuple[int, ...]]] = None
    for s in seqs[1:]:
        windows = {s[k : k + length] for k in range(len(s) - length + 1)}
        common = windows if common is None else common & windows
        if not common:
            return None
    first = seqs[0]
    for k in range(len(first) - length + 1):
        w = first[k : k + length]
        if common is None or w in common:
            return w
    return None


def _lcs_distinct(seqs: Sequence[tuple[int, ...]]) -> tuple[int, ...]:
    """``find_lcs`` when no sequence repeats an element: ``first[k], first[k+1]`` can continue a
    common window iff every sequence has ``first[k+1]`` right after ``first[k]``, so one scan
    over the common adjacencies finds the longest run, ``O(n·m)``."""
    first = seqs[0]
    common = set(first).intersection(*seqs[1:])
    adjacent = set(zip(first, first[1:])).intersection(*(zip(s, s[1:]) for s in seqs[1:]))
    best_start, best_len = 0, 0
    start = -1  # start of the current run, -1 when none
    for k, x in enumerate(first):
        if x not in common:
            start = -1
            continue
        if start < 0 or (first[k - 1], x) not in adjacent:
            start = k
        if k - start + 1 > best_len:
            best_start, best_len = start, k - start + 1
    return first[best_start : best_start + best_len]


def _reversed_pair_lcs(r: tuple[int, ...], pos_b: dict[int, int]) -> tuple[int, ...]:
    """``find_lcs([r, b])`` for distinct elements, with ``r`` an already reversed sequence and
    ``b`` given by its positions: a run continues while ``b`` holds the next element of ``r``
    right after the previous one."""
    best_start, best_len = 0, 0
    start = 0
    prev = -2
    for k, x in enumerate(r):
        p = pos_b.get(x, -2)
        if p < 0 or p != prev + 1:
            start = k
        prev = p if p >= 0 else -2
        if p >= 0 and k - start + 1 > best_len:
            best_start, best_len = start, k - start + 1
    return r[best_start : best_start + best_len]


def find_lcs(seqs: Sequence[Sequence[int]]) -> tuple[int, ...]:
    """The longest consecutive subsequence common to all ``seqs`` (§6.4.1).

    Sequences of distinct elements (every demonstration: each action occurs once, and so does
    each meta-action) take a linear scan of adjacencies, ``O(n·m)``; otherwise a binary search
    on the length (a common window of length L implies one of L-1), each test hashing the
    windows of every sequence, ``O(n·m·L·log m)``. Ties: the first window in ``seqs[0]``.
    Returns ``()`` when the sequences share no element (or there are none).

    Elements are action ids by this module's one rule (integers, or numbers equal to one such
    as 2.0; see :func:`_action_id`); the sequences may differ in length and repeat elements.

    Parameters
    ----------
    seqs
        The sequences, an iterable of iterables of action ids (``Ξ``, or a pair of them).

    Returns
    -------
    tuple of int
        The common window, as the ids are read (2.0 is 2); ``()`` as above.

    Raises
    ------
    hrc.ShapeError
        ``seqs`` or one of its sequences a str or not iterable (``find_lcs("abc")`` would
        compare the letters); an element that is not an action id (a bool, text, 2.5, NaN).
    """
    return _find_lcs(_id_sequences(seqs, "seqs"))


def _find_lcs(tuples: list[tuple[int, ...]]) -> tuple[int, ...]:
    """:func:`find_lcs` of checked sequences (Algorithm 4's loop)."""
    if not tuples:
        return ()
    if all(len(set(s)) == len(s) for s in tuples):
        return _lcs_distinct(tuples)
    lo, hi = 0, min(len(s) for s in tuples)
    best: tuple[int, ...] = ()
    while lo < hi:
        mid = (lo + hi + 1) // 2
        w = _has_common(tuples, mid)
        if w is not None:
            lo, best = mid, w
        else:
            hi = mid - 1
    return best


# ---------------------------------------------------------------- Algorithm 4
def _id_sequences(sequences: object, what: str) -> list[tuple[int, ...]]:
    """``sequences`` (an iterable of iterables of action ids, see :func:`_action_id`) as
    integer tuples; errors name the argument ``what``."""
    if isinstance(sequences, (str, bytes)) or not isinstance(sequences, Iterable):
        raise ShapeError(f"{what}: expected a list of action sequences (lists of int), got "
                         f"{type(sequences).__name__}")
    seqs: list[tuple[int, ...]] = []
    for n, s in enumerate(sequences):
        if isinstance(s, (str, bytes)) or not isinstance(s, Iterable):
            raise ShapeError(f"{what}[{n}]: expected a sequence of integer action ids, got "
                             f"{type(s).__name__}")
        raw = tuple(s)
        reject_bool(raw, f"{what}[{n}]", "integer action ids")
        t = tuple(map(_action_id, raw))
        if None in t:  # inf was a bare OverflowError from int()
            raise ShapeError(f"{what}[{n}]: action ids must be integers, got {list(raw)!r}")
        seqs.append(t)  # type: ignore[arg-type]
    return seqs


def _validate(sequences: object, what: str = "sequences") -> list[tuple[int, ...]]:
    """``sequences`` as integer tuples: at least one, each a complete plan (every action once,
    the same actions in all); errors name the argument ``what``."""
    seqs = _id_sequences(sequences, what)
    if not seqs:
        raise EmptyInputError(f"{what} is empty: expected at least 1 demonstration")
    m = len(seqs[0])
    if m == 0:
        raise EmptyInputError(f"{what}[0] is empty: expected at least 1 action")
    for n, s in enumerate(seqs):
        if len(s) != m:
            raise ShapeError(
                f"{what}[{n}]: expected {m} actions like {what}[0] (every plan of an "
                f"assembly has the same number of steps, §6.4), got {len(s)}"
            )
        if len(set(s)) != m:
            dup = sorted({a for a in s if s.count(a) > 1})
            raise InvalidArgumentError(
                f"{what}[{n}]: action(s) {dup} repeated; each action occurs once per plan"
            )
    ref = set(seqs[0])
    for n, s in enumerate(seqs):
        if set(s) != ref:
            extra = sorted(set(s) - ref)
            raise UnknownNameError(
                f"{what}[{n}]: action(s) {extra} not in {what}[0]; expected the same "
                f"actions in every plan: {sorted(ref)}"
            )
    return seqs


def _dedupe(seqs: Iterable[tuple[int, ...]]) -> list[tuple[int, ...]]:
    return list(dict.fromkeys(seqs))


def _refresh_sequential(seqs: list[tuple[int, ...]], psi: tuple[int, ...], meta: int) -> list[tuple[int, ...]]:
    out = []
    L = len(psi)
    for s in seqs:
        for k in range(len(s) - L + 1):
            if s[k : k + L] == psi:
                s = s[:k] + (meta,) + s[k + L :]
                break
        out.append(s)
    return _dedupe(out)


def _refresh_independent(seqs: list[tuple[int, ...]], members: frozenset[int], meta: int) -> list[tuple[int, ...]]:
    out = []
    L = len(members)
    for s in seqs:
        for k in range(len(s) - L + 1):
            if frozenset(s[k : k + L]) == members:
                s = s[:k] + (meta,) + s[k + L :]
                break
        out.append(s)
    return _dedupe(out)


def _is_window_everywhere(seqs: list[tuple[int, ...]], members: frozenset[int]) -> bool:
    """Whether ``members`` occupy consecutive positions (in some order) in every sequence."""
    L = len(members)
    return all(
        any(frozenset(s[k : k + L]) == members for k in range(len(s) - L + 1)) for s in seqs
    )


def _set_window(seqs: list[tuple[int, ...]]) -> Optional[tuple[int, ...]]:
    """The fallback: the largest action set that is a consecutive window of every sequence,
    seen in at least two orders. Returns the window as it appears in ``seqs[0]``."""
    first = seqs[0]
    for L in range(len(first), 1, -1):
        for k in range(len(first) - L + 1):
            w = first[k : k + L]
            target = frozenset(w)
            orders = set()
            for s in seqs:
                found = None
                for j in range(len(s) - L + 1):
                    if frozenset(s[j : j + L]) == target:
                        found = s[j : j + L]
                        break
                if found is None:
                    break
                orders.add(found)
            else:
                if len(orders) > 1:
                    return w
    return None


def learn_table(
    sequences: Sequence[Sequence[int]],
    objects: Mapping[int, str],
    trace: Optional[list[tuple[Entry, list[tuple[int, ...]]]]] = None,
) -> tuple[list[Entry], int, int]:
    """Algorithm 4: the table ``T`` of meta-actions from the demonstration set ``Ξ``.

    Parameters
    ----------
    sequences
        The demonstrations, each a list of ``m`` distinct integer action ids, all over the same
        actions.
    objects
        The object of interaction of every action id.
    trace
        If given, a list that receives (new entry, updated demonstration set Ξ') after every
        update, as in Fig. 6.4 (relations before the parallel check of lines 20-25).

    Returns
    -------
    (T, root, fallbacks)
        The table rows in creation order, the id of the root meta-action (or of the single
        action when ``m == 1``) and how many times the stall fallback was used.

    Raises
    ------
    hrc.EmptyInputError, hrc.ShapeError, hrc.UnknownNameError, hrc.InvalidArgumentError
        Empty input, unequal lengths, an action missing from ``objects`` or from a sequence,
        repeated actions, demonstrations that are not a sequential/parallel task; ``objects``
        not a mapping or one of its objects not a str, ``trace`` neither a list nor None.
    """
    return _learn_table(_validate(sequences), objects, trace)


def _learn_table(
    sequences: list[tuple[int, ...]],
    objects: Mapping[int, str],
    trace: Optional[list[tuple[Entry, list[tuple[int, ...]]]]],
) -> tuple[list[Entry], int, int]:
    """:func:`learn_table` on demonstrations :func:`_validate` has checked."""
    # Ξ is a set (§6.4): taken in sorted order, so that the ties below (the first window, the
    # first pair) and the model do not depend on the order the demonstrations were listed in.
    seqs = sorted(_dedupe(sequences))
    if not isinstance(objects, Mapping):
        raise InvalidArgumentError(f"objects: expected a dict of action id -> object of interaction (str), "
                                   f"got {type(objects).__name__}")
    if trace is not None and not isinstance(trace, list):
        raise InvalidArgumentError(f"trace: expected a list to append the steps to, or None, got {type(trace).__name__}")
    missing = sorted(set(seqs[0]) - set(objects))
    if missing:
        raise UnknownNameError(
            f"action(s) {missing} have no object of interaction in `objects`; expected a "
            f"mapping of every action id to its object (known: {sorted(objects)})"
        )
    wrong = next((a for a in seqs[0] if not isinstance(objects[a], str)), None)
    if wrong is not None:  # compared by equality and hashed: "ab" and ["a", "b"] are not names
        raise InvalidArgumentError(f"objects[{wrong}]: expected a str (the object of interaction), got "
                                   f"{objects[wrong]!r:.40} ({type(objects[wrong]).__name__})")
    atoms = set(seqs[0])
    next_id = max(max(atoms), 0) + 1
    table: list[Entry] = []
    fallbacks = 0
    while len(seqs) > 1 or len(seqs[0]) > 1:
        psi = _find_lcs(seqs)
        if len(psi) > 1:
            seqs = _refresh_sequential(seqs, psi, next_id)
            table.append(Entry(next_id, "s", psi))
            next_id += 1
            if trace is not None:
                trace.append((table[-1], list(seqs)))
            continue
        best: tuple[int, ...] = ()
        positions = [{x: k for k, x in enumerate(q)} for q in seqs]
        reverses = [q[::-1] for q in seqs]
        for a, b in combinations(range(len(seqs)), 2):
            cand = _reversed_pair_lcs(reverses[a], positions[b])
            if len(cand) > len(best) and _is_window_everywhere(seqs, frozenset(cand)):
                best = cand
        if len(best) > 1:
            seqs = _refresh_independent(seqs, frozenset(best), next_id)
            table.append(Entry(next_id, "i", best))
            next_id += 1
            if trace is not None:
                trace.append((table[-1], list(seqs)))
            continue
        w = _set_window(seqs)
        if w is None:
            raise InvalidArgumentError(
                "the demonstrations cannot be aggregated into a sequential/parallel task "
                f"model; stalled at {[list(s) for s in seqs]}"
            )
        seqs = _refresh_independent(seqs, frozenset(w), next_id)
        table.append(Entry(next_id, "i", w))
        next_id += 1
        fallbacks += 1
        if trace is not None:
            trace.append((table[-1], list(seqs)))
    root = seqs[0][0]
    # Lines 20-25: independent entries whose children share no object become parallel.
    children_of = {e.id: e.children for e in table}

    # A sequential child of a sequential node is inlined: s(s(a,b),c) and s(a,b,c) allow the
    # same plans, and the chain s(a,b,c) is the sequential subtask of §6.5.
    rel = {e.id: e.relation for e in table}
    inlined: set[int] = set()

    def flat(e: Entry) -> Entry:
        """``e`` with its sequential children inlined, and theirs, in order. An explicit
        stack: two demonstrations can nest nodes deeper than the recursion limit."""
        if e.relation != "s":
            return e
        kids: list[int] = []
        stack = list(reversed(e.children))
        while stack:
            c = stack.pop()
            if rel.get(c) == "s":
                inlined.add(c)
                stack.extend(reversed(children_of[c]))
            else:
                kids.append(c)
        return Entry(e.id, "s", tuple(kids))

    table = [flat(e) for e in table]
    table = [e for e in table if e.id not in inlined]
    children_of = {e.id: e.children for e in table}

    final = []
    for e in table:
        if e.relation == "i":
            groups = [{objects[a] for a in _leaves(children_of, c)} for c in e.children]
            disjoint = all(not (g & h) for g, h in combinations(groups, 2))
            e = Entry(e.id, "p" if disjoint else "i", e.children)
        final.append(e)
    return final, root, fallbacks


# ---------------------------------------------------------------- trees
#: A marker on a walk's stack (:meth:`TaskModel.nested`): the entry below it is text.
_TEXT = object()


def _preorder(children: Mapping[int, tuple[int, ...]], node: int) -> list[int]:
    """The nodes of ``node``'s subtree, each before its descendants, children left to right
    (``children``: inner node -> its children; any other id is a leaf). An explicit stack,
    so the depth of the tree is not bounded by Python's recursion limit. O(size)."""
    out: list[int] = []
    stack = [node]
    while stack:
        x = stack.pop()
        out.append(x)
        stack.extend(reversed(children.get(x, ())))
    return out


def _leaves(children: Mapping[int, tuple[int, ...]], node: int) -> list[int]:
    """The leaves of ``node``'s subtree left to right (``node`` itself when a leaf). O(size)."""
    return [x for x in _preorder(children, node) if x not in children]


def _combine(relation: str, kid_plans: Sequence[Sequence[tuple[int, ...]]]) -> list[tuple[int, ...]]:
    """The plans of a node from its children's: concatenated in order for ``s``, in every
    order for ``i``/``p`` (permutations of the children, lexicographic); within an order,
    every combination of the children's plans (``itertools.product`` order)."""
    orders = permutations(range(len(kid_plans))) if relation in ("i", "p") else [tuple(range(len(kid_plans)))]
    return [
        tuple(a for part in combo for a in part)
        for order in orders
        for combo in product(*(kid_plans[k] for k in order))
    ]


# ---------------------------------------------------------------- the model
#: The digits of an action id in a nested model: ASCII only ("²" passed str.isdigit() and
#: failed int(); int() read the Arabic-Indic "٣" as 3).
_DIGITS = frozenset("0123456789")


def _check_actions(actions: object) -> None:
    """Raises unless ``actions`` is a mapping of ids to :class:`Action` values with that id
    (an action's id was not compared with its key, so a mismatch went unnoticed)."""
    if not isinstance(actions, Mapping):
        raise InvalidArgumentError(f"actions: expected a dict of action id -> hrc.planning.Action, got "
                                   f"{type(actions).__name__}")
    for a, x in actions.items():
        if not isinstance(x, Action):
            raise InvalidArgumentError(
                f"actions[{a!r}]: expected an Action, got {type(x).__name__}"
            )
        if _action_id(a) != _action_id(x.id):
            raise InvalidArgumentError(
                f"actions[{a!r}] is Action {x.id!r}: expected each action under its own id"
            )


def _check_tree(actions: Mapping[int, Action], table: Sequence[Entry], root: int) -> dict[int, int]:
    """Raises unless ``table`` is a tree over ``actions`` rooted at ``root``: rows that are
    :class:`Entry` with integer ids and a tuple (or list) of integer children (ids by
    :func:`_action_id`'s rule), known relations and children, no node under two parents (an
    action used twice), every action reached once from the root. Iterative, so a table with
    a cycle is an error, not a RecursionError. Returns the parent of every child (the
    model's ``_parent``). The kinds are checked in the loops that visit each row and child
    anyway (the common case, an int, in one test)."""
    rows = {}
    for e in table:
        if type(e) is not Entry:
            instance(e, Entry, f"table[{_row(table, e)}]", "an hrc.planning.Entry(id, relation, children)")
        if type(e.id) is not int and _action_id(e.id) is None:  # a bool, text, 2.5, None, a list
            raise InvalidArgumentError(f"table[{_row(table, e)}].id: expected an integer (the meta-action's "
                                       f"id), got {e.id!r:.40} ({type(e.id).__name__})")
        kids = e.children
        if type(kids) is not tuple and not isinstance(kids, (tuple, list)):
            raise InvalidArgumentError(f"table[{_row(table, e)}].children: expected a tuple of action or "
                                       f"entry ids, got {kids!r:.40} ({type(kids).__name__})")
        if e.relation not in RELATIONS:
            raise InvalidArgumentError(f"table entry {e.id}: relation {e.relation!r}; expected one of {RELATIONS}")
        if e.id in rows or e.id in actions:
            raise InvalidArgumentError(f"table entry {e.id}: the id is used twice (by another entry or an action)")
        if not kids:
            raise InvalidArgumentError(f"table entry {e.id} has no children")
        rows[e.id] = kids
    parent: dict[int, int] = {}
    for node, kids in rows.items():
        for c in kids:
            if type(c) is not int and _action_id(c) is None:
                raise InvalidArgumentError(
                    f"table[{list(rows).index(node)}].children: expected integer action or entry ids, got "
                    f"{c!r:.40} ({type(c).__name__}) at index {_row(kids, c)}")
            if c not in rows and c not in actions:
                raise UnknownNameError(f"table entry {node}: child {c} is neither an action nor an entry")
            if c in parent:
                where = f"twice in entry {node}" if parent[c] == node else f"in entries {parent[c]} and {node}"
                raise InvalidArgumentError(f"node {c} occurs {where}: each action occurs once in a task model")
            parent[c] = node
    if root not in rows and root not in actions:
        raise UnknownNameError(f"root {root} is neither an action nor a table entry")
    if root in parent:
        raise InvalidArgumentError(f"root {root} is a child of {parent[root]}: the table has a cycle")
    seen, stack = set(), [root]
    while stack:
        node = stack.pop()
        seen.add(node)
        stack.extend(rows.get(node, ()))
    missing = sorted(set(actions) - seen)
    if missing or len(seen) != len(rows) + len(actions):
        raise InvalidArgumentError(
            f"the table does not reach every action from root {root} exactly once (unreached "
            f"actions {missing}; a cycle or a detached entry)"
        )
    return parent


def _row(xs: Sequence[Any], x: Any) -> int:
    """The index of the object ``x`` in ``xs`` (for a message: the loops do not count)."""
    return next(k for k, y in enumerate(xs) if y is x)


def _check_arguments(actions: object, table: object, root: object, fallbacks: object) -> None:
    """Raises unless the :class:`TaskModel` constructor's arguments are of the right kind
    (``None`` for each failed as an AttributeError or TypeError deep inside, a bool root was
    read as action 1); the rows are checked by :func:`_check_tree`, the actions by
    :func:`_check_actions`."""
    _check_actions(actions)
    if not actions:
        raise EmptyInputError("actions is empty: expected the actions of the model")
    if not isinstance(table, (list, tuple)):
        raise InvalidArgumentError(f"table: expected a list of hrc.planning.Entry rows, got {type(table).__name__}")
    if type(root) is not int and _action_id(root) is None:
        raise InvalidArgumentError(f"root: expected the integer id of the root node (an entry or an action), "
                                   f"got {root!r:.40} ({type(root).__name__})")
    count(fallbacks, "fallbacks")


@dataclass
class TaskModel:
    """A sequential/parallel task model (§6.2): the table ``T`` and the actions.

    Build it with :meth:`from_demonstrations` (Algorithm 4) or :meth:`from_nested`, or
    directly from a table written by hand: ``TaskModel(actions, table, root)``.

    Attributes
    ----------
    actions
        Action id -> :class:`Action` (a dict or another mapping, not empty), each under its
        own id.
    table
        The rows of ``T``, a list (or tuple) of :class:`Entry`: meta-action id, relation
        's'/'i'/'p', children ids (a tuple or list of action and entry ids). Ids follow the
        rule of the actions' (integers, or numbers equal to one such as 2.0, see
        :func:`_action_id`), kept as given; the table must be a tree over the actions.
    root
        The id of the root node (an entry, or the single action when there is one).
    fallbacks
        How many independent nodes came from the stall fallback (0 for a run of Algorithm 4
        proper; see the module docstring): an integer >= 0.

    Raises
    ------
    hrc.InvalidArgumentError
        ``actions`` not a mapping of ids to :class:`Action` under their own id; ``table``
        not a list of :class:`Entry`, an entry's id or a child id not an integer (a bool,
        text, 2.5, None), its children not a tuple or list, an unknown relation, an entry
        without children; ``root`` not an integer id; ``fallbacks`` not an integer >= 0;
        a table that is not a tree reaching every action once from ``root``.
    hrc.EmptyInputError
        ``actions`` empty.
    hrc.UnknownNameError
        A child or ``root`` that is neither an action nor an entry.
    """

    actions: dict[int, Action]
    table: list[Entry]
    root: int
    fallbacks: int = 0
    _children: dict[int, tuple[int, ...]] = field(init=False, repr=False)
    _relation: dict[int, str] = field(init=False, repr=False)
    _parent: dict[int, int] = field(init=False, repr=False)
    _order: list[int] = field(init=False, repr=False)
    _position: dict[int, int] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _check_arguments(self.actions, self.table, self.root, self.fallbacks)
        # {c: e.id for e in table for c in e.children}, as the tree check built it
        self._parent = _check_tree(self.actions, self.table, self.root)
        self._children = {e.id: e.children for e in self.table}
        self._relation = {e.id: e.relation for e in self.table}
        self._order = sorted(self.actions)
        # An action's index in the indicators, in O(1): req() looks up every earlier sibling,
        # which with a list search was O(m^2) per call on a long sequential node.
        self._position = {a: i for i, a in enumerate(self._order)}

    # ---- construction
    @classmethod
    def from_demonstrations(
        cls,
        sequences: Sequence[Sequence[int]],
        objects: Union[Mapping[int, str], Mapping[int, Action], None] = None,
    ) -> "TaskModel":
        """Learn the model from demonstrations by Algorithm 4.

        Parameters
        ----------
        sequences
            Demonstrations: lists of integer action ids, all of the same length and actions.
        objects
            Action id -> its object of interaction (str), or -> :class:`Action` (object and
            durations). None (default): every action its own object (then every independent
            node is parallel). Actions made from a str have no motion and times of 1 s.

        Returns
        -------
        TaskModel
            The learned model; :attr:`fallbacks` counts the stall fallbacks used.

        Raises
        ------
        hrc.HrcError
            See :func:`learn_table`; ``objects`` neither a mapping nor None, or a value
            neither a str nor an :class:`Action` (InvalidArgumentError).
        """
        seqs = _validate(sequences)
        if objects is None:
            objects = {a: f"object {a}" for a in seqs[0]}
        elif not isinstance(objects, Mapping):
            raise InvalidArgumentError(f"objects: expected a dict of action id -> object (str) or Action, "
                                       f"or None, got {type(objects).__name__}")
        actions: dict[int, Action] = {}
        for a in seqs[0]:
            if a not in objects:
                raise UnknownNameError(
                    f"action {a} has no entry in `objects`; expected every action id of the "
                    f"demonstrations (known: {sorted(objects)})"
                )
            v = objects[a]
            if not isinstance(v, (Action, str)):
                raise InvalidArgumentError(f"objects[{a}]: expected a str (the object of interaction) or an "
                                           f"hrc.planning.Action, got {v!r:.40} ({type(v).__name__})")
            actions[a] = v if isinstance(v, Action) else Action(a, "", v)
        table, root, fallbacks = _learn_table(seqs, {a: actions[a].object for a in actions}, None)
        return cls(actions, table, root, fallbacks)

    @classmethod
    def from_nested(cls, nested: str, actions: Mapping[int, Action]) -> "TaskModel":
        """The model written as a nested string such as ``i(s(1,2),p(3,4))`` (ground truth).

        Spaces are ignored; an action id is written in the ASCII digits 0-9 (any other
        character, such as "²" or "٣", is a malformed string at its position). ``actions``
        maps each id to its :class:`Action`. Entries are numbered from ``max(actions) + 1``
        in the order their ``)`` closes them. Read left to right with an explicit stack of
        the open nodes, so at any depth (it was a recursion, one call per level: an
        InvalidArgumentError beyond ~990 levels, for strings :meth:`nested` writes).

        Parameters
        ----------
        nested
            The model, e.g. ``"i(s(1,2),p(3,4))"``: ``s``/``i``/``p`` nodes and action ids, every
            action of ``actions`` exactly once.
        actions
            Action id -> :class:`Action` (not empty), each under its own id.

        Returns
        -------
        TaskModel
            The model, with ``fallbacks`` 0.

        Raises
        ------
        hrc.EmptyInputError
            ``actions`` is empty.
        hrc.UnknownNameError
            An action id not in ``actions``.
        hrc.InvalidArgumentError
            A malformed string (naming the position), unbalanced parentheses, trailing text,
            not every action used exactly once, ``actions`` not a mapping, or an ``actions``
            value that is not an Action with its key as id.
        hrc.ShapeError
            ``nested`` is not a str.
        """
        if not isinstance(nested, str):
            raise ShapeError(f"nested: expected a str such as 'i(s(1,2),p(3,4))', got {type(nested).__name__}")
        _check_actions(actions)
        if not actions:
            raise EmptyInputError("actions is empty: expected the actions the nested model uses")
        table: list[Entry] = []
        next_id = max(actions) + 1
        nested = nested.replace(" ", "")
        pos = 0
        # The open nodes, outermost first: (relation, the children read so far).
        open_nodes: list[tuple[str, list[int]]] = []
        try:
            while True:
                # A term starts at pos: an action id, or a relation and "(" (then its first child).
                if nested[pos] in _DIGITS:
                    k = pos
                    while pos < len(nested) and nested[pos] in _DIGITS:
                        pos += 1
                    node = int(nested[k:pos])
                    if node not in actions:
                        raise UnknownNameError(f"action {node} in {nested!r} is not in `actions`")
                else:
                    rel = nested[pos]
                    if rel not in RELATIONS or nested[pos + 1] != "(":
                        raise InvalidArgumentError(f"bad nested model {nested!r} at {pos}")
                    pos += 2
                    open_nodes.append((rel, []))
                    continue
                # A term ended: it is a child of the innermost open node, which either goes on
                # (",": the next term) or closes (")": itself a term that ended).
                while open_nodes:
                    rel, kids = open_nodes[-1]
                    kids.append(node)
                    if nested[pos] == ",":
                        pos += 1
                        break
                    if nested[pos] != ")":
                        raise InvalidArgumentError(f"bad nested model {nested!r} at {pos}: expected ',' or ')'")
                    pos += 1
                    open_nodes.pop()
                    table.append(Entry(next_id, rel, tuple(kids)))
                    node = next_id
                    next_id += 1
                else:
                    break
        except IndexError:
            raise InvalidArgumentError(f"bad nested model {nested!r}: unbalanced parentheses") from None
        root = node
        if pos != len(nested):
            raise InvalidArgumentError(f"bad nested model {nested!r}: trailing text at {pos}")
        if sorted(set(a for e in table for a in e.children if a in actions) | ({root} & set(actions))) != sorted(actions):
            raise InvalidArgumentError(f"nested model {nested!r} must use every action of `actions` exactly once")
        return cls(dict(actions), table, root)

    # ---- structure
    def _node(self, node: Any, what: str) -> None:
        """Raises unless ``node`` is a node of the model, an action or a table entry (the
        structure methods answered for any id as for an action: relation(99) was 'a',
        plans(99) [(99,)]). A bool is a ShapeError, as in :meth:`_as_list`."""
        if type(node) is int and (node in self._children or node in self.actions):
            return  # the common case, first
        reject_bool(node, what, "a node id (an action or a table entry)")
        try:
            if node in self._children or node in self.actions:
                return
        except TypeError:  # unhashable
            pass
        raise UnknownNameError(
            f"{what}: unknown node {node!r:.40}; expected an action id (one of "
            f"{len(self._order)}, {self._order[0]}..{self._order[-1]}) or a table entry id"
            + (f" ({min(self._children)}..{max(self._children)})" if self._children else "")
        )

    # is_atom, relation, children: an int node answered first, checked by the lookups
    # themselves (walks call them once per node); anything else through _node.
    def is_atom(self, node: int) -> bool:
        """Whether ``node`` is an atomic action (not a table entry).

        Parameters
        ----------
        node
            An action id or a table entry id (an integer, or a number equal to one).

        Returns
        -------
        bool
            True for an action, False for an entry.

        Raises
        ------
        hrc.UnknownNameError
            ``node`` neither an action nor an entry of the model (an unhashable value too).
        hrc.ShapeError
            ``node`` a bool.
        """
        if type(node) is int:
            if node in self._children:
                return False
            if node in self.actions:
                return True
        self._node(node, "TaskModel.is_atom")
        return node not in self._children

    def relation(self, node: int) -> str:
        """The relation of a node: ``'s'``, ``'i'`` or ``'p'`` for an entry, ``'a'`` for an action.

        Parameters
        ----------
        node
            An action or table entry id.

        Returns
        -------
        str
            One of ``'s'``, ``'i'``, ``'p'``, ``'a'``.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError
            As :meth:`is_atom`.
        """
        if type(node) is int:
            r = self._relation.get(node)
            if r is not None:
                return r
            if node in self.actions:
                return "a"
        self._node(node, "TaskModel.relation")
        return self._relation.get(node, "a")

    def children(self, node: int) -> tuple[int, ...]:
        """The children of a node, as its table entry lists them.

        Parameters
        ----------
        node
            An action or table entry id.

        Returns
        -------
        tuple of int
            The entry's children in table order (the order of execution for ``'s'``; not
            the display order of :meth:`nested`); ``()`` for an action.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError
            As :meth:`is_atom`.
        """
        if type(node) is int:
            kids = self._children.get(node)
            if kids is not None:
                return kids
            if node in self.actions:
                return ()
        self._node(node, "TaskModel.children")
        return self._children.get(node, ())

    def parent(self, node: int) -> Optional[int]:
        """The entry holding ``node``.

        Parameters
        ----------
        node
            An action or table entry id.

        Returns
        -------
        int or None
            The id of the entry whose children include ``node``; None for the root.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError
            As :meth:`is_atom`.
        """
        self._node(node, "TaskModel.parent")
        return self._parent.get(node)

    def atoms(self, node: int) -> list[int]:
        """The atomic actions a node represents (``retrieveAtomicActions``), in tree order.
        O(size of the subtree), without recursion (it was one call per level: RecursionError
        ~500 levels deep).

        Parameters
        ----------
        node
            An action or table entry id.

        Returns
        -------
        list of int
            The action ids of the subtree, left to right in table order; ``[node]`` for an
            action.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError
            As :meth:`is_atom`.
        """
        self._node(node, "TaskModel.atoms")
        return _leaves(self._children, node)

    def _canonical(self, node: int, low: Optional[Mapping[int, int]] = None) -> list[int]:
        """Children in display order: sequential as is, i/p by their smallest action id
        (from ``low``, :meth:`_lowest` of a subtree holding ``node``, if given; else found
        in the children's subtrees)."""
        kids = list(self.children(node))
        if self.relation(node) in ("i", "p"):
            kids.sort(key=(lambda c: min(self.atoms(c))) if low is None else low.__getitem__)
        return kids

    def _lowest(self, node: int) -> dict[int, int]:
        """Every node of ``node``'s subtree -> its smallest action id, bottom-up in O(size):
        the sort keys of :meth:`_canonical` for the whole subtree (finding each in the
        child's subtree made a walk O(m·depth))."""
        low: dict[int, int] = {}
        for x in reversed(_preorder(self._children, node)):  # children before their parent
            kids = self._children.get(x)
            low[x] = x if kids is None else min(low[c] for c in kids)
        return low

    def nested(self, node: Optional[int] = None) -> str:
        """The model as a nested string of relations and action ids, e.g. ``i(s(1,2),p(3,4))``.

        Written in one pre-order walk with an explicit stack, O(size of the subtree) (it was
        a recursion, RecursionError, also from ``repr``, ~330 levels deep; then built
        bottom-up, each node's text copying its children's and each i/p node finding its
        children's smallest actions in their subtrees, O(m·depth)). :meth:`from_nested`
        reads it back at any depth.

        Parameters
        ----------
        node
            The node to write (an action or table entry id); None (default): the root.

        Returns
        -------
        str
            No spaces; the children of ``i``/``p`` nodes ordered by their smallest action id,
            those of ``s`` nodes in execution order; an integral id such as 2.0 written ``2``.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError
            As :meth:`is_atom`.
        """
        node = self.root if node is None else node
        self._node(node, "TaskModel.nested")
        low = self._lowest(node)
        out: list[str] = []
        # Nodes to write; _TEXT on top means the entry below it is text to write as is.
        stack: list[Any] = [node]
        while stack:
            x = stack.pop()
            if x is _TEXT:
                out.append(stack.pop())
            elif self.is_atom(x):
                out.append(str(x if type(x) is int else _action_id(x)))  # 2.0 is written 2
            else:
                out.append(f"{self.relation(x)}(")
                stack += [")", _TEXT]
                kids = self._canonical(x, low)
                for k in range(len(kids) - 1, 0, -1):
                    stack += [kids[k], ",", _TEXT]
                stack.append(kids[0])
        return "".join(out)

    def tree(self, format: str = "text") -> str:
        """The model drawn as indented text (``format="text"``) or Graphviz dot (``"dot"``).
        O(size of the text): the children's order comes from :meth:`_lowest`.

        Parameters
        ----------
        format
            ``"text"`` (default): one line per node, box-drawing branches, an action as
            ``"id name"``, an entry as ``"[id] relation"``. ``"dot"``: a ``digraph`` with
            boxed actions and the edges of sequential nodes in red.

        Returns
        -------
        str
            The drawing, one line per node (text) or statement (dot), without a
            trailing newline.

        Raises
        ------
        hrc.UnknownNameError
            Any other ``format``.
        """
        names = {"s": "sequential ->", "i": "independent ⊥", "p": "parallel ||"}
        if format == "text":
            low = self._lowest(self.root)
            lines: list[str] = []
            # Pre-order with an explicit stack (a recursion failed ~1000 levels deep): each
            # entry is a node, the prefix of its line, whether it is the last child, the root.
            stack = [(self.root, "", True, True)]
            while stack:
                node, prefix, last, top = stack.pop()
                label = (
                    f"{node} {self.actions[node].name}".rstrip()
                    if self.is_atom(node)
                    else f"[{node}] {names[self.relation(node)]}"
                )
                lines.append(label if top else prefix + ("└─ " if last else "├─ ") + label)
                kids = self._canonical(node, low)
                ext = "" if top else prefix + ("   " if last else "│  ")
                stack.extend((c, ext, n == len(kids) - 1, False) for n, c in reversed(list(enumerate(kids))))
            return "\n".join(lines)
        if format == "dot":
            low = self._lowest(self.root)
            out = ["digraph task {", "  node [fontname=Helvetica];"]
            todo = [self.root]
            while todo:
                node = todo.pop()
                if self.is_atom(node):
                    out.append(f'  n{node} [shape=box, label="{node}: {self.actions[node].name}"];')
                else:
                    out.append(f'  n{node} [shape=ellipse, label="{names[self.relation(node)]}"];')
                    for c in self._canonical(node, low):
                        style = "red" if self.relation(node) == "s" else "black"
                        out.append(f"  n{node} -> n{c} [color={style}];")
                        todo.append(c)
            out.append("}")
            return "\n".join(out)
        raise UnknownNameError(f"unknown tree format '{format}'; expected one of: text, dot")

    # ---- execution indicators (§6.2)
    def _index(self, a: int) -> int:
        try:
            return self._position[a]
        except (KeyError, TypeError):  # TypeError: an unhashable a, which list.index compared
            raise UnknownNameError(
                f"unknown action {a}; expected one of: {self._order}"
            ) from None

    def _as_list(self, x: Any, what: str) -> list[int]:
        """An action id or an iterable of them as a list of ints, by the rule of the
        demonstrations (:func:`_action_id`): integers, numpy integers and integral numbers
        such as 2.0 (read as 2). Anything else is a ShapeError naming ``what``: a bool,
        alone or among them (``int(True)`` is 1, so a flag passed by mistake was read as
        action 1), text (the string "12" was actions 1 and 2), a non-integral number (2.5
        was truncated to action 2), NaN, inf. Ids not in the model: see :meth:`_index`."""
        if type(x) is int:  # the common case, first (enabled() and req() are hot)
            return [x]
        expected = "an integer action id or a sequence of them"
        reject_bool(x, what, expected)
        if isinstance(x, (str, bytes, bytearray)):
            raise ShapeError(f"{what}: expected {expected}, got text {x!r:.40}; text is not read as action ids")
        one = _action_id(x)
        if one is not None:
            return [one]
        try:
            xs = list(x)
        except TypeError:  # not iterable: 2.5, None, a 0-d float array...
            raise ShapeError(f"{what}: expected {expected}, got {x!r:.40} ({type(x).__name__})") from None
        out = []
        for k, a in enumerate(xs):
            v = a if type(a) is int else _action_id(a)
            if v is None:
                reject_bool(xs, what, expected)  # a bool anywhere: that message, as before
                raise ShapeError(
                    f"{what}: expected {expected}, got {a!r:.40} ({type(a).__name__}) at index {k}"
                    + ("; text is not read as action ids" if isinstance(a, (str, bytes, bytearray)) else "")
                )
            out.append(v)
        return out

    def prod(self, x: Union[int, Sequence[int]]) -> np.ndarray:
        """Resulting execution indicator of an action or sequence: its own actions executed
        (effects are additive, prod(abc) = prod(a)+prod(b)+prod(c)); shape (m,), 0/1, in
        ascending action-id order.

        Parameters
        ----------
        x
            An action id or a sequence (any iterable) of them, by the rule of
            :func:`_action_id` (2.0 is action 2).

        Returns
        -------
        numpy.ndarray
            (m,) uint8, 1 at the actions of ``x`` (a repeated action counts once).

        Raises
        ------
        hrc.ShapeError
            ``x`` or an element of it not an action id: a bool, text, 2.5, NaN, inf, None.
        hrc.UnknownNameError
            An action id the model does not have (an entry id too: indicators are over
            actions).
        """
        v = np.zeros(len(self._order), dtype=np.uint8)
        for a in self._as_list(x, "TaskModel.prod"):
            v[self._index(a)] = 1
        return v

    def req(self, x: Union[int, Sequence[int]]) -> np.ndarray:
        """Requisite execution indicator: the actions that must be done before (every earlier
        sibling of a sequential ancestor); for a sequence, the union over its actions.

        Parameters
        ----------
        x
            An action id or a sequence of them, as for :meth:`prod`.

        Returns
        -------
        numpy.ndarray
            (m,) uint8 in ascending action-id order, 1 at the requisite actions.

        Raises
        ------
        hrc.ShapeError, hrc.UnknownNameError
            As :meth:`prod`.
        """
        v = np.zeros(len(self._order), dtype=np.uint8)
        for a in self._as_list(x, "TaskModel.req"):
            self._index(a)
            node = a
            # The tables, not parent()/relation()/children()/atoms(): the nodes are known.
            while (p := self._parent.get(node)) is not None:
                if self._relation[p] == "s":
                    kids = self._children[p]
                    for c in kids[: kids.index(node)]:
                        for b in _leaves(self._children, c):
                            v[self._position[b]] = 1
                node = p
        return v

    def depends(self, a: Union[int, Sequence[int]], b: Union[int, Sequence[int]]) -> bool:
        """``a ⊥̸ b``: ``req(a) ∧ prod(b) = prod(b)`` (§6.2).

        Parameters
        ----------
        a, b
            Action ids or sequences of them, as for :meth:`prod`.

        Returns
        -------
        bool
            True when every action of ``b`` is requisite to ``a`` (an empty ``b`` too).

        Raises
        ------
        hrc.ShapeError, hrc.UnknownNameError
            As :meth:`prod`.
        """
        pb = self.prod(b)
        return bool(np.array_equal(self.req(a) & pb, pb))

    def independent(self, a: Union[int, Sequence[int]], b: Union[int, Sequence[int]]) -> bool:
        """``a ⊥ b``: ``req(a) ∧ prod(b) = 0`` and ``req(b) ∧ prod(a) = 0`` (§6.2).

        Parameters
        ----------
        a, b
            Action ids or sequences of them, as for :meth:`prod`.

        Returns
        -------
        bool
            True when neither requires an action of the other.

        Raises
        ------
        hrc.ShapeError, hrc.UnknownNameError
            As :meth:`prod`.
        """
        return not (self.req(a) & self.prod(b)).any() and not (self.req(b) & self.prod(a)).any()

    def parallel(self, a: Union[int, Sequence[int]], b: Union[int, Sequence[int]]) -> bool:
        """``a ∥ b``: independent and sharing no object of interaction (§6.2).

        Parameters
        ----------
        a, b
            Action ids or sequences of them, as for :meth:`prod`.

        Returns
        -------
        bool
            :meth:`independent` and no :attr:`Action.object` of ``a`` equal to one of ``b``.

        Raises
        ------
        hrc.ShapeError, hrc.UnknownNameError
            As :meth:`prod`.
        """
        xa, xb = self._as_list(a, "TaskModel.parallel"), self._as_list(b, "TaskModel.parallel")
        for x in (*xa, *xb):  # an unknown id: the UnknownNameError of prod/req (was a KeyError)
            self._index(x)
        oa = {self.actions[x].object for x in xa}
        ob = {self.actions[x].object for x in xb}
        return self.independent(a, b) and not (oa & ob)

    def enabled(self, a: int, done: Iterable[int]) -> bool:
        """Whether every requisite action of ``a`` is executed: ``req(a) ∧ s = req(a)`` (§6.2).

        Parameters
        ----------
        a
            An action id or a sequence of them, as for :meth:`prod`.
        done
            The executed actions (the execution indicator ``s``): an action id or any
            iterable of them (a list, a set, a numpy array); empty is nothing done.

        Returns
        -------
        bool
            True when :meth:`req` of ``a`` is within ``done``.

        Raises
        ------
        hrc.ShapeError, hrc.UnknownNameError
            ``a`` or ``done`` as in :meth:`prod`.
        """
        # done: any iterable of ids (a numpy array was "truth value ... ambiguous"), read as
        # prod reads them; empty is nothing done.
        d = np.zeros(len(self._order), dtype=np.uint8)
        for b in self._as_list(done, "TaskModel.enabled done"):
            d[self._index(b)] = 1
        r = self.req(a)
        return bool(np.array_equal(r & d, r))

    def plans(self, node: Optional[int] = None) -> list[tuple[int, ...]]:
        """Every action sequence the model allows (sequential actions uninterrupted, §6.4.1).

        All are listed: a sequential node's plans are the combinations of its children's, an
        independent or parallel node's also in every order of its children, so ``n`` parallel
        actions have ``n!`` plans (3.6 million for 10); order of the list: see
        :func:`_combine`. Time and memory: the plans of every node, each built from its
        children's and dropped once its parent's are (at least the output; O(m^2) for a
        chain of m nested sequential nodes, one plan). Bottom-up with an explicit stack: it
        was a recursion, RecursionError ~500 levels deep.

        Parameters
        ----------
        node
            The subtree to expand (an action or table entry id); None (default): the root.

        Returns
        -------
        list of tuple of int
            Every plan of the subtree, each a tuple of action ids; ``[(node,)]`` for an
            action.

        Raises
        ------
        hrc.UnknownNameError, hrc.ShapeError
            As :meth:`is_atom`.
        """
        node = self.root if node is None else node
        self._node(node, "TaskModel.plans")
        built: dict[int, list[tuple[int, ...]]] = {}
        for x in reversed(_preorder(self._children, node)):  # children before their parent
            if self.is_atom(x):
                built[x] = [(x,)]
            else:
                built[x] = _combine(self.relation(x), [built.pop(c) for c in self._children[x]])
        return built[node]

    def __repr__(self) -> str:
        return f"TaskModel({self.nested()})"


def require_model(model: object, what: str = "model") -> TaskModel:
    """``model`` if it is a :class:`TaskModel`; otherwise an InvalidArgumentError naming
    ``what`` (the planners read ``model.actions`` first, which failed as an AttributeError).
    """
    return instance(model, TaskModel, what)
