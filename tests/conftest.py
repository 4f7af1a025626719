"""Shared paths and fixtures of the sphysics2d tests.

The original SPHysics2D case files and the outputs of the original programs
live beside the repository, in ``../shared`` (not part of the project); tests
that need them skip with the reason when they are absent.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

#: Hypothesis profiles: "quick" for the default run, "long" (thousands of
#: examples) with ``pytest --fuzz-long``, which also runs the tests marked
#: fuzz_long.
settings.register_profile("quick", max_examples=25, deadline=None,
                          derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("long", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])


def pytest_addoption(parser):
    parser.addoption("--fuzz-long", action="store_true",
                     help="the long fuzz campaign: thousands of malformed "
                          "inputs of each kind, fresh seeds (an hour or more)")


def pytest_configure(config):
    # the tiers: the default run is every test but the long fuzz campaign
    # (what CI runs); `-m "not slow"` leaves out the validation runs too
    # (a few minutes, for quick work); --fuzz-long adds the campaign
    config.addinivalue_line(
        "markers", "slow: a validation run, 20 s or more (deselect with "
                   "-m 'not slow')")
    config.addinivalue_line(
        "markers", "fuzz_long: the long fuzz campaign, run with --fuzz-long")
    settings.load_profile("long" if config.getoption("--fuzz-long") else "quick")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--fuzz-long"):
        return
    skip = pytest.mark.skip(reason="the long fuzz campaign: run with "
                                   "pytest --fuzz-long")
    for item in items:
        if "fuzz_long" in item.keywords:
            item.add_marker(skip)

REPO = Path(__file__).resolve().parents[1]


def package_env(**extra: str) -> dict:
    """The environment of a child ``python -m sphysics2d`` that imports the
    same package as the tests: the installed one (CI) or the source tree
    (a development setup that put it on PYTHONPATH)."""
    import os

    import sphysics2d

    here = str(Path(sphysics2d.__file__).resolve().parents[1])
    rest = os.environ.get("PYTHONPATH", "")
    return dict(os.environ, PYTHONPATH=here + (os.pathsep + rest if rest else ""),
                **extra)

SHARED = REPO.parent / "shared"
#: Outputs of the original generator and solver (``CaseN/``, ``CaseN_early/``).
REFERENCE_DIR = SHARED / "reference"
#: The case files shipped with SPHysics2D v2.2.
CASES_DIR = SHARED / "sphysics" / "cases"
#: The numbers of the shipped 2-D cases.
CASE_NUMBERS = (1, 2, 3, 4, 6, 7, 8)


def reference_folder(name: str) -> Path:
    """``REFERENCE_DIR / name``, or skip the calling test with the reason."""
    folder = REFERENCE_DIR / name
    if not folder.is_dir():
        pytest.skip(f"outputs of the original SPHysics2D not found at {folder}")
    return folder


def shipped_case(number: int) -> Path:
    """The shipped ``Case<number>.txt``, or skip the calling test."""
    path = CASES_DIR / f"Case{number}.txt"
    if not path.is_file():
        pytest.skip(f"original SPHysics2D case file not found at {path}")
    return path


def reference_case_file(name: str) -> Path:
    """The case file that produced the reference folder ``name``."""
    folder = reference_folder(name)
    candidates = sorted(folder.glob("Case*.txt"))
    if not candidates:
        pytest.skip(f"no case file in {folder}")
    return candidates[0]


@pytest.fixture
def case_lines():
    """Lines of a shipped case file (CRLF removed), for making variants."""

    def lines(number: int) -> list[str]:
        return shipped_case(number).read_text().replace("\r", "").split("\n")

    return lines
