"""Speed of the solver on the original SPHysics2D cases: ns per particle-step.

Runs each case for a window of simulated time (all outputs off) and prints
one fixed-width table: particles, steps, wall and CPU seconds, ns per
particle-step (wall and CPU, each step with its two force evaluations as in
the original), and the original's figure.

    python benchmarks/bench_cases.py            # all seven cases for 0.3 s
    python benchmarks/bench_cases.py --full     # to each case's tmax
    python benchmarks/bench_cases.py --threads 2
    python benchmarks/bench_cases.py --precision both   # double and single
    python benchmarks/bench_cases.py --original DIR --repeat 3
    python benchmarks/bench_cases.py --quick    # a check that it runs

The original is never built here.  ``--original DIR`` takes a folder where
the user built SPHysics2D by hand, one subfolder per case (``DIR/Case1``,
...), each holding what the original's generator wrote for that case
(INDAT, IPART and the other input files) and the solver it built (an
executable whose name starts with ``SPHYSICS_2D``).  The benchmark runs it
in a scratch copy of that folder, to the same simulated time as ours (it
rewrites tmax, INDAT line 31, in the copy), alternately with ours, and
takes the fastest of ``--repeat`` runs of each: its user CPU time over the
steps of its RESTART file times np.  Without ``--original`` the column is
the reference README's figure (../shared/reference/README.md, user CPU over
steps x np, gfortran -O3), taken on another CPU, and the table says so.

One thread unless --threads says otherwise: the original runs on one, and
the speed-up column compares CPU time (with threads, CPU exceeds wall).
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from benchlib import SHARED, add_quick, print_machine
from sphysics2d import core
from sphysics2d.input.casefile import UnsupportedFeature, read_case_file
from sphysics2d.simulation import Simulation

ORIGINAL_NS = {"Case1": 1668, "Case2": 1716, "Case3": 1114, "Case4": 1216,
               "Case6": 2507, "Case7": 2455, "Case8": 1714}
BUNDLED = {"Case1": "dambreak_box.txt", "Case2": "dambreak_wet_bed_gate.txt"}


def case_path(name: str) -> Path | None:
    p = SHARED / "sphysics" / "cases" / f"{name}.txt"
    if p.exists():
        return p
    if name in BUNDLED:
        return Path(__file__).resolve().parents[1] / "cases" / BUNDLED[name]
    return None


def measure(name: str, until: float | None, precision: int = 2):
    sim = Simulation.from_sphysics_case(case_path(name),
                                        search_dirs=[SHARED / "sphysics" / "cases"],
                                        precision=precision)
    wall0, cpu0 = time.perf_counter(), time.process_time()
    sim.run(until=until)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    psteps = sim.itime * sim.np
    return sim, wall, cpu, 1e9 * wall / psteps, 1e9 * cpu / psteps


class OriginalError(RuntimeError):
    """The user's build of the original cannot be run as asked."""


def original_solver(folder: Path) -> Path:
    """The executable the user built in ``folder`` (SPHYSICS_2D...)."""
    found = sorted(p for p in folder.glob("SPHYSICS_2D*")
                   if p.is_file() and os.access(p, os.X_OK))
    if not found:
        raise OriginalError(f"{folder}: no executable SPHYSICS_2D* (build the "
                            "original's solver for this case there)")
    if not (folder / "INDAT").is_file():
        raise OriginalError(f"{folder}: no INDAT (run the original's generator "
                            "on the case file there)")
    return found[0]


