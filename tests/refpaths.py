"""Where the original SPHysics2D outputs are (../shared/reference beside the repo)."""

from pathlib import Path

import pytest

REFERENCE = Path(__file__).resolve().parents[1].parent / "shared" / "reference"
CASES = Path(__file__).resolve().parents[1].parent / "shared" / "sphysics" / "cases"


def reference(name: str) -> Path:
    """The reference folder ``name``, or skip the test with the reason."""
    folder = REFERENCE / name
    if not folder.is_dir():
        pytest.skip(f"reference outputs of the original not found at {folder}")
    return folder
