"""The README's Python examples run as written, and say what they return.

A top-level expression whose line ends in a comment that opens with a Python literal, such as
``r.distance, r.end  # (0.0, 2): ...``, is evaluated and compared with that literal, so the
README cannot drift from the library. Comments in words ("signed distance (m)") are prose.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path
from typing import Any, Optional

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def _blocks() -> list[str]:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "the README shows no Python example"
    return blocks


def _claimed(line: str) -> Optional[tuple[Any, str]]:
    """The literal a line's comment opens with (up to ": " or the end), if it is one."""
    if "#" not in line:
        return None
    comment = line.split("#", 1)[1].strip()
    text = comment.split(": ", 1)[0].strip()
    try:
        return ast.literal_eval(text), text
    except (ValueError, SyntaxError):
        return None


def _same(got: Any, claimed: Any) -> bool:
    """Equal, floats to the README's rounding (half a unit in the second decimal)."""
    if isinstance(claimed, tuple) and not isinstance(got, tuple) and len(claimed) == 1:
        claimed = claimed[0]
    if isinstance(claimed, (tuple, list)):
        got = tuple(got) if isinstance(got, (tuple, list)) else got
        return isinstance(got, tuple) and len(got) == len(claimed) and all(map(_same, got, claimed))
    if isinstance(claimed, float):
        return bool(np.isclose(float(got), claimed, rtol=0.0, atol=0.005))
    return got == claimed and type(got) is type(claimed)


def test_readme_python_examples_run_and_return_what_they_say() -> None:
    checked = []
    for code in _blocks():
        lines = code.splitlines()
        namespace: dict[str, Any] = {}
        for node in ast.parse(code).body:
            source = ast.get_source_segment(code, node)
            if isinstance(node, ast.Expr):
                got = eval(compile(ast.Expression(node.value), str(README), "eval"), namespace)
                claim = _claimed(lines[(node.end_lineno or node.lineno) - 1])
                if claim is not None:
                    assert _same(got, claim[0]), f"README: {source} gives {got!r}, the README says {claim[1]}"
                    checked.append(source)
            else:
                exec(compile(ast.Module([node], type_ignores=[]), str(README), "exec"), namespace)
    # the README's claims: DTW (0.0, 2), corrected action 2, next actions, shapes, the task model
    assert len(checked) >= 5, checked
