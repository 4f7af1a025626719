"""Writers of a run's outputs, called by :class:`~sphysics2d.simulation.Simulation`.

* :class:`SphysicsWriter`: the original's files and timing (``PART_nnnn``,
  ``DETPART_nnnn``, ``EPART``, ``DT``, ``ENERGY``, ``RESTART``,
  ``Floating_Bodies.RESTART``, the log ``sph.out``) and, for a SPHysics case
  file, the generator's files (``INDAT``, ``IPART``, ...), so that the
  original's post-processing and :mod:`sphysics2d.compare` read them alike.
* :class:`Hdf5Writer`: one HDF5 file with every frame and the run's
  parameters.
* :class:`CheckpointWriter`: the exact checkpoint (:mod:`.restart`) at every
  PART file and at the end.
* :func:`clean_stale_temporaries`: removes the temporary files that a run
  killed in the middle of a write leaves in its folder.

Nothing is ever half-written: text files are replaced atomically (the
growing ``DT`` and ``ENERGY`` are rewritten whole, which costs little at
output frequency; the log ``sph.out`` is appended a whole line at a time), and the HDF5 file is built as ``NAME.h5.part``,
flushed after every frame and renamed when the run ends or stops.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np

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


class Hdf5Writer(Writer):
    """Every frame of the run in one HDF5 file (``frames/NNNNNN``)."""

    def __init__(self, path: str | Path, parameters: dict | None = None):
        self.path = Path(path)
        self.parameters = parameters or {}
        self._file = None
        self._nframes = 0

    @property
    def partial_path(self) -> Path:
        return self.path.with_name(self.path.name + ".part")

    def start(self, sim, label: str = "initial"):
        import h5py

        from .core import threads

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
        if getattr(sim, "phase", None) is not None:
            f.create_dataset("phase", data=np.asarray(sim.phase, dtype=np.int8))
        f.create_group("frames")
        f.create_dataset("energy", shape=(0, 7), maxshape=(None, 7),
                         dtype="f8", chunks=True)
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
        self._file = f = h5py.File(self.partial_path, "a")
        frames = f["frames"]
        for name in sorted(frames):
            if int(name) >= state["h5_frames"]:
                del frames[name]
        self._nframes = len(frames)
        n = min(f["energy"].shape[0], state["energy_lines"])
        f["energy"].resize(n, axis=0)
        if "stopped" in f.attrs:
            del f.attrs["stopped"]
        f.flush()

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
        bodies = sim.bodies
        if bodies:
            # one row per body: centre, velocity, rotation rate
            g.create_dataset("bodies", data=np.array(
                [[b[k] for k in ("x_centre", "z_centre", "u", "w", "omega")]
                 for b in bodies]))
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


#: Files of a run folder written through a temporary file: the original's
#: outputs and the generator's files (sphysics_io.generator_file_texts),
#: this port's checkpoint (restart.CHECKPOINT_NAME).
_ATOMIC_NAMES = (r"(?:PART|DETPART|VORT)_\d{4,}|EPART|DT|ENERGY|RESTART|"
                 rf"Floating_Bodies\.RESTART|{re.escape(CHECKPOINT_NAME)}|"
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
