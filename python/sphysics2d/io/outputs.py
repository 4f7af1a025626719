"""Writers of a run's outputs, called by :class:`~sphysics2d.simulation.Simulation`.

* :class:`SphysicsWriter`: the original's files and timing (``PART_nnnn``,
  ``DETPART_nnnn``, ``EPART``, ``DT``, ``ENERGY``, ``RESTART``,
  ``Floating_Bodies.RESTART``, the log ``sph.out``) and, for a SPHysics case
  file, the generator's files (``INDAT``, ``IPART``, ...), so that the
  original's post-processing and :mod:`sphysics2d.analysis.compare` read them alike.
* :class:`Hdf5Writer`: one HDF5 file with every frame and the run's
  parameters, self-describing (layout below).
* :class:`CheckpointWriter`: the exact checkpoint (:mod:`.restart`) at every
  PART file and at the end.
* :class:`RunSummaryWriter`: ``run_summary.json``, what the run was and
  what it cost (options, particle counts, steps, dt range, wall and CPU
  time, threads, the guard or limit that stopped it, versions).
* :func:`clean_stale_temporaries`: removes the temporary files that a run
  killed in the middle of a write leaves in its folder.

Nothing is ever half-written: text files are replaced atomically (the
growing ``DT`` and ``ENERGY`` are rewritten whole, which costs little at
output frequency; the log ``sph.out`` is appended a whole line at a time), and the HDF5 file is built as ``NAME.h5.part``,
flushed after every frame and renamed when the run ends or stops.

The HDF5 file (format ``sphysics2d-hdf5``, :data:`HDF5_FORMAT_VERSION`):

* root attributes ``name np nb nbf threads``, ``options`` and ``parameters``
  (JSON), ``stopped`` (the message of a run stopped early), ``format``,
  ``format_version``, ``sphysics2d_version`` and, for a run from a git
  checkout, ``git_revision``;
* ``kind`` (np) and, where the scene has phases, ``phase`` (np), each with
  its legend: ``legend`` (JSON, code -> name), ``flag_values`` and
  ``flag_meanings`` (CF style); ``phase`` names the case's phases;
* ``energy`` (n, 7): the ENERGY lines, columns named by ``columns`` with
  ``column_units`` and ``column_descriptions``;
* ``frames/NNNNNN``: attributes ``time dt dt_1 dt_2 dt_new itime label``
  (described by the ``attributes`` attribute of ``frames``), datasets
  ``x z u w rho p mass active`` (np), ``bodies`` (one row per floating body)
  and, in scenes with a mu(I) granular material, ``eta``,
  ``inertial_number`` and ``p_eff`` (np);
* ``options/NAME``: one scalar dataset per option the run set, with the
  unit, meaning and allowed values of :mod:`.options` and, for a coded
  option, ``value_name`` (``kernel`` 5: ``"wendland"``) and ``legend``;
  ``phase_options/K/NAME`` likewise for each phase K of a multi-phase scene.

Every dataset has the attributes ``units`` (SI; ``"1"`` for a number
without dimension) and ``description``.
"""

from __future__ import annotations

import datetime
import functools
import json
import logging
import math
import os
import re
import subprocess
import time
from pathlib import Path

import numpy as np

from .._version import __version__
from ..options import OPTIONS, PHASE_OPTIONS
from .restart import CHECKPOINT_NAME
from .sphysics_io import (atomic_write_text, floating_bodies_restart_text,
                          format_e16_8, format_list_directed_real4,
                          write_generator_files)


class Writer:
    """Interface of output writers (all hooks optional).

    ``resume(sim, state)`` replaces ``start`` for a run restored from a
    checkpoint or restarted from a run folder (:mod:`.restart`): ``state``
    says how many ``DT`` lines (``dt_lines``), ``ENERGY`` lines
    (``energy_lines``) and HDF5 frames (``h5_frames``, the initial one
    included) the run had written at that point, so that a writer can cut its
    files back to them and continue.  By default it starts anew.
    """

    def start(self, sim): ...
    def resume(self, sim, state): self.start(sim)
    def energy(self, sim, lines): ...
    def part(self, sim, index: int): ...
    def detail(self, sim, index: int): ...
    def final(self, sim): ...
    def log(self, sim, line: str): ...
    def stopped(self, sim, message: str): ...
    def close(self, sim): ...


def _dt_line(clock: dict) -> str:
    return "".join(format_list_directed_real4(clock[k])
                   for k in ("time", "dt_1", "dt_2", "dt_new")) + "\n"


