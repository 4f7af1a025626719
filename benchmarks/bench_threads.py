"""Threads: ns per particle-step (wall) on one thread and on N, side by side.

Each case is built afresh for every run, takes 20 steps to warm up, then a
window of steps is timed; the runs alternate between one thread and N
(1, N, 1, N, ...) and the fastest of each is kept, so that the machine's
drift falls on both alike.  The fields are the same to the last bit on any
number of threads (tests/test_threads.py), so only the time differs.

Only the pair sweep runs on threads (fortran/sweep/sweep.f90, compute_rates);
the implicit viscous solve of the mu(I) cases, the sorting into cells and
the time integration stay serial, which bounds the gain (Amdahl).

    python benchmarks/bench_threads.py [CASE ...] [--threads N] [--steps S]
        [--repeat R] [--quick]

CASE: an original SPHysics case (Case1 .. Case8, from ../shared) or a
bundled TOML case (granular_collapse_lajeunesse,
dambreak_movable_bed_spinewine, ...).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from benchlib import add_quick, print_machine
from sphysics2d import core
from sphysics2d.case import load_case
from sphysics2d.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
BUNDLED = {"Case1": "dambreak_box.txt", "Case2": "dambreak_wet_bed_gate.txt"}
DEFAULT = {"Case1": 200, "Case3": 100, "granular_collapse_lajeunesse": 100,
           "dambreak_movable_bed_spinewine": 30}


def build(name: str):
    if name.startswith("Case"):
        path = SHARED / "sphysics" / "cases" / f"{name}.txt"
        if not path.exists():
            path = ROOT / "cases" / BUNDLED[name]
        return Simulation.from_sphysics_case(
            path, search_dirs=[SHARED / "sphysics" / "cases"])
    return load_case(ROOT / "cases" / f"{name}.toml").to_simulation()


def ns_per_particle_step(name: str, threads: int, steps: int,
                         warm: int = 20) -> float:
    core.set_threads(threads)
    sim = build(name)
    sim.step(warm)
    t0 = time.perf_counter()
    sim.step(steps)
    return 1e9 * (time.perf_counter() - t0) / (steps * sim.np)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help="default: " + ", ".join(DEFAULT))
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1,
                    help="the N beside one thread (default: the cores)")
    ap.add_argument("--steps", type=int, default=None,
                    help="timed steps per run (default: per case)")
    ap.add_argument("--repeat", type=int, default=3)
    add_quick(ap)
    args = ap.parse_args(argv)
    warm = 20
    args.cases = args.cases or (["Case1"] if args.quick else list(DEFAULT))
    if args.quick:
        args.steps, args.repeat, warm = 3, 1, 2
    n, with_openmp = core.threads()
    if not with_openmp:
        ap.error("this core was built without OpenMP (-Dopenmp=disabled)")
    print_machine()
    print(f"one thread against {args.threads}, "
          f"fastest of {args.repeat} alternating runs, ns per particle-step "
          "(wall)")
    head = (f"{'case':32s} {'np':>7s} {'steps':>6s} {'1 thread':>9s} "
            f"{str(args.threads) + ' threads':>10s} {'speed-up':>9s}")
    print(head)
    print("-" * len(head))
    for name in args.cases:
        steps = args.steps or DEFAULT.get(name, 100)
        one, many = [], []
        for _ in range(args.repeat):
            one.append(ns_per_particle_step(name, 1, steps, warm))
            many.append(ns_per_particle_step(name, args.threads, steps, warm))
        np_ = build(name).np
        print(f"{name:32s} {np_:7d} {steps:6d} {min(one):9.0f} "
              f"{min(many):10.0f} {min(one) / min(many):8.2f}x")
    core.set_threads(n)


if __name__ == "__main__":
    main()
