"""What modified dynamic boundaries (mDBC) cost: ns per particle-step beside
SPHysics' dynamic boundaries (DBC), on one thread.

Scenes, each run with DBC and with mDBC (no-slip) in alternation, three
times, the fastest kept:

* SPHysics2D Case1 (the bundled dam break; its walls are a tenth of its
  particles) to t = 0.2 s;
* the still-water tank of the accuracy report (1 m by 0.5 m, dx 2 cm,
  h = 1.7 dx; walls a third of its particles) to t = 0.3 s, mDBC with
  delta-SPH 0.1 as the report runs it.

The table gives both rates, their ratio, the wall particles' share of the
scene and the steps.  It measures and never asserts.

    python benchmarks/bench_walls.py [--repeat N] [--quick]

``--quick`` (what CI runs): one repeat of short windows.
"""

from __future__ import annotations

import argparse
import functools
import time

from benchlib import add_quick, print_machine
from sphysics2d import core
from sphysics2d.analysis import reports
from sphysics2d.paths import resolve_case
from sphysics2d.simulation import Simulation


def case1(mdbc: int) -> Simulation:
    return Simulation.from_sphysics_case(resolve_case("dambreak_box"),
                                         **({"mdbc": mdbc} if mdbc else {}))


def rate(make, until: float) -> tuple[float, int, int, float]:
    """Wall ns per particle-step of one run, its steps, particles and the
    wall particles' share."""
    sim = make()
    t0 = time.perf_counter()
    sim.run(until=until)
    wall = time.perf_counter() - t0
    return 1e9 * wall / (sim.itime * sim.np), sim.itime, sim.np, sim.nb / sim.np


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    add_quick(ap)
    args = ap.parse_args(argv)
    repeat = 1 if args.quick else args.repeat
    scenes = {
        "Case1 (dam break)": (case1, 0.02 if args.quick else 0.2),
        "still water, dx 2 cm": (
            lambda m: reports.still_water_scene(0.02, m),
            0.02 if args.quick else 0.3),
    }
    core.set_threads(1)
    print_machine()
    print(f"one thread, fastest of {repeat} alternating runs")
    print(f"{'scene':24s} {'walls':>6s} {'steps':>6s} {'DBC ns/ps':>10s} "
          f"{'mDBC ns/ps':>11s} {'mDBC/DBC':>9s}")
    for name, (make, until) in scenes.items():
        best = {0: float("inf"), 1: float("inf")}
        for _ in range(repeat):
            for mdbc in (0, 1):
                ns, steps, n, share = rate(functools.partial(make, mdbc), until)
                best[mdbc] = min(best[mdbc], ns)
        print(f"{name:24s} {100 * share:5.0f}% {steps:6d} {best[0]:10.0f} "
              f"{best[1]:11.0f} {best[1] / best[0]:8.2f}x", flush=True)


if __name__ == "__main__":
    main()
