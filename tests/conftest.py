"""Shared fixtures.

``real_data``: the folder of real third-party data named by ``HRC_REAL_DATA``. Unset, the
tests that need it are skipped with a reason; set but missing, they fail (CI sets it).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def real_data() -> Path:
    value = os.environ.get("HRC_REAL_DATA")
    if not value:
        pytest.skip("HRC_REAL_DATA is not set: the real third-party data tests are skipped")
    path = Path(value)
    if not path.is_dir():
        pytest.fail(f"HRC_REAL_DATA={value} is set but is not a folder")
    return path
