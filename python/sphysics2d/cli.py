"""The ``sphysics2d`` command: run cases, compare runs, make pictures."""

from __future__ import annotations

import argparse
import logging
import math
import shlex
import sys
import tempfile
import time
from pathlib import Path

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_LIMIT = 0, 1, 2, 3, 4

#: The command's messages (stderr, "sphysics2d: ..."): -q warnings and
#: errors only, -v also debugging detail.
log = logging.getLogger("sphysics2d")

from . import __version__
from .limits import DEFAULT_MAX_PARTICLES, memory_text, particle_limit
from .paths import bundled_cases, resolve_case

#: Folder of the bundled cases (installed with the package).
BUNDLED_CASES = bundled_cases()


def _resolve_case(name: str) -> Path:
    return resolve_case(name)


def _parse_overrides(items, allow_case_keys: bool = False):
    """``--set name=value`` pairs: core options, read strictly and checked
    against the option table (:mod:`.options`), and, for our TOML cases,
    dotted case keys (``run.tmax=0.1``), which the case reader checks."""
    import tomllib

    from .options import parse_option

    out, case_keys = {}, {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if sep and allow_case_keys and "." in name:
            try:
                case_keys[name] = tomllib.loads(f"v = {text}")["v"]
            except (tomllib.TOMLDecodeError, ValueError):
                case_keys[name] = text
            continue
        shown = item if len(item) <= 80 else item[:80] + "..."
        if not sep:
            raise ValueError(f"--set {shown!r}: expected NAME=VALUE")
        out[name] = parse_option(name, text, f"--set {shown}")
    return (out, case_keys) if allow_case_keys else out


def _with_sets(err: Exception, items) -> str:
    """An error of the core about the options, with the ``--set`` values
    that went into them (the core names the option, not the command line)."""
    msg = str(err)
    if items and "--set" not in msg:
        msg += " [the options included " + " ".join(
            f"--set {shlex.quote(item)}" for item in items) + "]"
    return msg


def _prepare_output(name: str) -> Path:
    """The output folder, made if needed; a clear error when it cannot be."""
    outdir = Path(name)
    try:
        if outdir.exists() and not outdir.is_dir():
            raise ValueError(f"-o {name}: exists and is not a folder")
        outdir.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=outdir, prefix=".sphysics2d-",
                                            suffix=".probe")
        probe.close()
    except OSError as err:
        raise ValueError(f"-o {name}: cannot write the outputs there: "
                         f"{err.strerror or err}") from None
    return outdir


def _positive_real(text: str) -> float:
    """An argparse type: a finite real > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{text!r}: must be finite and > 0")
    return value


def _count(lo: int, hi: int):
    """An argparse type: a whole number in [lo, hi]."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a whole number") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(
                f"{text}: must be {lo} to {hi}" if hi < 2**31
                else f"{text}: must be at least {lo}")
        return value
    return parse