class SphysicsWriter(Writer):
    """The original SPHysics2D output files in ``outdir``."""

    def __init__(self, outdir: str | Path):
        self.outdir = Path(outdir)
        self.outdir.mkdir(parents=True, exist_ok=True)
        self._dt = [" time dt1 dt2 dt_new\n"]
        self._energy: list[str] = []

    def _write(self, name: str, text: str) -> None:
        atomic_write_text(self.outdir / name, text)

    def start(self, sim):
        (self.outdir / "sph.out").unlink(missing_ok=True)
        if sim.generated is not None:
            write_generator_files(sim.generated, self.outdir)
        self._write("DT", "".join(self._dt))

    def resume(self, sim, state):
        """Continue DT, ENERGY and sph.out of the run restored: the lines
        written after the restart point are dropped (the continued run
        writes them again); the generator's files are left as they are."""
        dt = self._lines("DT")
        if dt:
            self._dt = dt[:1]
        kept = dt[1:1 + state["dt_lines"]]
        self._dt += kept
        energy = self._lines("ENERGY")[:state["energy_lines"]]
        self._energy = ["".join(energy)] if energy else []
        self._write("DT", "".join(self._dt))
        self._write("ENERGY", "".join(self._energy))
        for name, have, want in (("DT", len(kept), state["dt_lines"]),
                                 ("ENERGY", len(energy), state["energy_lines"])):
            if have < want:
                self.log(sim, f"note: {self.outdir / name} held {have} of the "
                              f"{want} lines of the run restored; continued "
                              "from those")

    def _lines(self, name: str) -> list[str]:
        path = self.outdir / name
        if not path.is_file():
            return []
        return path.read_text(encoding="utf-8").splitlines(keepends=True)

    def energy(self, sim, lines):
        if len(lines) == 0:
            return
        self._energy.append(format_e16_8(np.asarray(lines)))
        self._write("ENERGY", "".join(self._energy))

    def _particles(self, sim, name: str) -> None:
        self._write(name, format_e16_8(sim.state_array()))
        self._dt.append(_dt_line(sim.clock))
        self._write("DT", "".join(self._dt))

    def part(self, sim, index):
        self._particles(sim, f"PART_{index:04d}")
        if int(sim.options.get("vorticity", 0)) == 1:
            # VORT_nnnn, (1e16.8): zero for boundary particles, as the original
            vort = sim.field("vort")
            vort[:sim.nb] = 0.0
            self._write(f"VORT_{index:04d}", format_e16_8(vort.reshape(-1, 1)))
        # the bodies' state (the record "0, 0" in a scene without bodies)
        # with RESTART, so that the two describe the same PART file.  (The
        # original's poute writes it at every particle file: after a
        # finished run or a DETPART it pairs the last PART file with bodies
        # of a later time.)
        double = int(sim.options.get("position_precision", 2)) == 2
        self._write("Floating_Bodies.RESTART",
                    floating_bodies_restart_text(sim.nbfm, sim.bodies, double))
        c = sim.clock
        self._write("RESTART", f"{int(c['itime']):8d}"
                    + format_e16_8(np.array([[c["time"]]])).rstrip("\n")
                    + f"{int(c['ngrab']):8d}"
                    + format_e16_8(np.array([[c["dt"]]])))
        self.log(sim, f"PART_{index:04d} at t = {c['time']:.8g} s, "
                      f"step {int(c['itime'])}")

    def detail(self, sim, index):
        self._particles(sim, f"DETPART_{index:04d}")

    def final(self, sim):
        self._particles(sim, "EPART")
        self.log(sim, f"End at t = {sim.time:.8g} s after {sim.itime} steps")

    def log(self, sim, line):
        # the log is appended line by line (a whole line per write, flushed)
        with open(self.outdir / "sph.out", "a", encoding="utf-8") as handle:
            handle.write(line + "\n")
            handle.flush()

    def stopped(self, sim, message):
        # the log already has the message; the last PART file stays as it was
        pass


#: The HDF5 run file's format and layout version (1: the frames, kind,
#: phase, energy and the JSON attributes; 2 adds units, descriptions,
#: legends, the options groups and the granular fields, nothing moved).
HDF5_FORMAT = "sphysics2d-hdf5"
HDF5_FORMAT_VERSION = 2

#: Particle kinds (:attr:`Simulation.kind`): code -> name.
KIND_LEGEND = {0: "fixed boundary", 1: "moving boundary", 2: "fluid"}
#: Phase labels where a case does not name its phases (sphysics2d.input.case).
PHASE_LEGEND = {0: "boundary", 1: "water", 2: "granular"}

#: The ENERGY columns (fortran/schemes/run_loop.f90 energy_record): name, units,
#: meaning.  Energies are per metre of span, as the masses.
ENERGY_COLUMNS = (
    ("time", "s", "simulated time"),
    ("KE_fluid", "J/m", "kinetic energy of the fluid particles"),
    ("PE_fluid", "J/m", "potential energy m g z of the fluid particles"),
    ("TE_fluid", "J/m", "thermal energy m e of the fluid particles"),
    ("KE_boundary", "J/m", "kinetic energy of the boundary particles (0 "
                           "with repulsive boundaries)"),
    ("PE_boundary", "J/m", "potential energy m g z of the boundary particles "
                           "(0 with repulsive boundaries)"),
    ("TE_boundary", "J/m", "thermal energy of the boundary particles (0 "
                           "with repulsive boundaries)"),
)

