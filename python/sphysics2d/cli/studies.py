"""The subcommands of studies of many runs: ``report`` (the accuracy and
stability reports), ``sweep`` (a sweep file's runs on Dask) and
``plot-sweep`` (a figure of a sweep's table)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .common import (EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, count, log,
                     positive_real)


def cmd_report(args) -> int:
    if args.kind == "stability":
        from ..analysis.reports import run_stability, write_stability

        def show_row(r):
            if not args.quiet:
                print(f"{r.scene:28s} {r.setting:44s} {r.outcome:24s} "
                      f"t {r.t_end:7.4f}  {r.wall:6.1f} s", flush=True)

        rows = run_stability(progress=show_row)
        print(f"wrote {write_stability(rows, args.output)}")
        return EXIT_OK
    from ..paths import shared_dir
    from ..analysis.reports import observed_orders, run_accuracy, write_report

    data = shared_dir() / "data" / "dambreak_front"
    if not data.is_dir():
        print(f"sphysics2d: the validation data are not at {data}; run from "
              "the repository (with ../shared beside it) or set "
              "SPHYSICS2D_SHARED", file=sys.stderr)
        return EXIT_BAD_INPUT

    def show(r):
        if not args.quiet:
            print(f"{r.problem:38s} dx {r.dx:8.4g}  {r.np:6d} particles  "
                  f"{r.wall:7.2f} s  error {100 * r.error:6.2f} %", flush=True)

    map_jobs = None
    if args.workers or args.scheduler:
        import functools

        from ..sweep import map_tasks

        map_jobs = functools.partial(map_tasks, scheduler=args.scheduler,
                                     workers=args.workers,
                                     connect_timeout=args.connect_timeout)
    from ..sweep import SweepDependencyError, SweepError

    try:
        results = run_accuracy("full" if args.full else "reduced",
                               progress=show, map_jobs=map_jobs)
    except SweepDependencyError as err:
        print(f"sphysics2d: {err}", file=sys.stderr)
        return EXIT_FAILED
    except SweepError as err:
        print(f"sphysics2d: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    md, png = write_report(results, args.output)
    for k, v in observed_orders(results).items():
        print(f"observed order, {k}: {v:.2f}")
    print(f"wrote {md} and {png}")
    return EXIT_OK


def cmd_sweep(args) -> int:
    """The runs of a sweep file on a Dask cluster, and their table."""
    import signal

    from ..sweep import SweepDependencyError, SweepError, run

    def stop(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        table = run(args.sweep, output=args.output, scheduler=args.scheduler,
                    workers=args.workers, retries=args.retries,
                    connect_timeout=args.connect_timeout, sets=args.set,
                    progress=not args.quiet,
                    progress_every=args.progress_every)
    except SweepDependencyError as err:
        log.error(str(err))
        return EXIT_FAILED
    except SweepError as err:
        log.error(str(err))
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        log.warning("the same command continues the sweep: the finished runs "
                    "are kept, the others go on from their checkpoints")
        return 130
    except OSError as err:
        log.error(f"sweep {args.sweep}: {err}")
        return EXIT_FAILED
    finally:
        signal.signal(signal.SIGTERM, previous)
    if not args.quiet:
        counts = table["status"].value_counts()
        print(f"{len(table)} runs: " + ", ".join(
            f"{n} {status}" for status, n in counts.items())
            + f"; table {table.attrs.get('output', '.')}/results.csv")
    return EXIT_OK


def cmd_plot_sweep(args) -> int:
    """A figure of a sweep's results table."""
    import re

    from ..sweep import SweepDependencyError, SweepError, plot_results

    xs = [x.strip() for x in args.x.split(",") if x.strip()]
    table = Path(args.results)
    folder = table if table.is_dir() else table.parent
    name = re.sub(r"[^A-Za-z0-9_.=+-]+", "_",
                  f"{args.y}_vs_{'_'.join(xs)}"
                  + (f"_by_{args.hue}" if args.hue else "")) + ".png"
    try:
        out = plot_results(table, xs, args.y, args.output or folder / name,
                           hue=args.hue,
                           status=None if args.all else "finished")
    except SweepDependencyError as err:
        log.error(str(err))
        return EXIT_FAILED
    except SweepError as err:
        log.error(str(err))
        return EXIT_BAD_INPUT
    except OSError as err:
        log.error(f"cannot write the figure: {err}")
        return EXIT_BAD_INPUT
    print(out)
    return EXIT_OK


