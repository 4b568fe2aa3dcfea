"""Shared fixtures. ``../shared/reference`` holds the public URDFs when the suite runs in CI."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

REPO = Path(__file__).resolve().parents[1]
REFERENCE = REPO.parent / "shared" / "reference"


@pytest.fixture(scope="session")
def reference_dir() -> Path:
    """Folder of the public robot URDFs; skips only where the optional folder is absent."""
    if not REFERENCE.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"{REFERENCE} must be present in CI")
        pytest.skip(f"{REFERENCE} not present")
    return REFERENCE
