"""The extension's stub (``hrc/_core.pyi``) says what the compiled module is.

mypy's stubtest imports ``hrc._core`` and compares every name, signature (argument names,
kinds, defaults), property and class of the stub with the runtime objects: a binding changed
without its stub (or the reverse) fails here.
"""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_stub_matches_the_compiled_module() -> None:
    pytest.importorskip("mypy.stubtest", reason="mypy is a test dependency (pip install '.[test]')")
    run = subprocess.run([sys.executable, "-m", "mypy.stubtest", "hrc._core"], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
