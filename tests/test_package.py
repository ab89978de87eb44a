"""The package as a user meets it: a light import, the CLI, the report format."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import hrc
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
