"""A case run to its end with its outputs in a folder: what ``sphysics2d run``
does, from Python.

:func:`run` is the whole of it::

    sim = sphysics2d.run("dambreak_box", "runs/dambreak", options={"tmax": 0.6})

:class:`CaseRun` takes it in the three steps the command takes, each with its
own errors: :meth:`CaseRun.open` reads the case (an original ``CaseN.txt``
or a TOML case, a path or a bundled case's name), makes the output folder,
removes what an interrupted run left half-written and continues a run
stopped in that folder if asked (or if the case says so);
:meth:`CaseRun.add_writers` chooses the files; :meth:`CaseRun.run` runs.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping

from .limits import DEFAULT_MAX_PARTICLES, particle_limit
from .paths import resolve_case

#: The output formats: the original's files (PART, DT, ENERGY, ...), our
#: HDF5 run file, VTKHDF for ParaView.
FORMATS = ("sphysics", "hdf5", "vtkhdf")


def prepare_output(name: str | Path) -> Path:
    """The output folder, made if needed; a ValueError naming it when it
    cannot be written."""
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


def start_from_restart(sim, outdir: Path, exact: str | None,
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


@dataclass
class CaseRun:
    """A case's run and its output folder."""

    #: the run
    sim: object
    #: the case file (a ``.txt`` case file or a ``.toml`` case)
    case_file: Path
    #: the output folder
    output: Path
    #: what the run's HDF5 file records of the case (a TOML case's summary)
    summary: dict = field(default_factory=dict)
    #: temporary files of an interrupted run that :meth:`open` removed
    removed: list[Path] = field(default_factory=list)
    #: how the run continues a stopped one (None: a new run)
    restarted: str | None = None
    #: the exact checkpoint written as the run goes (None: none)
    checkpoint: Path | None = None
    #: wall and CPU seconds of :meth:`run`'s time loop
    wall: float = 0.0
    cpu: float = 0.0

    @classmethod
    def open(cls, case: str | Path, output: str | Path | None = None, *,
             options: Mapping[str, float | int] | None = None,
             settings: Mapping[str, object] | None = None,
             restart: str | None = None, data_dirs: Iterable[str] | None = None,
             max_particles: int = DEFAULT_MAX_PARTICLES) -> "CaseRun":
        """Read the case and ready its output folder (default
        ``runs/NAME``).

        ``options``: core options by name, replacing the case's values;
        ``settings``: a TOML case's dotted keys (``{"run.tmax": 0.5}``);
        ``restart``: "yes" to continue exactly from the folder's
        checkpoint, "auto" if there is one (default: what the case says,
        a TOML case's ``run.restart`` or a case file's ``i_restartRun``);
        ``data_dirs``: folders of the motion files of a case file;
        ``max_particles``: the largest scene built.  A case, option or
        folder that cannot be used raises CaseFileError, CaseError,
        FileNotFoundError, ValueError (OptionError) or SPHError.
        """
        from .io.outputs import clean_stale_temporaries
        from .simulation import Simulation

        path = resolve_case(case)
        options = dict(options or {})
        exact, restart_run, summary = restart, None, {}
        with particle_limit(max_particles):
            if path.suffix == ".toml":
                # our own case format (multi-phase scenes)
                from .input.case import load_case

                toml_case = load_case(path)
                if settings:
                    toml_case = toml_case.with_overrides(settings)
                sim = toml_case.to_simulation(**options)
                summary = toml_case.summary()
                if exact is None and toml_case.run.restart != "no":
                    exact = toml_case.run.restart
            else:
                from .input.casefile import read_case_file

                sph_case = read_case_file(path)
                restart_run = sph_case.restart_run
                sim = Simulation.from_sphysics_case(sph_case,
                                                    search_dirs=data_dirs,
                                                    **options)
        outdir = prepare_output(output if output is not None
                                else f"runs/{path.stem}")
        # what a killed run left half-written (its files are whole)
        removed = clean_stale_temporaries(outdir)
        how = start_from_restart(sim, outdir, exact, restart_run)
        return cls(sim, path, outdir, summary, removed, how)

    def add_writers(self, formats: Iterable[str] = FORMATS, *,
                    checkpoint: bool = True) -> None:
        """The files the run writes: ``formats`` (of :data:`FORMATS`), the
        exact checkpoint unless ``checkpoint`` is False, and always the run
        summary.  An unknown format raises ValueError."""
        from .io.outputs import (CheckpointWriter, Hdf5Writer,
                                 RunSummaryWriter, SphysicsWriter)
        from .io.restart import CHECKPOINT_NAME

        formats = set(formats)
        unknown = formats - set(FORMATS)
        if unknown or not formats:
            raise ValueError(f"unknown output format(s) {sorted(unknown)}; "
                             "use sphysics, hdf5, vtkhdf")
        sim, outdir, stem = self.sim, self.output, self.case_file.stem
        if "sphysics" in formats:
            sim.writers.append(SphysicsWriter(outdir))
        if "hdf5" in formats:
            sim.writers.append(Hdf5Writer(outdir / f"{stem}.h5",
                                          self.summary
                                          | {"case_file": str(self.case_file)}))
        if "vtkhdf" in formats:
            from .io.vtkhdf import VtkHdfWriter

            sim.writers.append(VtkHdfWriter(outdir / f"{stem}.vtkhdf"))
        if checkpoint:
            self.checkpoint = outdir / CHECKPOINT_NAME
            sim.writers.append(CheckpointWriter(self.checkpoint))
        # what ran, how long it took and how it ended (run_summary.json)
        sim.writers.append(RunSummaryWriter(outdir, case_file=self.case_file))

    def run(self, until: float | None = None,
            callback: Callable[[object, str], None] | None = None, *,
            max_steps: int | None = None, max_wall: float | None = None,
            progress_every: float | None = None) -> None:
        """Run to ``until`` (default the case's tmax) and close the files;
        the arguments are those of :meth:`Simulation.run`.  A run stopped
        at ``until`` before tmax writes its last state as the end of a run
        does.  A run stopped by ``max_steps`` or ``max_wall`` writes its
        checkpoint (if it keeps one), then RunLimitReached goes on up; a
        blow-up or another core error closes the files first."""
        from .core import RunLimitReached, SPHError

        sim = self.sim
        start, cpu0 = time.perf_counter(), time.process_time()
        try:
            sim.run(until=until, callback=callback, max_steps=max_steps,
                    max_wall=max_wall, progress_every=progress_every)
        except RunLimitReached:
            sim.close()
            if self.checkpoint is not None:
                sim.checkpoint(self.checkpoint)
            raise
        except SPHError:
            sim.close()
            raise
        self.wall = time.perf_counter() - start
        self.cpu = time.process_time() - cpu0
        if not sim.finished:
            # stopped early by until: keep the state as EPART-like last frame
            for w in sim.writers:
                w.final(sim)
        sim.close()


