"""Algorithm 4 and the sequential/parallel task model (§6.2, §6.4)."""

from __future__ import annotations

from itertools import permutations

import numpy as np
import pytest

import hrc
from hrc.planning.task_model import Action, Entry, TaskModel, find_lcs
from hrc.planning.tasks import (
    DESKTOP_NESTED,
    SCENARIOS,
    demonstrations,
    desktop_actions,
    desktop_model,
)
from _task_trees import deep_nesting


def brute_lcs_len(seqs) -> int:
    first = seqs[0]
    best = 0
    for i in range(len(first)):
        for j in range(i + 1, len(first) + 1):
            w = tuple(first[i:j])
            if all(any(tuple(s[k : k + len(w)]) == w for k in range(len(s))) for s in seqs):
                best = max(best, len(w))
    return best


def test_find_lcs_matches_brute_force() -> None:
    rng = np.random.default_rng(3)
    for _ in range(200):
        m = int(rng.integers(1, 9))
        n = int(rng.integers(1, 4))
        seqs = [tuple(rng.integers(0, 4, m).tolist()) for _ in range(n)]
        psi = find_lcs(seqs)
        assert len(psi) == brute_lcs_len(seqs)
        assert all(any(s[k : k + len(psi)] == psi for k in range(len(s) - len(psi) + 1)) for s in seqs)


def test_find_lcs_distinct_fast_path_matches_brute_force() -> None:
    rng = np.random.default_rng(8)
    for _ in range(300):
        m = int(rng.integers(1, 9))
        n = int(rng.integers(1, 5))
        base = np.arange(m)
        seqs = []
        for _ in range(n):
            s = base.copy()
            # Swap a few blocks so that long common runs exist.
            for _ in range(int(rng.integers(0, 3))):
                i, j = sorted(rng.integers(0, m, 2).tolist())
                s[i : j + 1] = s[i : j + 1][::-1] if rng.random() < 0.5 else np.roll(s[i : j + 1], 1)
            seqs.append(tuple(s.tolist()))
        psi = find_lcs(seqs)
        assert len(psi) == brute_lcs_len(seqs)
        assert all(any(s[k : k + len(psi)] == psi for k in range(len(s) - len(psi) + 1)) for s in seqs)



@pytest.mark.parametrize("bad, msg", [
    pytest.param("abc", r"seqs: expected a list of action sequences .*got str", id="str"),
    pytest.param(None, r"seqs: expected a list of action sequences .*got NoneType", id="none"),
    pytest.param([[1, 2], None], r"seqs\[1\]: expected a sequence of integer action ids, got NoneType", id="none-entry"),
    pytest.param([[1, 2], "12"], r"seqs\[1\]: expected a sequence of integer action ids, got str", id="text-entry"),
    pytest.param([[1.5, 2], [1, 2]], r"seqs\[0\]: action ids must be integers, got \[1.5, 2\]", id="non-integral"),
    pytest.param([[1, True]], r"seqs\[0\]: expected integer action ids, got bool True", id="bool"),
    pytest.param([[1, np.nan]], r"seqs\[0\]: action ids must be integers", id="nan"),
])
def test_find_lcs_refuses_what_is_not_action_ids(bad, msg) -> None:
    """find_lcs("abc") compared the letters and returned (), None raised Python's TypeError,
    [1.5, 2] and [1, 2] had the common run (2,): the one rule for action ids now applies."""
    with pytest.raises(hrc.ShapeError, match=msg):
        find_lcs(bad)


def test_find_lcs_reads_integral_numbers_as_ids() -> None:
    """Numpy integers and integral floats (label arrays) are the ids they equal; the answer is
    the one for plain ints, as ints."""
    seqs = [[3, 1, 2, 4], [1, 2, 4, 3], [4, 1, 2, 3]]
    want = find_lcs(seqs)
    assert want == (1, 2) and find_lcs([]) == () and find_lcs([[], [1]]) == ()
    for conv in (np.array, lambda s: np.asarray(s, dtype=float), lambda s: tuple(np.int32(v) for v in s)):
        got = find_lcs([conv(s) for s in seqs])
        assert got == want and all(type(v) is int for v in got)


def test_desktop_model_exactly() -> None:
    """Fig. 6.2/6.4: the model learned from every plan of the desktop assembly."""
    demos = demonstrations(desktop_model())
    assert len(demos) == 12  # 3! orders of the motherboard x 2 orders at the root
    model = hrc.TaskModel.from_demonstrations(demos, objects=desktop_actions())
    assert model.nested() == DESKTOP_NESTED == "i(s(p(s(1,2),s(3,4),s(5,6)),7),s(8,9))"
    assert model.fallbacks == 0
    rel = {e.relation for e in model.table}
    assert rel == {"s", "i", "p"}
    # T table: four sequential pairs, the motherboard parallel node, the main body, the root.
    pairs = sorted(tuple(e.children) for e in model.table if e.relation == "s" and len(e.children) == 2
                   and all(c <= 9 for c in e.children))
    assert pairs == [(1, 2), (3, 4), (5, 6), (8, 9)]
    assert model.relation(model.root) == "i"
    assert set(model.plans()) == set(demos)
    # Objects as plain strings work too.
    m2 = hrc.TaskModel.from_demonstrations(demos, objects={a: x.object for a, x in desktop_actions().items()})
    assert m2.nested() == DESKTOP_NESTED


