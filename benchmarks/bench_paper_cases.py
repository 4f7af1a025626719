"""Run time of the seed paper's two cases at the paper's resolutions, beside
the paper's own (Omidvar et al. 2018, Intel i7-6800K): 7 420 s for the
granular collapse (19 275 particles) and 2 716 s for the dam break over a
movable bed (33 708 particles).  Targets: 1/20 and 1/10 of those.

Each case runs a window of steps on --threads threads (default one; see
bench_threads.py for what runs on threads); the
table gives ns per particle-step (after 20 steps of warm-up) and the
projected wall time to the case's tmax at the time step the run has
reached, and ``--full`` runs them to the end.

    python benchmarks/bench_paper_cases.py [CASE ...] [--steps 300] [--full]
        [--threads N] [--set KEY=VALUE ...] [--quick]

``--set numerics.dx=0.0073`` runs the movable bed at the paper's particle
count (the dx its 33 708 particles come from; its stated 5 mm gives 75 198).

e.g. ``granular_collapse_lajeunesse --full`` runs the collapse to 1 s (about
6 minutes).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from benchlib import add_quick, print_machine
from sphysics2d import core
from sphysics2d.cli.common import parse_overrides
from sphysics2d.input.case import load_case

CASES = Path(__file__).resolve().parents[1] / "cases"
WARM_STEPS = 20
PAPER = {"granular_collapse_lajeunesse": (7420.0, 19275, 20),
         "dambreak_movable_bed_spinewine": (2716.0, 33708, 10)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=list(PAPER),
                    help=f"some of {', '.join(PAPER)} (default: both)")
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="as sphysics2d run --set: a case key by dotted name, "
                         "e.g. numerics.dx=0.0075, or a core option "
                         "(repeatable)")
    add_quick(ap)
    args = ap.parse_args(argv)
    warm = WARM_STEPS
    if args.quick:
        args.steps, args.full, warm = 2, False, 1
    try:
        options, settings = parse_overrides(args.set, allow_case_keys=True)
    except ValueError as err:
        ap.error(str(err))
    core.set_threads(args.threads)
    print_machine()
    if args.set:
        print("settings: " + ", ".join(args.set))
    print(f"threads: {core.threads()[0]}, wall time")
    for name in args.cases:
        if name not in PAPER:
            ap.error(f"unknown case {name!r}; choose from {', '.join(PAPER)}")
    head = (f"{'case':32s} {'np':>7s} {'steps':>7s} {'dt (s)':>9s} {'ns/ps':>7s} "
            f"{'to tmax (s)':>12s} {'paper (s)':>10s} {'paper np':>9s} "
            f"{'target (s)':>10s}")
    print(head)
    print("-" * len(head))
    for name in args.cases:
        paper_s, paper_np, factor = PAPER[name]
        case = load_case(CASES / f"{name}.toml")
        if settings:
            case = case.with_overrides(settings)
        sim = case.to_simulation(**options)
        t0 = time.perf_counter()
        if args.full:
            sim.run()
            wall = time.perf_counter() - t0
            per_step = wall / max(sim.itime, 1)
            projected = wall
        else:
            # the first steps allocate and start the implicit solve cold:
            # the rate is taken after WARM_STEPS of them
            sim.step(warm)
            t1 = time.perf_counter()
            sim.step(args.steps)
            wall = time.perf_counter() - t0
            per_step = (time.perf_counter() - t1) / args.steps
            projected = wall + sim.projected_cost(
                wall_per_step=per_step)["wall"]
        print(f"{name:32s} {sim.np:7d} {sim.itime:7d} {sim.dt:9.2e} "
              f"{1e9 * per_step / sim.np:7.0f} {projected:12.0f} {paper_s:10.0f} "
              f"{paper_np:9d} {paper_s / factor:10.0f}")


if __name__ == "__main__":
    main()