def run(case: str | Path, output: str | Path | None = None, *,
        options: Mapping[str, float | int] | None = None,
        settings: Mapping[str, object] | None = None,
        formats: Iterable[str] = FORMATS, checkpoint: bool = True,
        restart: str | None = None, until: float | None = None,
        max_steps: int | None = None, max_wall: float | None = None,
        callback: Callable[[object, str], None] | None = None,
        progress_every: float | None = None,
        data_dirs: Iterable[str] | None = None,
        max_particles: int = DEFAULT_MAX_PARTICLES):
    """Run a case to its end (or to ``until``) with its outputs in
    ``output`` (default ``runs/NAME``), as ``sphysics2d run`` does; returns
    the finished :class:`~sphysics2d.simulation.Simulation`.

    The arguments are those of :meth:`CaseRun.open`,
    :meth:`CaseRun.add_writers` and :meth:`CaseRun.run`: ``options`` core
    options by name, ``settings`` a TOML case's dotted keys, ``formats``
    the files written, ``restart`` "yes" or "auto" to continue the run in
    ``output`` exactly from its checkpoint.
    """
    case_run = CaseRun.open(case, output, options=options, settings=settings,
                            restart=restart, data_dirs=data_dirs,
                            max_particles=max_particles)
    case_run.add_writers(formats, checkpoint=checkpoint)
    case_run.run(until, callback, max_steps=max_steps, max_wall=max_wall,
                 progress_every=progress_every)
    return case_run.sim
