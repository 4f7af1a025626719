"""Speed of the solver on the original SPHysics2D cases: ns per particle-step.

Runs each case for a window of simulated time (all outputs off) and prints
one fixed-width table: particles, steps, wall and CPU seconds, ns per
particle-step (wall and CPU, each step with its two force evaluations as in
the original), and the original's figure on this machine kind from
../shared/reference/README.md (user CPU over steps x np, gfortran -O3).

    python benchmarks/bench_cases.py            # all seven cases for 0.3 s
    python benchmarks/bench_cases.py --full     # to each case's tmax
    python benchmarks/bench_cases.py --threads 2
    python benchmarks/bench_cases.py --quick    # a check that it runs

One thread unless --threads says otherwise: the original runs on one, and
the speed-up column compares CPU time (with threads, CPU exceeds wall).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from benchlib import SHARED, add_quick, print_machine
from sphysics2d import core
from sphysics2d.input.casefile import UnsupportedFeature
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


def measure(name: str, until: float | None):
    sim = Simulation.from_sphysics_case(case_path(name),
                                        search_dirs=[SHARED / "sphysics" / "cases"])
    wall0, cpu0 = time.perf_counter(), time.process_time()
    sim.run(until=until)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    psteps = sim.itime * sim.np
    return sim, wall, cpu, 1e9 * wall / psteps, 1e9 * cpu / psteps


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=list(ORIGINAL_NS))
    ap.add_argument("--until", type=float, default=0.3,
                    help="simulated time per case (s), default 0.3")
    ap.add_argument("--full", action="store_true", help="run to tmax")
    ap.add_argument("--threads", type=int, default=1,
                    help="threads (default 1)")
    add_quick(ap)
    args = ap.parse_args(argv)
    if args.quick:
        args.until, args.full = 0.002, False
    core.set_threads(args.threads)
    print_machine()
    print(f"threads used: {core.threads()[0]}; to t = "
          f"{'tmax' if args.full else args.until} s")
    head = (f"{'case':6s} {'np':>6s} {'steps':>7s} {'t_end':>7s} {'wall s':>8s} "
            f"{'CPU s':>8s} {'ns/ps wall':>11s} {'ns/ps CPU':>10s} "
            f"{'original':>9s} {'speed-up':>9s}")
    print(head)
    print("-" * len(head))
    for name in args.cases:
        if case_path(name) is None:
            print(f"{name:6s} not run: its case file is in ../shared/sphysics/cases, "
                  "which is absent")
            continue
        try:
            sim, wall, cpu, ns_wall, ns_cpu = measure(name, None if args.full
                                                      else args.until)
        except UnsupportedFeature as err:
            print(f"{name:6s} not run: {err}")
            continue
        orig = ORIGINAL_NS.get(name)
        ratio = f"{orig / ns_cpu:8.1f}x" if orig else "       -"
        print(f"{name:6s} {sim.np:6d} {sim.itime:7d} {sim.time:7.3f} {wall:8.2f} "
              f"{cpu:8.2f} {ns_wall:11.0f} {ns_cpu:10.0f} {orig or '-':>9} {ratio:>9s}")


if __name__ == "__main__":
    main()