def test_two_demonstrations_are_enough() -> None:
    """§6.4.4: two specific plans (every independent node reversed) recover the model."""
    demos = [[1, 2, 3, 4, 5, 6, 7, 8, 9], [8, 9, 5, 6, 3, 4, 1, 2, 7]]
    model = TaskModel.from_demonstrations(demos, objects=desktop_actions())
    assert model.nested() == DESKTOP_NESTED
    assert model.fallbacks == 0


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_scenario_models_recovered(name: str) -> None:
    truth = SCENARIOS[name]()
    model = TaskModel.from_demonstrations(demonstrations(truth), objects=truth.actions)
    assert model.nested() == truth.nested()


def random_tree(rng: np.random.Generator, atoms: list[int], depth: int = 0) -> str:
    if len(atoms) == 1:
        return str(atoms[0])
    k = int(rng.integers(2, min(3, len(atoms)) + 1))
    cuts = sorted(rng.choice(np.arange(1, len(atoms)), size=k - 1, replace=False).tolist())
    parts = [atoms[a:b] for a, b in zip([0, *cuts], [*cuts, len(atoms)])]
    # Relations alternate with depth, as in every model of the book: a sequential child of a
    # sequential node is the same constraint flattened, and an independent node directly
    # under an independent node (its children kept contiguous) is not identifiable from
    # plans by Theorem 1, which sees one independent node.
    rel = "s" if depth % 2 == 0 else "i"
    kids = [random_tree(rng, p, depth + 1) for p in parts]
    return f"{rel}({','.join(kids)})"


def test_random_models_plan_sets_are_recovered() -> None:
    """Oracle: the learned model allows exactly the demonstrated plans (complete sets)."""
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(60):
        m = int(rng.integers(2, 8))
        atoms = rng.permutation(np.arange(1, m + 1)).tolist()
        nested = random_tree(rng, atoms, depth=int(rng.integers(2)))
        acts = {a: Action(a, "do", f"obj{a}") for a in atoms}
        truth = TaskModel.from_nested(nested, acts)
        demos = truth.plans()
        if len(demos) > 400:
            continue
        learned = TaskModel.from_demonstrations(demos, objects=acts)
        assert set(learned.plans()) == set(demos), (nested, learned.nested())
        checked += 1
    assert checked > 30


def test_incomplete_demonstrations_stay_sound() -> None:
    """Every retained demonstration is a plan of the learned model; the learned plans lie
    within the ground truth's when the fallback is not used."""
    truth = desktop_model()
    demos = demonstrations(truth)
    rng = np.random.default_rng(5)
    for frac in (0.3, 0.5):
        for _ in range(20):
            keep = rng.choice(len(demos), size=len(demos) - round(frac * len(demos)), replace=False)
            sub = [demos[k] for k in sorted(keep)]
            model = TaskModel.from_demonstrations(sub, objects=truth.actions)
            assert set(sub) <= set(model.plans())


def test_req_prod_and_relations_against_plans() -> None:
    """§6.2: a depends on b iff b precedes a in every plan; a ⊥ b iff both orders occur."""
    model = desktop_model()
    plans = model.plans()
    acts = sorted(model.actions)
    for a, b in permutations(acts, 2):
        before = [p.index(b) < p.index(a) for p in plans]
        assert model.depends(a, b) == all(before), (a, b)
        assert model.independent(a, b) == (any(before) and not all(before)), (a, b)
    assert model.parallel(1, 3) and model.parallel([1, 2], [8, 9])
    assert model.independent(7, 9) and not model.parallel(7, 9)  # both on the hood
    assert model.depends(7, [1, 2, 3, 4, 5, 6])
    assert list(model.prod([1, 2])) == [1, 1, 0, 0, 0, 0, 0, 0, 0]
    assert list(model.req(7)) == [1, 1, 1, 1, 1, 1, 0, 0, 0]
    with pytest.raises(hrc.HrcError):
        model.req(42)


def test_tree_text_and_dot() -> None:
    model = desktop_model()
    text = model.tree()
    dot = model.tree("dot")
    for a, x in desktop_actions().items():
        assert x.name in text
        assert f"n{a} " in dot
    assert dot.startswith("digraph") and dot.rstrip().endswith("}")
    import re

    assert len(re.findall(r"n\d+ -> n\d+", dot)) == len(model.actions) + len(model.table) - 1
    with pytest.raises(hrc.HrcError):
        model.tree("svg")


@pytest.mark.parametrize(
    "sequences, objects, error",
    [
        ([], None, hrc.EmptyInputError),
        ([[]], None, hrc.EmptyInputError),
        ([[1, 2, 3], [1, 2]], None, hrc.ShapeError),
        ([[1, 2, 3], [1, 2, 4]], None, hrc.UnknownNameError),
        ([[1, 2, 3]], {1: "a", 2: "b"}, hrc.UnknownNameError),
        ([[1, 1, 2]], None, hrc.InvalidArgumentError),
        ([["a", "b"]], None, hrc.ShapeError),
        ("123", None, hrc.ShapeError),
        ([[1, 2], None], None, hrc.ShapeError),
        ([[1, 2.5]], None, hrc.ShapeError),
    ],
)
def test_malformed_demonstrations(sequences, objects, error) -> None:
    with pytest.raises(error):
        TaskModel.from_demonstrations(sequences, objects=objects)


def test_stall_fallback_is_reported() -> None:
    """No reversed pair and no common block: the stall fallback makes one independent node."""
    model = TaskModel.from_demonstrations([[1, 2, 3, 4], [3, 1, 4, 2]])
    assert model.fallbacks == 1
    assert model.nested() == "p(1,2,3,4)"