class _Progress:
    """Where a run is: a tqdm bar with its ETA on a terminal, updated a few
    times a second; elsewhere (a batch job's log) a line every
    ``every`` seconds.  Both in simulated seconds, to ``t_end``."""

    def __init__(self, t_end: float, t_start: float, terminal: bool,
                 every: float | None):
        self.t_end, self.t_start = t_end, t_start
        self.terminal, self.every = terminal, every
        self.start = self.last = time.perf_counter()
        self.bar = None
        if terminal:
            from tqdm import tqdm

            self.bar = tqdm(total=t_end, initial=t_start, unit="s",
                            unit_scale=False, file=sys.stderr, leave=True,
                            bar_format="{l_bar}{bar}| t = {n:.4g}/{total:.4g} s "
                                       "[{elapsed}<{remaining}{postfix}]")

    @property
    def interval(self) -> float | None:
        """Wall seconds between the run's progress callbacks."""
        return 0.25 if self.terminal else self.every

    def __call__(self, sim, event: str) -> None:
        now = time.perf_counter()
        if event in ("part", "detail"):
            log.debug(f"{event} frame {sim.clock['ngrab' if event == 'part' else 'ngrab_det']:.0f} "
                      f"at t = {sim.time:.6g} s, step {sim.itime}")
        if self.bar is not None:
            self.bar.n = min(sim.time, self.t_end)
            self.bar.set_postfix_str(f"step {sim.itime}, dt {sim.dt:.2e} s",
                                     refresh=False)
            self.bar.refresh()
            if event == "done":
                self.close()
            return
        if self.every is None or (now - self.last < self.every
                                  and event != "done"):
            return
        self.last = now
        wall = now - self.start
        done = max(sim.time - self.t_start, 0.0)
        left = max(self.t_end - sim.time, 0.0)
        eta = (f", about {wall * left / done:.0f} s to go" if done > 0
               else "")
        frac = 100 * min(sim.time / self.t_end, 1.0) if self.t_end > 0 else 100
        log.info(f"t = {sim.time:.5g} of {self.t_end:.5g} s ({frac:.0f} %), "
                 f"step {sim.itime}, dt {sim.dt:.3g} s, {wall:.0f} s of wall "
                 f"time{eta}")

    def close(self) -> None:
        """End the bar's line, so that what follows starts a line of its own."""
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _start_from_restart(sim, outdir: Path, exact: str | None,
                        restart_run: int | None) -> str | None:
    """Restore or restart ``sim`` from the run folder, as asked: ``exact``
    "yes" (our checkpoint, required) or "auto" (if there is one); else the
    case file's i_restartRun (1, 3: the original's restart from RESTART and
    the last PART file; 2: that too when RESTART records a step).  Returns
    what was done, for the log, or None for a new run."""
    from .io.restart import CHECKPOINT_NAME, restart_record_step

    ckpt = outdir / CHECKPOINT_NAME
    if exact == "yes" or (exact == "auto" and ckpt.exists()):
        sim.restore(ckpt)
        return f"restarted exactly from {ckpt} at t = {sim.time:.6g} s"
    if restart_run in (1, 3) or (restart_run == 2
                                 and (restart_record_step(outdir) or 0) > 0):
        if sim.resume_from_output(outdir):
            return (f"restarted as SPHysics2D does from {outdir / 'RESTART'} "
                    f"at t = {sim.time:.6g} s")
        return f"{outdir / 'RESTART'} records no step yet: a new run"
    return None


