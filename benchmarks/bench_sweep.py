"""Sweeps: a ladder of runs one after another, and on a LocalCluster.

Two ladders of the coarse granular collapse, each of four runs: a
parameter ladder (mu_s 0.30, 0.35, 0.40, 0.45: runs of one cost) and a
resolution ladder (dx 2.5, 2.8, 3.3, 4 mm, the finest first: 1 496 to
725 particles, runs of unequal cost, about 1 : 0.75 : 0.5 : 0.3).  Each
ladder is timed both ways, in folders of its own, ``--repeat`` times in
alternation (the fastest of each way kept: the machines are noisy):

* serially: each run made in turn in this process's thread, as the sweep's
  Dask task makes it (``sphysics2d run`` in a child process on one thread,
  then its quantities), no Dask;
* on the LocalCluster: ``sphysics2d.sweep.run`` with one single-threaded
  worker per core (``--workers``), each running its runs in processes of
  their own, the cluster's start and stop included.

The table gives both walls, their ratio, and the wall ns per particle-step
of each (the wall over the sum of the runs' steps times particles).  It
measures and never asserts.

    python benchmarks/bench_sweep.py [--tmax T] [--workers N] [--repeat K]
        [-o DIR] [--quick]

``--quick`` (what CI runs): the first ladder only, to t = 0.005 s.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from benchlib import add_quick, cpu_name, print_machine

CASE = "granular_collapse_lajeunesse_coarse"
LADDERS = {
    "mu_s (runs of one cost)": ("phase.glass_beads.mu_s",
                                [0.30, 0.35, 0.40, 0.45]),
    "dx (finest first)": ("numerics.dx", [0.0025, 0.0028, 0.0033, 0.004]),
}


def sweep_of(name: str, values: list, tmax: float, out: float):
    from sphysics2d import sweep

    return sweep.load({"sweep": {"case": CASE, "name": name},
                       "set": {"run.tmax": tmax, "run.out": out},
                       "grid": {name: values},
                       "extract": {"runout": True, "final_height": True}})


def serial(sw, folder: Path) -> tuple[float, list[dict]]:
    from sphysics2d import sweep

    folder.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rows = [sweep.run_task(job) for job in sweep._jobs(sw, folder)]
    return time.perf_counter() - t0, rows


def on_cluster(sw, folder: Path, workers: int) -> tuple[float, list[dict]]:
    from sphysics2d import sweep

    t0 = time.perf_counter()
    df = sweep.run(sw, output=folder, workers=workers, progress=False)
    return time.perf_counter() - t0, df.to_dict("records")


def particle_steps(rows: list[dict]) -> float:
    """Steps times particles, summed over the runs that finished (the
    others are named)."""
    total = 0.0
    for r in rows:
        if r["status"] == "finished":
            total += float(r["steps"]) * float(r["particles"])
        else:
            print(f"  {r['run']}: {r['status']}: {r['reason']}",
                  file=sys.stderr)
    return total or float("nan")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--tmax", type=float, default=0.4,
                    help="simulated time of each run (s, default 0.4)")
    ap.add_argument("--repeat", type=int, default=2,
                    help="times each ladder runs each way, alternating; the "
                         "fastest is kept (default 2)")
    ap.add_argument("--workers", type=int, default=None,
                    help="workers of the LocalCluster (default: one per "
                         "core)")
    ap.add_argument("-o", "--output", help="keep the runs in this folder "
                    "(default: a temporary folder, removed)")
    add_quick(ap)
    args = ap.parse_args(argv)
    print_machine()
    try:
        import distributed  # noqa: F401
        import pandas  # noqa: F401
    except ImportError as err:
        print(f"needs dask.distributed and pandas ({err}): "
              "pip install 'sphysics2d[sweep]'", file=sys.stderr)
        return 2
    from sphysics2d.sweep import local_cluster_size

    tmax = 0.005 if args.quick else args.tmax
    repeat = 1 if args.quick else args.repeat
    out = tmax / 4
    workers = args.workers or local_cluster_size(1)
    root = Path(args.output) if args.output else Path(
        tempfile.mkdtemp(prefix="bench_sweep-"))
    print(f"{CASE}, four runs to t = {tmax:g} s per ladder, one solver "
          f"thread each; cluster: LocalCluster of {workers} worker"
          f"(s) on {cpu_name()}; fastest of {repeat} alternating tries")
    head = (f"{'ladder':26s} {'serial (s)':>11s} {'cluster (s)':>12s} "
            f"{'speed-up':>9s} {'serial ns/ps':>13s} {'cluster ns/ps':>14s} "
            f"{'finished':>9s}")
    lines = []
    load0 = os.getloadavg()[0]
    try:
        ladders = list(LADDERS.items())[:1 if args.quick else None]
        for k, (label, (name, values)) in enumerate(ladders):
            sw = sweep_of(name, values, tmax, out)
            t_serial = t_cluster = float("inf")
            for rep in range(repeat):
                t, rows_s = serial(sw, root / f"ladder{k}_serial{rep}")
                t_serial = min(t_serial, t)
                t, rows_c = on_cluster(sw, root / f"ladder{k}_cluster{rep}",
                                       workers)
                t_cluster = min(t_cluster, t)
            ok = sum(r["status"] == "finished" for r in rows_c)
            ps_s, ps_c = particle_steps(rows_s), particle_steps(rows_c)
            lines.append(f"{label:26s} {t_serial:11.2f} {t_cluster:12.2f} "
                         f"{t_serial / t_cluster:8.2f}x "
                         f"{1e9 * t_serial / ps_s:13.0f} "
                         f"{1e9 * t_cluster / ps_c:14.0f} "
                         f"{ok:>6d} of {len(rows_c)}")
            print(lines[-1] if k else head + "\n" + lines[-1], flush=True)
    finally:
        if not args.output:
            shutil.rmtree(root, ignore_errors=True)
    print(f"load average (1 min) {load0:.1f} at the start, "
          f"{os.getloadavg()[0]:.1f} at the end: other work on the cores "
          "takes from both figures, and more from the cluster's")
    print("serial: the runs one after another (child process, one thread "
          "each, as the sweep's tasks); cluster: sphysics2d.sweep.run, the "
          "LocalCluster's start and stop included; ns/ps: wall ns per "
          "particle-step over all the runs of the ladder")
    if args.quick:
        print("(--quick: runs far too short to measure anything)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
