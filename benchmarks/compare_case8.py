"""SPHysics2D Case8 (floating bodies, periodic) to its tmax against the original.

Runs the case file of ../shared/reference/Case8 (3 s, about 35 700 steps,
some 90 s on one core), writes our outputs to a folder, and prints:

* the RMS difference of each ENERGY column, relative to the original's RMS;
* each body's centre (mean of its particles, across the period) at every
  PART file the original kept, and the distance to the original's;
* the final Floating_Bodies.RESTART of both runs;
* steps, particles lost, CPU ns per particle-step beside the original's.

    python benchmarks/compare_case8.py [-o OUTDIR] [--until T] [--quick]

The test suite runs the first 0.81 s (tests/test_floating_bodies.py); this
is the whole run, too long for CI.  Never asserts.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from benchlib import SHARED, add_quick, print_machine, reference_missing
from sphysics2d.io.outputs import SphysicsWriter
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import (read_dt, read_energy, read_floating_bodies,
                                    read_part_file)

ORIGINAL_NS = 1714          # ../shared/reference/README.md, Case8
ENERGY_COLUMNS = ("fluid kinetic", "fluid potential", "fluid thermal",
                  "boundary kinetic", "boundary potential", "boundary thermal")


def centroid(state, first, last, x0, length):
    """Mean position of a body's particles, across the period in x."""
    x = np.asarray(state[first - 1:last, 0], dtype=float)
    z = np.asarray(state[first - 1:last, 1], dtype=float)
    x = x - length * np.round((x - x[0]) / length)
    return (x.mean() - x0) % length + x0, z.mean()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--outdir", default="runs/case8_full")
    ap.add_argument("--until", type=float, default=None,
                    help="stop here (default: the case's tmax)")
    add_quick(ap)
    args = ap.parse_args(argv)
    if args.quick:
        args.until = 0.02
    print_machine()
    why = reference_missing("reference", "Case8")
    if why:
        print(f"not run: the original's outputs are needed ({why})")
        return
    ref = SHARED / "reference" / "Case8"
    out = Path(args.outdir)
    sim = Simulation.from_sphysics_case(next(ref.glob("Case*.txt")))
    sim.writers.append(SphysicsWriter(out))
    cpu0 = time.process_time()
    sim.run(until=args.until)
    cpu = time.process_time() - cpu0
    sim.close()
    ns = 1e9 * cpu / (sim.itime * sim.np)
    print(f"Case8: {sim.np} particles, {sim.itime} steps to t = {sim.time:.5f} s, "
          f"{cpu:.1f} s CPU, {ns:.0f} ns per particle-step (original "
          f"{ORIGINAL_NS}, {ORIGINAL_NS / ns:.1f}x), {sim.clock['lost']:.0f} "
          "particles lost (the original: 2)")
    restart = (ref / "RESTART").read_text().split()
    print(f"original: {restart[0]} steps to its last PART file at t = "
          f"{float(restart[1]):.5f} s")

    e_ref, e_ours = read_energy(ref / "ENERGY"), read_energy(out / "ENERGY")
    e_ref = e_ref[e_ref[:, 0] <= sim.time + 1e-9]
    print("\nENERGY, RMS difference relative to the original's RMS:")
    for col, name in enumerate(ENERGY_COLUMNS, start=1):
        ours = np.interp(e_ref[:, 0], e_ours[:, 0], e_ours[:, col])
        scale = np.sqrt(np.mean(e_ref[:, col] ** 2))
        if scale > 0:
            rms = np.sqrt(np.mean((ours - e_ref[:, col]) ** 2)) / scale
            print(f"  {name:19s} {100 * rms:7.3f} %")
    for t0, t1 in ((0, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.1)):
        m = (e_ref[:, 0] >= t0) & (e_ref[:, 0] < t1)
        scale = np.sqrt(np.mean(e_ref[:, 1] ** 2))
        if m.any() and scale > 0:
            ours = np.interp(e_ref[m, 0], e_ours[:, 0], e_ours[:, 1])
            rms = np.sqrt(np.mean((ours - e_ref[m, 1]) ** 2)) / scale
            print(f"    fluid kinetic over [{t0}, {t1}) s: {100 * rms:.3f} %")

    c = sim.clock
    x0, length = c["xmin_container"], c["xmax_container"] - c["xmin_container"]
    dt_ref = read_dt(ref / "DT")
    print("\nbody centres (m), the original's and ours - the original's:")
    print(f"{'file':10s} {'t':>6s}" + "".join(
        f"  {'body %d: x, z' % (k + 1):>16s} {'dx':>7s} {'dz':>7s} {'dist':>6s}"
        for k in range(len(sim.bodies))))
    worst = {}
    for path in sorted(ref.glob("PART_*.gz")) + [ref / "EPART.gz"]:
        name = path.name[:-3]
        if not (out / name).exists():
            continue
        k = int(name[5:]) if name.startswith("PART_") else len(dt_ref)
        if k > len(dt_ref):
            continue
        r, o = read_part_file(path), read_part_file(out / name)
        line = f"{name:10s} {dt_ref[k - 1, 0]:6.3f}"
        for n, b in enumerate(sim.bodies):
            xr, zr = centroid(r, b["first"], b["last"], x0, length)
            xo, zo = centroid(o, b["first"], b["last"], x0, length)
            dx = (xo - xr + length / 2) % length - length / 2
            dist = float(np.hypot(dx, zo - zr))
            worst.setdefault(n, []).append((dt_ref[k - 1, 0], dist))
            line += f"  {xr:7.3f}, {zr:7.3f} {dx:+7.3f} {zo - zr:+7.3f} {dist:6.3f}"
        print(line)
    for n, rows in worst.items():
        rows = np.array(rows)
        for t_end in (0.81, 1.0, 2.0, rows[:, 0].max()):
            m = rows[:, 0] <= t_end + 0.005
            print(f"body {n + 1}: largest centre distance to t = {t_end:.2f} s: "
                  f"{1000 * rows[m, 1].max():.1f} mm")
    if (out / "Floating_Bodies.RESTART").exists():
        _, ours = read_floating_bodies(out / "Floating_Bodies.RESTART")
        _, theirs = read_floating_bodies(ref / "Floating_Bodies.RESTART")
        print("\nFloating_Bodies.RESTART at the end (x, z, U, W, Omega):")
        for b_o, b_r in zip(ours, theirs):
            keys = ("x_centre", "z_centre", "u", "w", "omega")
            print(f"  body {b_o['number']}: original "
                  + " ".join(f"{b_r[k]:+.4f}" for k in keys)
                  + "  ours " + " ".join(f"{b_o[k]:+.4f}" for k in keys))


if __name__ == "__main__":
    main()