def test_errors_are_value_errors() -> None:
    assert issubclass(hrc.HrcError, ValueError)
    with pytest.raises(ValueError, match="equal|expected 3 actions"):
        TaskModel.from_demonstrations([[1, 2, 3], [1, 2]])


@pytest.mark.parametrize("bad", ["s(1,p(2,3)", "s(1,2)", "s(1,2,3))", "q(1,2,3)", "s(1,2,4)", "s(1,2,3]", "s(1,2,3x", "s(1,1,2,3)", "p(1,s(2,3),2)"])
def test_from_nested_rejects_malformed(bad: str) -> None:
    acts = {a: Action(a, "x", str(a)) for a in (1, 2, 3)}
    with pytest.raises(hrc.HrcError):
        TaskModel.from_nested(bad, acts)


def test_from_nested_needs_actions_and_reads_deep_nesting() -> None:
    """A string nested 5000 deep was an InvalidArgumentError ("nested too deeply"): the
    parser was a recursion, one call per level."""
    with pytest.raises(hrc.EmptyInputError):
        TaskModel.from_nested("s(1,2)", {})
    acts = {a: Action(a, "x", str(a)) for a in (1, 2)}
    model = TaskModel.from_nested("s(" * 5000 + "1,2" + ")" * 5000, acts)
    assert model.root == 5002 and model.table[0] == Entry(3, "s", (1, 2)) and len(model.table) == 5000
    assert model.table[-1] == Entry(5002, "s", (5001,)) and model.plans() == [(1, 2)]


def recursive_from_nested(nested: str, actions) -> TaskModel:
    """``TaskModel.from_nested`` as written before it was made iterative (verbatim but for
    ``cls`` and for ids in ASCII digits only, ``in "0123456789"`` where it had
    ``str.isdigit``): the oracle of its results and of its errors."""
    from hrc._core import EmptyInputError, InvalidArgumentError, UnknownNameError
    from hrc.planning.task_model import RELATIONS

    if not actions:
        raise EmptyInputError("actions is empty: expected the actions the nested model uses")
    pos = 0
    table: list[Entry] = []
    next_id = max(actions) + 1

    def parse() -> int:
        nonlocal pos, next_id
        if nested[pos] in "0123456789":
            k = pos
            while pos < len(nested) and nested[pos] in "0123456789":
                pos += 1
            a = int(nested[k:pos])
            if a not in actions:
                raise UnknownNameError(f"action {a} in {nested!r} is not in `actions`")
            return a
        rel = nested[pos]
        if rel not in RELATIONS or nested[pos + 1] != "(":
            raise InvalidArgumentError(f"bad nested model {nested!r} at {pos}")
        pos += 2
        kids = [parse()]
        while nested[pos] == ",":
            pos += 1
            kids.append(parse())
        if nested[pos] != ")":
            raise InvalidArgumentError(f"bad nested model {nested!r} at {pos}: expected ',' or ')'")
        pos += 1
        table.append(Entry(next_id, rel, tuple(kids)))
        next_id += 1
        return next_id - 1

    nested = nested.replace(" ", "")
    try:
        root = parse()
    except IndexError:
        raise InvalidArgumentError(f"bad nested model {nested!r}: unbalanced parentheses") from None
    except RecursionError:
        raise InvalidArgumentError(f"nested model of {len(nested)} characters is nested too deeply") from None
    if pos != len(nested):
        raise InvalidArgumentError(f"bad nested model {nested!r}: trailing text at {pos}")
    if sorted(set(a for e in table for a in e.children if a in actions) | ({root} & set(actions))) != sorted(actions):
        raise InvalidArgumentError(f"nested model {nested!r} must use every action of `actions` exactly once")
    return TaskModel(dict(actions), table, root)


def outcome(parse, nested: str, actions) -> tuple:
    """What ``parse`` makes of ``nested``: the model's table, root and actions, or the type
    and message of what it raised."""
    try:
        model = parse(nested, actions)
    except Exception as e:  # noqa: BLE001 - every exception is compared
        return ("raised", type(e), str(e))
    return ("model", model.table, model.root, model.actions, model.fallbacks)


def test_from_nested_matches_the_recursive_parser() -> None:
    """Same table (ids, relations, children, order), root and actions on random models written
    by ``nested`` and as generated (spaces, unary nodes, ids out of tree order); the same
    exception type and message on malformed strings: random edits of valid ones (deleted,
    inserted, replaced, swapped characters, truncations) and random text."""
    rng = np.random.default_rng(41)
    alphabet = list("sipq(),[] x0123456789") + ["²", "٣", "10", "s(", "),"]
    valid = raised = 0
    kinds: set[type] = set()
    for n in range(400):
        m = int(rng.integers(1, 9)) if n % 10 else int(rng.integers(20, 41))
        atoms = rng.permutation(np.arange(1, m + 1)).tolist()
        acts = {a: Action(a, "do", f"obj{a}") for a in atoms}
        text = any_tree(rng, atoms)
        written = TaskModel.from_nested(text, acts).nested()
        strings = [text, written, " ".join(text)]
        for _ in range(12):
            s = list(written if rng.random() < 0.5 else text)
            for _ in range(int(rng.integers(1, 3))):
                s = s or [str(rng.choice(alphabet))]
                op = int(rng.integers(5))
                k = int(rng.integers(len(s)))
                if op == 0 and len(s) > 1:
                    del s[k]
                elif op == 1:
                    s.insert(k, str(rng.choice(alphabet)))
                elif op == 2:
                    s[k] = str(rng.choice(alphabet))
                elif op == 3:
                    j = int(rng.integers(len(s)))
                    s[k], s[j] = s[j], s[k]
                else:
                    s = s[:k]
            strings.append("".join(s))
        strings.append("".join(rng.choice(alphabet, size=int(rng.integers(0, 12))).tolist()))
        sub = {a: acts[a] for a in atoms if rng.random() < 0.9} or acts  # some ids unknown
        for s in strings:
            for table in (acts, sub):
                want = outcome(recursive_from_nested, s, table)
                assert outcome(TaskModel.from_nested, s, table) == want, (s, sorted(table))
                valid += want[0] == "model"
                raised += want[0] == "raised"
                if want[0] == "raised":
                    kinds.add(want[1])
    assert valid > 1000 and raised > 5000
    assert kinds == {hrc.InvalidArgumentError, hrc.UnknownNameError}  # "²" was a bare ValueError


