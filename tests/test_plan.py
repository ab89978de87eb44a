"""hrc.PlanLibrary / hrc.PlanRecognizer: the posterior of §3.2.3 recomputed with dtw-python."""

from __future__ import annotations

import numpy as np
import pytest

import hrc
from hrc.sim import desktop_task

dtwpy = pytest.importorskip("dtw", reason="dtw-python is the oracle of these tests (extra 'test')")


def oracle_posterior(library: dict[str, list[int]], actions: list[int], beta: float, prior=None):
    """P(g | a) ∝ exp(-beta * D_OE(a, R_g)) P(g), D_OE by dtw-python on the 0/1 cost matrix."""
    names = list(library)
    prior = np.ones(len(names)) if prior is None else np.asarray(prior, float)
    prior = prior / prior.sum()
    dist, ends = [], []
    for name in names:
        ref = np.asarray(library[name])
        lm = (np.asarray(actions)[:, None] != ref[None, :]).astype(float)
        al = dtwpy.dtw(lm, step_pattern="symmetric2", open_end=True)
        dist.append(al.normalizedDistance)
        ends.append(al.jmin)
    logits = np.log(prior) - beta * np.asarray(dist)
    p = np.exp(logits - logits.max())
    return dict(zip(names, p / p.sum())), dict(zip(names, ends))


def test_posterior_matches_the_oracle_at_every_step() -> None:
    library = desktop_task.plan_library_dict()
    rng = np.random.default_rng(0)
    labels = sorted({a for seq in library.values() for a in seq})
    for trial in range(10):
        beta = float(rng.uniform(0.5, 30.0))
        prior = rng.uniform(0.1, 1.0, size=len(library))
        rec = hrc.PlanRecognizer(hrc.PlanLibrary(library), beta=beta, prior=list(prior))
        truth = library[list(library)[trial % len(library)]]
        actions: list[int] = []
        for a in truth:
            for _ in range(int(rng.integers(1, 5))):
                obs = a if rng.random() < 0.7 else int(rng.choice(labels + [99]))
                actions.append(obs)
                got = rec.update(obs)
                want, ends = oracle_posterior(library, actions, beta, prior)
                for name in library:
                    assert got[name] == pytest.approx(want[name], rel=1e-9, abs=1e-12)
                    assert rec.match_end(name) == ends[name]
                best_name = max(want, key=lambda n: (want[n], -list(library).index(n)))
                assert rec.best(1)[0][0] == best_name
                assert rec.corrected_action() == library[best_name][ends[best_name]]
                assert rec.next_actions(best_name) == library[best_name][ends[best_name] + 1 :]
        assert rec.steps == len(actions)


def test_best_is_sorted_and_posterior_sums_to_one() -> None:
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(desktop_task.plan_library_dict()), beta=10.0)
    assert sum(rec.posterior.values()) == pytest.approx(1.0)  # the prior before any update
    assert rec.corrected_action() is None
    for a in desktop_task.plan_library_dict()["cables>cpu_fan>system_fan"][:4]:
        post = rec.update(a)
        assert sum(post.values()) == pytest.approx(1.0)
    ranked = rec.best(6)
    assert [p for _, p in ranked] == sorted((p for _, p in ranked), reverse=True)
    assert ranked[0][0] == "cables>cpu_fan>system_fan"
    assert len(rec.best(2)) == 2


def test_a_change_of_plan_switches_the_posterior() -> None:
    """§3.4: the person starts on the CPU fan, then tapes the cables instead."""
    library = desktop_task.plan_library_dict()
    rec = hrc.PlanRecognizer(hrc.PlanLibrary(library), beta=20.0)
    h = {k: v.label for k, v in desktop_task.HUMAN_ACTIONS.items()}
    for _ in range(6):
        rec.update(h["H1"])
    assert rec.best(1)[0][0].startswith("cpu_fan")
    for name in ("H7", "H8", "H9", "H1", "H2"):
        for _ in range(6):
            rec.update(h[name])
    assert rec.best(1)[0][0] == "cables>cpu_fan>system_fan"
    assert rec.next_actions("cables>cpu_fan>system_fan")[0] == h["H3"]
    rec.reset()
    assert rec.steps == 0 and rec.corrected_action() is None


