"""Full runs of the original SPHysics2D cases against the original's outputs.

For each case in ../shared/reference: the shipped case file run to its tmax
(as the reference was), then the RMS difference of the fluid's kinetic,
potential and thermal energy against the original's ENERGY file (relative
to the reference's RMS), the steps taken to the original's last PART file
beside its own (its RESTART record), and the CPU time with ns per
particle-step beside the original's.  With moving boundaries (paddles, wedge, bodies) it also
compares the free surface: at every PART file the reference kept, the
highest fluid particle in bins of 2 dx along x, ours against the original's,
as the RMS over the bins (in mm, and relative to the range of the
original's surface then); and the floating bodies' centres (mean of their
particles) at those files.  The tests check Cases 1 and 2 whole, Case7 to
0.45 s and Case8 to 0.81 s; this prints the rest (minutes per case).

    python benchmarks/bench_agreement.py [Case3 Case4 Case7 ...] [--until T]
    python benchmarks/bench_agreement.py --quick    # Case1 to 0.02 s
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchlib import SHARED, add_quick, print_machine, reference_missing
from sphysics2d.input.casefile import UnsupportedFeature
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import read_energy

REFERENCE = SHARED / "reference"
CASES = SHARED / "sphysics" / "cases"
ORIGINAL_NS = {"Case1": 1668, "Case2": 1716, "Case3": 1114, "Case4": 1216,
               "Case6": 2507, "Case7": 2455, "Case8": 1714}


class Recorder:
    """Collects the ENERGY lines a run writes and its states at the PART
    files the reference kept."""

    def __init__(self, wanted):
        self.lines = []
        self.wanted = set(wanted)
        self.states = {}
        self.itime = {}

    def __getattr__(self, name):          # the writer events not needed
        return lambda *args, **kw: None

    def energy(self, sim, lines):
        self.lines.extend(np.asarray(lines).tolist())

    def part(self, sim, index):
        self.itime[index] = sim.itime
        if index in self.wanted:
            self.states[index] = sim.state_array()


def surface(state, fluid, x_edges):
    """Highest fluid z in each x bin (NaN where a bin holds no fluid)."""
    x, z = state[fluid, 0], state[fluid, 1]
    k = np.digitize(x, x_edges) - 1
    top = np.full(len(x_edges) - 1, np.nan)
    ok = (k >= 0) & (k < len(top))
    np.fmax.at(top, k[ok], z[ok])
    return top


def surface_error(rec, folder, sim):
    """Largest RMS surface difference over the kept PART files (m), and the
    largest relative to the range of the reference surface."""
    from sphysics2d.io.sphysics_io import read_part_file

    fluid = np.arange(sim.np) >= sim.nb
    dx = float(sim.options.get("h", 0.01)) / 0.92 / np.sqrt(2)
    worst, worst_rel = 0.0, 0.0
    for index, ours in rec.states.items():
        ref = read_part_file(folder / f"PART_{index:04d}.gz")
        edges = np.arange(ref[fluid, 0].min(), ref[fluid, 0].max() + 2 * dx,
                          2 * dx)
        a, b = surface(ours, fluid, edges), surface(ref, fluid, edges)
        both = np.isfinite(a) & np.isfinite(b)
        rms = float(np.sqrt(np.mean((a[both] - b[both]) ** 2)))
        span = float(np.nanmax(b) - np.nanmin(b)) or 1.0
        worst, worst_rel = max(worst, rms), max(worst_rel, rms / span)
    return worst, worst_rel


def body_error(rec, folder, sim):
    """Largest distance between our body centres and the original's (mean of
    the body particles) over the kept PART files, m."""
    from sphysics2d.io.sphysics_io import read_part_file

    bodies = getattr(sim, "bodies", None)
    if not bodies or int(sim.options.get("periodic_x", 0)):
        return None           # (periodic: benchmarks/compare_case8.py)
    worst = 0.0
    for index, ours in rec.states.items():
        ref = read_part_file(folder / f"PART_{index:04d}.gz")
        for b in bodies:
            sl = slice(int(b["first"]) - 1, int(b["last"]))
            d = np.hypot(*(ours[sl, :2].mean(axis=0) - ref[sl, :2].mean(axis=0)))
            worst = max(worst, float(d))
    return worst


def rms_error(ours, ref, col):
    o = np.interp(ref[:, 0], ours[:, 0], ours[:, col])
    scale = np.sqrt(np.mean(ref[:, col] ** 2))
    return float(np.sqrt(np.mean((o - ref[:, col]) ** 2)) / scale) if scale else 0.0


def original_steps(folder: Path) -> tuple[int, int]:
    """The step count and the output index of the original's last PART
    file (its RESTART record)."""
    words = (folder / "RESTART").read_text().split()
    return int(words[0]), int(words[2])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", help="default: " + ", ".join(ORIGINAL_NS))
    ap.add_argument("--until", type=float, default=None,
                    help="stop here (default: each case's tmax); the energies "
                         "are compared over the time run")
    add_quick(ap)
    args = ap.parse_args(argv)
    args.cases = args.cases or (["Case1"] if args.quick else list(ORIGINAL_NS))
    if args.quick:
        args.until = 0.02
    print_machine()
    why = reference_missing("reference")
    if why:
        print(f"not run: the original's outputs are needed ({why})")
        return
    head = (f"{'case':6s} {'np':>6s} {'steps':>7s} {'original':>8s} "
            f"{'KE RMS':>8s} {'PE RMS':>8s} {'TE RMS':>8s} {'CPU s':>7s} "
            f"{'ns/ps':>6s} {'original':>8s}")
    print(head)
    print("-" * len(head))
    for name in args.cases:
        folder = REFERENCE / name
        case_file = next(folder.glob("Case*.txt"))
        try:
            sim = Simulation.from_sphysics_case(case_file, search_dirs=[CASES])
        except UnsupportedFeature as err:
            print(f"{name:6s} not run: {err}")
            continue
        kept = sorted(int(p.name[5:9]) for p in folder.glob("PART_*.gz"))
        rec = Recorder(kept)
        sim.writers.append(rec)
        rec.energy(sim, [sim.energy()])
        t0 = time.process_time()
        sim.run(until=args.until)
        cpu = time.process_time() - t0
        ours, ref = np.array(rec.lines), read_energy(folder / "ENERGY")
        ref = ref[ref[:, 0] <= sim.time + 1e-9]
        errs = [rms_error(ours, ref, c) for c in (1, 2, 3)]
        ns = 1e9 * cpu / (sim.itime * sim.np)
        steps_ref, last = original_steps(folder)
        if last in rec.itime:
            steps = rec.itime[last]                  # both at that PART file
        else:                                        # stopped before it
            steps, steps_ref = sim.itime, "-"
        print(f"{name:6s} {sim.np:6d} {steps:7d} {steps_ref!s:>8} "
              + " ".join(f"{100 * e:7.3f}%" for e in errs)
              + f" {cpu:7.1f} {ns:6.0f} {ORIGINAL_NS[name]:8d}", flush=True)
        if sim.nb > sim.nbf:          # moving boundaries: surface and bodies
            worst, rel = surface_error(rec, folder, sim)
            line = (f"       free surface at {len(rec.states)} kept PART files: "
                    f"RMS up to {1000 * worst:.2f} mm ({100 * rel:.1f} % of its range)")
            be = body_error(rec, folder, sim)
            if be is not None:
                line += f"; body centres within {1000 * be:.1f} mm"
            print(line, flush=True)


if __name__ == "__main__":
    main()
