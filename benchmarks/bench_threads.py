"""Threads: ns per particle-step (wall) on one thread and on N, side by side.

Each case is built afresh for every run, takes 20 steps to warm up, then a
window of steps is timed; the runs alternate between one thread and N
(1, N, 1, N, ...) and the fastest of each is kept, so that the machine's
drift falls on both alike.  The fields are the same to the last bit on any
number of threads (tests/test_threads.py), so only the time differs.

The pair sweep (fortran/sweep/sweep.f90, compute_rates) and the time
scheme's passes over the particles run on threads; the implicit viscous
solve of the mu(I) cases, the sorting into cells when a pair list is made
anew and the MLS filter's matrices stay serial, which bounds the gain
(Amdahl; docs/threads.md).

The paired speed-up is measured within one run: pairs of adjacent windows
of the same number of steps, one on one thread and one on N (the order
alternating), one thread's time over N's in each pair, the median and
quartiles over the pairs.  On a machine whose speed drifts from run to run
(other tenants of a virtual machine), the two windows of a pair see nearly
the same machine, so the ratio holds where the fastest of separate runs
does not.

Then the same with another process busy on one core (a loop in a second
Python process): one thread, N threads throughout, and N threads with the
thread chooser a run uses by default (sphysics2d.thread_policy: it times
one thread against N now and then and goes on with the faster).

    python benchmarks/bench_threads.py [CASE ...] [--threads N] [--steps S]
        [--repeat R] [--pairs P] [--window S] [--no-loaded] [--quick]

CASE: an original SPHysics case (Case1 .. Case8, from ../shared) or a
bundled TOML case (granular_collapse_lajeunesse,
dambreak_movable_bed_spinewine, ...).
"""

from __future__ import annotations

import argparse
import functools
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

from benchlib import add_quick, print_machine
from sphysics2d import core
from sphysics2d.input.case import load_case
from sphysics2d.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / "shared"
BUNDLED = {"Case1": "dambreak_box.txt", "Case2": "dambreak_wet_bed_gate.txt"}
DEFAULT = {"Case1": 200, "Case3": 100, "granular_collapse_lajeunesse": 100,
           "dambreak_movable_bed_spinewine": 30}


#: the core's arithmetic of the runs (--precision): 2 double, 1 single
PRECISION = {"double": 2, "single": 1}


def build(name: str, precision: int = PRECISION["double"]):
    if name.startswith("Case"):
        path = SHARED / "sphysics" / "cases" / f"{name}.txt"
        if not path.exists():
            path = ROOT / "cases" / BUNDLED[name]
        return Simulation.from_sphysics_case(
            path, search_dirs=[SHARED / "sphysics" / "cases"],
            **({} if precision == 2 else {"precision": precision}))
    return load_case(ROOT / "cases" / f"{name}.toml").to_simulation()


def ns_per_particle_step(name: str, threads: int, steps: int,
                         warm: int = 20, adaptive: bool = False,
                         window: float | None = None,
                         precision: int = PRECISION["double"]) -> float:
    """Wall ns per particle-step over `steps` steps (or, with `window`,
    over as many steps as fill that many seconds), after `warm` steps."""
    core.set_threads(threads)
    sim = build(name, precision)
    sim.adaptive_threads = adaptive
    sim.step(warm)
    t0, done = time.perf_counter(), 0
    while True:
        sim.step(steps)
        done += steps
        if window is None or time.perf_counter() - t0 >= window:
            break
    return 1e9 * (time.perf_counter() - t0) / (done * sim.np)


def paired_speedup(name: str, threads: int, steps: int, pairs: int,
                   warm: int = 20,
                   precision: int = PRECISION["double"]) -> list[float]:
    """One thread's time over N threads' for `pairs` pairs of adjacent
    windows of `steps` steps in one run (the order alternating, 1 N N 1
    ...): the fields are the same on any number of threads, so the count
    may change between any two steps, and the two windows of a pair see the
    same flow and nearly the same load of the machine."""
    sim = build(name, precision)
    sim.adaptive_threads = False
    core.set_threads(threads)
    sim.step(warm)
    ratios = []
    for k in range(pairs):
        wall = {}
        for count in ((1, threads) if k % 2 == 0 else (threads, 1)):
            core.set_threads(count)
            t0 = time.perf_counter()
            sim.step(steps)
            wall[count] = time.perf_counter() - t0
        ratios.append(wall[1] / wall[threads])
    return ratios


