"""The :class:`Simulation`: state, stepping and outputs of one run.

The time loop runs inside the Fortran core between output events; Python is
called only when a file is due (and every step only if the user asks for it
with :meth:`Simulation.step`).  After every return the state arrays held here
are refreshed from the core; the public arrays are read-only views of them.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable, Mapping

import numpy as np

from . import core
from . import options as options_table
from .input.spec import GateSpec
from .thread_policy import ThreadGovernor

#: Particle kinds returned by :attr:`Simulation.kind`.
FIXED_BOUNDARY, MOVING_BOUNDARY, FLUID = 0, 1, 2

#: Options of the core by type, and of one phase of a multi-phase scene
#: ("granular" is 0 or 1): their units and ranges are in :mod:`.options`.
INT_OPTIONS, REAL_OPTIONS = options_table.INT_OPTIONS, options_table.REAL_OPTIONS
PHASE_OPTIONS = tuple(options_table.PHASE_OPTIONS)


@dataclass
class RunLimits:
    """Where a call to :meth:`Simulation.run` or :meth:`Simulation.step` stops.

    ``max_steps`` ends the call quietly (``step(n)``); ``step_limit`` and
    ``wall_limit`` are the user's limits on a run, which stop it with
    :class:`~sphysics2d.core.RunLimitReached` and the projected cost.
    """

    until: float = math.inf
    max_steps: int = 2**62
    step_limit: int | None = None
    wall_limit: float | None = None
    #: seconds between "progress" callbacks (None: output events only)
    progress_every: float | None = None

    def check_every(self) -> float | None:
        """Wall seconds between returns from the core: often enough for
        the progress callbacks and to stop within a few per cent of the
        wall-time limit."""
        every = [t for t in (self.progress_every,
                             None if self.wall_limit is None
                             else max(0.05, self.wall_limit / 50)) if t]
        return min(every) if every else None


@dataclass
class _Bookkeeping:
    energy_buffer: np.ndarray = field(
        default_factory=lambda: np.zeros((7, 256), order="F"))


class Simulation:
    """One SPH run: particles, options, and the compiled core that steps them.

    Parameters
    ----------
    particles : mapping
        Arrays ``x, z, u, w, rho, mass`` (and optionally ``p``, ``te``) of
        length np, ordered as SPHysics orders them: fixed boundary particles
        first, then moving boundary particles, then fluid.
    nb, nbf : int
        Number of boundary particles and, of these, fixed ones.
    options : mapping
        Core options by name (see ``INT_OPTIONS``, ``REAL_OPTIONS``).
    gates : iterable of GateSpec
        Moving gates.
    name : str
        A label for outputs.
    generated : object, optional
        The generator's output when the run comes from a SPHysics case file;
        kept so that writers can reproduce the generator's files.
    phase : int array, optional
        Multi-phase scenes (model.md 2-3): the phase of each particle, 0 for
        boundary particles and 1..4 for fluid; ``phase_options[k]`` holds
        phase k's options (``PHASE_OPTIONS``: its EOS, ``granular=1`` with
        the mu(I) parameters for sediment, ``nu`` for water).  Needs
        ``viscosity=4``.  A scene without ``phase`` allocates nothing of it.
    paddles, wedges : sequences of dicts, optional
        Wavemaker paddles (``kind`` 1 piston, 2 piston-flap, 3 table;
        ``first``, ``last``, ``xc``, ``swl``, ``flap_length``, ``stroke``,
        ``amp``, ``period``, ``t_start``, ``table`` rows t x u) and sliding
        wedges (``first``, ``last``, ``slope``, ``table`` rows t x), over
        moving boundary particles.
    backpressure : float array, optional
        With the option ``backpressure=1``: the pressure added to each
        particle's EOS (the pore water pressure of a saturated bed), held
        fixed.  With ``backpressure=2`` the core recomputes it for the
        sediment from the water column above at every force evaluation
        (this array, if given, is replaced at the start).
    wall_links : (prev, next), optional
        For repulsive boundaries: for each boundary particle the 1-based
        index of the previous and the next particle along its wall (a
        particle that is its own neighbour ends a wall).
    floating_bodies : sequence of dicts, optional
        Rigid bodies over moving boundary particles (SPHysics2D's floating
        bodies), in particle order, each starting right after the last:
        ``first``, ``last`` (1-based, inclusive), ``mass`` and ``inertia``
        (per metre of span), centre ``x_centre``, ``z_centre``, velocity
        ``u``, ``w``, rotation rate ``omega`` (u = U + omega (z - Zc),
        w = W - omega (x - Xc)), Coulomb ``friction`` (repulsive walls), and
        for the output files ``x_size``, ``z_size``, ``density``,
        ``specific_weight``.  The option ``vnorm_mass`` (1 for an SC, 0.5
        for a BCC lattice) scales their repulsive forces as the original.
    """

    def __init__(self, particles: Mapping[str, np.ndarray], *, nb: int,
                 nbf: int, options: Mapping[str, float | int],
                 gates: Iterable[GateSpec] = (), name: str = "case",
                 generated=None, wall_links=None, phase=None,
                 phase_options=None, backpressure=None, paddles=(),
                 wedges=(), floating_bodies=()):
        # what built this run, for checkpoints (restart.py): every argument,
        # so that a new one is carried without being listed here
        self._init_args = {k: v for k, v in locals().items()
                           if k not in ("self", "__class__")}
        n = len(particles["x"])
        if not 0 <= nbf <= nb <= n:
            raise ValueError(f"need 0 <= nbf <= nb <= np; got nbf={nbf}, "
                             f"nb={nb}, np={n}")
        unknown = set(options) - set(INT_OPTIONS) - set(REAL_OPTIONS)
        if unknown:
            raise ValueError("unknown options: " + ", ".join(sorted(unknown))
                             + "; known: " + ", ".join(INT_OPTIONS + REAL_OPTIONS))
        self.name = name
        self.generated = generated
        self.options = dict(options)
        self.gates = tuple(gates)
        self._core = core.CoreHandle(n, nb, nbf, precision=int(
            options_table.check_option("precision",
                                       self.options.get("precision", core.DOUBLE))))
        self._state, self._iflag = core.new_state(n)
        for col, key in enumerate(core.FIELDS):
            if key in particles:
                values = np.asarray(particles[key], dtype=np.float64)
                if values.shape != (n,):
                    raise ValueError(f"particle array {key!r} has shape "
                                     f"{values.shape}, expected ({n},)")
                if not np.isfinite(values).all():
                    bad = int(np.flatnonzero(~np.isfinite(values))[0])
                    raise ValueError(f"particle array {key!r}: particle "
                                     f"{bad + 1} has {values[bad]!r}")
                self._state[:, col] = values
            elif key not in ("p", "te"):
                raise ValueError(f"particle array {key!r} is missing")
        for key, value in self.options.items():
            self._core.set_option(key, options_table.check_option(key, value))
        for g in self.gates:
            self._core.add_gate(g.first, g.last, g.vx, g.vz, g.t0)
        if phase is not None:
            phase = np.ascontiguousarray(phase, dtype=np.int32)
            if phase.shape != (n,):
                raise ValueError(f"phase has shape {phase.shape}, expected ({n},)")
            for k, opts in sorted((phase_options or {}).items()):
                bad = set(opts) - set(PHASE_OPTIONS)
                if bad:
                    raise ValueError(f"unknown options of phase {k}: "
                                     + ", ".join(sorted(bad)) + "; known: "
                                     + ", ".join(PHASE_OPTIONS))
                for name, value in opts.items():
                    value = options_table.check_option(
                        name, value, f"option {name!r} of phase {k} = {value!r}",
                        options_table.PHASE_OPTIONS)
                    self._core.set_phase_option(int(k), name, value)
            self._core.set_phases(phase)
        elif phase_options:
            raise ValueError("phase_options given without the phase of each particle")
        if backpressure is not None:
            self._core.set_backpressure(
                np.ascontiguousarray(backpressure, dtype=np.float64))
        self.phase = None if phase is None else phase.copy()
        if wall_links is not None:
            prev, nxt = (np.ascontiguousarray(a, dtype=np.int32)
                         for a in wall_links)
            self._core.set_wall_links(prev, nxt)
        self._core.set_state(self._state, self._iflag)
        if int(self.options.get("mdbc", 0)) != 0:
            self._core.set_wall_ghosts(*self._wall_ghosts(
                nb, paddles, floating_bodies))
        # (paddles and wedges keep the initial positions: after set_state)
        for pd in paddles:
            self._core.add_paddle(pd)
        for wg in wedges:
            self._core.add_wedge(wg)
        for body in floating_bodies:
            self._core.add_floating_body(body)
        self._has_bodies = bool(floating_bodies)
        self._nbfm = (int(floating_bodies[0]["first"]) - 1 if floating_bodies
                      else 0)
        self._paddles, self._wedges = tuple(paddles), tuple(wedges)
        self._init_args.update(
            particles={k: np.array(v) for k, v in particles.items()},
            options=dict(self.options), gates=self.gates,
            paddles=self._paddles, wedges=self._wedges, generated=None)
        self._check_grid(float(self.options.get("h", 0.0)))
        self._core.initialise()
        self._bodies = self._core.floating_bodies() if self._has_bodies else []
        self._core.get_state(self._state, self._iflag)
        self.nb, self.nbf, self.np = nb, nbf, n
        kind = np.full(n, FLUID, dtype=np.int8)
        kind[:nbf] = FIXED_BOUNDARY
        kind[nbf:nb] = MOVING_BOUNDARY
        self._kind = kind
        self._book = _Bookkeeping()
        self._clock = self._core.clock()
        self.finished = False
        self.writers: list = []
        self.log_lines: list[str] = []
        self._started = False
        #: ENERGY lines handed to the writers so far (for checkpoints)
        self._n_energy = 0
        #: set by a restore: how the writers continue their files
        self._resume: dict | None = None
        #: with more than one thread, run each stretch on one thread or on
        #: all of them, whichever was measured faster (thread_policy)
        self.adaptive_threads = True
        self._governor: ThreadGovernor | None = None

    def _wall_ghosts(self, nb: int, paddles, floating_bodies
                     ) -> tuple[np.ndarray, np.ndarray]:
        """mDBC: each wall particle's ghost, from the initial particles
        (`sphysics2d.input.wall_ghosts`); the spacing is the square root of
        the fluid particles' median area m / rho.  Fixed walls, gates,
        pistons and wedges have ghosts (a translation carries them along);
        flap paddles and floating bodies turn, and keep dynamic walls."""
        from .input.wall_ghosts import wall_ghosts

        col = {k: c for c, k in enumerate(core.FIELDS)}
        fluid = self._state[nb:]
        if not len(fluid):
            return np.zeros(nb), np.zeros(nb)
        spacing = float(np.sqrt(np.median(fluid[:, col["mass"]]
                                          / fluid[:, col["rho"]])))
        gx, gz = wall_ghosts(self._state[:, col["x"]],
                             self._state[:, col["z"]], nb, spacing)
        turning = [obj for obj in paddles if int(obj["kind"]) == 2]
        turning += list(floating_bodies)
        for obj in turning:
            gx[int(obj["first"]) - 1:int(obj["last"])] = 0
            gz[int(obj["first"]) - 1:int(obj["last"])] = 0
        return gx, gz

    #: The most cells the core's neighbour grid has (MAX_CELLS in
    #: fortran/sweep/neighbours.f90; its cells are h wide).
    MAX_GRID_CELLS = 50_000_000

    def _check_grid(self, h: float) -> None:
        """Refuse an h that is far too small for the particles' extent
        (or a particle far outside the scene) before the first step builds
        a grid of more cells than the core holds."""
        if not h > 0:
            return                  # the core names a missing h
        x, z = self._state[:, 0], self._state[:, 1]
        if not len(x):
            return
        cells = ((float(x.max() - x.min()) / h + 0.05)
                 * (float(z.max() - z.min()) / h + 0.05))
        if cells >= self.MAX_GRID_CELLS:
            raise ValueError(
                f"option 'h' = {h!r}: the particles spread over x in "
                f"[{x.min():.4g}, {x.max():.4g}] m and z in [{z.min():.4g}, "
                f"{z.max():.4g}] m, which would take {cells:.3g} neighbour "
                f"cells of side h (at most {self.MAX_GRID_CELLS:,}): h is far "
                "too small for the scene, or a particle lies far outside it")

    # ------------------------------------------------------------ construction
    @classmethod
    def from_case(cls, spec) -> "Simulation":
        """The run of a :class:`~sphysics2d.input.spec.CaseSpec`: what an
        original case file and a TOML case both give the solver."""
        return cls(**spec.simulation_arguments())

    @classmethod
    def from_sphysics_case(cls, case, search_dirs=None,
                           **overrides) -> "Simulation":
        """A run from an original SPHysics2D ``CaseN.txt`` (a path, the name
        of a bundled case such as ``"dambreak_box"``, or a parsed case).

        The generator runs in Python (see :mod:`sphysics2d.input.generator`); the
        solver starts from the values the original solver would read back from
        ``INDAT`` and ``IPART``.  ``overrides`` replace core options, e.g.
        ``tmax=0.5``.  ``search_dirs``: folders where the paddle and wedge
        motion files are looked for after the case file's own folder.
        """
        from .input.sphysics_bridge import case_file_spec

        return cls.from_case(case_file_spec(case, search_dirs, **overrides))

    # ------------------------------------------------------------ restarts
    def checkpoint(self, path: str | Path) -> Path:
        """Write an exact checkpoint of the run to ``path`` (``.npz``),
        atomically: every array and counter the core carries between steps,
        the inputs that built the run and the writers' counters.  A run
        restored from it continues bit for bit (see :mod:`.restart`)."""
        from .io.restart import save_checkpoint

        return save_checkpoint(self, path)

    def restore(self, path: str | Path) -> None:
        """Continue the run of checkpoint ``path`` in this new Simulation of
        the same case.  A checkpoint of another case (particle count,
        options, particles, scheme) is refused with the mismatch named; the
        options ``restart.MAY_DIFFER`` (tmax, output intervals, guards) may
        differ.  The writers continue their files on the first run call."""
        from .io.restart import read_checkpoint, restore_checkpoint

        restore_checkpoint(self, read_checkpoint(path))

    @classmethod
    def from_checkpoint(cls, path: str | Path, **overrides) -> "Simulation":
        """The run saved in checkpoint ``path``, rebuilt from the inputs the
        checkpoint holds and restored; ``overrides`` may change the options
        of ``restart.MAY_DIFFER`` (e.g. a later ``tmax``)."""
        from .io.restart import simulation_from_checkpoint

        return simulation_from_checkpoint(cls, path, **overrides)

    def resume_from_output(self, folder: str | Path) -> bool:
        """Restart as SPHysics2D does (i_restartRun = 1, 3): from the
        ``RESTART`` file of run folder ``folder`` and the ``PART_nnnn`` it
        names, with the schemes' history reset as the original resets it.
        Not exact (8 printed digits; see :mod:`.restart`).  False, with the
        state untouched, when RESTART records no step yet (a new run)."""
        from .io.restart import resume_from_sphysics_output

        return resume_from_sphysics_output(self, folder)

    # ------------------------------------------------------------ state views
    def _column(self, key: str) -> np.ndarray:
        view = self._state[:, core.FIELDS.index(key)]
        view = view.view()
        view.flags.writeable = False
        return view

    x = property(lambda self: self._column("x"), doc="x positions (m)")
    z = property(lambda self: self._column("z"), doc="z positions (m), up")
    u = property(lambda self: self._column("u"), doc="x velocities (m/s)")
    w = property(lambda self: self._column("w"), doc="z velocities (m/s)")
    rho = property(lambda self: self._column("rho"), doc="densities (kg/m^3)")
    p = property(lambda self: self._column("p"), doc="pressures (Pa)")
    mass = property(lambda self: self._column("mass"), doc="masses (kg/m)")
    te = property(lambda self: self._column("te"),
                  doc="specific thermal energy (J/kg)")

    @property
    def kind(self) -> np.ndarray:
        """0 fixed boundary, 1 moving boundary, 2 fluid."""
        view = self._kind.view()
        view.flags.writeable = False
        return view

    @property
    def active(self) -> np.ndarray:
        """False for fluid particles that have left the domain."""
        return self._iflag != 0

    @property
    def time(self) -> float:
        return self._clock["time"]

    @property
    def dt(self) -> float:
        """The time step the next step will use."""
        return self._clock["dt"]

    @property
    def itime(self) -> int:
        return int(self._clock["itime"])

    @property
    def clock(self) -> dict:
        """Time, dt and its criteria (dt_1, dt_2, dt_new), counters, constants."""
        return dict(self._clock)

    @property
    def bodies(self) -> list[dict]:
        """The floating bodies now: per body its particle range, mass,
        inertia, centre ``x_centre z_centre``, ``u w omega`` and the rates
        ``udot wdot omegadot`` of its last move (copies)."""
        return [dict(b) for b in self._bodies]

    @property
    def nbfm(self) -> int:
        """Particles before the first floating body (0 without bodies)."""
        return self._nbfm

    def state_array(self) -> np.ndarray:
        """A copy of x z u w rho p mass as the columns of an (np, 7) array."""
        return np.array(self._state[:, :7])

    def memory(self) -> dict:
        """Bytes the core holds for this run, by group ("particles",
        "rates", "sweep", "optional physics"): a scene allocates only what its
        physics uses."""
        return self._core.memory()

    def field(self, name: str) -> np.ndarray:
        """A derived field of the last force evaluation, as a new array:
        ``cs``, ``ax``, ``az``, ``ar``, and where the scene computes them
        ``eta`` (apparent viscosity), ``dudx dudz dwdx dwdz``, ``conc``."""
        return self._core.field(name)

    def energy(self) -> np.ndarray:
        """The current ENERGY line: time, fluid KE PE TE, boundary KE PE TE."""
        return self._core.energy_now()

    # ------------------------------------------------------------ running
    def step(self, n: int = 1) -> None:
        """Take n steps (outputs that fall due are written by the writers)."""
        if n < 0:
            raise ValueError("n must be >= 0")
        self._drive(RunLimits(max_steps=n))

    def run(self, until: float | None = None,
            callback: Callable[["Simulation", str], None] | None = None, *,
            max_steps: int | None = None, max_wall: float | None = None,
            progress_every: float | None = None) -> None:
        """Run to ``until`` (default: the case's tmax).

        ``callback(sim, event)`` is called at every output event ("part",
        "detail", "done") and, with ``progress_every`` (seconds), also
        ("progress") at least that often between them.  ``max_steps`` and
        ``max_wall`` (seconds) are limits on this call: reaching one raises
        :class:`~sphysics2d.core.RunLimitReached` with what the run would
        still cost at its current time step (the outputs so far are kept).
        """
        limit = math.inf if until is None else float(until)
        self._drive(RunLimits(until=limit, step_limit=max_steps,
                              wall_limit=max_wall,
                              progress_every=progress_every), callback)

    def projected_cost(self, t_end: float | None = None,
                       wall_per_step: float | None = None) -> dict:
        """Steps (and wall seconds, given the wall time of a step) to reach
        ``t_end`` (default tmax) at the current time step, and which limit
        sets that step ("viscous" where the explicit viscous limit
        c_nu h^2 / nu binds, as in a granular scene or a viscous fluid at a
        fine spacing, else "force/sound")."""
        t_end = float(self.options.get("tmax", self.time)) if t_end is None else t_end
        c = self.clock
        dt = max(c["dt"], 1e-300)
        steps = max(0.0, (t_end - self.time) / dt)
        viscous = c["dt_visc"] <= c["dt"] * (1 + 1e-9)
        out = {"steps": steps, "dt": dt,
               "limit": "viscous" if viscous else "force/sound",
               "dt_visc": c["dt_visc"], "eta_peak": c["eta_peak"]}
        if wall_per_step is not None:
            out["wall"] = steps * wall_per_step
        return out

    def _drive(self, limits: RunLimits, callback=None) -> None:
        if not self._started:
            self._started = True
            self._start_writers()
        start_steps = self.itime
        wall0 = time.perf_counter()
        governor = self._thread_governor()
        try:
            self._drive_loop(limits, callback, start_steps, wall0, governor)
        finally:
            governor.finish()

    def thread_summary(self) -> dict:
        """The threads of the runs so far: the most the sweep may use,
        whether the chooser was on, wall seconds on each count, and its
        last choice."""
        if self._governor is None:
            n, openmp = core.threads()
            return {"max": n, "adaptive": False, "seconds_on": {},
                    "last_choice": n}
        return self._governor.summary()

    def _thread_governor(self) -> ThreadGovernor:
        """The run's thread chooser, kept across calls while the process's
        thread count stays what it was."""
        n, openmp = core.threads()
        adaptive = bool(openmp and self.adaptive_threads)
        g = self._governor
        if g is None or g.n_max != n or g.adaptive != adaptive:
            self._governor = ThreadGovernor(n, core.set_threads,
                                            adaptive=adaptive)
        return self._governor

    def _drive_loop(self, limits, callback, start_steps, wall0, governor):
        # with a user limit, progress reports or the thread chooser, come
        # back to Python every so often: a number of steps sized from the
        # wall time of the last ones (a pause between steps changes nothing
        # in the results)
        every = limits.check_every()
        seconds_per_step = None
        while True:
            span = min(math.inf if every is None else every, governor.before())
            if math.isinf(span):
                chunk = 2**62
            elif seconds_per_step is None:
                chunk = 10
            else:
                chunk = int(min(max(span / seconds_per_step, 1), 100_000))
            if limits.step_limit is not None:
                chunk = min(chunk, 200)
            done_steps = self.itime - start_steps   # the clock is synced
            remaining = limits.max_steps - done_steps
            if limits.step_limit is not None:
                remaining = min(remaining, limits.step_limit - done_steps)
            self._check_limits(limits, done_steps, wall0)
            call_start, call_steps = time.perf_counter(), self.itime
            try:
                try:
                    event, lines = self._core.advance(limits.until,
                                                      min(remaining, chunk),
                                                      self._book.energy_buffer)
                except core.SPHLimit as err:
                    # particles flung far apart mid-run: a blow-up
                    raise core.SPHBlowUp(f"{err}: the particles have spread "
                                         "far beyond the scene") from None
            except core.SPHBlowUp as err:
                self._report_lost()
                self.log(f"STOPPED: {err}")
                self._n_energy += len(self._core.last_energy_lines)
                for w in self.writers:
                    w.energy(self, self._core.last_energy_lines)
                    w.stopped(self, str(err))
                raise
            self._sync()
            took = time.perf_counter() - call_start
            steps = self.itime - call_steps
            governor.after(steps, took)
            if steps > 0:
                seconds_per_step = took / steps
            if len(lines):
                self._n_energy += len(lines)
                for w in self.writers:
                    w.energy(self, lines)
            self._report_lost()
            if event == core.EV_PART:
                for w in self.writers:
                    w.part(self, int(self._clock["ngrab"]))
                if callback:
                    callback(self, "part")
            elif event == core.EV_DETAIL:
                for w in self.writers:
                    w.detail(self, int(self._clock["ngrab_det"]))
                if callback:
                    callback(self, "detail")
            elif event == core.EV_DONE:
                if not self.finished:
                    self.finished = True
                    for w in self.writers:
                        w.final(self)
                    if callback:
                        callback(self, "done")
                return
            elif event == core.EV_PAUSE:
                if every is not None and callback and limits.progress_every:
                    callback(self, "progress")
                done_steps = self.itime - start_steps
                if self.time < limits.until and done_steps < limits.max_steps:
                    continue       # a chunk of a limited run: check, go on
                return

    def _start_writers(self) -> None:
        """Start the writers (a new run: its ENERGY line at t = 0) or, after
        a restore, let them continue the files of the run restored."""
        resume = self._resume
        if resume is None:
            for w in self.writers:
                w.start(self)
            first = [self._core.energy_now()]
        else:
            for w in self.writers:
                w.resume(self, resume)
            # the original's restart writes an ENERGY line at the restart
            # time; an exact restart continues the series as it was
            first = [self._core.energy_now()] if resume.get("energy_line") else []
            self.log(resume["message"])
        if first:
            self._n_energy += 1
            for w in self.writers:
                w.energy(self, first)

    def _check_limits(self, limits: RunLimits, done_steps: int,
                      wall0: float) -> None:
        """Raise RunLimitReached, with the projected cost, past a limit."""
        wall = time.perf_counter() - wall0
        hit = None
        if limits.step_limit is not None and done_steps >= limits.step_limit:
            hit = f"the step limit {limits.step_limit}"
        elif limits.wall_limit is not None and wall >= limits.wall_limit:
            hit = f"the wall-time limit {limits.wall_limit:g} s"
        if hit is None:
            return
        t_end = min(limits.until, float(self.options.get("tmax", math.inf)))
        cost = self.projected_cost(t_end, wall / max(done_steps, 1))
        msg = (f"stopped at {hit}: t = {self.time:.6g} s after {done_steps} "
               f"steps ({wall:.1f} s); reaching t = {t_end:.6g} s at the "
               f"current dt = {cost['dt']:.3g} s ({cost['limit']} limit"
               + (f", largest viscosity {cost['eta_peak']:.3g} Pa s"
                  if cost["limit"] == "viscous" else "")
               + f") needs about {cost['steps']:.3g} more steps, "
               f"{cost['wall']:.3g} s of wall time")
        self.log(msg)
        for w in self.writers:
            w.stopped(self, msg)
        raise core.RunLimitReached(msg)

    def _sync(self) -> None:
        self._core.get_state(self._state, self._iflag)
        self._clock = self._core.clock()
        if self._has_bodies:
            self._bodies = self._core.floating_bodies()

    def _report_lost(self) -> None:
        for idx, t, x, z in self._core.lost():
            self.log(f"Particle out of limits: {idx} at t = {t:.8g} s, "
                     f"last x = {x:.9g}, last z = {z:.9g}")

    def log(self, line: str) -> None:
        self.log_lines.append(line)
        for w in self.writers:
            w.log(self, line)

    def close(self) -> None:
        """Close the writers (idempotent)."""
        for w in self.writers:
            w.close(self)