def test_from_nested_reads_back_a_model_3000_deep() -> None:
    """``from_nested(m.nested())`` rebuilds ``m`` on models nested 3000 deep (the recursive
    parser refused them, "nested too deeply"): a chain of sequential nodes, the same table;
    s and p nodes alternating over an action and the rest, on either side, the same table
    but for the order of a parallel node's children (``nested`` sorts them), and exactly the
    recursive parser's model once the recursion limit lets it read the string."""
    import sys

    depth = 3000
    chain = deep_chain(depth)
    text = chain.nested()
    back = TaskModel.from_nested(text, chain.actions)
    assert back.table == chain.table and back.root == chain.root and back.nested() == text
    with pytest.raises(hrc.InvalidArgumentError, match="deeply"):
        recursive_from_nested(text, chain.actions)
    written = str(depth + 1)
    for a in range(depth, 0, -1):
        written = f"{'sp'[a % 2]}({a},{written})" if a % 3 else f"{'sp'[a % 2]}({written},{a})"
    acts = {a: Action(a, "do", f"obj{a}") for a in range(1, depth + 2)}
    model = TaskModel.from_nested(written, acts)
    assert len(model.table) == depth and sorted(model.atoms(model.root)) == list(range(1, depth + 2))
    again = TaskModel.from_nested(model.nested(), acts)
    assert again.root == model.root and again.nested() == model.nested()
    for e, f in zip(model.table, again.table, strict=True):
        assert (e.id, e.relation) == (f.id, f.relation)
        assert e.children == f.children if e.relation == "s" else sorted(e.children) == sorted(f.children)
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(4 * depth + 100)
    try:
        for s in (written, model.nested(), text):
            table = acts if s is not text else chain.actions
            assert outcome(TaskModel.from_nested, s, table) == outcome(recursive_from_nested, s, table)
    finally:
        sys.setrecursionlimit(limit)


def test_a_table_that_is_not_a_tree_is_refused() -> None:
    """A cycle in the table used to end in RecursionError (not a ValueError) on first use;
    an action used twice gave a model whose plans repeat it."""
    from hrc.planning.task_model import Entry

    acts = {a: Action(a, "x", str(a)) for a in (1, 2)}
    cases = {
        "cycle at the root": ([Entry(10, "s", (10, 1))], 10),
        "cycle below": ([Entry(10, "s", (1, 11)), Entry(11, "s", (12, 2)), Entry(12, "s", (11,))], 10),
        "action twice": ([Entry(10, "s", (1, 1, 2))], 10),
        "unknown child": ([Entry(10, "p", (1, 2, 7))], 10),
        "action missing": ([Entry(10, "s", (1,))], 10),
        "bad relation": ([Entry(10, "x", (1, 2))], 10),
    }
    for name, (table, root) in cases.items():
        with pytest.raises(hrc.HrcError):
            TaskModel(acts, table, root)
    assert TaskModel(acts, [Entry(10, "s", (1, 2))], 10).plans() == [(1, 2)]


# ---------------------------------------------------------------- the recursive definitions
def recursive_atoms(model: TaskModel, node: int) -> list[int]:
    """``TaskModel.atoms`` as first written: the oracle of the iterative one."""
    if model.is_atom(node):
        return [node]
    return [a for c in model.children(node) for a in recursive_atoms(model, c)]


def recursive_plans(model: TaskModel, node: int) -> list[tuple[int, ...]]:
    """``TaskModel.plans`` as first written."""
    from itertools import product

    if model.is_atom(node):
        return [(node,)]
    kid_plans = [recursive_plans(model, c) for c in model.children(node)]
    orders = [tuple(range(len(kid_plans)))]
    if model.relation(node) in ("i", "p"):
        orders = list(permutations(range(len(kid_plans))))
    out = []
    for order in orders:
        for combo in product(*(kid_plans[k] for k in order)):
            out.append(tuple(a for part in combo for a in part))
    return out


def recursive_nested(model: TaskModel, node: int) -> str:
    """``TaskModel.nested`` as first written."""
    if model.is_atom(node):
        return str(node)
    kids = list(model.children(node))
    if model.relation(node) in ("i", "p"):
        kids.sort(key=lambda c: min(recursive_atoms(model, c)))
    return f"{model.relation(node)}({','.join(recursive_nested(model, c) for c in kids)})"


