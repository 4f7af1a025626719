"""The full ladder of ``sphysics2d report accuracy`` (about 20 minutes):
error against wall time for the hydrostatic tank and still water, the
dam-break front, the Poiseuille and Couette flows and the granular
collapse, with dynamic and mDBC walls, at finer resolutions than the
reduced ladder that CI runs.  Writes accuracy.md and accuracy.png.

    python benchmarks/bench_accuracy.py [-o report_full] [--quick]

``--quick`` runs one coarse rung of each problem instead.
"""

import argparse

from benchlib import add_quick, print_machine, reference_missing
from sphysics2d.analysis.reports import observed_orders, run_accuracy, write_report


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default="report_full")
    add_quick(ap)
    args = ap.parse_args(argv)
    print_machine()
    why = reference_missing("data")
    if why:
        print(f"not run: the validation data are needed ({why})")
        return
    results = run_accuracy("smoke" if args.quick else "full", progress=lambda r: print(
        f"{r.problem:42s} dx {r.dx:8.4g} {r.np:7d} particles {r.wall:8.1f} s "
        f"error {100 * r.error:6.2f} %", flush=True))
    for k, v in observed_orders(results).items():
        print(f"observed order, {k}: {v:.2f}")
    print(*write_report(results, args.output))


if __name__ == "__main__":
    main()
