"""Every script in benchmarks/ runs, in its quick mode, after the README's
install exactly as written (no meson on PATH, no activated venv).

The figures of a quick run are not measurements and are not checked; what
is checked is that the script ends cleanly and prints its machine line and
its table.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from refpaths import REFERENCE

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"

# script -> (extra arguments, a line the table must contain, needs ../shared)
SCRIPTS = {
    "bench_cases.py": ([], "ns/ps CPU", False),
    "bench_threads.py": ([], "speed-up", False),
    "bench_paper_cases.py": ([], "to tmax (s)", False),
    "bench_pays_nothing.py": (["--lean-cache", "{tmp}/lean"], "full / water-only:",
                              False),
    "bench_agreement.py": ([], "KE RMS", True),
    "compare_case8.py": (["-o", "{tmp}/case8"], "ENERGY, RMS difference", True),
    "bench_accuracy.py": (["-o", "{tmp}/accuracy"], "accuracy.md", True),
    "bench_sweep.py": (["-o", "{tmp}/sweep"], "speed-up", False),
    "bench_walls.py": ([], "mDBC/DBC", False),
}


def test_every_benchmark_is_listed():
    scripts = {p.name for p in BENCH.glob("*.py") if p.name != "benchlib.py"}
    assert scripts == set(SCRIPTS)


#: Benchmarks whose quick mode takes a minute or more (they build a second
#: core, or start a Dask cluster).
SLOW = {"bench_pays_nothing.py", "bench_sweep.py"}


@pytest.mark.parametrize("script", [
    pytest.param(s, marks=pytest.mark.slow) if s in SLOW else s
    for s in sorted(SCRIPTS)])
def test_benchmark_quick(script, tmp_path):
    extra, expect, needs_shared = SCRIPTS[script]
    if needs_shared and not REFERENCE.is_dir():
        pytest.skip(f"needs the original's outputs in {REFERENCE}")
    if script == "bench_threads.py":
        from sphysics2d import core
        if not core.threads()[1]:
            pytest.skip("core built without OpenMP")
    # PATH without the venv's bin: the script must not rely on an activated venv
    env = dict(os.environ, PATH="/usr/bin:/bin", OMP_NUM_THREADS="1")
    args = [a.format(tmp=tmp_path) for a in extra]
    out = subprocess.run([sys.executable, str(BENCH / script), "--quick", *args],
                         cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.startswith("machine: "), out.stdout[:500]
    assert "commit" in out.stdout.splitlines()[0]
    assert expect in out.stdout, out.stdout[-3000:]
    assert "Traceback" not in out.stderr


FAKE_ORIGINAL = """#!{python}
# Stands for a user's build of the original: checks that the benchmark
# rewrote tmax (INDAT line 31), spends a little CPU, writes RESTART.
import sys
lines = open("INDAT").read().splitlines()
if abs(float(lines[30]) - {until}) > 1e-12:
    sys.exit(3)
sum(i * i for i in range(300000))
open("RESTART", "w").write("      40  0.20000000E-02       1  0.50000000E-04\\n")
"""


def test_bench_cases_runs_the_users_original_alternately(tmp_path):
    """--original DIR: the user's build runs in a scratch copy of its folder
    to our window, its steps from its RESTART; a folder without a build is
    named in the table, not a traceback."""
    indat = REFERENCE / "Case1" / "INDAT"
    if not indat.is_file():
        pytest.skip(f"needs the original's INDAT in {REFERENCE}")
    orig = tmp_path / "orig"
    (orig / "Case1").mkdir(parents=True)
    (orig / "Case1" / "INDAT").write_text(indat.read_text())
    solver = orig / "Case1" / "SPHYSICS_2D"
    solver.write_text(FAKE_ORIGINAL.format(python=sys.executable, until=0.002))
    solver.chmod(0o755)
    (orig / "Case3").mkdir()
    out = subprocess.run([sys.executable, str(BENCH / "bench_cases.py"),
                          "--quick", "--original", str(orig), "--repeat", "2",
                          "Case1", "Case3"],
                         cwd=tmp_path, capture_output=True, text=True,
                         timeout=600, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert out.returncode == 0, out.stderr[-3000:]
    assert f"the builds in {orig}" in out.stdout
    row = next(line for line in out.stdout.splitlines()
               if line.startswith("Case1  double"))
    original, speedup = row.split()[-2:]
    assert float(original) > 0 and speedup.endswith("x")
    # the stand-in's own figure, not the reference README's (1668 ns)
    assert original != "1668"
    assert (solver.parent / "RESTART").exists() is False   # a scratch copy ran
    assert "Case3  original not run" in out.stdout
    assert "no executable SPHYSICS_2D" in out.stdout


def test_bench_threads_takes_the_single_core(tmp_path):
    """--precision single: the original's cases on the single core; a TOML
    scene is named as not run, not a traceback."""
    from sphysics2d import core
    if not core.threads()[1]:
        pytest.skip("core built without OpenMP")
    out = subprocess.run([sys.executable, str(BENCH / "bench_threads.py"),
                          "--quick", "--no-loaded", "--precision", "single",
                          "Case1", "granular_collapse_lajeunesse_coarse"],
                         cwd=tmp_path, capture_output=True, text=True,
                         timeout=600, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert out.returncode == 0, out.stderr[-3000:]
    assert "single precision" in out.stdout
    assert any(line.startswith("Case1 ") and line.rstrip().endswith("|")
               for line in out.stdout.splitlines()), out.stdout
    assert "granular_collapse_lajeunesse_coarse not run" in out.stdout
