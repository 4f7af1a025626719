"""The documentation: the Sphinx site builds without a warning, and the
README stays a short front door that keeps the set-up commands CI runs.

The site (``docs/``, MyST Markdown, the API reference from the installed
package's docstrings) is built exactly as ``README.md`` says, with warnings
as errors, into a temporary folder.  The README must keep its two set-up
commands byte for byte (``.ci/run`` takes the test command from between
the ``test-command`` markers).  No page tells the project's history: a page
says what the software does and what was measured.
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys

import pytest

from conftest import REPO

DOCS = REPO / "docs"
README = REPO / "README.md"

#: The two commands of the README's "Set up" section, as a new user copies
#: them: the first runs the bundled dam break, the second the test suite.
RUN_COMMAND = (
    "apt-get update && apt-get install -y gfortran python3-dev python3-venv"
    " && python3 -m venv .venv && .venv/bin/pip install . && "
    ".venv/bin/sphysics2d run cases/dambreak_box.txt --until 0.6 "
    "-o runs/dambreak --picture")
TEST_COMMAND = (
    "apt-get update && apt-get install -y gfortran python3-dev python3-venv"
    " && python3 -m venv .venv && .venv/bin/pip install '.[test]' && "
    ".venv/bin/python -m pytest -q -n 2 tests")

#: Phrases that tell the development history instead of the software.
HISTORY = [
    r"\bissues? #?\d+",
    r"\bPR #?\d+",
    r"\bbefore this change",
    r"\bsessions?\b",
    r"\bwhat was wrong\b",
    r"\bwhat changed\b",
    r"\b(?:main|speed) branch\b",
    r"\bbefore \(main\)",
    r"\bwork in progress\b",
    r"\bpull request\b",
]

#: Files outside docs/ that a page includes.
INCLUDED = [REPO / "cases" / "README_toml.md"]


def _pages():
    pages = [p for p in DOCS.rglob("*.md") if "_build" not in p.parts]
    return [README, *sorted(pages), *INCLUDED]


def _missing_tools():
    for module in ("sphinx", "myst_parser", "pydata_sphinx_theme"):
        if importlib.util.find_spec(module) is None:
            return module
    return None


@pytest.mark.slow
def test_site_builds_without_warnings(tmp_path):
    missing = _missing_tools()
    if missing:
        pytest.skip(f"{missing} is not installed (pip install '.[docs]')")
    out = tmp_path / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(DOCS), str(out)],
        capture_output=True, text=True, cwd=REPO)
    assert proc.returncode == 0, (
        f"sphinx failed (exit {proc.returncode}):\n{proc.stderr[-6000:]}")
    for page in ("index", "install", "cli", "python", "cases", "outputs",
                 "restarts", "threads", "options", "api", "model",
                 "validation/index", "performance", "design"):
        assert (out / f"{page}.html").is_file(), f"{page}.html not built"
    api = (out / "api.html").read_text(encoding="utf-8")
    for name in ("sphysics2d.simulation.Simulation", "sphysics2d.load"):
        assert f'id="{name}"' in api, f"{name} missing from the API page"


def test_readme_is_a_front_door():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 220, f"README.md has {len(lines)} lines (at most 220)"


def test_readme_keeps_the_set_up_commands():
    text = README.read_text(encoding="utf-8")
    assert f"```\n{RUN_COMMAND}\n```" in text
    assert (f"<!-- test-command -->\n```\n{TEST_COMMAND}\n```\n"
            "<!-- /test-command -->") in text
    # .ci/run's extraction gives back exactly the test command
    block = re.search(r"<!-- test-command -->\n(.*?)<!-- /test-command -->",
                      text, re.S).group(1)
    command = [line for line in block.splitlines()
               if line and not line.startswith("```")]
    assert command == [TEST_COMMAND]
    setup = text.index("## Set up")
    assert text.index(RUN_COMMAND) > setup
    assert text.index(TEST_COMMAND) > text.index(RUN_COMMAND)


@pytest.mark.parametrize("page", _pages(),
                         ids=lambda p: str(p.relative_to(REPO)))
def test_no_page_tells_history(page):
    text = page.read_text(encoding="utf-8")
    for pattern in HISTORY:
        for m in re.finditer(pattern, text, re.I):
            line = text.count("\n", 0, m.start()) + 1
            pytest.fail(f"{page.relative_to(REPO)}:{line}: {m.group(0)!r} "
                        "tells the history; say what the software does "
                        "and what was measured")