#: Per-particle datasets of a frame: name -> (units, description).
FRAME_FIELDS = {
    "x": ("m", "horizontal position"),
    "z": ("m", "vertical position (z up, gravity along -z)"),
    "u": ("m/s", "horizontal velocity"),
    "w": ("m/s", "vertical velocity"),
    "rho": ("kg/m^3", "density"),
    "p": ("Pa", "pressure (with the backpressure added where that option "
                "is on)"),
    "mass": ("kg/m", "mass per metre of span (V rho in the conservative "
                     "Riemann form, where it evolves)"),
    "active": ("1", "1 while the particle is in the domain, 0 once it has "
                    "left it"),
    # mu(I) granular scenes only
    "eta": ("Pa s", "apparent dynamic viscosity the next force evaluation "
                    "uses: mu(I) p_eff / sqrt(|gamma_dot|^2 + alpha_r^2) "
                    "capped at eta_max for granular particles, rho nu for the "
                    "water of a two-phase scene, 0 for boundary particles"),
    "inertial_number": ("1", "inertial number I = |gamma_dot| d / sqrt(p_eff "
                             "/ rho_s) of the granular particles, |gamma_dot| "
                             "from the velocity gradients of the last force "
                             "evaluation and p_eff clipped at 0 (inf where "
                             "p_eff <= 0, as the rheology takes it); NaN for "
                             "other particles"),
    "p_eff": ("Pa", "effective (intergranular) pressure of the granular "
                    "particles, p less the pore water backpressure: the "
                    "pressure mu(I) sees; NaN for other particles"),
}
#: The per-frame fields written only in granular scenes.
GRANULAR_FIELDS = ("eta", "inertial_number", "p_eff")

#: Columns of a frame's ``bodies`` rows: name, units, meaning.
BODY_COLUMNS = (("x_centre", "m", "horizontal position of the centre"),
                ("z_centre", "m", "vertical position of the centre"),
                ("u", "m/s", "horizontal velocity of the centre"),
                ("w", "m/s", "vertical velocity of the centre"),
                ("omega", "rad/s", "rotation rate"))

#: Attributes of each frame group: name -> (units, description).
FRAME_ATTRIBUTES = {
    "time": ("s", "simulated time of the frame"),
    "dt": ("s", "time step the next step uses"),
    "dt_1": ("s", "time step of the force criterion"),
    "dt_2": ("s", "time step of the sound speed and viscosity criterion"),
    "dt_new": ("s", "time step of the CFL condition, the smaller of the two"),
    "itime": ("1", "steps taken"),
    "label": ("", "the frame's particle file (initial, PART_nnnn, EPART) or "
                  "restart"),
}

#: Defaults of the core's granular material (fortran/models/rheology.f90,
#: granular_t) for a scene that leaves grain_d or grain_rho unset.
_GRAIN_DEFAULTS = {"grain_d": 1.0e-3, "grain_rho": 2500.0}


def _units(unit: str) -> str:
    """A unit of the option table as a units attribute: "1" for none, so
    that an empty attribute never reads as "not given"."""
    return unit or "1"