class BusyCore:
    """Another process holding one core for as long as it is open."""

    def __enter__(self):
        self.proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        time.sleep(0.2)
        return self

    def __exit__(self, *exc):
        self.proc.kill()
        self.proc.wait()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help="default: " + ", ".join(DEFAULT))
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1,
                    help="the N beside one thread (default: the cores)")
    ap.add_argument("--steps", type=int, default=None,
                    help="timed steps per run (default: per case)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--window", type=float, default=4.0,
                    help="seconds timed per run with another process busy "
                         "(the thread chooser needs a few probes)")
    ap.add_argument("--pairs", type=int, default=10,
                    help="pairs of adjacent windows, one thread and N, in one "
                         "run (the paired speed-up; 0: none)")
    ap.add_argument("--no-loaded", action="store_true",
                    help="skip the runs with another process busy")
    ap.add_argument("--precision", choices=tuple(PRECISION), default="double",
                    help="the core's arithmetic (single: the original's "
                         "water cases without a Riemann solver)")
    add_quick(ap)
    args = ap.parse_args(argv)
    precision = PRECISION[args.precision]
    measure = functools.partial(ns_per_particle_step, precision=precision)
    warm = 20
    args.cases = args.cases or (["Case1"] if args.quick else list(DEFAULT))
    if args.quick:
        args.steps, args.repeat, warm, args.window = 3, 1, 2, 0.3
        args.pairs = min(args.pairs, 2)
    n, with_openmp = core.threads()
    if not with_openmp:
        ap.error("this core was built without OpenMP (-Dopenmp=disabled)")
    print_machine()
    print(f"one thread against {args.threads}, fastest of {args.repeat} "
          "alternating runs, ns per particle-step (wall), "
          f"{args.precision} precision")
    print(f"  idle: {args.threads} threads throughout (no thread chooser); "
          f"paired: the median and quartiles of one thread's time over "
          f"{args.threads} threads' in {args.pairs} pairs of adjacent windows "
          "of one run")
    print(f"  loaded: another process busy on one core; {args.threads} "
          "threads throughout, and with the thread chooser (the default of "
          "a run)")
    head = (f"{'case':32s} {'np':>7s} {'1 thread':>9s} "
            f"{str(args.threads) + ' threads':>10s} {'speed-up':>9s} "
            f"{'paired':>17s} | "
            f"{'loaded: 1':>10s} {str(args.threads) + ' fixed':>8s} "
            f"{'chooser':>8s} {'chooser/1':>10s}")
    print(head)
    print("-" * len(head))
    for name in args.cases:
        if precision == 1 and not name.startswith("Case"):
            print(f"{name:32s} not run: precision single is for water "
                  "scenes (the original's case files)")
            continue
        steps = args.steps or DEFAULT.get(name, 100)
        one, many = [], []
        for _ in range(args.repeat):
            one.append(measure(name, 1, steps, warm))
            many.append(measure(name, args.threads, steps, warm))
        line = (f"{name:32s} {build(name, precision).np:7d} {min(one):9.0f} "
                f"{min(many):10.0f} {min(one) / min(many):8.2f}x ")
        if args.pairs > 0:
            r = paired_speedup(name, args.threads, steps, args.pairs, warm,
                               precision)
            q1, med, q3 = (statistics.quantiles(r, n=4) if len(r) > 1
                           else (r[0],) * 3)
            line += f"{med:5.2f}x ({q1:.2f}-{q3:.2f})"
        else:
            line += f"{'-':>17s}"
        line += " |"
        if not args.no_loaded:
            l_one, l_many, l_auto = [], [], []
            with BusyCore():
                for _ in range(args.repeat):
                    l_one.append(measure(
                        name, 1, steps, warm, window=args.window))
                    l_many.append(measure(
                        name, args.threads, steps, warm, window=args.window))
                    l_auto.append(measure(
                        name, args.threads, steps, warm, adaptive=True,
                        window=args.window))
            line += (f" {min(l_one):10.0f} {min(l_many):8.0f} "
                     f"{min(l_auto):8.0f} {min(l_one) / min(l_auto):9.2f}x")
        print(line, flush=True)
    core.set_threads(n)


if __name__ == "__main__":
    main()