def cmd_run(args) -> int:
    from .input.casefile import CaseFileError, read_case_file
    from .core import RunLimitReached, SPHBlowUp, SPHError, set_threads, threads
    from .io.outputs import (CheckpointWriter, Hdf5Writer, RunSummaryWriter,
                          SphysicsWriter, clean_stale_temporaries)
    from .io.restart import CHECKPOINT_NAME
    from .simulation import Simulation

    case_summary = {}
    exact, restart_run = args.restart, None
    try:
        if args.threads is not None:
            set_threads(args.threads)
        path = _resolve_case(args.case)
        with particle_limit(args.max_particles):
            if path.suffix == ".toml":
                # our own case format (multi-phase scenes)
                from .input.case import load_case

                overrides, case_keys = _parse_overrides(args.set,
                                                        allow_case_keys=True)
                case = load_case(path)
                if case_keys:
                    case = case.with_overrides(case_keys)
                sim = case.to_simulation(**overrides)
                case_summary = case.summary()
                if exact is None and case.run.restart != "no":
                    exact = case.run.restart
            else:
                overrides = _parse_overrides(args.set)
                sph_case = read_case_file(path)
                restart_run = sph_case.restart_run
                sim = Simulation.from_sphysics_case(sph_case,
                                                    search_dirs=args.data_dir,
                                                    **overrides)
        outdir = _prepare_output(args.output or f"runs/{path.stem}")
        # what a killed run left half-written (its files are whole)
        stale = clean_stale_temporaries(outdir)
        how = _start_from_restart(sim, outdir, exact, restart_run)
    except SPHError as err:
        log.error(_with_sets(err, args.set))
        return EXIT_BAD_INPUT
    except (CaseFileError, FileNotFoundError, ValueError) as err:
        log.error(str(err))
        return EXIT_BAD_INPUT
    if stale:
        log.info("removed %d temporary file(s) of an interrupted run from %s",
                 len(stale), outdir)
    if how:
        log.info(how)
    log.debug("case %s: %d particles (%d boundary, %d of them fixed); "
              "options %s", path, sim.np, sim.nb, sim.nbf, sim.options)
    itime0 = sim.itime
    formats = {f.strip() for f in args.format.split(",") if f.strip()}
    unknown = formats - {"sphysics", "hdf5", "vtkhdf"}
    if unknown or not formats:
        log.error(f"--format {args.format!r}: unknown output format(s) "
                  f"{sorted(unknown)}; use sphysics, hdf5, vtkhdf")
        return EXIT_BAD_INPUT
    if "sphysics" in formats:
        sim.writers.append(SphysicsWriter(outdir))
    if "hdf5" in formats:
        sim.writers.append(Hdf5Writer(outdir / f"{path.stem}.h5",
                                      case_summary | {"case_file": str(path)}))
    if "vtkhdf" in formats:
        from .io.vtkhdf import VtkHdfWriter

        sim.writers.append(VtkHdfWriter(outdir / f"{path.stem}.vtkhdf"))
    checkpoint = None
    if not args.no_checkpoint:
        checkpoint = outdir / CHECKPOINT_NAME
        sim.writers.append(CheckpointWriter(checkpoint))
    # what ran, how long it took and how it ended (run_summary.json)
    sim.writers.append(RunSummaryWriter(outdir, case_file=path))
    tmax = sim.options["tmax"]
    t_end = min(args.until, tmax) if args.until else tmax
    if args.until and args.until > tmax:
        log.warning(f"--until {args.until:g} is past the case's tmax = "
                    f"{tmax:g} s; the run ends at tmax (extend it with --set "
                    "tmax=...)")
    progress = _Progress(t_end, sim.time, sys.stderr.isatty() and not args.quiet,
                         None if args.quiet else args.progress_every)
    sim.adaptive_threads = not getattr(args, "fixed_threads", False)
    start = time.perf_counter()
    cpu0 = time.process_time()
    try:
        try:
            sim.run(until=args.until, callback=progress, max_steps=args.max_steps,
                    max_wall=args.max_wall, progress_every=progress.interval)
        finally:
            progress.close()
    except RunLimitReached as err:
        sim.close()
        resume = ""
        if checkpoint is not None:
            sim.checkpoint(checkpoint)
            words = ["sphysics2d", "run", args.case, "-o", str(outdir)]
            for item in args.set or []:
                words += ["--set", item]
            resume = (" Continue it exactly with: "
                      + shlex.join(words + ["--restart"]))
        log.warning(f"{err}\nThe outputs written before it are intact in "
                    f"{outdir}.{resume}")
        return EXIT_LIMIT
    except SPHBlowUp as err:
        sim.close()
        log.error(f"run stopped: {err}\nThe outputs written before it are "
                  f"intact in {outdir}.")
        return EXIT_BLOWUP
    except SPHError as err:
        sim.close()
        log.error(str(err))
        return EXIT_FAILED
    wall = time.perf_counter() - start
    cpu = time.process_time() - cpu0
    if not sim.finished:
        # stopped early by --until: keep the state as EPART-like last frame
        for w in sim.writers:
            w.final(sim)
    sim.close()
    psteps = max(sim.itime - itime0, 1) * sim.np
    msg = (f"{sim.name}: {sim.np} particles, {sim.itime - itime0} steps to t = "
           f"{sim.time:.5g} s in {wall:.2f} s wall, {cpu:.2f} s CPU on "
           f"{threads()[0]} thread(s) "
           f"({1e9 * wall / psteps:.0f} ns per particle-step); "
           f"outputs in {outdir}")
    if args.picture:
        from .plotting.pictures import picture_of_simulation

        pic = picture_of_simulation(sim, outdir / "particles.png")
        msg += f"; picture {pic}"
    if not args.quiet:
        print(msg)
    return EXIT_OK


def cmd_convert(args) -> int:
    """A run folder (ours or the original's) as one VTKHDF file."""
    from .io.vtkhdf import convert_run

    try:
        out = convert_run(args.run, args.output)
    except (ValueError, OSError) as err:
        log.error(str(err))
        return EXIT_BAD_INPUT
    if not args.quiet:
        print(f"wrote {out}")
    return EXIT_OK


