"""What every benchmark prints first: the machine, the commit, the core.

A figure without its machine means little (Intel and AMD machines of the
same kind differ by tens of per cent), so each table starts with the CPU's
model name, the core count, the git revision of the package measured and
how its core was built.  ``--quick`` (every script has it) runs a very
short version that checks the script works, as CI does; its numbers are
not measurements.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
# the package finds the validation data through this (a benchmark may be
# started from any folder)
if SHARED.is_dir():
    os.environ.setdefault("SPHYSICS2D_SHARED", str(SHARED))


def cpu_name() -> str:
    """The CPU's model name as the kernel reports it."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_revision() -> str:
    """The commit of the working tree measured (with '+changes' if dirty)."""
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=10",
                              "HEAD"], capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True,
                               text=True, check=True).stdout.strip()
        return rev + ("+changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown (not a git checkout)"


def machine_line() -> str:
    import sphysics2d
    from sphysics2d import core
    n, openmp = core.threads()
    return (f"machine: {cpu_name()}, {os.cpu_count()} cores; sphysics2d "
            f"{sphysics2d.__version__} at commit {git_revision()}; core "
            f"{'with' if openmp else 'without'} OpenMP")


def print_machine() -> None:
    print(machine_line(), flush=True)


def add_quick(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--quick", action="store_true",
                    help="a very short run that checks the script works "
                         "(what CI runs); its figures are not measurements")


def reference_missing(*parts: str) -> str | None:
    """Why a benchmark that needs ../shared cannot run, or None."""
    path = SHARED.joinpath(*parts)
    return None if path.exists() else f"{path} is absent"