def test_zero_prior_plan_stays_at_zero() -> None:
    lib = hrc.PlanLibrary({"a": [1, 2], "b": [1, 3]})
    rec = hrc.PlanRecognizer(lib, prior={"a": 0.0, "b": 1.0})
    for x in (1, 2, 2):
        post = rec.update(x)
    assert post["a"] == 0.0 and post["b"] == 1.0


@pytest.mark.parametrize(
    "call, error, words",
    [
        (lambda: hrc.PlanLibrary({}), hrc.EmptyInputError, "plan library"),
        (lambda: hrc.PlanLibrary({"a": []}), hrc.EmptyInputError, "plan 'a'"),
        (lambda: hrc.PlanLibrary([1, 2]), hrc.ShapeError, "dict"),
        (lambda: hrc.PlanLibrary({"a": [1.5]}), hrc.ShapeError, "integer"),
        (lambda: hrc.PlanLibrary({1: [1]}), hrc.ShapeError, "str"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), beta=0.0), hrc.InvalidArgumentError, "beta"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), beta=float("nan")), hrc.InvalidArgumentError, "beta"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), prior=[1.0, 2.0]), hrc.ShapeError, "prior"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), prior=[-1.0]), hrc.InvalidArgumentError, "prior"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), prior={"zz": 1.0}), hrc.UnknownNameError, "zz"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), step_pattern="nope"), hrc.UnknownNameError, "step pattern"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]})).update("x"), hrc.ShapeError, "integer label"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]})).next_actions("b"), hrc.UnknownNameError, "plan 'b'"),
        (lambda: hrc.PlanLibrary({"a": [1]})["b"], hrc.UnknownNameError, "expected one of: a"),
        # A negative k was an OverflowError, a float one a TypeError.
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]})).best(-1), hrc.InvalidArgumentError, "k"),
        (lambda: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]})).best(1.5), hrc.InvalidArgumentError, "k"),
    ],
)
def test_bad_input_raises_a_clear_value_error(call, error, words) -> None:
    with pytest.raises(error, match=words):
        call()


@pytest.mark.parametrize("name", ["a\ud800", "\udcff", "x\ud83d\ude00"])
def test_a_name_without_utf8_form_is_said_to_be_one(name: str) -> None:
    # A str with a lone surrogate (bytes decoded with errors="surrogateescape") failed pyo3's
    # String extraction like a non-str did, and read "plan names must be str, got str".
    utf8 = r"is not valid UTF-8 \(it contains a lone surrogate\); expected a str encodable as UTF-8"
    with pytest.raises(hrc.InvalidArgumentError, match=r"plans: plan name '.*' " + utf8):
        hrc.PlanLibrary({name: [1]})
    with pytest.raises(hrc.InvalidArgumentError, match=r"prior: plan name '.*' " + utf8):
        hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), prior={name: 1.0})
    # A name that is not a str at all keeps its message.
    with pytest.raises(hrc.ShapeError, match="plan names must be str, got bytes"):
        hrc.PlanLibrary({name.encode("utf-8", "surrogatepass"): [1]})


def test_overflowing_logits_give_the_limit_posterior_not_nan() -> None:
    """β·D_OE beyond f64 for every plan (a huge β with symmetric1's raw distances) made the
    softmax NaN; the posterior is the limit of the oracle as β grows: all mass on the least
    distance, split evenly among ties."""
    lib = hrc.PlanLibrary({"a": [1, 2, 3], "b": [1, 3, 2], "c": [2, 1, 3]})
    rec = hrc.PlanRecognizer(lib, beta=1e308, step_pattern="symmetric1")
    for a in (9, 9, 9):
        post = rec.update(a)
    assert post == pytest.approx({"a": 1 / 3, "b": 1 / 3, "c": 1 / 3}, abs=1e-15)
    post = rec.update(1)
    post = rec.update(2)  # raw distances: a 3 (the three 9s), b and c 4
    assert rec.distances == {"a": 3.0, "b": 4.0, "c": 4.0}
    assert post == {"a": 1.0, "b": 0.0, "c": 0.0}
    assert rec.best(1)[0][0] == "a"


