"""The ``run`` subcommand: a case to its end with its outputs
(:mod:`sphysics2d.runner` does the work), with a progress bar or progress
lines and the exit status of how it ended."""

from __future__ import annotations

import shlex
import sys
import time

from ..limits import DEFAULT_MAX_PARTICLES, memory_text
from ..paths import resolve_case
from .common import (EXIT_BAD_INPUT, EXIT_BLOWUP, EXIT_FAILED, EXIT_LIMIT,
                     EXIT_OK, count, log, parse_overrides, positive_real,
                     with_sets)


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


def cmd_run(args) -> int:
    from ..core import RunLimitReached, SPHBlowUp, SPHError, set_threads, threads
    from ..input.casefile import CaseFileError
    from ..runner import CaseRun

    try:
        if args.threads is not None:
            set_threads(args.threads)
        path = resolve_case(args.case)
        if path.suffix == ".toml":
            options, settings = parse_overrides(args.set, allow_case_keys=True)
        else:
            options, settings = parse_overrides(args.set), {}
        case_run = CaseRun.open(path, args.output or f"runs/{path.stem}",
                                options=options, settings=settings,
                                restart=args.restart, data_dirs=args.data_dir,
                                max_particles=args.max_particles)
    except SPHError as err:
        log.error(with_sets(err, args.set))
        return EXIT_BAD_INPUT
    except (CaseFileError, FileNotFoundError, ValueError) as err:
        log.error(str(err))
        return EXIT_BAD_INPUT
    sim, outdir = case_run.sim, case_run.output
    if case_run.removed:
        log.info("removed %d temporary file(s) of an interrupted run from %s",
                 len(case_run.removed), outdir)
    if case_run.restarted:
        log.info(case_run.restarted)
    log.debug("case %s: %d particles (%d boundary, %d of them fixed); "
              "options %s", path, sim.np, sim.nb, sim.nbf, sim.options)
    itime0 = sim.itime
    formats = {f.strip() for f in args.format.split(",") if f.strip()}
    try:
        case_run.add_writers(formats, checkpoint=not args.no_checkpoint)
    except ValueError as err:
        log.error(f"--format {args.format!r}: {err}")
        return EXIT_BAD_INPUT
    tmax = sim.options["tmax"]
    t_end = min(args.until, tmax) if args.until else tmax
    if args.until and args.until > tmax:
        log.warning(f"--until {args.until:g} is past the case's tmax = "
                    f"{tmax:g} s; the run ends at tmax (extend it with --set "
                    "tmax=...)")
    progress = _Progress(t_end, sim.time, sys.stderr.isatty() and not args.quiet,
                         None if args.quiet else args.progress_every)
    sim.adaptive_threads = not getattr(args, "fixed_threads", False)
    try:
        try:
            case_run.run(args.until, progress, max_steps=args.max_steps,
                         max_wall=args.max_wall,
                         progress_every=progress.interval)
        finally:
            progress.close()
    except RunLimitReached as err:
        resume = ""
        if case_run.checkpoint is not None:
            words = ["sphysics2d", "run", args.case, "-o", str(outdir)]
            for item in args.set or []:
                words += ["--set", item]
            resume = (" Continue it exactly with: "
                      + shlex.join(words + ["--restart"]))
        log.warning(f"{err}\nThe outputs written before it are intact in "
                    f"{outdir}.{resume}")
        return EXIT_LIMIT
    except SPHBlowUp as err:
        log.error(f"run stopped: {err}\nThe outputs written before it are "
                  f"intact in {outdir}.")
        return EXIT_BLOWUP
    except SPHError as err:
        log.error(str(err))
        return EXIT_FAILED
    wall, cpu = case_run.wall, case_run.cpu
    psteps = max(sim.itime - itime0, 1) * sim.np
    msg = (f"{sim.name}: {sim.np} particles, {sim.itime - itime0} steps to t = "
           f"{sim.time:.5g} s in {wall:.2f} s wall, {cpu:.2f} s CPU on "
           f"{threads()[0]} thread(s)"
           f"{' in single precision' if sim.options.get('precision') == 1 else ''} "
           f"({1e9 * wall / psteps:.0f} ns per particle-step); "
           f"outputs in {outdir}")
    if args.picture:
        from ..plotting.pictures import picture_of_simulation

        pic = picture_of_simulation(sim, outdir / "particles.png")
        msg += f"; picture {pic}"
    if not args.quiet:
        print(msg)
    return EXIT_OK


def add_parsers(sub) -> None:
    """The subcommand run."""
    r = sub.add_parser("run", help="run a case file",
                       description="Run an original SPHysics2D case file "
                       "(CaseN.txt) or one of our TOML cases and write its "
                       "outputs.")
    r.add_argument("case", help="case file, or the name of a bundled case")
    r.add_argument("-o", "--output", help="output folder (default runs/CASE)")
    r.add_argument("--until", type=positive_real, default=None,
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
    r.add_argument("--max-steps", type=count(1, 2**62), default=None,
                   help="stop after this many steps, saying what the rest "
                   "would cost (exit status 4)")
    r.add_argument("--max-wall", type=positive_real, default=None,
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
    r.add_argument("--max-particles", type=count(1, 10**12),
                   default=DEFAULT_MAX_PARTICLES, metavar="N",
                   help="refuse a scene of more particles, before anything "
                   "is allocated for it (default %(default)s, about "
                   f"{memory_text(DEFAULT_MAX_PARTICLES)} of memory)")
    r.add_argument("--threads", type=count(1, 1024), default=None,
                   metavar="N",
                   help="most threads of the pair sweep (default: "
                   "OMP_NUM_THREADS, else every core); the run times one "
                   "thread against N now and then and uses the faster "
                   "(--fixed-threads: N throughout); the results are the "
                   "same for any N")
    r.add_argument("--fixed-threads", action="store_true",
                   help="run on exactly --threads threads throughout")
    r.add_argument("--progress-every", type=positive_real, default=60.0,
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