def recursive_tree_text(model: TaskModel) -> str:
    """``TaskModel.tree("text")`` as first written."""
    names = {"s": "sequential ->", "i": "independent ⊥", "p": "parallel ||"}
    lines: list[str] = []

    def walk(node: int, prefix: str, last: bool, top: bool) -> None:
        label = (
            f"{node} {model.actions[node].name}".rstrip()
            if model.is_atom(node)
            else f"[{node}] {names[model.relation(node)]}"
        )
        lines.append(label if top else prefix + ("└─ " if last else "├─ ") + label)
        kids = list(model.children(node))
        if model.relation(node) in ("i", "p"):
            kids.sort(key=lambda c: min(recursive_atoms(model, c)))
        ext = "" if top else prefix + ("   " if last else "│  ")
        for n, c in enumerate(kids):
            walk(c, ext, n == len(kids) - 1, False)

    walk(model.root, "", True, True)
    return "\n".join(lines)


def any_tree(rng: np.random.Generator, atoms: list[int], depth: int = 0) -> str:
    """Any nesting of ``atoms`` (in order): s/i/p nodes of 1-4 children at any depth."""
    if len(atoms) == 1 and rng.random() < 0.85:
        return str(atoms[0])
    k = int(rng.integers(1, min(4, len(atoms)) + 1)) if depth < 8 else len(atoms)
    cuts = sorted(rng.choice(np.arange(1, len(atoms)), size=k - 1, replace=False).tolist()) if k > 1 else []
    parts = [atoms[a:b] for a, b in zip([0, *cuts], [*cuts, len(atoms)])]
    rel = "sip"[int(rng.integers(3))]
    return f"{rel}({','.join(any_tree(rng, p, depth + 1) for p in parts)})"


def test_atoms_plans_nested_and_tree_match_their_recursive_definitions() -> None:
    """Same lists in the same order, at every node of random models (unary nodes, ids out of
    tree order); plans only where they are few."""
    rng = np.random.default_rng(21)
    compared = 0
    for n in range(300):
        m = int(rng.integers(1, 8)) if n % 10 else int(rng.integers(20, 61))
        atoms = rng.permutation(np.arange(1, m + 1)).tolist()
        model = TaskModel.from_nested(any_tree(rng, atoms), {a: Action(a, "do", f"obj{a}") for a in atoms})
        for node in [model.root, *model.actions, *(e.id for e in model.table)]:
            assert model.atoms(node) == recursive_atoms(model, node)
            assert model.nested(node) == recursive_nested(model, node)
            if m < 8:
                assert model.plans(node) == recursive_plans(model, node)
                compared += 1
        assert model.nested() == model.nested(model.root)
        assert model.tree() == recursive_tree_text(model)
        if m < 8:
            assert model.plans() == model.plans(model.root)
    assert compared > 1500


def iterative_nested(model: TaskModel, node=None) -> str:
    """``TaskModel.nested`` as it was before it was made O(size) (bottom-up, each i/p node
    sorting its children by a walk of their subtrees, O(m·depth)): an oracle at any depth."""
    from hrc.planning.task_model import _preorder

    def canonical(x: int) -> list[int]:
        kids = list(model.children(x))
        if model.relation(x) in ("i", "p"):
            kids.sort(key=lambda c: min(model.atoms(c)))
        return kids

    node = model.root if node is None else node
    text: dict[int, str] = {}
    for x in reversed(_preorder(model._children, node)):  # children before their parent
        if model.is_atom(x):
            text[x] = str(x)
        else:
            text[x] = f"{model.relation(x)}({','.join(text.pop(c) for c in canonical(x))})"
    return text[node]


def iterative_tree(model: TaskModel, format: str = "text") -> str:
    """``TaskModel.tree`` as it was before it was made O(size of the text), the oracle."""

    def canonical(x: int) -> list[int]:
        kids = list(model.children(x))
        if model.relation(x) in ("i", "p"):
            kids.sort(key=lambda c: min(model.atoms(c)))
        return kids

    names = {"s": "sequential ->", "i": "independent ⊥", "p": "parallel ||"}
    if format == "text":
        lines: list[str] = []
        stack = [(model.root, "", True, True)]
        while stack:
            node, prefix, last, top = stack.pop()
            label = (
                f"{node} {model.actions[node].name}".rstrip()
                if model.is_atom(node)
                else f"[{node}] {names[model.relation(node)]}"
            )
            lines.append(label if top else prefix + ("└─ " if last else "├─ ") + label)
            kids = canonical(node)
            ext = "" if top else prefix + ("   " if last else "│  ")
            stack.extend((c, ext, n == len(kids) - 1, False) for n, c in reversed(list(enumerate(kids))))
        return "\n".join(lines)
    assert format == "dot"
    out = ["digraph task {", "  node [fontname=Helvetica];"]
    todo = [model.root]
    while todo:
        node = todo.pop()
        if model.is_atom(node):
            out.append(f'  n{node} [shape=box, label="{node}: {model.actions[node].name}"];')
        else:
            out.append(f'  n{node} [shape=ellipse, label="{names[model.relation(node)]}"];')
            for c in canonical(node):
                style = "red" if model.relation(node) == "s" else "black"
                out.append(f"  n{node} -> n{c} [color={style}];")
                todo.append(c)
    out.append("}")
    return "\n".join(out)