def run_original(folder: Path, until: float | None) -> tuple[int, int, float, float]:
    """Run the user's original for ``folder``'s case in a scratch copy, to
    ``until`` (None: the case's own tmax): (np, steps, wall s, user CPU s)."""
    solver = original_solver(folder)
    with tempfile.TemporaryDirectory(prefix="sph_original_") as tmp:
        work = Path(tmp) / folder.name
        shutil.copytree(folder, work)
        indat = (work / "INDAT").read_text().splitlines(True)
        if len(indat) < 47:
            raise OriginalError(f"{folder / 'INDAT'}: {len(indat)} lines, the "
                                "original's generator writes 47")
        try:
            n_particles = int(indat[25].split()[0])
        except (ValueError, IndexError):
            raise OriginalError(f"{folder / 'INDAT'}, line 26: np is "
                                f"{indat[25].strip()!r}") from None
        if until is not None:
            indat[30] = f"{until:.8e}\n"
            (work / "INDAT").write_text("".join(indat))
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime
        wall0 = time.perf_counter()
        with open(work / "sph.out", "w") as log:
            done = subprocess.run([str(work / solver.name)], cwd=work,
                                  stdin=subprocess.DEVNULL, stdout=log,
                                  stderr=subprocess.STDOUT)
        wall = time.perf_counter() - wall0
        cpu = resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime - before
        if done.returncode != 0:
            raise OriginalError(f"{solver} ended with status {done.returncode} "
                                f"(its log: sph.out)")
        restart = work / "RESTART"
        try:
            steps = int((restart.read_text().split() or ["?"])[0])
        except (OSError, ValueError):
            raise OriginalError(f"{solver} wrote no readable RESTART (its step "
                                "count)") from None
    return n_particles, steps, wall, cpu


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=list(ORIGINAL_NS))
    ap.add_argument("--until", type=float, default=0.3,
                    help="simulated time per case (s), default 0.3")
    ap.add_argument("--full", action="store_true", help="run to tmax")
    ap.add_argument("--threads", type=int, default=1,
                    help="threads (default 1)")
    ap.add_argument("--precision", choices=("double", "single", "both"),
                    default="double",
                    help="the core's arithmetic (single: water cases without "
                         "a Riemann solver; both: a row of each)")
    ap.add_argument("--original", type=Path, metavar="DIR",
                    help="folder of the user's builds of the original, one "
                         "subfolder per case (the module doc)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs of each, alternating; the fastest is shown")
    add_quick(ap)
    args = ap.parse_args(argv)
    if args.quick:
        args.until, args.full = 0.002, False
    if args.original is not None and not args.original.is_dir():
        ap.error(f"--original {args.original}: not a folder")
    core.set_threads(args.threads)
    until = None if args.full else args.until
    precisions = {"double": [2], "single": [1], "both": [2, 1]}[args.precision]
    print_machine()
    print(f"threads used: {core.threads()[0]}; to t = "
          f"{'tmax' if args.full else args.until} s; fastest of {args.repeat}")
    if args.original is None:
        print("original: the reference README's figures (user CPU, gfortran "
              "-O3), taken on another CPU: the speed-up is a ratio across "
              "machines")
    else:
        print(f"original: the builds in {args.original}, run alternately "
              "with ours on this machine")
    head = (f"{'case':6s} {'prec':6s} {'np':>6s} {'steps':>7s} {'t_end':>7s} "
            f"{'wall s':>8s} {'CPU s':>8s} {'ns/ps wall':>11s} "
            f"{'ns/ps CPU':>10s} {'original':>9s} {'speed-up':>9s}")
    print(head)
    print("-" * len(head))
    for name in args.cases:
        if case_path(name) is None:
            print(f"{name:6s} not run: its case file is in ../shared/sphysics/cases, "
                  "which is absent")
            continue
        best: dict[int, tuple] = {}
        runs = [p for p in precisions if p == 2 or single_runs(name)]
        # the user's original, measured here, or the reference README's figure
        orig_ns = None if args.original is not None else ORIGINAL_NS.get(name)
        orig_measured, orig_error = [], None
        try:
            for _ in range(max(args.repeat, 1)):
                for p in runs:
                    got = measure(name, until, p)
                    if p not in best or got[4] < best[p][4]:
                        best[p] = got
                if args.original is not None and orig_error is None:
                    try:
                        n_o, steps_o, _, cpu_o = run_original(
                            args.original / name, until)
                        orig_measured.append(1e9 * cpu_o / max(steps_o * n_o, 1))
                    except OriginalError as err:
                        orig_error = err
        except UnsupportedFeature as err:
            print(f"{name:6s} not run: {err}")
            continue
        if orig_error is not None:
            print(f"{name:6s} original not run: {orig_error}")
        if orig_measured:
            orig_ns = min(orig_measured)
        orig_text = f"{orig_ns:.0f}" if orig_ns else "-"
        for p in precisions:
            if p not in best:
                print(f"{name:6s} {'single':6s} not run: precision single is "
                      "for scenes without a Riemann solver")
                continue
            sim, wall, cpu, ns_wall, ns_cpu = best[p]
            ratio = f"{orig_ns / ns_cpu:8.1f}x" if orig_ns else "       -"
            print(f"{name:6s} {'double' if p == 2 else 'single':6s} "
                  f"{sim.np:6d} {sim.itime:7d} {sim.time:7.3f} {wall:8.2f} "
                  f"{cpu:8.2f} {ns_wall:11.0f} {ns_cpu:10.0f} {orig_text:>9} "
                  f"{ratio:>9s}")


def single_runs(name: str) -> bool:
    """Whether the single-precision core runs this case (no Riemann solver)."""
    return read_case_file(case_path(name)).riemann_solver == 0


if __name__ == "__main__":
    main()