@functools.lru_cache(maxsize=1)
def git_revision() -> str | None:
    """The git commit the package's source folder is checked out at, or
    None (not a checkout, no git, or git failing).

    The package's own files must be tracked there: a copy installed inside
    another repository (a virtual environment in a checkout) is not that
    repository's revision.
    """
    folder = Path(__file__).resolve().parent
    # no optional locks: other processes may be using the same repository
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0", LC_ALL="C")

    def git(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(["git", "-C", str(folder), *args], env=env,
                              stdin=subprocess.DEVNULL, capture_output=True,
                              text=True, timeout=10, check=False)

    try:
        if git("ls-files", "--error-unmatch", Path(__file__).name).returncode:
            return None
        found = git("rev-parse", "--verify", "--quiet", "HEAD")
    except (OSError, subprocess.SubprocessError):
        return None
    rev = found.stdout.strip()
    if found.returncode or not re.fullmatch(r"[0-9a-f]{40}|[0-9a-f]{64}", rev):
        return None
    return rev


def _legend_attrs(legend: dict[int, str]) -> dict:
    """A code legend as attributes: ``legend`` JSON (code -> name) and the
    CF convention's ``flag_values``/``flag_meanings``."""
    codes = sorted(legend)
    return {"legend": json.dumps({str(k): legend[k] for k in codes}),
            "flag_values": np.array(codes, dtype=np.int8),
            "flag_meanings": " ".join(re.sub(r"\s+", "_", legend[k].strip())
                                      for k in codes)}


def _set_attrs(obj, attrs: dict) -> None:
    for key, value in attrs.items():
        obj.attrs[key] = value


def _option_name(opt, value) -> str | None:
    """The word that stands for a coded option's value, if any."""
    for word, code in opt.names:
        if code == value:
            return word
    return None


def _write_options(group, values: dict, table: dict) -> None:
    """One scalar dataset per option in ``group``, with its unit, meaning,
    allowed values and, for a coded option, the name of its value."""
    for name in sorted(values):
        opt = table[name]
        value = values[name]
        data = (np.int64(value) if opt.kind is int else np.float64(value))
        d = group.create_dataset(name, data=data)
        attrs = {"units": _units(opt.unit), "description": opt.meaning,
                 "allowed": opt.allowed(with_names=False)}
        if opt.names:
            word = _option_name(opt, int(value))
            if word is not None:
                attrs["value_name"] = word
            attrs["legend"] = json.dumps({str(c): w for w, c in opt.names})
        _set_attrs(d, attrs)


def _phase_options(sim) -> dict[int, dict]:
    """The per-phase options a multi-phase Simulation was built with, by
    label (a checkpoint's JSON gives the labels as text)."""
    given = getattr(sim, "_init_args", {}).get("phase_options") or {}
    return {int(k): dict(v) for k, v in given.items()}


def _phase_values(sim) -> np.ndarray | None:
    """The phase label of each particle: the two-phase core's, or the
    labels a TOML case gives a single-phase scene."""
    for attr in ("phase", "phase_labels"):
        values = getattr(sim, attr, None)
        if values is not None:
            return np.asarray(values, dtype=np.int8)
    return None


def _phase_legend(sim, parameters: dict, stored: str | None = None):
    """(label -> name, label -> "water"/"granular") of the scene's phases:
    the case's phase names, else those of the parameters (a case summary),
    else the legend already in the file, else the kind of each phase."""
    names, kinds = dict(PHASE_LEGEND), {}
    case = getattr(sim, "case", None)
    found = False
    if case is not None and getattr(case, "phases", None):
        for ph in case.phases:
            names[int(ph.label)], kinds[int(ph.label)] = ph.name, ph.kind
        found = True
    elif isinstance(parameters.get("phases"), list):
        for ph in parameters["phases"]:
            if isinstance(ph, dict) and "name" in ph and "kind" in ph:
                # as case.Phase.label numbers them
                label = 1 if ph["kind"] == "water" else 2
                names[label], kinds[label] = str(ph["name"]), str(ph["kind"])
                found = True
    if not found and stored:
        names.update({int(k): v for k, v in json.loads(stored).items()})
    for label, po in _phase_options(sim).items():
        kinds.setdefault(label, "granular" if int(po.get("granular", 0))
                         else "water")
    values = _phase_values(sim)
    if values is not None:
        for v in np.unique(values):
            names.setdefault(int(v), f"phase {int(v)}")
    if not kinds and int(sim.options.get("viscosity", 0)) == 4:
        kinds[2] = "granular"
    return names, kinds


def _granular_material(sim):
    """For a scene with a mu(I) material: (mask of its particles, grain
    diameter and grain density of each particle); None otherwise."""
    opts = sim.options
    if int(opts.get("viscosity", 0)) != 4:
        return None
    n = sim.np
    fluid = np.asarray(sim.kind) == 2
    phase = getattr(sim, "phase", None)
    if phase is None:
        # one granular fluid: its material is in the global options
        d = float(opts.get("grain_d", _GRAIN_DEFAULTS["grain_d"]))
        rho_s = float(opts.get("grain_rho", _GRAIN_DEFAULTS["grain_rho"]))
        return fluid, np.full(n, d), np.full(n, rho_s)
    phase = np.asarray(phase)
    mask = np.zeros(n, dtype=bool)
    d, rho_s = np.full(n, np.nan), np.full(n, np.nan)
    for label, po in _phase_options(sim).items():
        if not int(po.get("granular", 0)):
            continue
        sel = fluid & (phase == label)
        mask |= sel
        d[sel] = float(po.get("grain_d", _GRAIN_DEFAULTS["grain_d"]))
        rho_s[sel] = float(po.get("grain_rho", _GRAIN_DEFAULTS["grain_rho"]))
    return (mask, d, rho_s) if mask.any() else None


def granular_fields(sim, material=None) -> dict[str, np.ndarray]:
    """The granular fields of a frame that the core offers for ``sim``:
    ``eta`` (the core's), ``p_eff`` (p less the backpressure) and
    ``inertial_number`` (from the core's velocity gradients, as
    fortran/models/rheology.f90 defines it); empty for a scene without a mu(I)
    material."""
    from ..core import SPHError

    material = _granular_material(sim) if material is None else material
    if material is None:
        return {}
    mask, d, rho_s = material

    def core_field(name):
        try:
            return sim.field(name)
        except SPHError:        # this scene does not compute it
            return None

    out = {}
    eta = core_field("eta")
    if eta is not None:
        out["eta"] = eta
    p_back = core_field("p_back")
    p_eff = np.array(sim.p, dtype=np.float64)
    if p_back is not None:
        p_eff -= p_back
    p_eff[~mask] = np.nan
    out["p_eff"] = p_eff
    grads = [core_field(k) for k in ("dudx", "dudz", "dwdx", "dwdz")]
    if all(g is not None for g in grads):
        dudx, dudz, dwdx, dwdz = grads
        gamma_dot = np.sqrt(2 * dudx**2 + 2 * dwdz**2 + (dudz + dwdx)**2)
        pp = np.where(mask, np.maximum(p_eff, 0.0), 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            inertial = np.where(pp > 0, gamma_dot * d / np.sqrt(pp / rho_s),
                                np.inf)
        inertial[~mask] = np.nan
        out["inertial_number"] = inertial
    return out


class Hdf5Writer(Writer):
    """Every frame of the run in one self-describing HDF5 file
    (``frames/NNNNNN``; the layout is in the module doc)."""

    def __init__(self, path: str | Path, parameters: dict | None = None):
        self.path = Path(path)
        self.parameters = parameters or {}
        self._file = None
        self._nframes = 0
        self._material = None

    @property
    def partial_path(self) -> Path:
        return self.path.with_name(self.path.name + ".part")

    def start(self, sim, label: str = "initial"):
        import h5py

        from ..core import threads

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = h5py.File(self.partial_path, "w")
        f = self._file
        f.attrs["name"] = sim.name
        f.attrs["np"] = sim.np
        f.attrs["nb"] = sim.nb
        f.attrs["nbf"] = sim.nbf
        # the sweep's threads (the fields do not depend on them:
        # tests/test_threads.py)
        f.attrs["threads"] = threads()[0]
        f.attrs["options"] = json.dumps(sim.options, sort_keys=True)
        f.attrs["parameters"] = json.dumps(self.parameters, sort_keys=True,
                                           default=str)
        f.create_dataset("kind", data=np.asarray(sim.kind))
        phase = _phase_values(sim)
        if phase is not None:
            f.create_dataset("phase", data=phase)
        f.create_group("frames")
        f.create_dataset("energy", shape=(0, 7), maxshape=(None, 7),
                         dtype="f8", chunks=True)
        self._describe(sim)
        self._frame(sim, label)

    def resume(self, sim, state):
        """Reopen the run's file (finished or partial) and drop the frames
        and energy lines after the restart point; without a file, a new one
        whose first frame is the restart."""
        import h5py

        if self.path.is_file() and not self.partial_path.is_file():
            os.replace(self.path, self.partial_path)
        if not self.partial_path.is_file():
            self.start(sim, label="restart")
            return
        try:
            self._file = f = h5py.File(self.partial_path, "a")
            frames, _ = f["frames"], f["energy"]
        except (OSError, KeyError) as err:
            # cut off mid-write (a killed run): keep it aside, start again
            if self._file is not None:
                self._file.close()
                self._file = None
            kept = self.partial_path.with_name(self.partial_path.name + ".unreadable")
            os.replace(self.partial_path, kept)
            logging.getLogger("sphysics2d").warning(
                f"{self.partial_path} could not be read ({err}); kept as "
                f"{kept.name}, and the run's HDF5 file starts again at the "
                "restart (its earlier frames are in the PART files)")
            self.start(sim, label="restart")
            return
        for name in sorted(frames):
            if int(name) >= state["h5_frames"]:
                del frames[name]
        self._nframes = len(frames)
        n = min(f["energy"].shape[0], state["energy_lines"])
        f["energy"].resize(n, axis=0)
        if "stopped" in f.attrs:
            del f.attrs["stopped"]
        # the options the run continues with (a restart may extend tmax);
        # a file of an earlier layout gets the descriptions it lacked
        f.attrs["options"] = json.dumps(sim.options, sort_keys=True)
        self._describe(sim)
        f.flush()

    def _describe(self, sim) -> None:
        """The file's self-description: format and versions, legends,
        column names, the options by name, units and meanings of every
        dataset the frames hold so far."""
        f = self._file
        f.attrs["format"] = HDF5_FORMAT
        f.attrs["format_version"] = HDF5_FORMAT_VERSION
        f.attrs["sphysics2d_version"] = __version__
        rev = git_revision()
        if rev:
            f.attrs["git_revision"] = rev
        elif "git_revision" in f.attrs:
            del f.attrs["git_revision"]   # not the code that continues it
        _set_attrs(f["kind"], {
            "units": "1", "description": "particle kind: " + ", ".join(
                f"{k} {v}" for k, v in KIND_LEGEND.items()),
            **_legend_attrs(KIND_LEGEND)})
        if "phase" in f:
            d = f["phase"]
            stored = d.attrs.get("legend")
            names, kinds = _phase_legend(
                sim, self.parameters,
                stored.decode() if isinstance(stored, bytes) else stored)
            present = {int(v) for v in np.unique(d[()])} | {0}
            legend = {k: v for k, v in names.items() if k in present}
            _set_attrs(d, {
                "units": "1", "description": "phase label of each particle: "
                + ", ".join(f"{k} {v}" for k, v in legend.items())
                + " (0: boundary particles)", **_legend_attrs(legend),
                "phase_kinds": json.dumps({str(k): v for k, v in
                                           sorted(kinds.items())
                                           if k in present})})
        names = [c[0] for c in ENERGY_COLUMNS]
        _set_attrs(f["energy"], {
            "units": ", ".join(c[1] for c in ENERGY_COLUMNS),
            "description": "the ENERGY lines, one row per line: "
            + ", ".join(names) + " (energies per metre of span)",
            "columns": names,
            "column_units": [c[1] for c in ENERGY_COLUMNS],
            "column_descriptions": [c[2] for c in ENERGY_COLUMNS]})
        frames = f["frames"]
        _set_attrs(frames, {
            "description": "one group per output: the initial state, every "
            "PART file, EPART (a restarted run's first is its restart point)",
            "attributes": json.dumps({k: {"units": u, "description": t}
                                      for k, (u, t) in
                                      FRAME_ATTRIBUTES.items()})})
        for name in frames:
            self._describe_frame(frames[name])
        # rewritten whole: a restart may change some options
        for group in ("options", "phase_options"):
            if group in f:
                del f[group]
        g = f.create_group("options")
        g.attrs["description"] = ("the solver options the run set, one "
                                  "dataset each (units, meaning and allowed "
                                  "values from sphysics2d.options)")
        _write_options(g, sim.options, OPTIONS)
        phase_opts = _phase_options(sim)
        if phase_opts:
            g = f.create_group("phase_options")
            g.attrs["description"] = ("the options of each phase of a "
                                      "multi-phase scene, one group per "
                                      "phase label")
            names, kinds = _phase_legend(sim, self.parameters)
            for label, po in sorted(phase_opts.items()):
                sub = g.create_group(str(label))
                sub.attrs["name"] = names.get(label, f"phase {label}")
                sub.attrs["description"] = (f"options of phase {label} "
                                            f"({sub.attrs['name']})")
                _write_options(sub, po, PHASE_OPTIONS)
        self._material = _granular_material(sim)

    @staticmethod
    def _describe_frame(g) -> None:
        for name in g:
            d = g[name]
            if name == "bodies":
                _set_attrs(d, {
                    "units": ", ".join(c[1] for c in BODY_COLUMNS),
                    "description": "one row per floating body: "
                    + ", ".join(c[0] for c in BODY_COLUMNS),
                    "columns": [c[0] for c in BODY_COLUMNS],
                    "column_units": [c[1] for c in BODY_COLUMNS],
                    "column_descriptions": [c[2] for c in BODY_COLUMNS]})
            elif name in FRAME_FIELDS:
                units, text = FRAME_FIELDS[name]
                _set_attrs(d, {"units": units, "description": text})

    def _frame(self, sim, label: str) -> None:
        f = self._file
        g = f["frames"].create_group(f"{self._nframes:06d}")
        c = sim.clock
        for key in ("time", "dt", "dt_1", "dt_2", "dt_new", "itime"):
            g.attrs[key] = c[key]
        g.attrs["label"] = label
        for key in ("x", "z", "u", "w", "rho", "p", "mass"):
            g.create_dataset(key, data=np.asarray(getattr(sim, key)))
        g.create_dataset("active", data=np.asarray(sim.active, dtype=np.int8))
        if self._material is not None:
            for key, values in granular_fields(sim, self._material).items():
                g.create_dataset(key, data=values)
        bodies = sim.bodies
        if bodies:
            # one row per body: centre, velocity, rotation rate
            g.create_dataset("bodies", data=np.array(
                [[b[k] for k, _, _ in BODY_COLUMNS] for b in bodies]))
        self._describe_frame(g)
        self._nframes += 1
        f.flush()

    def energy(self, sim, lines):
        if self._file is None or len(lines) == 0:
            return
        d = self._file["energy"]
        n = d.shape[0]
        d.resize(n + len(lines), axis=0)
        d[n:] = np.asarray(lines)
        self._file.flush()

    def part(self, sim, index):
        self._frame(sim, f"PART_{index:04d}")

    def final(self, sim):
        self._frame(sim, "EPART")
        self.close(sim)

    def stopped(self, sim, message):
        if self._file is not None:
            self._file.attrs["stopped"] = message
        self.close(sim)

    def close(self, sim):
        if self._file is not None:
            self._file.close()
            self._file = None
            os.replace(self.partial_path, self.path)


class CheckpointWriter(Writer):
    """The exact checkpoint of the run (:mod:`.restart`), replaced atomically
    at every PART file and at the end, so that a run stopped anywhere resumes
    from its last output."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    def part(self, sim, index):
        sim.checkpoint(self.path)

    def final(self, sim):
        sim.checkpoint(self.path)


#: The run summary's file name in the run folder.
RUN_SUMMARY_NAME = "run_summary.json"
RUN_SUMMARY_FORMAT_VERSION = 2

#: The name a runtime guard's message gives (fortran/schemes/run_loop.f90
#: check_guards: 'guard "density": step ...').
_GUARD = re.compile(r'guard "([^"]+)"')
#: The user limits of Simulation.run (simulation.py _check_limits).
_USER_LIMIT = re.compile(r"stopped at the (step limit|wall-time limit)")


def _stop_reason(message: str) -> dict:
    """What stopped a run, from the message the writers were given."""
    m = _GUARD.search(message)
    if m:
        return {"by": "guard", "name": m.group(1), "message": message}
    m = _USER_LIMIT.search(message)
    if m:
        return {"by": "user limit", "name": m.group(1), "message": message}
    return {"by": "error", "name": None, "message": message}


def _finite(value) -> float | None:
    """A float for JSON, None where it is not finite (JSON has no NaN)."""
    value = float(value)
    return value if math.isfinite(value) else None


def _now() -> str:
    return datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="seconds")


class RunSummaryWriter(Writer):
    """``run_summary.json`` in ``outdir``: the case, its options by name,
    particle counts, steps, the range of dt, wall and CPU time, threads,
    what stopped the run, the package version and git revision.

    Written atomically at the start, at every PART file (status
    ``"running"``), when the run stops (``"stopped"``, with the guard or
    limit and its message) and at the end (``"finished"``; ``"closed"``
    for a run closed before its end).  dt is read at every output (start,
    ENERGY lines, PART files, end): ``dt.min`` and ``dt.max`` are over those
    samples, ``dt.mean`` over the steps since the run was last started.  A resumed run
    (:meth:`resume`) takes over the wall and CPU time and the dt range of
    the summary it finds (of the same case) and adds its own.
    """

    def __init__(self, outdir: str | Path,
                 case_file: str | Path | None = None):
        self.outdir = Path(outdir)
        self.path = self.outdir / RUN_SUMMARY_NAME
        self.case_file = None if case_file is None else str(case_file)
        self._open = False

    # -- the writer protocol --
    def start(self, sim):
        self._begin(sim, None, {})

    def resume(self, sim, state):
        self._begin(sim, state.get("message"), self._previous(sim))

    def energy(self, sim, lines):
        if self._open:
            self._sample(sim)

    def part(self, sim, index):
        if self._open:
            self._sample(sim)
            self._write(sim)

    def detail(self, sim, index):
        if self._open:
            self._sample(sim)

    def final(self, sim):
        if self._open:
            self._sample(sim)
            self._status = "finished"
            self._write(sim)

    def log(self, sim, line):
        if self._open and line.startswith("Particle out of limits"):
            self._lost_reported += 1

    def stopped(self, sim, message):
        if self._open:
            self._status = "stopped"
            self._stop = _stop_reason(message)
            self._write(sim)

    def close(self, sim):
        if not self._open:
            return
        if self._status == "running":
            self._status = "closed"
        self._write(sim)
        self._open = False

    # -- bookkeeping --
    def _begin(self, sim, restarted: str | None, earlier: dict) -> None:
        self.outdir.mkdir(parents=True, exist_ok=True)
        self._open = True
        self._status = "running"
        self._stop = None
        self._restarted = restarted
        self._started = _now()
        self._wall0, self._cpu0 = time.perf_counter(), time.process_time()
        self._t0, self._itime0 = sim.time, sim.itime
        self._lost_reported = 0
        self._earlier = earlier
        self._dt_min = self._dt_max = None
        self._samples = 0
        self._sample(sim)
        self._write(sim)

    def _previous(self, sim) -> dict:
        """Wall, CPU time and dt range of the run before its restart, from
        the summary it left (nothing when it is absent, unreadable or of
        another case)."""
        try:
            old = json.loads(self.path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return {}
        if not (isinstance(old, dict) and isinstance(old.get("case"), dict)
                and old["case"].get("name") == sim.name):
            return {}
        dt = old.get("dt") if isinstance(old.get("dt"), dict) else {}
        out = {}
        for key, value in (("wall", old.get("wall_time_s")),
                           ("cpu", old.get("cpu_time_s")),
                           ("dt_min", dt.get("min")),
                           ("dt_max", dt.get("max")),
                           ("starts", old.get("starts"))):
            if isinstance(value, (int, float)) and math.isfinite(value):
                out[key] = value
        return out

    def _sample(self, sim) -> None:
        dt = float(sim.dt)
        if not (math.isfinite(dt) and dt > 0):
            return
        self._dt_min = dt if self._dt_min is None else min(self._dt_min, dt)
        self._dt_max = dt if self._dt_max is None else max(self._dt_max, dt)
        self._samples += 1

    def summary(self, sim) -> dict:
        """The summary as it stands (what :meth:`_write` writes)."""
        from ..core import threads

        earlier = self._earlier
        opts = {}
        for name, value in sorted(sim.options.items()):
            opt = OPTIONS[name]
            entry = {"value": value}
            if opt.unit:
                entry["unit"] = opt.unit
            word = _option_name(opt, int(value)) if opt.names else None
            if word is not None:
                entry["name"] = word
            opts[name] = entry
        particles = {"total": sim.np, "fixed_boundary": sim.nbf,
                     "moving_boundary": sim.nb - sim.nbf,
                     "fluid": sim.np - sim.nb,
                     "fluid_active": int(np.count_nonzero(
                         np.asarray(sim.active)[sim.nb:]))}
        phase = _phase_values(sim)
        if phase is not None:
            names, _ = _phase_legend(sim, {})
            fluid = np.asarray(sim.kind) == 2
            particles["by_phase"] = {
                names.get(int(k), f"phase {int(k)}"): int(
                    np.count_nonzero(fluid & (phase == k)))
                for k in np.unique(phase[fluid])}
        clock = sim.clock
        steps = sim.itime - self._itime0
        mins = [v for v in (self._dt_min, earlier.get("dt_min"))
                if v is not None]
        maxs = [v for v in (self._dt_max, earlier.get("dt_max"))
                if v is not None]
        wall = time.perf_counter() - self._wall0
        cpu = time.process_time() - self._cpu0
        guards = {"stopped_by": None if self._stop is None
                  or self._stop["by"] != "guard" else self._stop["name"],
                  "particles_lost": int(clock["lost"])}
        if _granular_material(sim) is not None:
            # particle-evaluations whose mu(I) viscosity hit eta_max
            guards["viscosity_capped"] = int(clock["eta_capped"])
        n_threads, openmp = threads()
        case = {"name": sim.name}
        source = self.case_file or getattr(getattr(sim, "case", None),
                                           "source", None) or getattr(
            getattr(sim, "generated", None), "source", None)
        if source is not None:
            case["file"] = str(source)
        return {
            "format": "sphysics2d-run-summary",
            "format_version": RUN_SUMMARY_FORMAT_VERSION,
            "status": self._status,
            "case": case,
            "sphysics2d_version": __version__,
            "git_revision": git_revision(),
            "started": self._started,
            "updated": _now(),
            "restarted": self._restarted,
            "starts": int(earlier.get("starts", 0)) + 1,
            "particles": particles,
            "steps": {"total": sim.itime, "since_start": steps},
            "time": {"start": _finite(self._t0), "end": _finite(sim.time),
                     "tmax": _finite(sim.options.get("tmax", math.nan))},
            "dt": {"min": _finite(min(mins)) if mins else None,
                   "max": _finite(max(maxs)) if maxs else None,
                   "mean": (_finite((sim.time - self._t0) / steps)
                            if steps > 0 else None),
                   "samples": self._samples,
                   "unit": "s"},
            "wall_time_s": wall + float(earlier.get("wall", 0.0)),
            "cpu_time_s": cpu + float(earlier.get("cpu", 0.0)),
            "wall_time_since_start_s": wall,
            "cpu_time_since_start_s": cpu,
            "threads": max(n_threads, int(sim.thread_summary()["max"])),
            "openmp": openmp,
            "thread_choice": sim.thread_summary(),
            "stop": self._stop,
            "guards": guards,
            "options": opts,
        }

    def _write(self, sim) -> None:
        atomic_write_text(self.path, json.dumps(self.summary(sim), indent=2,
                                                allow_nan=False) + "\n")


#: Files of a run folder written through a temporary file: the original's
#: outputs and the generator's files (sphysics_io.generator_file_texts),
#: this port's checkpoint (restart.CHECKPOINT_NAME) and run summary.
_ATOMIC_NAMES = (r"(?:PART|DETPART|VORT)_\d{4,}|EPART|DT|ENERGY|RESTART|"
                 rf"Floating_Bodies\.RESTART|{re.escape(CHECKPOINT_NAME)}|"
                 rf"{re.escape(RUN_SUMMARY_NAME)}|"
                 r"INDAT|IPART|"
                 r"matlabin|obstacle|wavemaker|gate|Tsunami_Landslide\.txt|"
                 r"Floating_Bodies\.txt|NORMALS\.init|"
                 r"Benchmark_4_initialPositions\.dat")
#: tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp") as the writers call
#: it (sphysics_io.atomic_write_text, restart.save_checkpoint_arrays): eight
#: characters of tempfile's alphabet between the two; and the command's
#: probe of the output folder (cli, prefix ".sphysics2d-", suffix ".probe")
_TEMPORARY = re.compile(rf"\.(?:{_ATOMIC_NAMES})\.[a-z0-9_]{{8}}\.tmp|"
                        r"\.sphysics2d-[a-z0-9_]{8}\.probe")


def clean_stale_temporaries(outdir: str | Path) -> list[Path]:
    """Remove from run folder ``outdir`` the temporary files this project
    leaves when a run is killed during an atomic write (``.NAME.XXXXXXXX.tmp``
    for NAME one of the files it writes so) or while the command probes the
    folder (``.sphysics2d-XXXXXXXX.probe``); return those removed, sorted.

    Nothing else is touched: not other files, not directories or symbolic
    links of those names, not the HDF5 file's ``NAME.h5.part`` (a restart
    continues it).  Call it before a run starts writing into ``outdir``:
    the temporary file of a write in progress has the same form.
    """
    folder = Path(outdir)
    if not folder.is_dir():
        return []
    removed = []
    with os.scandir(folder) as entries:
        for entry in entries:
            if (_TEMPORARY.fullmatch(entry.name)
                    and entry.is_file(follow_symlinks=False)):
                try:
                    os.unlink(entry.path)
                except FileNotFoundError:
                    continue            # gone meanwhile
                removed.append(folder / entry.name)
    return sorted(removed)