def test_nested_and_tree_match_their_previous_implementations() -> None:
    """``nested`` at every node, ``tree`` as text and dot, the same strings as the O(m·depth)
    versions on random models (unary nodes, ids out of tree order, actions with and without
    a name), and on models nested 300 and 1100 deep with s/i/p nodes over an action and the rest
    on either side (the parallel children out of order)."""
    rng = np.random.default_rng(23)
    models = []
    for n in range(200):
        m = int(rng.integers(1, 10)) if n % 10 else int(rng.integers(20, 81))
        atoms = rng.permutation(np.arange(1, m + 1)).tolist()
        acts = {a: Action(a, "do" if a % 3 else "", f"obj{a}" if a % 4 else "") for a in atoms}
        models.append(TaskModel.from_nested(any_tree(rng, atoms), acts))
    for depth in (300, 1100):
        ids = rng.permutation(np.arange(1, depth + 2)).tolist()
        models.append(TaskModel.from_nested(deep_nesting(rng, ids), {a: Action(a, "do", f"obj{a}") for a in ids}))
    compared = 0
    for model in models:
        nodes = [*model.actions, *(e.id for e in model.table)]
        if len(nodes) > 200:
            nodes = [model.root, *rng.choice(nodes, size=20, replace=False).tolist()]
        for node in nodes:
            assert model.nested(node) == iterative_nested(model, node), node
            compared += 1
        assert model.nested() == iterative_nested(model)
        assert model.tree() == iterative_tree(model) and model.tree("dot") == iterative_tree(model, "dot")
    assert compared > 1500


def deep_chain(depth: int) -> TaskModel:
    """``s(1, s(2, ... s(depth, depth + 1)))``: ``depth`` nested entries, built through the
    constructor (as ``from_nested`` numbers them: the innermost first), one plan."""
    from hrc.planning.task_model import Entry

    n = depth + 1
    acts = {a: Action(a, "do", f"obj{a}") for a in range(1, n + 1)}
    table, child = [], n
    for a in range(n - 1, 0, -1):
        table.append(Entry(n + len(table) + 1, "s", (a, child)))
        child = table[-1].id
    return TaskModel(acts, table, child)


def test_a_model_deeper_than_the_recursion_limit() -> None:
    """atoms, plans, nested (so repr) and the text tree were recursions, one call per level:
    RecursionError on a model ~330-1000 deep (the constructor took it)."""
    import sys

    depth = sys.getrecursionlimit() + 200
    model = deep_chain(depth)
    chain = list(range(1, depth + 2))
    assert model.atoms(model.root) == chain
    assert model.plans() == [tuple(chain)]
    assert model.plans(model.children(model.root)[1]) == [tuple(chain[1:])]
    assert list(model.req(depth + 1)) == [1] * depth + [0]
    assert model.enabled(depth + 1, chain[:-1]) and not model.enabled(depth + 1, chain[:-2])
    nested = "".join(f"s({a}," for a in chain[:-1]) + str(chain[-1]) + ")" * depth
    assert model.nested() == nested and repr(model) == f"TaskModel({nested})"
    lines = model.tree().split("\n")
    assert len(lines) == 2 * depth + 1 and lines[-1] == "   " * (depth - 1) + f"└─ {depth + 1} do obj{depth + 1}"


def test_two_demonstrations_can_nest_deeper_than_the_recursion_limit() -> None:
    """Each action k either before or after all of 1..k-1 in the second demonstration gives
    p(s(p(s(...,3),4),5),6)...: Algorithm 4 nests one node per action. Its parallel check
    collected each child's actions by a recursion (RecursionError from ~500 actions)."""
    import sys

    n = sys.getrecursionlimit() + 100
    second = [1]
    for k in range(2, n + 1):
        second = [k, *second] if k % 2 == 0 else [*second, k]
    want = "1"
    for k in range(2, n + 1):
        want = f"{'p' if k % 2 == 0 else 's'}({want},{k})"
    model = TaskModel.from_demonstrations([list(range(1, n + 1)), second])
    assert model.nested() == want and model.fallbacks == 0
    assert sorted(model.atoms(model.root)) == list(range(1, n + 1))


# ---------------------------------------------------------------- argument checks
@pytest.mark.parametrize("field", ["human_time", "robot_time"])
@pytest.mark.parametrize(
    "bad", [float("nan"), np.float64("nan"), float("inf"), -float("inf"), -1.0, -1e-300, -2, "1.0", None, 1 + 0j, [1.0]]
)
def test_action_refuses_times_that_are_not_durations(field: str, bad) -> None:
    """An action's human and robot times are completion times (s), summed by the planner's
    MILP (6.1), M3's critical paths and the simulation: NaN, inf, negative or non-numbers
    were accepted (NaN then ordered the critical paths by the order of comparisons)."""
    with pytest.raises(hrc.InvalidArgumentError, match=f"Action 7: {field} is an empirical completion time; expected a finite number of seconds >= 0"):
        Action(7, "m", "o", **{field: bad})


def test_action_keeps_valid_times_as_given() -> None:
    for v in (0, 0.0, 2, 1.5, np.float64(0.25), np.int64(3), 1e300):
        x = Action(1, "m", "o", v, v)
        assert x.human_time is v and x.robot_time is v
    assert Action(1, "m", "o") == Action(1, "m", "o", 1.0, 1.0)


@pytest.mark.parametrize("bad", [True, False, np.True_, [1, True], (2, np.False_), np.array([True, False]), [np.True_]])
def test_prod_and_req_refuse_bools(bad) -> None:
    """``int(True)`` is 1: prod(True), req([1, True]) read the flag as action 1. Refused as
    the demonstrations refuse bools (ShapeError, "a bool is not read as 0 or 1"), also
    through depends/independent/parallel/enabled."""
    model = desktop_model()
    for call in (model.prod, model.req):
        with pytest.raises(hrc.ShapeError, match=rf"TaskModel\.{call.__name__}: expected an integer action id or a sequence of them, got .*bool"):
            call(bad)
    with pytest.raises(hrc.ShapeError, match="bool"):
        model.prod(x for x in ([bad] if np.ndim(bad) == 0 else list(bad)))
    for call in (lambda: model.depends(bad, 1), lambda: model.independent(1, bad), lambda: model.parallel(bad, 2)):
        with pytest.raises(hrc.ShapeError, match="bool"):
            call()
    with pytest.raises(hrc.ShapeError, match="bool"):
        model.enabled(3, [1, 2, True])