def test_prior_weights_whose_sum_overflows_keep_their_proportions() -> None:
    lib = hrc.PlanLibrary({"a": [1], "b": [2], "c": [3]})
    rec = hrc.PlanRecognizer(lib, prior=[1e308, 1e308, 5e307])  # the sum is inf
    assert rec.posterior == pytest.approx({"a": 0.4, "b": 0.4, "c": 0.2}, rel=1e-15)
    small = hrc.PlanRecognizer(lib, prior=[2.0, 2.0, 1.0])
    for x in (1, 3):
        post = rec.update(x)
        assert post == pytest.approx(small.update(x), rel=1e-12)


def test_reset_returns_exactly_to_the_prior() -> None:
    """The posterior after reset was exp(ln p), which is not p (1/6 became 1/6 + 2 ulp)."""
    library = desktop_task.plan_library_dict()
    for prior in (None, [0.1, 0.2, 0.3, 0.15, 0.05, 0.2]):
        rec = hrc.PlanRecognizer(hrc.PlanLibrary(library), beta=5.0, prior=prior)
        before = rec.posterior
        rec.update(next(iter(library.values()))[0])
        rec.reset()
        assert rec.posterior == before


@pytest.mark.parametrize("step", ["symmetric1", "symmetric2", "asymmetric"])
def test_prior_and_step_pattern_read_back_as_given(step: str) -> None:
    lib = hrc.PlanLibrary({"a": [1, 2], "b": [2, 1], "c": [3]})
    rec = hrc.PlanRecognizer(lib, beta=2.0, prior={"c": 2.0, "a": 1.0, "b": 1.0}, step_pattern=step)
    assert rec.step_pattern == step
    assert rec.prior == {"a": 0.25, "b": 0.25, "c": 0.5}
    rec.update(1)
    assert rec.prior == {"a": 0.25, "b": 0.25, "c": 0.5}  # the prior, not the posterior
    assert hrc.PlanRecognizer(lib).prior == pytest.approx({"a": 1 / 3, "b": 1 / 3, "c": 1 / 3}, rel=1e-15)


def test_any_mapping_serves_as_the_plan_table_and_the_prior() -> None:
    # the stub promises Mapping; a read-only view (or any collections.abc.Mapping) is read as
    # the dict it views, in its iteration order
    from types import MappingProxyType

    plans = {"b": [3, 1, 2], "a": [1, 2, 3], "c": [2, 2]}
    prior = {"a": 0.5, "b": 0.2, "c": 0.3}
    by_dict = hrc.PlanRecognizer(hrc.PlanLibrary(plans), beta=2.0, prior=prior)
    by_view = hrc.PlanRecognizer(hrc.PlanLibrary(MappingProxyType(plans)), beta=2.0, prior=MappingProxyType(prior))
    assert by_view.library.names == ["b", "a", "c"]
    assert by_view.posterior == by_dict.posterior
    for action in (1, 2, 3):
        assert by_view.update(action) == by_dict.update(action)


def test_desktop_task_definition() -> None:
    plans = desktop_task.plans()
    assert len(plans) == 6 and all(len(seq) == 9 for seq in plans.values())
    assert all(sorted(seq) == sorted(desktop_task.HUMAN_ACTIONS) for seq in plans.values())
    labels = [a.label for a in desktop_task.HUMAN_ACTIONS.values()]
    assert len(set(labels)) == 9
    assert desktop_task.robot_actions_after("cpu_fan>system_fan>cables", 0) == ["R1", "R2", "R3"]
    assert desktop_task.robot_actions_after("cpu_fan>system_fan>cables", 4) == ["R2", "R3"]
    assert desktop_task.robot_actions_after("cpu_fan>system_fan>cables", 5) == ["R3"]
    assert desktop_task.consistent_plans(("H1",)) == {"cpu_fan>system_fan>cables", "cpu_fan>cables>system_fan"}
    with pytest.raises(hrc.UnknownNameError):
        desktop_task.action_label("juggling", "cpu_fan")
    with pytest.raises(hrc.UnknownNameError):
        desktop_task.robot_actions_after("nope", 0)