def cmd_compare(args) -> int:
    from .analysis.compare import compare_runs, format_report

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
    from .plotting.figures import frames_at, no_frame_text
    from .plotting.pictures import parse_times, part_file_kinds, picture_of_part_file

    def bad(message: str) -> int:
        print(f"sphysics2d: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT

    run = Path(args.run)
    try:
        times = parse_times(args.times) if args.times is not None else None
        case = None
        if args.case:
            try:
                path = _resolve_case(args.case)
            except FileNotFoundError as err:
                raise ValueError(f"--case {err}") from None
            if path.suffix != ".toml":
                raise ValueError(
                    f"--case {args.case}: {path} is a SPHysics case file; "
                    "--case takes a TOML case, whose [analysis] table says "
                    "what the run is compared with")
            from .input.case import load_case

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
        from .plotting.figures import plot_run, read_run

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
    from .analysis.compare import output_interval, read_outputs
    from .io.sphysics_io import read_part_file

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


def _case_options(path: Path, data_dirs) -> dict:
    """The core options a case file or TOML case sets, by name."""
    if path.suffix == ".toml":
        from .input.case import load_case

        opts, _ = load_case(path).core_options()
        return opts
    from .input.casefile import read_case_file
    from .input.generator import generate
    from .input.sphysics_bridge import solver_inputs

    return solver_inputs(generate(read_case_file(path),
                                  search_dirs=data_dirs))[1]


def cmd_options(args) -> int:
    """List every solver option: type, unit, allowed values, meaning, and
    the value a case sets."""
    from .options import OPTIONS

    values = {}
    if args.case:
        try:
            path = _resolve_case(args.case)
            with particle_limit(args.max_particles):
                values = _case_options(path, args.data_dir)
        except (FileNotFoundError, ValueError) as err:
            print(f"sphysics2d: {err}", file=sys.stderr)
            return EXIT_BAD_INPUT
    for opt in OPTIONS.values():
        unit = f" [{opt.unit}]" if opt.unit else ""
        head = f"{opt.name}{unit}"
        if opt.name in values:
            head += f" = {values[opt.name]:g}"
        print(f"{head}\n    {opt.meaning}; {opt.allowed()}")
    print("\nSet one with: sphysics2d run CASE --set NAME=VALUE; a TOML "
          "case's own keys with dotted names (--set run.tmax=0.5, --set "
          "numerics.dx=0.01; cases/README_toml.md).")
    return EXIT_OK


def _case_file_descriptions() -> dict[str, str]:
    """What each bundled SPHysics case file is, from the cases' README
    (a case file has no room for a title)."""
    out = {}
    readme = BUNDLED_CASES / "README.md"
    if readme.is_file():
        for line in readme.read_text(encoding="utf-8").splitlines():
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) >= 2 and cells[0].startswith("`") and \
                    cells[0].endswith(".txt`"):
                same = f" ({cells[2]})" if len(cells) > 2 and cells[2] else ""
                out[cells[0].strip("`")] = cells[1] + same
    return out


def cmd_cases(args) -> int:
    """List the bundled cases with a line about each."""
    import tomllib

    described = _case_file_descriptions()
    for path in sorted(BUNDLED_CASES.glob("*")):
        if path.suffix == ".toml":
            try:
                data = tomllib.loads(path.read_text())
                what = data.get("run", {}).get("description", "")
                if "sweep" in data:
                    what = ("sweep file (sphysics2d sweep): "
                            + data["sweep"].get("description", ""))
            except tomllib.TOMLDecodeError:
                what = "(unreadable)"
        elif path.suffix == ".txt":
            what = described.get(path.name, "SPHysics2D case file")
        else:
            continue
        print(f"{path.name:48s} {what}")
    print(f"(in {BUNDLED_CASES}; run one with: sphysics2d run NAME)")
    return EXIT_OK