def test_prod_and_req_on_ids_unchanged() -> None:
    model = desktop_model()
    assert list(model.prod(np.int64(2))) == list(model.prod(2)) == [0, 1, 0, 0, 0, 0, 0, 0, 0]
    assert list(model.prod(range(1, 3))) == list(model.prod(np.array([1, 2]))) == [1, 1, 0, 0, 0, 0, 0, 0, 0]
    assert list(model.req((x for x in [7]))) == [1, 1, 1, 1, 1, 1, 0, 0, 0]
    with pytest.raises(hrc.UnknownNameError):
        model.prod([1, 42])


# ---------------------------------------------------------------- action ids
IDS_NOT_READ = ["12", b"12", "1", [2.5], 2.5, np.float64(2.5), ["1", "2"], (1, "2"), np.array([2.5, 1.0]),
                [float("inf")], float("nan"), [np.float64("nan")], None, [None], 1 + 0j, np.array(2.5)]


@pytest.mark.parametrize("bad", IDS_NOT_READ, ids=repr)
def test_indicators_refuse_text_and_non_integral_ids(bad) -> None:
    """The string "12" was read as actions 1 and 2 (``list("12")``, then ``int``), [2.5] as
    action 2 (``int`` truncates), inf was a bare OverflowError, 2.5 or None a bare TypeError:
    each is a ShapeError naming the call, through every indicator."""
    model = desktop_model()
    for call in (model.prod, model.req):
        with pytest.raises(hrc.ShapeError, match=rf"TaskModel\.{call.__name__}: expected an integer action id or a sequence of them, got "):
            call(bad)
    for call in (lambda: model.depends(bad, 1), lambda: model.independent(1, bad), lambda: model.parallel(bad, 2),
                 lambda: model.parallel(2, bad), lambda: model.enabled(bad, []), lambda: model.enabled(7, bad)):
        with pytest.raises(hrc.ShapeError, match="expected an integer action id or a sequence of them"):
            call()


def test_text_ids_say_text_is_not_read() -> None:
    model = desktop_model()
    with pytest.raises(hrc.ShapeError, match="got text '12'; text is not read as action ids"):
        model.prod("12")
    with pytest.raises(hrc.ShapeError, match=r"got '2' \(str\) at index 1; text is not read as action ids"):
        model.req([1, "2"])
    with pytest.raises(hrc.ShapeError, match=r"got 2\.5 \(float\) at index 0"):
        model.prod([2.5])


def test_integral_numbers_are_ids_as_in_the_demonstrations() -> None:
    """The demonstrations read 2.0 and numpy integers as the ids 2 (``_validate``, unchanged;
    the model learned from float demonstrations is the one from ints): the indicators read
    them the same way (a single 2.0 or 0-d array was a bare TypeError)."""
    plans = desktop_model().plans()[:40]
    a = TaskModel.from_demonstrations(plans)
    b = TaskModel.from_demonstrations([[float(x) for x in p] for p in plans])
    c = TaskModel.from_demonstrations(np.array(plans, dtype=float))
    assert a.table == b.table == c.table and a.root == b.root == c.root
    model = desktop_model()
    for x, want in [(2.0, 2), (np.float64(2.0), 2), (np.array(2), 2), (np.array(2.0), 2), (np.int32(2), 2),
                    ([1.0, np.float32(2.0)], [1, 2]), (np.array([1.0, 2.0]), [1, 2]), ((np.uint8(1), 2.0), [1, 2])]:
        assert np.array_equal(model.prod(x), model.prod(want)) and np.array_equal(model.req(x), model.req(want))
    assert model.depends(7.0, [1.0, 2.0]) and model.parallel(1.0, np.array([3.0]))
    assert model.enabled(7, np.array([1, 2, 3, 4, 5, 6])) and not model.enabled(7, np.array([1, 2, 3]))
    assert model.enabled(3, np.array([], dtype=int)) and model.enabled(3, ()) and model.enabled(3, set())


@pytest.mark.parametrize("bad", [[float("inf"), 1], [1, -np.inf]], ids=repr)
def test_demonstrations_refuse_non_integral_ids(bad) -> None:
    """inf was a bare OverflowError from ``int``."""
    with pytest.raises(hrc.ShapeError, match=r"sequences\[0\]: action ids must be integers"):
        TaskModel.from_demonstrations([bad])


def test_unknown_ids_are_unknown_name_errors_in_every_indicator() -> None:
    """``parallel`` looked the object of interaction up first: a bare KeyError."""
    model = desktop_model()
    calls = [lambda: model.parallel(1, 99), lambda: model.parallel([99], 1), lambda: model.parallel([1, 2], [3, 42]),
             lambda: model.prod(99), lambda: model.req([1, 99]), lambda: model.depends(99, 1),
             lambda: model.independent(1, 99), lambda: model.enabled(99, []), lambda: model.enabled(1, [99])]
    for call in calls:
        with pytest.raises(hrc.UnknownNameError, match=r"unknown action (99|42); expected one of: \[1, 2, 3, 4, 5, 6, 7, 8, 9\]"):
            call()
    assert model.parallel(1, 3) and not model.parallel(1, 2)