def add_parsers(sub) -> None:
    """The subcommands report, sweep and plot-sweep."""
    rp = sub.add_parser("report", help="accuracy and stability reports",
                        description="accuracy: a ladder of resolutions of "
                        "reference problems (hydrostatic tank and still "
                        "water, dam-break front against Koshizuka & Oka, "
                        "Poiseuille and Couette flows, the original's Case1, "
                        "the granular collapse's runout and final height "
                        "against Lajeunesse's law; with dynamic and mDBC "
                        "walls side by side) with the "
                        "error and the wall time of each run; writes "
                        "accuracy.md and accuracy.png.  stability: stiff and "
                        "extreme scenes, each bounded, each ending stable or "
                        "stopped with a diagnosis; writes stability.md.")
    rp.add_argument("kind", choices=["accuracy", "stability"])
    rp.add_argument("-o", "--output", default="report",
                    help="folder for the report (default ./report)")
    rp.add_argument("--full", action="store_true",
                    help="the longer ladder (minutes to an hour)")
    rp.add_argument("--workers", type=count(1, 4096), default=None,
                    metavar="N", help="accuracy: run the ladder's runs on a "
                    "Dask LocalCluster of N single-threaded worker processes "
                    "(pip install 'sphysics2d[sweep]'); default: one after "
                    "another in this process")
    rp.add_argument("--scheduler", metavar="ADDRESS",
                    help="accuracy: run them on the Dask scheduler at "
                    "ADDRESS instead")
    rp.add_argument("--connect-timeout", type=positive_real, default=10.0,
                    metavar="SECONDS", help=argparse.SUPPRESS)
    rp.add_argument("-q", "--quiet", action="store_true")
    rp.set_defaults(func=cmd_report)
    sw = sub.add_parser("sweep", help="run a study of many runs on Dask",
                        description="Run the variants of a sweep file (a "
                        "base case, the settings to vary as a grid, a zip of "
                        "lists or explicit variants, the quantities to "
                        "extract) on a dask.distributed cluster: by default "
                        "a LocalCluster of one single-threaded worker "
                        "process per core.  Each run has its own folder "
                        "(named from its parameters and a hash) in the "
                        "output folder, beside results.csv and "
                        "results.parquet (one row a run: parameters, "
                        "quantities, status, reason, wall time).  Run the "
                        "same command again to continue a stopped sweep: "
                        "finished runs are kept, the others go on from "
                        "their checkpoints.  docs/sweeps.md gives the file's "
                        "keys.  Needs pip install 'sphysics2d[sweep]'.")
    sw.add_argument("sweep", help="the sweep file (TOML)")
    sw.add_argument("-o", "--output", help="folder of the runs and the table "
                    "(default: the file's [sweep] output, else runs/NAME)")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="a running Dask scheduler, e.g. tcp://host:8786 "
                    "(dask-jobqueue, dask-scheduler, ...); default: the "
                    "file's [sweep] scheduler, else a LocalCluster here")
    sw.add_argument("--workers", type=count(1, 4096), default=None,
                    metavar="N", help="workers of the LocalCluster, each "
                    "running one run at a time (default: the file's, else "
                    "one per core)")
    sw.add_argument("--retries", type=count(0, 100), default=None,
                    metavar="N", help="times a run whose process crashed or "
                    "whose worker died is tried again, from its checkpoint "
                    "(default: the file's, else 1)")
    sw.add_argument("--connect-timeout", type=positive_real, default=None,
                    metavar="SECONDS", help="how long to wait for the "
                    "scheduler to answer (default 10)")
    sw.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="a setting added to every run, as sphysics2d run "
                    "--set takes it (repeatable; it changes the runs' "
                    "folders)")
    sw.add_argument("--progress-every", type=positive_real, default=30.0,
                    metavar="SECONDS", help="a progress line (runs done, "
                    "running, failed, time to go) at least this often "
                    "(default 30); one at each run's end too")
    sw.add_argument("-q", "--quiet", action="store_true",
                    help="no progress (the sweep's sweep.log has it)")
    sw.set_defaults(func=cmd_sweep)
    ps = sub.add_parser("plot-sweep", help="a figure of a sweep's table",
                        description="Plot a quantity of a sweep's table "
                        "against one parameter, one line per value of "
                        "another (--hue), or against two parameters as a "
                        "map (--x P1,P2).  Only the finished runs are drawn "
                        "unless --all.")
    ps.add_argument("results", help="results.csv or results.parquet, or the "
                    "sweep's folder")
    ps.add_argument("--x", required=True, metavar="P[,P2]",
                    help="the parameter (column) along x; two, "
                    "comma-separated, for a map")
    ps.add_argument("--y", required=True, metavar="Q",
                    help="the quantity (column) drawn")
    ps.add_argument("--hue", metavar="R", help="one line per value of this "
                    "column")
    ps.add_argument("--all", action="store_true",
                    help="also the rows whose run did not finish")
    ps.add_argument("-o", "--output", help="the PNG file (default: beside "
                    "the table, named from the columns)")
    ps.set_defaults(func=cmd_plot_sweep)
