"""The subcommands on finished runs: ``compare`` (two runs side by side),
``plot`` (figures of a run, pictures of its PART files), ``convert`` (a run
as one VTKHDF file)."""

from __future__ import annotations

import sys
from pathlib import Path

from ..paths import resolve_case
from .common import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK, log, positive_real


def cmd_compare(args) -> int:
    from ..analysis.compare import compare_runs, format_report

    try:
        c = compare_runs(args.ours, args.reference, time_tol=args.time_tol)
    except (OSError, ValueError, KeyError) as err:
        # a missing folder, or a damaged PART, DT, ENERGY or HDF5 file
        print(f"sphysics2d: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(format_report(c))
    failed = list(c.problems)
    worst = c.worst_frame_rel()
    if worst > args.rtol:
        failed.append(f"particle fields differ by {worst:.2e} > rtol {args.rtol:g}")
    if c.energy_rms_rel is not None:
        e = float(max(c.energy_rms_rel[0], c.energy_rms_rel[1]))
        if e > args.energy_rtol:
            lo, hi = c.energy_range
            failed.append(f"fluid energies differ by {e:.2e} RMS > "
                          f"{args.energy_rtol:g} (t = {lo:.6g} to {hi:.6g} s)")
    if failed:
        print("DIFFERENT: " + "; ".join(failed))
        return EXIT_FAILED
    print("SAME within tolerances")
    return EXIT_OK


def cmd_plot(args) -> int:
    from ..plotting.figures import frames_at, no_frame_text
    from ..plotting.pictures import parse_times, part_file_kinds, picture_of_part_file

    def bad(message: str) -> int:
        print(f"sphysics2d: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT

    run = Path(args.run)
    try:
        times = parse_times(args.times) if args.times is not None else None
        case = None
        if args.case:
            try:
                path = resolve_case(args.case)
            except FileNotFoundError as err:
                raise ValueError(f"--case {err}") from None
            if path.suffix != ".toml":
                raise ValueError(
                    f"--case {args.case}: {path} is a SPHysics case file; "
                    "--case takes a TOML case, whose [analysis] table says "
                    "what the run is compared with")
            from ..input.case import load_case

            case = load_case(path)
    except (FileNotFoundError, ValueError) as err:
        return bad(str(err))
    if args.files and times is not None:
        return bad("give PART files or --times, not both")
    if run.suffix == ".h5" and not run.is_file():
        return bad(f"{run}: no such run file")
    h5 = [run] if run.suffix == ".h5" else (sorted(run.glob("*.h5"))
                                            if run.is_dir() else [])
    if h5 and (run.suffix == ".h5" or not args.files):
        # an HDF5 run: the figures of plotting.figures.plot_run (phases, speed,
        # pressure at the chosen times, profiles against the references)
        from ..plotting.figures import plot_run, read_run

        if len(h5) > 1:
            return bad(f"{run}: {len(h5)} .h5 files; name the one to plot")
        try:
            r = read_run(h5[0])
        except (OSError, KeyError, ValueError) as err:
            return bad(f"{h5[0]}: not a run file of ours: {err}")
        if times is not None:
            picks, missing = frames_at(r.times, times, r.output_interval)
            if missing:
                text = no_frame_text(r.path, r.times, missing,
                                     r.output_interval)
                print(f"sphysics2d: {text}"
                      + ("; those are left out" if picks else ""),
                      file=sys.stderr)
            if not picks:
                return EXIT_BAD_INPUT
            # the frames' own times, so that plot_run draws exactly these
            times = [float(r.times[i]) for i in picks]
        out = Path(args.output) if args.output else (
            (run.parent if run.suffix == ".h5" else run) / "figures")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            return bad(f"cannot write the figures in {out}: "
                       f"{err.strerror or err}")
        for p in plot_run(r.path, out, times=times, case=case):
            print(p)
        return EXIT_OK
    folder = run
    if not folder.is_dir():
        return bad(f"{folder}: no such run folder")
    from ..analysis.compare import output_interval, read_outputs
    from ..io.sphysics_io import read_part_file

    try:
        frames = {f.name: f for f in read_outputs(folder).frames}
    except (OSError, ValueError, KeyError) as err:
        return bad(str(err))
    if times is not None:
        # PART files by time (from DT or the HDF5 file)
        known = [f for f in frames.values() if f.time is not None]
        if not known:
            return bad(f"{folder}: the times of its PART files are unknown "
                       "(no DT line for each); name the files instead")
        interval = output_interval(known)
        picks, missing = frames_at([f.time for f in known], times, interval)
        if missing:
            text = no_frame_text(folder, [f.time for f in known], missing,
                                 interval)
            print(f"sphysics2d: {text}"
                  + ("; those are left out" if picks else ""),
                  file=sys.stderr)
        if not picks:
            return EXIT_BAD_INPUT
        names = [known[i].name for i in picks]
    else:
        names = args.files or ["EPART"]
    out_dir = Path(args.output) if args.output else folder
    kinds = {}
    for name in names:
        part = folder / name
        if not part.exists() and (folder / f"{name}.gz").exists():
            part = folder / f"{name}.gz"
        if not part.exists():
            return bad(f"{part}: no such file")
        label = name[:-3] if name.endswith(".gz") else name
        frame = frames.get(label)
        title = f"{folder.name}: {label}" + (
            f", t = {frame.time:.5g} s" if frame is not None
            and frame.time is not None else " (time unknown)")
        try:
            data = read_part_file(part)
            n = len(data)
            if n not in kinds:
                kinds[n], where = part_file_kinds(folder, n)
                if kinds[n] is None:
                    print(f"sphysics2d: cannot tell the boundary particles "
                          f"of {part} from the fluid ({where}); all are "
                          "drawn as fluid", file=sys.stderr)
            kind = kinds[n] if kinds[n] is not None else 0
            out_dir.mkdir(parents=True, exist_ok=True)
            out = picture_of_part_file(part, kind, out_dir
                                       / f"{Path(label).name}.png", title,
                                       data=data)
        except (OSError, ValueError) as err:
            return bad(f"{part}: {err}")
        print(out)
    return EXIT_OK


def cmd_convert(args) -> int:
    """A run folder (ours or the original's) as one VTKHDF file."""
    from ..io.vtkhdf import convert_run

    try:
        out = convert_run(args.run, args.output)
    except (ValueError, OSError) as err:
        log.error(str(err))
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"wrote {out}")
    return EXIT_OK


def add_parsers(sub) -> None:
    """The subcommands compare, plot and convert."""
    c = sub.add_parser("compare", help="compare two run folders",
                       description="Differences of the particle fields, DT "
                       "records and ENERGY series between two runs (folders "
                       "of PART/EPART files, ours or the original's, or of "
                       "our HDF5 file only), at the frames whose times agree "
                       "and over the time range both cover; exit status 1 "
                       "beyond the tolerances.")
    c.add_argument("ours", help="run folder or its .h5 file")
    c.add_argument("reference", help="run folder or its .h5 file")
    c.add_argument("--time-tol", type=positive_real, default=None,
                   metavar="SECONDS",
                   help="frames are compared when their times differ by at "
                   "most this (default: the largest time step the runs "
                   "record, at most a quarter of the output interval)")
    c.add_argument("--rtol", type=float, default=1e-4,
                   help="largest allowed difference of a particle field, "
                   "relative to the field's largest magnitude (default 1e-4)")
    c.add_argument("--energy-rtol", type=float, default=0.01,
                   help="largest allowed RMS difference of the fluid kinetic "
                   "and potential energies, relative (default 0.01)")
    c.set_defaults(func=cmd_compare)
    pl = sub.add_parser("plot", help="figures of a run",
                        description="Figures of a run: from its HDF5 file, "
                        "particles coloured by phase, speed and pressure at "
                        "the given times and profiles against the references; "
                        "or PNG pictures of its PART files, coloured by speed.")
    pl.add_argument("run", help="run folder or its .h5 file")
    pl.add_argument("files", nargs="*",
                    help="PART_nnnn or EPART pictures instead (default EPART "
                    "when the folder has no .h5 file)")
    pl.add_argument("-o", "--output", help="folder for the figures (default "
                    "RUN/figures; the run folder for PART pictures)")
    pl.add_argument("--times", metavar="T1,T2,...",
                    help="comma-separated times (s) of the snapshots: the "
                    "frame nearest each, if within half an output interval "
                    "(the times without one are named; exit status 2 when "
                    "none has one)")
    pl.add_argument("--case", help="the TOML case of the run (a file or a "
                    "bundled case's name), whose [analysis] table gives the "
                    "references")
    pl.set_defaults(func=cmd_plot)
    cv = sub.add_parser("convert", help="a run as one file for ParaView",
                        description="Write RUN/NAME.vtkhdf (Kitware's VTKHDF, "
                        "which ParaView opens with its time slider) from a "
                        "run's HDF5 file or, without one, from its "
                        "PART_nnnn/EPART files: ours or the original "
                        "SPHysics2D's.")
    cv.add_argument("run", help="run folder, or its .h5 file")
    cv.add_argument("--to", choices=["vtkhdf"], default="vtkhdf",
                    help="the format (vtkhdf)")
    cv.add_argument("-o", "--output", help="output file (default "
                    "RUN/NAME.vtkhdf)")
    cv.add_argument("-q", "--quiet", action="store_true")
    cv.set_defaults(func=cmd_convert)
