"""A scene pays nothing for physics it does not use.

Runs the Case1 dam break (water only: artificial viscosity, dynamic walls)
for a window of time as it is, and with one more term switched on each time
(laminar viscosity, SPS, the kernel correction, the mu(I) granular model on
the same particles), each in a fresh process so that its peak memory is its
own.  Prints ns per particle-step and the peak resident memory of the
process; the water-only line is the baseline the others are compared with,
and the water-only scene allocates none of the arrays of the others (see
`sim_prepare` in fortran/integrators.f90: SPS stress, gradients,
viscosities, phases, concentration, wall normals are allocated only when
used).

    python benchmarks/bench_pays_nothing.py [--until 0.2]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

CASE = Path(__file__).resolve().parents[1] / "cases" / "dambreak_box.txt"

VARIANTS = {
    "water only (as the case)": {},
    "+ laminar viscosity": {"viscosity": 2, "nu": 1e-6},
    "+ laminar + SPS": {"viscosity": 3, "nu": 1e-6, "sps_dp": 0.0212},
    "+ kernel correction": {"kernel_correction": 1},
    "+ mu(I) granular": {"viscosity": 4, "eta_max": 1.0, "mu_s": 0.38,
                         "mu_2": 0.64, "grain_rho": 2500.0},
}

CHILD = r"""
import json, resource, sys, time
from sphysics2d.simulation import Simulation
opts = json.loads(sys.argv[2])
sim = Simulation.from_sphysics_case(sys.argv[1], **opts)
t0 = time.process_time()
sim.run(until=float(sys.argv[3]))
cpu = time.process_time() - t0
mem = sim.memory()
print(json.dumps({"np": sim.np, "steps": sim.itime, "core_kb": sum(mem.values()) / 1024,
                  "optional_kb": mem["optional physics"] / 1024,
                  "ns": 1e9 * cpu / (sim.itime * sim.np),
                  "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--until", type=float, default=0.2)
    args = ap.parse_args(argv)
    rows = []
    for name, opts in VARIANTS.items():
        out = subprocess.run([sys.executable, "-c", CHILD, str(CASE),
                              json.dumps(opts), str(args.until)],
                             capture_output=True, text=True, check=True)
        rows.append((name, json.loads(out.stdout.strip().splitlines()[-1])))
    base = rows[0][1]["ns"]
    print(f"Case1 dam break, {rows[0][1]['np']} particles, to t = {args.until} s, "
          "one thread")
    head = (f"{'scene':28s} {'steps':>6s} {'ns/ps CPU':>10s} {'vs water':>9s} "
            f"{'core kB':>8s} {'of which optional':>18s} {'peak RSS MB':>12s}")
    print(head)
    print("-" * len(head))
    for name, r in rows:
        print(f"{name:28s} {r['steps']:6d} {r['ns']:10.0f} {r['ns'] / base:8.2f}x "
              f"{r['core_kb']:8.0f} {r['optional_kb']:18.0f} {r['rss_mb']:12.1f}")


if __name__ == "__main__":
    main()