def cmd_report(args) -> int:
    if args.kind == "stability":
        from .analysis.reports import run_stability, write_stability

        def show_row(r):
            if not args.quiet:
                print(f"{r.scene:28s} {r.setting:44s} {r.outcome:24s} "
                      f"t {r.t_end:7.4f}  {r.wall:6.1f} s", flush=True)

        rows = run_stability(progress=show_row)
        print(f"wrote {write_stability(rows, args.output)}")
        return EXIT_OK
    from .paths import shared_dir
    from .analysis.reports import observed_orders, run_accuracy, write_report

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

        from .sweep import map_tasks

        map_jobs = functools.partial(map_tasks, scheduler=args.scheduler,
                                     workers=args.workers,
                                     connect_timeout=args.connect_timeout)
    from .sweep import SweepDependencyError, SweepError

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

    from .sweep import SweepDependencyError, SweepError, run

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

    from .sweep import SweepDependencyError, SweepError, plot_results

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


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sphysics2d",
        description="2D SPH of water and of water-sediment flows: a port "
        "of SPHysics2D v2.2 (its CaseN.txt files run unchanged) with the "
        "mu(I) granular rheology and a two-phase water-sediment model "
        "(TOML cases).")
    p.add_argument("--version", action="version",
                   version=f"sphysics2d {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run a case file",
                       description="Run an original SPHysics2D case file "
                       "(CaseN.txt) or one of our TOML cases and write its "
                       "outputs.")
    r.add_argument("case", help="case file, or the name of a bundled case")
    r.add_argument("-o", "--output", help="output folder (default runs/CASE)")
    r.add_argument("--until", type=_positive_real, default=None,
                   help="stop at this time (s) instead of the case's tmax")
    r.add_argument("--format", default="sphysics,hdf5,vtkhdf",
                   help="comma-separated outputs: sphysics (PART, DT, ENERGY, "
                   "... as the original writes them), hdf5 (every frame and "
                   "the parameters in NAME.h5; sphysics2d.load opens it as "
                   "an xarray Dataset), vtkhdf (NAME.vtkhdf for ParaView, "
                   "its time slider walking the frames); default: all three")
    r.add_argument("--set", action="append", metavar="NAME=VALUE",
                   help="override a solver option, e.g. --set cfl=0.1 "
                   "--set kernel=wendland (repeatable; `sphysics2d options` "
                   "lists them); for a TOML case also its keys by dotted "
                   "name, e.g. --set run.tmax=0.5")
    r.add_argument("--data-dir", action="append", metavar="DIR",
                   help="folder holding the paddle or wedge motion files "
                   "(FocusWavePaddle.dat, Benchmark_4_run30.txt) when they are "
                   "not beside the case file (repeatable)")
    r.add_argument("--max-steps", type=_count(1, 2**62), default=None,
                   help="stop after this many steps, saying what the rest "
                   "would cost (exit status 4)")
    r.add_argument("--max-wall", type=_positive_real, default=None,
                   help="stop after this many seconds of wall time, saying "
                   "what the rest would cost (exit status 4)")
    r.add_argument("--restart", nargs="?", const="yes", choices=("yes", "auto"),
                   default=None,
                   help="continue the run in the output folder exactly, from "
                   "the checkpoint.npz it wrote at its last PART file or "
                   "where it stopped (an error if there is none); "
                   "--restart=auto: if there is one, else a new run.  Without "
                   "it, a case file's i_restartRun = 1 or 3 restarts as the "
                   "original does, from RESTART and the last PART file")
    r.add_argument("--no-checkpoint", action="store_true",
                   help="do not write checkpoint.npz (the exact checkpoint "
                   "written at every PART file and where the run stops)")
    r.add_argument("--picture", action="store_true",
                   help="also save particles.png of the last state")
    r.add_argument("--max-particles", type=_count(1, 10**12),
                   default=DEFAULT_MAX_PARTICLES, metavar="N",
                   help="refuse a scene of more particles, before anything "
                   "is allocated for it (default %(default)s, about "
                   f"{memory_text(DEFAULT_MAX_PARTICLES)} of memory)")
    r.add_argument("--threads", type=_count(1, 1024), default=None,
                   metavar="N",
                   help="most threads of the pair sweep (default: "
                   "OMP_NUM_THREADS, else every core); the run times one "
                   "thread against N now and then and uses the faster "
                   "(--fixed-threads: N throughout); the results are the "
                   "same for any N")
    r.add_argument("--fixed-threads", action="store_true",
                   help="run on exactly --threads threads throughout")
    r.add_argument("--progress-every", type=_positive_real, default=60.0,
                   metavar="SECONDS",
                   help="when the output is not a terminal (a batch job's "
                   "log), a progress line every this many seconds of wall "
                   "time (default 60); a terminal gets a progress bar")
    r.add_argument("-q", "--quiet", action="store_true",
                   help="no progress or summary: warnings and errors only")
    r.add_argument("-v", "--verbose", action="count", default=0,
                   help="also the case's particle counts and options, and "
                   "each output frame")
    r.set_defaults(func=cmd_run)

    c = sub.add_parser("compare", help="compare two run folders",
                       description="Differences of the particle fields, DT "
                       "records and ENERGY series between two runs (folders "
                       "of PART/EPART files, ours or the original's, or of "
                       "our HDF5 file only), at the frames whose times agree "
                       "and over the time range both cover; exit status 1 "
                       "beyond the tolerances.")
    c.add_argument("ours", help="run folder or its .h5 file")
    c.add_argument("reference", help="run folder or its .h5 file")
    c.add_argument("--time-tol", type=_positive_real, default=None,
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
    op = sub.add_parser("options", help="list every solver option",
                        description="Every solver option that --set takes: "
                        "its unit, meaning and allowed values (names such as "
                        "kernel=wendland stand for codes), and with CASE the "
                        "value that case sets.")
    op.add_argument("case", nargs="?", help="a case file or bundled case")
    op.add_argument("--data-dir", action="append", metavar="DIR",
                    help="folder of the case's motion files")
    op.add_argument("--max-particles", type=_count(1, 10**12),
                    default=DEFAULT_MAX_PARTICLES, metavar="N",
                    help=argparse.SUPPRESS)
    op.set_defaults(func=cmd_options)
    cs = sub.add_parser("cases", help="list the bundled cases",
                        description="List the bundled case files.")
    cs.set_defaults(func=cmd_cases)

    rp = sub.add_parser("report", help="accuracy and stability reports",
                        description="accuracy: a ladder of resolutions of "
                        "reference problems (hydrostatic tank, dam-break front "
                        "against Koshizuka & Oka, Poiseuille flow, the "
                        "original's Case1, the granular collapse's runout and "
                        "final height against Lajeunesse's law) with the "
                        "error and the wall time of each run; writes "
                        "accuracy.md and accuracy.png.  stability: stiff and "
                        "extreme scenes, each bounded, each ending stable or "
                        "stopped with a diagnosis; writes stability.md.")
    rp.add_argument("kind", choices=["accuracy", "stability"])
    rp.add_argument("-o", "--output", default="report",
                    help="folder for the report (default ./report)")
    rp.add_argument("--full", action="store_true",
                    help="the longer ladder (minutes to an hour)")
    rp.add_argument("--workers", type=_count(1, 4096), default=None,
                    metavar="N", help="accuracy: run the ladder's runs on a "
                    "Dask LocalCluster of N single-threaded worker processes "
                    "(pip install 'sphysics2d[sweep]'); default: one after "
                    "another in this process")
    rp.add_argument("--scheduler", metavar="ADDRESS",
                    help="accuracy: run them on the Dask scheduler at "
                    "ADDRESS instead")
    rp.add_argument("--connect-timeout", type=_positive_real, default=10.0,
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
    sw.add_argument("--workers", type=_count(1, 4096), default=None,
                    metavar="N", help="worker processes of the LocalCluster "
                    "(default: the file's, else one per core)")
    sw.add_argument("--retries", type=_count(0, 100), default=None,
                    metavar="N", help="times a run whose process crashed or "
                    "whose worker died is tried again, from its checkpoint "
                    "(default: the file's, else 1)")
    sw.add_argument("--connect-timeout", type=_positive_real, default=None,
                    metavar="SECONDS", help="how long to wait for the "
                    "scheduler to answer (default 10)")
    sw.add_argument("--set", action="append", metavar="NAME=VALUE",
                    help="a setting added to every run, as sphysics2d run "
                    "--set takes it (repeatable; it changes the runs' "
                    "folders)")
    sw.add_argument("--progress-every", type=_positive_real, default=30.0,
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
    return p


def _setup_logging(level: int) -> None:
    """Messages to stderr as ``sphysics2d: ...``, at ``level``."""
    logger = logging.getLogger("sphysics2d")
    for handler in list(logger.handlers):
        logger.removeHandler(handler)
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("sphysics2d: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    quiet, verbose = getattr(args, "quiet", False), getattr(args, "verbose", 0)
    _setup_logging(logging.WARNING if quiet else
                   logging.DEBUG if verbose else logging.INFO)
    return args.func(args)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