@pytest.mark.parametrize(
    "bad", [True, False, np.True_, -1, np.int64(-3), 2.5, float("nan"), float("inf"), "1", b"1", None, [1], 1 + 0j], ids=repr
)
def test_action_refuses_ids_that_are_not_numbers(bad) -> None:
    """The id was not checked: a bool, text or 2.5 made an Action; a negative id one that
    ``nested`` writes as "-1", which ``from_nested`` cannot read. Valid ids (integers >= 0,
    as the demonstrations read them) are kept as given."""
    with pytest.raises(hrc.InvalidArgumentError, match=r"id is the action's number; expected an integer >= 0 \(written as digits in a nested model\), got "):
        Action(bad, "m", "o")
    for v in (0, 1, 10**30, np.int64(3), np.uint8(4), 2.0, np.float64(5.0)):
        assert Action(v, "m", "o").id is v
    model = TaskModel.from_nested("s(0,p(1,2))", {a: Action(a, "m", f"o{a}") for a in (0, 1, 2)})
    assert TaskModel.from_nested(model.nested(), model.actions).table == model.table


def test_negative_demonstration_ids_are_refused() -> None:
    """A model of negative ids was written as "p(-1,2)", which from_nested cannot read."""
    with pytest.raises(hrc.InvalidArgumentError, match="Action -1: id is the action's number"):
        TaskModel.from_demonstrations([[-1, 2], [2, -1]])


def test_actions_must_be_actions_under_their_own_id() -> None:
    """``{1: Action(2, ...)}``: the key was the id and the Action's own id was ignored."""
    ok = {a: Action(a, "m", f"o{a}") for a in (1, 2)}
    for acts in ({1: ok[1], 2: Action(3, "m", "o3")}, {1: ok[2], 2: ok[1]}):
        with pytest.raises(hrc.InvalidArgumentError, match=r"actions\[\d\] is Action \d: expected each action under its own id"):
            TaskModel.from_nested("s(1,2)", acts)
        with pytest.raises(hrc.InvalidArgumentError, match="expected each action under its own id"):
            TaskModel(acts, [Entry(3, "s", (1, 2))], 3)
        with pytest.raises(hrc.InvalidArgumentError, match="expected each action under its own id"):
            TaskModel.from_demonstrations([[1, 2]], objects=acts)
    with pytest.raises(hrc.InvalidArgumentError, match=r"actions\[1\]: expected an Action, got str"):
        TaskModel.from_nested("s(1,2)", {1: "o1", 2: ok[2]})
    assert TaskModel.from_nested("s(1,2)", {np.int64(1): ok[1], 2.0: ok[2]}).plans() == [(1, 2)]


@pytest.mark.parametrize("text", ["s(1,²)", "s(²,1)", "s(1²,3)", "s(1,٣)", "s(٣,1)", "p(1,3٣)", "s(1,３)", "٣"])
def test_from_nested_reads_ascii_digits_only(text: str) -> None:
    """'²' passed ``str.isdigit`` and failed ``int`` (a bare ValueError); the Arabic-Indic
    '٣' (and the fullwidth '３') were read as action 3. Only 0-9 are digits of an id."""
    acts = {a: Action(a, "m", f"o{a}") for a in (1, 3)}
    with pytest.raises(hrc.InvalidArgumentError, match="bad nested model"):
        TaskModel.from_nested(text, acts)


@pytest.mark.parametrize("bad", [None, 12, b"s(1,2)", ["s(1,2)"]], ids=repr)
def test_from_nested_needs_a_string(bad) -> None:
    with pytest.raises(hrc.ShapeError, match="nested: expected a str"):
        TaskModel.from_nested(bad, {a: Action(a, "m", f"o{a}") for a in (1, 2)})


@pytest.mark.parametrize("bad", [99, 0, -1, 2.5, "1", None, (1,), [1]], ids=repr)
def test_structure_methods_refuse_unknown_nodes(bad) -> None:
    """relation(99) was 'a', children(99) (), parent(99) None, atoms(99) [99], nested(99)
    '99', plans(99) [(99,)], is_atom(99) True: answers for an action that is not there."""
    model = desktop_model()
    calls = [model.is_atom, model.relation, model.children, model.parent, model.atoms, model.nested, model.plans]
    for call in calls if bad is not None else calls[:5]:  # nested(None), plans(None): the root
        with pytest.raises(hrc.UnknownNameError, match=rf"TaskModel\.{call.__name__}: unknown node .*; expected an action id \(one of 9, 1\.\.9\) or a table entry id \(10\.\.16\)"):
            call(bad)
    for call in calls:
        with pytest.raises(hrc.ShapeError, match="a bool is not read as 0 or 1"):
            call(True)
    # Known nodes, numpy and integral ids as the other methods read them: as before.
    assert [model.relation(x) for x in (1, np.int64(7), 9.0, 16, 12)] == ["a", "a", "a", "i", "s"]
    assert model.atoms(np.int64(12)) == [5, 6] and model.plans(12.0) == [(5, 6)] and model.nested(14) == "s(p(s(1,2),s(3,4),s(5,6)),7)"
    assert model.parent(model.root) is None and model.parent(7) == 14 and model.children(1) == () and model.is_atom(1)
    assert model.nested(None) == DESKTOP_NESTED and model.plans(None) == model.plans(16)
