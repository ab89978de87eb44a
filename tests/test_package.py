"""The package as a user meets it: a light import, the CLI, the report format."""

from __future__ import annotations

import ast
import inspect
import json
import subprocess
import sys
from typing import Callable, Optional

import numpy as np
import pytest

import hrc
import hrc._core
from hrc.cli import main


def test_import_hrc_loads_no_optional_dependency() -> None:
    code = "import sys, hrc; print(sorted(m for m in ('torch', 'scipy', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_errors_are_value_errors() -> None:
    for name in ("ShapeError", "EmptyInputError", "NonFiniteError", "InvalidArgumentError",
                 "UnknownNameError", "InfeasibleError", "NumericalError", "UrdfError", "FileReadError"):
        cls = getattr(hrc, name)
        assert issubclass(cls, hrc.HrcError) and issubclass(cls, ValueError)


def test_cli_lists_and_rejects_unknown_experiments(capsys) -> None:
    assert main(["list"]) == 0
    assert "plan-recognition" in capsys.readouterr().out
    assert main(["reproduce", "no-such-experiment"]) == 2
    assert "unknown experiment" in capsys.readouterr().err



def test_cli_refuses_a_negative_seed_and_an_unwritable_folder(capsys, tmp_path) -> None:
    """--seed -1 and an --out that cannot be created ended in a traceback (numpy's "expected
    non-negative integer", FileNotFoundError) after the experiment had started; both are now
    a usage error before any work, and nothing is written."""
    with pytest.raises(SystemExit) as exit_info:
        main(["reproduce", "task-model", "--seed", "-1", "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "--seed: expected an integer >= 0, got -1" in capsys.readouterr().err
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    for out in (blocker, blocker / "below"):
        assert main(["reproduce", "task-model", "--out", str(out)]) == 2
        assert f"cannot write the output folder {out}" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0 and capsys.readouterr().out.strip() == f"hrc {hrc.__version__}"


def _stub_experiments(monkeypatch, fail: Optional[dict] = None) -> list:
    """Replace run_experiment by a recorder (the CLI's checks are what is tested, not the
    experiments); ``fail`` maps a name to the error its run raises."""
    import hrc.experiments

    calls: list = []

    def run(name, out, *, seed, quick, progress):
        calls.append((name, seed))
        if fail and name in fail:
            raise fail[name]
        return {"seconds": 0.0}

    monkeypatch.setattr(hrc.experiments, "run_experiment", run)
    return calls


def test_cli_checks_real_data_and_output_folders_before_the_first_experiment(monkeypatch, capsys, tmp_path) -> None:
    """HRC_REAL_DATA set to a missing folder was read as unset (rc 0, "is not set" in the
    report); OUT/NAME a file, or OUT/NAME/results.json a folder, was a traceback after the
    run. Both are now exit 2 before any experiment runs."""
    calls = _stub_experiments(monkeypatch)
    out = tmp_path / "out"
    missing = tmp_path / "no-data"
    monkeypatch.setenv("HRC_REAL_DATA", str(missing))
    assert main(["reproduce", "task-model", "long-term", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"hrc reproduce: long-term: HRC_REAL_DATA={missing}: no such folder" in err
    assert calls == [] and not out.exists()
    monkeypatch.setenv("HRC_REAL_DATA", str(tmp_path))  # there, but without human_motion/cmu
    assert main(["reproduce", "short-term", "--out", str(out)]) == 2
    assert "short-term reads the folder human_motion/cmu, which is not there" in capsys.readouterr().err
    monkeypatch.delenv("HRC_REAL_DATA")
    out.mkdir()
    (out / "long-term").write_text("")
    assert main(["reproduce", "task-model", "long-term", "--out", str(out)]) == 2
    assert f"cannot write the output folder {out / 'long-term'}: is a file, not a folder" in capsys.readouterr().err
    (out / "long-term").unlink()
    (out / "planner" / "results.json").mkdir(parents=True)
    assert main(["reproduce", "planner", "--out", str(out)]) == 2
    assert "is a folder, not a file" in capsys.readouterr().err
    assert calls == []
    assert main(["reproduce", "task-model", "--out", str(out)]) == 0 and calls == [("task-model", 0)]


def test_cli_reports_a_failing_experiment_and_runs_the_others(monkeypatch, capsys, tmp_path) -> None:
    """An OSError or hrc error during an experiment was a traceback that skipped the rest."""
    calls = _stub_experiments(monkeypatch, {"task-model": PermissionError(13, "Permission denied", "x.png"),
                                            "planner": hrc.NumericalError("the fit diverged")})
    assert main(["reproduce", "task-model", "planner", "system", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "  task-model: [Errno 13] Permission denied: 'x.png'" in err and "  planner: the fit diverged" in err
    assert "hrc reproduce: failed: task-model, planner" in err
    assert [c[0] for c in calls] == ["task-model", "planner", "system"]


def test_cli_seed_is_bounded_to_32_bits(monkeypatch, capsys, tmp_path) -> None:
    """A seed of 2**63 or more was accepted, and failed inside an experiment's fit."""
    calls = _stub_experiments(monkeypatch)
    assert main(["reproduce", "system", "--seed", str(2**32 - 1), "--out", str(tmp_path)]) == 0
    assert calls == [("system", 2**32 - 1)]
    with pytest.raises(SystemExit) as exit_info:
        main(["reproduce", "system", "--seed", str(2**32), "--out", str(tmp_path)])
    assert exit_info.value.code == 2
    assert "--seed: expected an integer < 2**32 (at most 4294967295), got 4294967296" in capsys.readouterr().err
    assert len(calls) == 1


@pytest.mark.parametrize("kw, msg", [
    ({"seed": -1}, "seed: expected an integer >= 0, got -1"),
    ({"seed": 1.5}, "seed: expected an integer >= 0, got 1.5"),
    ({"quick": "yes"}, "quick: expected True or False"),
])
def test_run_experiment_checks_its_settings(tmp_path, kw, msg) -> None:
    from hrc.experiments import run_experiment

    with pytest.raises(hrc.InvalidArgumentError, match=msg):
        run_experiment("task-model", tmp_path, **kw)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("name", [["task-model"], None, 3])
def test_run_experiment_refuses_a_name_that_is_not_text(tmp_path, name) -> None:
    """A list was a TypeError (unhashable) in the lookup of the experiment."""
    from hrc.experiments import run_experiment

    with pytest.raises(hrc.UnknownNameError, match="experiment name: expected one of: plan-recognition"):
        run_experiment(name, tmp_path)
    assert list(tmp_path.iterdir()) == []


def test_lazy_prediction_names_are_listed_by_dir() -> None:
    import hrc.prediction

    assert set(hrc.prediction.__all__) <= set(dir(hrc.prediction))


def test_public_annotations_resolve_at_run_time() -> None:
    """typing.get_type_hints raised NameError for a stub-only alias (StepPatternName)."""
    import typing

    from hrc.recognition import Pipeline

    hints = typing.get_type_hints(Pipeline.desktop_task)
    assert hints["step_pattern"] == typing.Literal["symmetric1", "symmetric2", "asymmetric"]
    assert typing.get_type_hints(Pipeline.__init__)["lookahead"] == typing.Optional[hrc.PlanRecognizer]


def test_reproduce_writes_the_documented_outputs(tmp_path) -> None:
    pytest.importorskip("matplotlib")
    assert main(["reproduce", "plan-recognition", "--quick", "--out", str(tmp_path), "--seed", "3"]) == 0
    folder = tmp_path / "plan-recognition"
    results = json.loads((folder / "results.json").read_text())
    assert set(results) == {"experiment", "seed", "quick", "seconds", "paper", "measured", "config"}
    assert results["experiment"] == "plan-recognition" and results["seed"] == 3 and results["quick"] is True
    by_delta = results["measured"]["pr_accuracy_by_delta"]
    assert set(by_delta) == {"0", "-5", "-10", "-15", "-20", "-30", "-40", "-45"}
    assert all(0.0 <= v <= 1.0 for v in by_delta.values())
    # Less noise never makes recognition much worse: the curve falls from δ = 0 to δ = -45.
    assert by_delta["0"] > by_delta["-45"]
    report = (folder / "report.md").read_text()
    assert "paper" in report.lower() and ("Met" in report or "Missed" in report)
    for png in ("fig3_6_pr_vs_delta.png", "posterior_change_of_plan.png"):
        assert (folder / png).stat().st_size > 1000


def _layouts(a: np.ndarray) -> list[np.ndarray]:
    """The same values in C order, Fortran order, strided and reversed-stride views."""
    wide = np.zeros((a.shape[0], 2 * a.shape[1]))
    wide[:, ::2] = a
    return [np.ascontiguousarray(a), np.asfortranarray(a), wide[:, ::2], a[::-1][::-1],
            np.asfortranarray(a).astype(np.int64) if np.all(a == np.round(a)) else a]


def test_every_memory_layout_means_the_same_values() -> None:
    # A Fortran-ordered array is contiguous too; read as C order it would be silently transposed.
    theta = np.arange(8.0).reshape(2, 4)
    for t in _layouts(theta):
        np.testing.assert_array_equal(hrc.RlsPaa(4, 2, theta0=t).theta, theta)
    rng = np.random.default_rng(0)
    q, r = rng.normal(size=(7, 3)), rng.normal(size=(9, 3))
    want = hrc.dtw(q, r).distance
    for a in _layouts(q):
        for b in _layouts(r):
            assert hrc.dtw(a, b).distance == want
    cost = rng.random((6, 8))
    want = hrc.oedtw(cost, metric="precomputed").distance
    for c in _layouts(cost):
        assert hrc.oedtw(c, metric="precomputed").distance == want


def _integer_arguments() -> dict[str, Callable[[object], object]]:
    """Every integer argument of the extension, as a call taking the value under test."""
    t = np.linspace(0.0, 1.0, 60)
    v = np.sin(np.pi * t) ** 2
    model = hrc.SigmaLognormal.fit(t, np.stack([v, v, v], axis=1))
    return {
        "RlsPaa n_features": lambda n: hrc.RlsPaa(n, 2),
        "RlsPaa n_outputs": lambda n: hrc.RlsPaa(4, n),
        "RlsPaa.constant_gain n_features": lambda n: hrc.RlsPaa.constant_gain(n, 2, gain=1.0),
        "MseePropagator window": lambda n: hrc.MseePropagator(4, 3, window=n),
        "KroneckerMsee n_features": lambda n: hrc.KroneckerMsee(n, 3),
        "NoiseEstimator n": lambda n: hrc.NoiseEstimator(n),
        "SigmaLognormal.fit n_components": lambda n: hrc.SigmaLognormal.fit(t, v, n_components=n),
        "SigmaLognormal.fit n_starts": lambda n: hrc.SigmaLognormal.fit(t, v, n_starts=n),
        "SigmaLognormal.fit_bounds n_components": lambda n: hrc.SigmaLognormal.fit_bounds(t, v, n),
        "SigmaLognormal.initial_guesses n_components": lambda n: hrc.SigmaLognormal.initial_guesses(t, v, n),
        "SigmaLognormal.jacobian axis": lambda n: model.jacobian(t, axis=n),
        "SigmaLognormal.beta_jacobian axis": lambda n: model.beta_jacobian(t, np.tile([1.0, 0.0, 1.0], 3), axis=n),
        "dtw window": lambda n: hrc.dtw([1.0, 2.0], [1.0], window=n),
        "PlanRecognizer.best k": lambda n: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]})).best(n),
    }


@pytest.mark.parametrize("name", sorted(_integer_arguments()))
@pytest.mark.parametrize("value", [-1, -(2**70), 2.5, "3"])
def test_integer_arguments_refuse_negatives_and_non_integers_with_hrc_errors(name: str, value: object) -> None:
    # pyo3's own integer conversion raised OverflowError (negative counts) or TypeError, which
    # `except ValueError` does not catch.
    with pytest.raises(hrc.InvalidArgumentError) as err:
        _integer_arguments()[name](value)
    assert "integer" in str(err.value) or "half-width" in str(err.value) or "plans" in str(err.value)


@pytest.mark.parametrize("name", sorted(_integer_arguments()))
def test_integer_arguments_beyond_int64_meet_the_callee_s_own_limit(name: str) -> None:
    # 2**70 saturates: a size is then too large for its limit, an axis out of range, a window
    # or k no limit at all; never an OverflowError.
    try:
        _integer_arguments()[name](2**70)
    except hrc.HrcError:
        pass
    for ok in (1, np.int64(1)):
        _integer_arguments()[name](ok)


def _stub_parameters(fn: ast.FunctionDef, method: bool) -> list[tuple[str, str, object]]:
    """(name, "pos" | "kw", default) of a stub's parameters; defaults as Python values,
    sequences as lists (a stub may spell a list default as a tuple)."""
    def value(node: Optional[ast.expr]) -> object:
        if node is None:
            return inspect.Parameter.empty
        v = ast.literal_eval(node)
        return list(v) if isinstance(v, tuple) else v

    a = fn.args
    pos = a.posonlyargs + a.args
    defaults = [None] * (len(pos) - len(a.defaults)) + list(a.defaults)
    out = [(p.arg, "pos", value(d)) for p, d in zip(pos, defaults)]
    out += [(p.arg, "kw", value(d)) for p, d in zip(a.kwonlyargs, a.kw_defaults)]
    return out[1:] if method else out


def _runtime_parameters(obj: object) -> Optional[list[tuple[str, str, object]]]:
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None  # no text signature (properties, slot wrappers)
    return [(p.name, "kw" if p.kind is p.KEYWORD_ONLY else "pos",
             list(p.default) if isinstance(p.default, tuple) else p.default)
            for p in sig.parameters.values() if p.name not in ("self", "$self")]


def _stub_functions() -> list[tuple[str, object, ast.FunctionDef, bool]]:
    """(qualified name, the extension's object, its stub, whether it takes self) for every
    function and non-dunder method the stub declares (dunders get CPython's slot signatures)."""
    from pathlib import Path

    import hrc._core as core

    tree = ast.parse((Path(hrc.__file__).parent / "_core.pyi").read_text(encoding="utf-8"))
    out = []
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            out.append((node.name, getattr(core, node.name), node, False))
        elif isinstance(node, ast.ClassDef) and hasattr(core, node.name):
            cls = getattr(core, node.name)
            for fn in node.body:
                if not isinstance(fn, ast.FunctionDef) or (fn.name.startswith("__") and fn.name != "__init__"):
                    continue
                decorators = {getattr(d, "id", None) for d in fn.decorator_list}
                if "property" in decorators:
                    continue
                target = cls if fn.name == "__init__" else getattr(cls, fn.name)
                out.append((f"{node.name}.{fn.name}", target, fn, "staticmethod" not in decorators))
    return out


def test_extension_signatures_match_their_stubs() -> None:
    # help() and IDEs read __text_signature__, type checkers read _core.pyi: both must give
    # the same names, kinds and defaults. pyo3 shows a non-literal default (Count(3)) as `...`,
    # so such bindings spell their text signature out, and this keeps it true.
    checked, wrong = 0, []
    for name, obj, fn, method in _stub_functions():
        runtime = _runtime_parameters(obj)
        if runtime is None:
            continue
        checked += 1
        stub = _stub_parameters(fn, method)
        if stub != runtime:
            wrong.append(f"{name}: stub {stub} != runtime {runtime}")
    assert checked > 50, checked  # the walk found the extension's functions
    assert not wrong, "\n".join(wrong)


def test_stub_declares_every_public_name_of_the_extension() -> None:
    from pathlib import Path

    import hrc._core as core

    tree = ast.parse((Path(hrc.__file__).parent / "_core.pyi").read_text(encoding="utf-8"))
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            top.add(node.target.id)
        elif isinstance(node, ast.Assign):
            top |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        if isinstance(node, ast.ClassDef):
            members[node.name] = {f.name for f in node.body if isinstance(f, ast.FunctionDef)} | {
                f.target.id for f in node.body if isinstance(f, ast.AnnAssign) and isinstance(f.target, ast.Name)}
    public = {n for n in dir(core) if not n.startswith("_")}
    assert public <= top, sorted(public - top)
    undeclared = {c: sorted(m for m in vars(getattr(core, c)) if not m.startswith("_") and m not in members[c])
                  for c in members if hasattr(core, c)}
    assert not any(undeclared.values()), {c: m for c, m in undeclared.items() if m}


def _masked_entry_points() -> dict[str, Callable[[np.ndarray], object]]:
    """Array arguments of the extension and of the Python classes, as calls taking the array
    under test (float values 0, 1, 2, 3 or labels 1, 2, 3, 4)."""
    from hrc._arrays import real_array

    def qp(u: np.ndarray) -> object:
        x, s = hrc._core.safety_qp(u, np.eye(4)[:1], [0.5], np.full(4, 10.0))
        return x.tolist(), s

    return {
        "dtw query": lambda x: hrc.dtw(x, [0.0, 2.0]).distance,
        "dtw reference": lambda x: hrc.dtw([0.0, 2.0], x).distance,
        "oedtw labels": lambda x: hrc.oedtw(x.astype(np.int64), [1, 2], metric="mismatch").distance,
        "OpenEndDtw reference": lambda x: hrc.OpenEndDtw(x).push(1.0).distance,
        "OpenEndDtw vector sample": lambda x: hrc.OpenEndDtw(np.zeros((2, 4))).push(x).distance,
        "safety_qp u_ref": qp,
        "solve_separation t1": lambda x: hrc.solve_separation(x, np.ones(4), 0.5),
        "real_array": lambda x: real_array(x, "x").tolist(),
    }


@pytest.mark.parametrize("name", sorted(_masked_entry_points()))
def test_masked_values_are_refused_not_read(name: str) -> None:
    # Masked arrays are ndarray subclasses: numpy's conversions and the bindings' read the
    # values under the mask (999 here) and dropped the mask, silently.
    call = _masked_entry_points()[name]
    values = np.array([1.0, 2.0, 3.0, 4.0])
    hidden = np.ma.array(np.where([False, True, False, False], 999.0, values), mask=[0, 1, 0, 0])
    with pytest.raises(hrc.ShapeError, match=r"masked values are not supported \(1 of 4"):
        call(hidden)
    # Nothing masked: the same answer as the plain array.
    assert call(np.ma.array(values)) == call(values)
    assert call(np.ma.array(values, mask=np.zeros(4, bool))) == call(values)


def _masked_rows_entry_points() -> dict[str, Callable[[object], object]]:
    """(2, 4) float arguments of the extension and of the Python classes, as calls taking the
    rows under test."""
    from hrc._arrays import real_array

    return {
        "dtw query": lambda x: hrc.dtw(x, np.zeros((3, 4))).distance,
        "dtw reference": lambda x: hrc.dtw(np.zeros((3, 4)), x).distance,
        "OpenEndDtw reference": lambda x: hrc.OpenEndDtw(x).push(np.zeros(4)).distance,
        "RlsPaa theta0": lambda x: hrc.RlsPaa(4, 2, theta0=x).theta.tolist(),
        "real_array": lambda x: real_array(x, "x").tolist(),
    }


@pytest.mark.parametrize("name", sorted(_masked_rows_entry_points()))
def test_masked_rows_of_a_list_are_refused_not_read(name: str) -> None:
    # np.asarray (and the bindings' conversion of a nested list) stacks the rows' data and
    # drops their masks, while the same masked array passed directly is refused.
    call = _masked_rows_entry_points()[name]
    rows = np.array([[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]])
    hidden = np.ma.array([5.0, 999.0, 7.0, 8.0], mask=[0, 1, 0, 0])
    for given in ([rows[0], hidden], (rows[0], hidden), [np.ma.array(rows[0]), hidden]):
        with pytest.raises(hrc.ShapeError, match=r"\[1\]: masked values are not supported \(1 of 4"):
            call(given)
    # Rows with nothing masked: the same answer as the array.
    assert call([np.ma.array(rows[0]), np.ma.array(rows[1], mask=np.zeros(4, bool))]) == call(rows)
    assert call(list(rows)) == call(rows) == call(rows.tolist())


def test_masked_scalars_of_a_list_are_not_read_as_their_values() -> None:
    from hrc._arrays import real_array

    # A masked integer scalar: the bindings' labels read it through __index__, which ignores
    # the mask, and numpy's int() raised numpy.ma.MaskError (no hrc error) from real_array.
    masked_int = np.ma.array(5, mask=True)
    with pytest.raises(hrc.ShapeError, match=r"plan 'a'\[0\]: masked values are not supported"):
        hrc.PlanLibrary({"a": [masked_int, 2]})
    with pytest.raises(hrc.ShapeError, match="masked values are not supported"):
        real_array([masked_int, 2], "x")
    # A masked float scalar goes through float() in both: NaN, with numpy's warning.
    with pytest.warns(UserWarning, match="masked element to nan"):
        assert np.isnan(real_array([np.ma.masked, 2.0], "x")[0])
    with pytest.warns(UserWarning, match="masked element to nan"), pytest.raises(hrc.NonFiniteError):
        hrc.dtw([np.ma.masked, 2.0], [1.0])


def _float_entry_points() -> dict[str, Callable[[object], object]]:
    """Float array arguments of the extension (the Rust conversion, flat and nested) and of
    the Python classes, as calls taking the two values under test."""
    from hrc._arrays import real_array

    return {
        "dtw query": lambda x: hrc.dtw(x, [0.0, 2.0]).distance,
        "dtw query (2, 1)": lambda x: hrc.dtw(np.reshape(x, (2, 1)) if isinstance(x, np.ndarray)
                                              else [[v] for v in x], [[0.0], [2.0]]).distance,
        "solve_separation t1": lambda x: hrc.solve_separation(x, np.ones(2), 0.5),
        "real_array": lambda x: real_array(x, "x").tolist(),
        "real_array (2, 1)": lambda x: real_array(np.reshape(x, (2, 1)) if isinstance(x, np.ndarray)
                                                  else [[v] for v in x], "x").tolist(),
    }


@pytest.mark.parametrize("name", sorted(_float_entry_points()))
@pytest.mark.parametrize("text", [
    np.array(["1.5", "2"], dtype=object), np.array([b"1.5", b"2"], dtype=object),
    np.array([1.5, "2"], dtype=object), ["1.5", "2"], [1.5, b"2"], (1.5, "2"),
])
def test_text_is_refused_in_object_arrays_and_lists_as_in_text_arrays(name: str, text: object) -> None:
    # A text-dtype array was refused, but float() parses the same text as elements of an
    # object array (and numpy's float conversion of a list), so '1.5' was read as 1.5.
    call = _float_entry_points()[name]
    with pytest.raises(hrc.ShapeError, match="real numbers"):
        call(np.array(["1.5", "2"]))
    with pytest.raises(hrc.ShapeError, match="real numbers"):
        call(text)


@pytest.mark.parametrize("name", sorted(_float_entry_points()))
def test_numbers_in_object_arrays_stay_accepted(name: str) -> None:
    call = _float_entry_points()[name]
    want = call(np.array([1.5, 2.0]))
    for numbers in (np.array([1.5, 2], dtype=object), np.array([np.float32(1.5), np.int64(2)], dtype=object),
                    [1.5, np.uint8(2)], [np.float64(1.5), 2]):
        assert call(numbers) == want


def _label_entry_points() -> dict[str, Callable[[object], object]]:
    """Integer label and id arguments (a sequence, or one value for the names ending in
    "one"), as calls taking the labels or ids under test (values 0 and 1)."""
    def classifier(y: object) -> object:
        from hrc.recognition.lstm import TrajectoryTypeClassifier

        clf = TrajectoryTypeClassifier(["a", "b"], hidden=2, input_size=2)
        return clf.fit([np.zeros((2, 2))], [y], epochs=1) and None

    nets: list = []

    def action(a: object) -> object:
        from hrc.prediction import SemiAdaptableNet

        nets[:] = nets or [SemiAdaptableNet(past=1, future=1, hidden=2)]  # one random network
        return nets[0].predict(np.zeros((1, 3)), a).tolist()

    def recognizer(a: object) -> object:
        return hrc.PlanRecognizer(hrc.PlanLibrary({"p": [0, 1], "q": [1, 1]})).update(a)

    return {
        "PlanLibrary plan": lambda y: hrc.PlanLibrary({"p": y})["p"],
        "dtw mismatch query": lambda y: hrc.dtw(y, [0, 1], metric="mismatch").distance,
        "solve_separation forbid_human": lambda y: hrc.solve_separation([1.0, 2.0], [2.0, 1.0], 0.5, forbid_human=y),
        "TaskModel demonstration": lambda y: hrc.TaskModel.from_demonstrations([y]).nested(),
        "classifier labels": classifier,
        "PlanRecognizer.update one": recognizer,
        "OpenEndDtw mismatch push one": lambda a: hrc.OpenEndDtw([0, 1], metric="mismatch").push(a).distance,
        "SemiAdaptableNet action one": action,
    }


@pytest.mark.parametrize("name", sorted(_label_entry_points()))
def test_bools_are_not_labels_in_any_form(name: str) -> None:
    # bool arrays were refused as labels while lists of Python bools were read as 0s and 1s
    # (and a Python True as action 1): a bool is not a label or an id, in either form.
    call = _label_entry_points()[name]
    if name.endswith("one"):
        given, bools = 1, (True, np.True_, np.array(True))
    else:
        given, bools = [0, 1], ([False, True], (False, True), [0, True], np.array([False, True]))
    want = call(given)
    for b in bools:
        with pytest.raises(hrc.ShapeError, match="bool"):
            call(b)
    # Integers in any form, and integral floats where ids were read from floats, still are.
    ints = ([np.int64(1), np.int32(1), np.uint8(1)] if name.endswith("one")
            else [np.array([0, 1]), np.array([0, 1], dtype=np.int32), [np.int64(0), np.uint8(1)], range(2)])
    if name in ("SemiAdaptableNet action one", "TaskModel demonstration"):
        ints += [1.0, np.float64(1.0)] if name.endswith("one") else [[0.0, 1.0], np.array([0.0, 1.0])]
    for v in ints:
        assert call(v) == want


def _number_arguments() -> dict:
    """Every float argument of the extension, as a call taking its value (the rest valid)."""
    from hrc._core import uncertainty_radii
    from hrc.safety import lrmate200id7l

    t = np.linspace(0.0, 1.0, 30)
    v = 0.3 * np.exp(-((np.log(t + 0.05) + 1.0) ** 2) / (2 * 0.3**2))
    model = hrc.SigmaLognormal.fit(t, np.stack([v, v, v], axis=1))
    robot = lrmate200id7l()
    monitor = hrc.SeparationMonitor()
    d = np.array([0.1, 0.0, 0.0])

    def adapter():
        return hrc.LognormalAdapter(model)

    out = {
        "RlsPaa forgetting": lambda x: hrc.RlsPaa(4, 2, forgetting=x),
        "RlsPaa lambda2": lambda x: hrc.RlsPaa(4, 2, lambda2=x),
        "RlsPaa init_gain": lambda x: hrc.RlsPaa(4, 2, init_gain=x),
        "RlsPaa max_trace": lambda x: hrc.RlsPaa(4, 2, max_trace=x),
        "RlsPaa.constant_gain gain": lambda x: hrc.RlsPaa.constant_gain(4, 2, gain=x),
        "NoiseEstimator memory": lambda x: hrc.NoiseEstimator(3, memory=x),
        "NoiseEstimator floor": lambda x: hrc.NoiseEstimator(3, floor=x),
        "PlanRecognizer beta": lambda x: hrc.PlanRecognizer(hrc.PlanLibrary({"a": [1]}), beta=x),
        "uncertainty_radii k": lambda x: uncertainty_radii(np.eye(3), k=x),
        "solve_separation t_o": lambda x: hrc.solve_separation([1.0, 2.0], [2.0, 1.0], x),
        "OpenEndDtw.push x": lambda x: hrc.OpenEndDtw([0.0, 1.0]).push(x),
        "SigmaLognormal.displacement t0": lambda x: model.displacement(x, 1.0),
        "SigmaLognormal.displacement t1": lambda x: model.displacement(0.0, x),
        "LognormalAdapter.update_sample t": lambda x: adapter().update_sample(x, d),
        "LognormalAdapter.update_goal t": lambda x: adapter().update_goal(x, d, d),
        "LognormalAdapter.update_goal t_v": lambda x: adapter().update_goal(0.5, d, d, t_v=x),
        "LognormalAdapter.step t": lambda x: adapter().step(x, d),
        "LognormalAdapter.step t_v": lambda x: adapter().step(0.5, d, d, t_v=x),
        "LognormalAdapter.final_time t": lambda x: adapter().final_time(x),
        "LognormalAdapter.displacement a": lambda x: adapter().displacement(x, 0.5),
        "SafetyController.protective_distance v_r": lambda x: monitor.protective_distance(x),
        "SeparationMonitor.speed_limit separation": lambda x: monitor.speed_limit(x),
        "SeparationMonitor.evaluate separation": lambda x: monitor.evaluate(separation=x, robot_speed=0.1),
        "SeparationMonitor.evaluate robot_speed": lambda x: monitor.evaluate(separation=1.0, robot_speed=x),
    }
    for name in ("threshold", "horizon", "threshold_fraction", "goal_scale", "forget", "distance_fraction"):
        out[f"LognormalAdapter {name}"] = lambda x, name=name: hrc.LognormalAdapter(model, **{name: x})
    for name in ("d_min", "k_phi", "eta", "dt"):
        out[f"SafetyController {name}"] = lambda x, name=name: hrc.SafetyController(robot, **{name: x})
    for name in ("human_speed", "reaction_time", "deceleration", "intrusion", "human_uncertainty",
                 "robot_uncertainty", "stop_speed"):
        out[f"SeparationMonitor {name}"] = lambda x, name=name: hrc.SeparationMonitor(**{name: x})
    return out


# A valid value of each argument (the defaults' neighbourhood; 0.5 is in range for all).
_GOOD_NUMBER = 0.5


@pytest.mark.parametrize("name", sorted(_number_arguments()))
@pytest.mark.parametrize("value", ["0.5", b"0.5", True, np.True_, np.array([0.5]), [0.5], 0.5j, np.complex128(0.5),
                                   np.array("0.5", dtype=object), None, 10**400],
                         ids=["str", "bytes", "bool", "np.bool", "array(1,)", "list", "complex", "np.complex",
                              "object0d", "None", "bigint"])
def test_number_arguments_refuse_what_is_not_one_real_number(name: str, value: object) -> None:
    """pyo3's float conversion read True as 1.0 (a forgetting factor, a human speed of 1 m/s)
    and raised TypeError or OverflowError on text, lists and huge ints, outside hrc's errors."""
    if value is None and ("max_trace" in name or "t_v" in name):
        _number_arguments()[name](value)  # None is their documented "not given"
        return
    with pytest.raises(hrc.ShapeError, match="expected one real number") as err:
        _number_arguments()[name](value)
    if "push" not in name and "t_o" not in name:  # the two read by hand name the argument in the message
        arg = name.split()[-1]
        assert any(f"'{arg}'" in note for note in getattr(err.value, "__notes__", [])), err.value.__notes__


@pytest.mark.parametrize("name", sorted(_number_arguments()))
def test_number_arguments_accept_every_real_number_type_alike(name: str) -> None:
    import fractions

    call = _number_arguments()[name]

    def outcome(x):
        try:
            r = call(x)
        except hrc.HrcError as e:  # a value out of this argument's range: the same refusal
            return type(e).__name__, str(e)
        if isinstance(r, np.ndarray):
            return r.tobytes()
        if " at 0x" in repr(r):  # no repr of its own: its properties
            return {k: repr(getattr(r, k)) for k in dir(r) if not k.startswith("_") and not callable(getattr(r, k))}
        return repr(r)

    for x in (_GOOD_NUMBER, 1.0):
        expect = outcome(x)
        for same in (np.float64(x), np.float32(x), np.array(x), fractions.Fraction(x)):
            assert outcome(same) == expect, (same, x)
        if x == 1.0:
            assert outcome(1) == outcome(np.int64(1)) == expect


def test_every_public_name_has_a_runtime_docstring() -> None:
    # help(hrc.RlsPaa) and help(hrc.PlanLibrary) were empty: their docs lived in the stub only.
    import importlib

    for module in ("hrc", "hrc.prediction", "hrc.recognition", "hrc.planning", "hrc.safety"):
        m = importlib.import_module(module)
        for name in m.__all__:
            obj = getattr(m, name)
            if callable(obj):
                assert len(inspect.getdoc(obj) or "") >= 20, f"{module}.{name}"
