"""Full runs of the original SPHysics2D cases against the original's outputs.

For each case in ../shared/reference: the shipped case file run to its tmax
(as the reference was), then the RMS difference of the fluid's kinetic,
potential and thermal energy against the original's ENERGY file (relative
to the reference's RMS), the steps taken beside the original's (its DT and
RESTART files), and the CPU time with ns per particle-step beside the
original's.  The tests check Cases 1 and 2 whole and Case7 to 0.45 s; this
prints the rest (several minutes per case).

    python benchmarks/bench_agreement.py [Case3 Case4 Case7 ...]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from sphysics2d.casefile import UnsupportedFeature
from sphysics2d.simulation import Simulation
from sphysics2d.sphysics_io import read_energy

SHARED = Path(__file__).resolve().parents[1].parent / "shared"
REFERENCE = SHARED / "reference"
CASES = SHARED / "sphysics" / "cases"
ORIGINAL_NS = {"Case1": 1668, "Case2": 1716, "Case3": 1114, "Case4": 1216,
               "Case6": 2507, "Case7": 2455, "Case8": 1714}


class EnergyRecorder:
    """Collects the ENERGY lines a run writes."""

    def __init__(self):
        self.lines = []

    def __getattr__(self, name):          # the writer events not needed
        return lambda *args, **kw: None

    def energy(self, sim, lines):
        self.lines.extend(np.asarray(lines).tolist())


def rms_error(ours, ref, col):
    o = np.interp(ref[:, 0], ours[:, 0], ours[:, col])
    scale = np.sqrt(np.mean(ref[:, col] ** 2))
    return float(np.sqrt(np.mean((o - ref[:, col]) ** 2)) / scale) if scale else 0.0


def original_steps(folder: Path) -> int:
    return int((folder / "RESTART").read_text().split()[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("cases", nargs="*", default=list(ORIGINAL_NS))
    args = ap.parse_args(argv)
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
        rec = EnergyRecorder()
        sim.writers.append(rec)
        rec.energy(sim, [sim.energy()])
        t0 = time.process_time()
        sim.run()
        cpu = time.process_time() - t0
        ours, ref = np.array(rec.lines), read_energy(folder / "ENERGY")
        errs = [rms_error(ours, ref, c) for c in (1, 2, 3)]
        ns = 1e9 * cpu / (sim.itime * sim.np)
        print(f"{name:6s} {sim.np:6d} {sim.itime:7d} {original_steps(folder):8d} "
              + " ".join(f"{100 * e:7.3f}%" for e in errs)
              + f" {cpu:7.1f} {ns:6.0f} {ORIGINAL_NS[name]:8d}", flush=True)


if __name__ == "__main__":
    main()
