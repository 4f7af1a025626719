"""ParaView output: every frame of a run in one VTKHDF file.

VTKHDF is Kitware's HDF5 layout for VTK data, which VTK's ``vtkHDFReader``
reads (ParaView opens ``.vtkhdf`` files with it); this module writes it with
h5py alone, and the tests read it back with VTK 9.7.  A run's file
``NAME.vtkhdf`` is a temporal ``PolyData`` (format version 2.2): one vertex
cell per particle, and one time step per frame, the frames of the HDF5 file
(:class:`~sphysics2d.io.outputs.Hdf5Writer`): the initial state, every PART
file and the final state (``EPART``), so ParaView's time slider walks them.

* :class:`VtkHdfWriter`: a writer of :mod:`.outputs`'s protocol that appends
  a step at every frame of a run, and on a restart continues the file from
  the checkpoint's frame.
* :func:`convert_run`: the ``.vtkhdf`` of a finished (or killed) run folder,
  from its HDF5 file or, without one, from its ``PART_nnnn`` / ``EPART``
  files (ours or the original SPHysics2D's).

Axes.  SPHysics's scene is the vertical x-z plane (z up).  ParaView shows a
2D scene in its x-y plane, so the points are ``(x, z, 0)``: the SPHysics x
is VTK's x and the SPHysics z (up) is VTK's y; the velocity is ``(u, w, 0)``
in the same frame.  ParaView's 2D view (camera along -Z) shows the scene
upright.

Point arrays of every step:

=====================  =====================================================
``velocity``           (u, w, 0), m/s
``density``            kg/m^3
``pressure``           Pa (the total pressure, as in the PART files)
``mass``               kg/m
``kind``               0 fixed boundary, 1 moving boundary (gate, paddle,
                       wedge, body), 2 fluid
``phase``              0 boundary, 1.. the phases of a multi-phase scene
                       (only in such scenes)
``active``             1, or 0 for a fluid particle that left the domain
=====================  =====================================================

and, in a live run, where the scene computes them (not in a conversion:
neither the HDF5 file nor the PART files hold them):

=========================  =================================================
``viscosity``              the apparent dynamic viscosity eta (Pa s) of the
                           mu(I) and multi-phase scenes
``effective_pressure``     p - P_back (Pa), with backpressure: the
                           intergranular pressure mu(I) sees
``inertial_number``        I = ``|gamma_dot|`` d / sqrt(p' / rho_s) of granular
                           particles (p' the effective pressure); NaN
                           elsewhere and where p' <= 0
``solid_concentration``    the multi-phase scenes' kernel-weighted share of
                           sediment around each particle (lagged one force
                           evaluation; NaN before the first)
``vorticity``              du/dz - dw/dx (1/s) with the option
                           ``vorticity = 1``: computed at PART steps only,
                           NaN at the frames of other steps, 0 on boundaries
                           as in the VORT files
=========================  =================================================

Field data of every step: ``time`` (s), ``dt`` (s, the time step the next
step takes) and ``step`` (the step count) where known.  Outside the
``VTKHDF`` group, which the reader ignores, the file keeps the run's name,
particle counts and options (root attributes) and, per step, the frame's
label (``initial``, ``PART_0003``, ``EPART``, ...) in ``sphysics2d/label``.

The file is written frame by frame and closed after each (h5py, without
HDF5's file locking, so that a viewer holding it open does not stop the
run): between frames it is complete and readable, and a run killed between
two frames leaves every frame written so far.  A frame's step is counted
(``Steps/NSteps``) only after all its data are written, so a run killed in
the middle of one normally leaves the earlier steps readable (HDF5 does not
journal its writes, so this is not guaranteed); what the cut frame left is
dropped by the next step appended or by a restart.  ParaView's "Reload
Files" shows the frames added since it opened the file.
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from .outputs import Writer

#: The VTKHDF version the files declare (temporal PolyData with field data).
VERSION = (2, 2)
SUFFIX = ".vtkhdf"
#: The four cell categories of a PolyData, in the order of the Steps offsets.
_TOPOLOGIES = ("Vertices", "Lines", "Polygons", "Strips")
#: Rows of a chunk of the growing particle datasets.
_CHUNK_ROWS = 32768
_KIND_NAMES = "0 fixed boundary, 1 moving boundary, 2 fluid"


# --------------------------------------------------------------------------
# the file: created once, then one step appended per frame
# --------------------------------------------------------------------------

def _open(path: Path, mode: str):
    import h5py

    # no file locks: a reader (ParaView) holding the file must not stop the
    # writer, which closes the file after each frame anyway
    return h5py.File(path, mode, locking=False)


def _grow(dset, values) -> None:
    """Append ``values`` along the first axis of a resizable dataset."""
    values = np.asarray(values, dtype=dset.dtype)
    n = dset.shape[0]
    dset.resize(n + values.shape[0], axis=0)
    if values.shape[0]:
        dset[n:] = values


def _dataset(group, name: str, dtype, tail=(), chunk_rows: int = 64):
    return group.create_dataset(name, shape=(0, *tail), maxshape=(None, *tail),
                                dtype=dtype, chunks=(chunk_rows, *tail))


def _create(path: Path, n_points: int, point_arrays: dict[str, tuple],
            field_arrays: tuple[str, ...], meta: dict) -> None:
    """A VTKHDF file of no steps yet, for ``n_points`` particles per step.

    ``point_arrays``: name -> (dtype, components); ``field_arrays``: names
    of one value per step.  Built under a temporary name and renamed over
    ``path``: a ParaView showing an older file at ``path`` keeps reading
    that one instead of a file truncated under it.
    """
    import h5py

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                               dir=path.parent)
    os.close(fd)
    try:
        rows = max(1, min(n_points, _CHUNK_ROWS))
        with _open(Path(tmp), "w") as f:
            for key, value in meta.items():
                f.attrs[key] = value
            f.attrs["kind_values"] = _KIND_NAMES
            side = f.create_group("sphysics2d")
            _dataset(side, "label", h5py.string_dtype())
            root = f.create_group("VTKHDF")
            root.attrs["Version"] = np.array(VERSION, dtype=np.int64)
            root.attrs["Type"] = np.bytes_("PolyData")
            _dataset(root, "NumberOfPoints", np.int64)
            _dataset(root, "Points", np.float64, (3,), rows)
            for topo in _TOPOLOGIES:
                g = root.create_group(topo)
                _dataset(g, "NumberOfCells", np.int64)
                _dataset(g, "NumberOfConnectivityIds", np.int64)
                big = topo == "Vertices"
                _dataset(g, "Offsets", np.int64, (), rows if big else 64)
                _dataset(g, "Connectivity", np.int64, (), rows if big else 64)
            pd = root.create_group("PointData")
            for name, (dtype, ncomp) in point_arrays.items():
                _dataset(pd, name, dtype, (ncomp,) if ncomp > 1 else (), rows)
            root.create_group("CellData")
            fd_ = root.create_group("FieldData")
            for name in field_arrays:
                _dataset(fd_, name, np.float64)
            steps = root.create_group("Steps")
            steps.attrs["NSteps"] = np.int64(0)
            _dataset(steps, "Values", np.float64)
            for name in ("PartOffsets", "NumberOfParts", "PointOffsets"):
                _dataset(steps, name, np.int64)
            for name in ("CellOffsets", "ConnectivityIdOffsets"):
                _dataset(steps, name, np.int64, (len(_TOPOLOGIES),))
            g = steps.create_group("PointDataOffsets")
            for name in point_arrays:
                _dataset(g, name, np.int64)
            g = steps.create_group("FieldDataOffsets")
            sizes = steps.create_group("FieldDataSizes")
            for name in field_arrays:
                _dataset(g, name, np.int64)
                _dataset(sizes, name, np.int64, (2,))
            steps.create_group("CellDataOffsets")
        os.chmod(tmp, 0o644)     # mkstemp makes it 0600: others view it too
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _step_datasets(f):
    """(dataset, rows per step) of everything that grows step by step."""
    root = f["VTKHDF"]
    steps = root["Steps"]
    counts = root["NumberOfPoints"]
    n_points = int(counts[0]) if counts.shape[0] else 0
    out = [(counts, 1), (root["Points"], n_points),
           (f["sphysics2d"]["label"], 1)]
    for topo in _TOPOLOGIES:
        g = root[topo]
        cells = n_points if topo == "Vertices" else 0
        out += [(g["NumberOfCells"], 1), (g["NumberOfConnectivityIds"], 1),
                (g["Offsets"], cells + 1), (g["Connectivity"], cells)]
    for name in root["PointData"]:
        out += [(root["PointData"][name], n_points),
                (steps["PointDataOffsets"][name], 1)]
    for name in root["FieldData"]:
        out += [(root["FieldData"][name], 1),
                (steps["FieldDataOffsets"][name], 1),
                (steps["FieldDataSizes"][name], 1)]
    for name in ("Values", "PartOffsets", "NumberOfParts", "PointOffsets",
                 "CellOffsets", "ConnectivityIdOffsets"):
        out.append((steps[name], 1))
    return out


def _trim(f, path: Path, n_steps: int | None = None) -> int:
    """Cut every growing dataset to the first ``n_steps`` steps (default
    all those counted in ``NSteps``): what a frame cut short left beyond
    them goes, so that the next step lands where the offsets say."""
    steps = f["VTKHDF"]["Steps"]
    counted = int(steps.attrs["NSteps"])
    keep = counted if n_steps is None else max(0, min(int(n_steps), counted))
    for dset, per in _step_datasets(f):
        if dset.shape[0] < counted * per:
            raise ValueError(f"{path}: {dset.name} holds {dset.shape[0]} "
                             f"rows, fewer than its {counted} steps need")
        if dset.shape[0] != keep * per:
            dset.resize(keep * per, axis=0)
    steps.attrs["NSteps"] = np.int64(keep)
    return keep


def _append(path: Path, time: float, points_xz, arrays: dict,
            fields: dict, label: str) -> None:
    """Append one step: ``points_xz`` the (x, z) columns, ``arrays`` the
    point arrays by name (each of the file's, in its shape), ``fields`` one
    value per field array.  The bulk data go first and the step count
    ``NSteps`` last: a step is counted only once all of it is written."""
    x, z = (np.asarray(c, dtype=np.float64) for c in points_xz)
    n = x.shape[0]
    with _open(path, "r+") as f:
        root = f["VTKHDF"]
        steps = root["Steps"]
        pd = root["PointData"]
        if set(arrays) != set(pd) or set(fields) != set(root["FieldData"]):
            raise ValueError(f"{path}: holds the arrays {sorted(pd)} and "
                             f"{sorted(root['FieldData'])}, this frame "
                             f"{sorted(arrays)} and {sorted(fields)}")
        s = _trim(f, path)
        first_point = root["Points"].shape[0]
        _grow(root["Points"], np.column_stack((x, z, np.zeros(n))))
        for name, values in arrays.items():
            values = np.asarray(values)
            if values.shape[0] != n:
                raise ValueError(f"{path}: array {name!r} has "
                                 f"{values.shape[0]} values, {n} points")
            _grow(steps["PointDataOffsets"][name], [pd[name].shape[0]])
            _grow(pd[name], values)
        for name, value in fields.items():
            _grow(steps["FieldDataOffsets"][name],
                  [root["FieldData"][name].shape[0]])
            _grow(steps["FieldDataSizes"][name], [[1, 1]])
            _grow(root["FieldData"][name], [value])
        # one vertex cell per particle, numbered within the step
        cells, ids = [], []
        for topo in _TOPOLOGIES:
            g = root[topo]
            cells.append(int(g["NumberOfCells"][:].sum()))
            ids.append(int(g["NumberOfConnectivityIds"][:].sum()))
            count = n if topo == "Vertices" else 0
            _grow(g["Offsets"], np.arange(count + 1))
            _grow(g["Connectivity"], np.arange(count))
            _grow(g["NumberOfCells"], [count])
            _grow(g["NumberOfConnectivityIds"], [count])
        _grow(root["NumberOfPoints"], [n])
        _grow(steps["PartOffsets"], [s])
        _grow(steps["NumberOfParts"], [1])
        _grow(steps["PointOffsets"], [first_point])
        _grow(steps["CellOffsets"], [cells])
        _grow(steps["ConnectivityIdOffsets"], [ids])
        _grow(f["sphysics2d"]["label"], [label])
        _grow(steps["Values"], [time])
        f.flush()
        steps.attrs["NSteps"] = np.int64(s + 1)
        f.flush()


def step_count(path: str | Path) -> int:
    """The steps of a VTKHDF file of this module (those written whole)."""
    with _open(Path(path), "r") as f:
        return int(f["VTKHDF"]["Steps"].attrs["NSteps"])


def truncate(path: str | Path, n_steps: int) -> int:
    """Cut a VTKHDF file of this module back to its first ``n_steps`` steps
    (or all its steps, if it has fewer) and drop what a frame cut short
    left after them; returns the steps kept."""
    path = Path(path)
    with _open(path, "r+") as f:
        keep = _trim(f, path, n_steps)
        if "stopped" in f.attrs:
            del f.attrs["stopped"]
        f.flush()
    return keep


# --------------------------------------------------------------------------
# a live run
# --------------------------------------------------------------------------

def _field(sim, name: str):
    """``sim.field(name)``, or None where the scene does not compute it
    (or has not yet: some fields appear at the first force evaluation)."""
    from ..core import SPHError

    try:
        return np.asarray(sim.field(name), dtype=np.float64)
    except SPHError:
        return None


def _granular_materials(sim) -> list[tuple[np.ndarray, float, float]]:
    """(particles, grain diameter, grain density) of each mu(I) material."""
    opts = sim.options
    if int(opts.get("viscosity", 0)) != 4:
        return []
    if sim.phase is None:
        if "grain_d" in opts and "grain_rho" in opts:
            return [(np.asarray(sim.kind) == 2, float(opts["grain_d"]),
                     float(opts["grain_rho"]))]
        return []
    # the phases' options are an input of the run; Simulation keeps them
    # with the other constructor arguments
    phase_options = getattr(sim, "_init_args", {}).get("phase_options") or {}
    out = []
    for k, o in sorted(phase_options.items()):
        granular = int(o.get("granular", 0)) == 1
        if granular and "grain_d" in o and "grain_rho" in o:
            out.append((np.asarray(sim.phase) == int(k), float(o["grain_d"]),
                        float(o["grain_rho"])))
    return out


class VtkHdfWriter(Writer):
    """A run's frames in ``path`` (``NAME.vtkhdf``), for ParaView.

    A writer of :mod:`.outputs`'s protocol: a step at ``start`` (the
    initial state), at every ``part`` (PART file) and at ``final``
    (``EPART``), the same frames as :class:`~.outputs.Hdf5Writer`; the file
    is complete after every step (see the module's notes: points
    ``(x, z, 0)``, the arrays, what a killed run leaves).  ``resume``, for a
    run restored from a checkpoint or restarted from its folder, cuts the
    file back to the frames the run had at that point and goes on from
    there.  ``derived=False`` leaves out the fields the core derives
    (viscosity, inertial number, ...): the file then holds the particles'
    state, kind, phase and active flag only.
    """

    def __init__(self, path: str | Path, derived: bool = True):
        self.path = Path(path)
        self.derived = derived
        self._extras: dict = {}
        self._started = False
        self._last_part_itime = None

    # -- the arrays of this run -------------------------------------------
    def _choose_extras(self, sim) -> dict:
        """name -> function(sim, fresh_vorticity) of the derived arrays."""
        if not self.derived:
            return {}
        extras = {}
        if _field(sim, "eta") is not None:
            extras["viscosity"] = lambda s, _: _field(s, "eta")
        has_back = _field(sim, "p_back") is not None
        if has_back:
            extras["effective_pressure"] = \
                lambda s, _: np.asarray(s.p) - _field(s, "p_back")
        materials = _granular_materials(sim)
        if materials and _field(sim, "dudx") is not None:
            extras["inertial_number"] = \
                lambda s, _: self._inertial_number(s, materials, has_back)
        if sim.phase is not None:
            extras["solid_concentration"] = lambda s, _: _field(s, "conc")
        if int(sim.options.get("vorticity", 0)) == 1:
            extras["vorticity"] = self._vorticity
        return extras

    @staticmethod
    def _inertial_number(sim, materials, has_back: bool) -> np.ndarray:
        g = {k: _field(sim, k) for k in ("dudx", "dudz", "dwdx", "dwdz")}
        # |gamma_dot| as the core's strain_rate_magnitude (rheology.f90)
        rate = np.sqrt(2 * g["dudx"] ** 2 + 2 * g["dwdz"] ** 2
                       + (g["dudz"] + g["dwdx"]) ** 2)
        p_eff = np.array(sim.p, dtype=np.float64)
        if has_back and sim.phase is not None:
            # as update_granular_viscosity: less the pore water pressure
            p_eff -= _field(sim, "p_back")
        out = np.full(sim.np, np.nan)
        for mask, d, rho_s in materials:
            sel = mask & (p_eff > 0)
            out[sel] = rate[sel] * d / np.sqrt(p_eff[sel] / rho_s)
        return out

    @staticmethod
    def _vorticity(sim, fresh: bool):
        vort = _field(sim, "vort") if fresh else None
        if vort is None:
            return None
        vort[:sim.nb] = 0.0
        return vort

    def _point_arrays(self, sim) -> dict[str, tuple]:
        arrays = {"velocity": (np.float64, 3), "density": (np.float64, 1),
                  "pressure": (np.float64, 1), "mass": (np.float64, 1),
                  "kind": (np.uint8, 1)}
        if sim.phase is not None:
            arrays["phase"] = (np.uint8, 1)
        arrays["active"] = (np.uint8, 1)
        for name in self._extras:
            arrays[name] = (np.float64, 1)
        return arrays

    # -- the protocol ------------------------------------------------------
    def start(self, sim, label: str = "initial"):
        self._extras = self._choose_extras(sim)
        meta = {"creator": "sphysics2d", "source": "run", "name": sim.name,
                "np": sim.np, "nb": sim.nb, "nbf": sim.nbf,
                "options": json.dumps(sim.options, sort_keys=True)}
        _create(self.path, sim.np, self._point_arrays(sim),
                ("time", "dt", "step"), meta)
        self._started = True
        self._frame(sim, label, fresh_vorticity=False)

    def resume(self, sim, state):
        """Continue the file of the run restored: its steps after the
        restart point are dropped (the continued run writes them again).
        Without a usable file (none, another run's, another layout), a new
        one whose first step is the restart."""
        self._extras = self._choose_extras(sim)
        want = int(state["h5_frames"])
        kept, problem = 0, ""
        if self.path.is_file():
            try:
                problem = self._mismatch(sim)
                if problem is None:
                    kept = truncate(self.path, want)
                    problem = None if kept else "holds no whole frame"
            except (OSError, KeyError, ValueError) as err:
                problem = f"cannot be continued ({err})"
        if problem is not None:
            if problem:
                sim.log(f"note: {self.path} {problem}; a new one is started "
                        "at the restart")
            self.start(sim, label="restart")
            return
        if kept < want:
            sim.log(f"note: {self.path} held {kept} of the {want} frames of "
                    "the run restored; continued from those")
        self._started = True

    def _mismatch(self, sim) -> str | None:
        """Why this run cannot continue the file at ``path``, or None."""
        with _open(self.path, "r") as f:
            root = f["VTKHDF"]
            if f.attrs.get("np") != sim.np:
                return (f"is of {f.attrs.get('np')} particles, this run "
                        f"{sim.np}")
            want = set(self._point_arrays(sim))
            have = set(root["PointData"])
            if have != want:
                return (f"holds the arrays {sorted(have)}, this run writes "
                        f"{sorted(want)}")
        return None

    def part(self, sim, index):
        self._frame(sim, f"PART_{index:04d}", fresh_vorticity=True)
        self._last_part_itime = sim.itime

    def final(self, sim):
        # the vorticity is computed at PART steps: fresh only if the last
        # step was one
        self._frame(sim, "EPART",
                    fresh_vorticity=sim.itime == self._last_part_itime)

    def stopped(self, sim, message):
        if self._started and self.path.is_file():
            with _open(self.path, "r+") as f:
                f.attrs["stopped"] = message

    def _frame(self, sim, label: str, fresh_vorticity: bool) -> None:
        u, w = np.asarray(sim.u), np.asarray(sim.w)
        arrays = {"velocity": np.column_stack((u, w, np.zeros_like(u))),
                  "density": sim.rho, "pressure": sim.p, "mass": sim.mass,
                  "kind": np.asarray(sim.kind, dtype=np.uint8),
                  "active": np.asarray(sim.active, dtype=np.uint8)}
        if sim.phase is not None:
            arrays["phase"] = np.asarray(sim.phase, dtype=np.uint8)
        for name, make in self._extras.items():
            values = make(sim, fresh_vorticity)
            arrays[name] = (np.full(sim.np, np.nan) if values is None
                            else values)
        c = sim.clock
        _append(self.path, float(c["time"]), (sim.x, sim.z), arrays,
                {"time": float(c["time"]), "dt": float(c["dt"]),
                 "step": float(c["itime"])}, label)


# --------------------------------------------------------------------------
# converting a run folder
# --------------------------------------------------------------------------

_PART = re.compile(r"(PART_(\d{4,})|EPART|IPART)(\.gz)?")
_FRAME_KEYS = ("x", "z", "u", "w", "rho", "p", "mass", "active")


def convert_run(rundir: str | Path, out: str | Path | None = None) -> Path:
    """Write the ``.vtkhdf`` of run folder ``rundir``; return its path.

    From the run's HDF5 file (``NAME.h5``, or ``NAME.h5.part`` of a run
    killed before its end; ``rundir`` may also be that file) when there is
    one: its every frame with its exact values.  Otherwise from the
    particle files, plain or ``.gz`` (runs of the original SPHysics2D
    too): ``IPART`` (t = 0), the ``PART_nnnn`` and ``EPART``, with ``nb``
    and ``nbf`` from ``INDAT`` (or this port's checkpoint, for a TOML case)
    and the times from the ``DT`` file (8 digits), whose n-th line is that
    of ``PART_n`` and whose last is that of ``EPART``.  Without a ``DT``
    line for every file, or with ``DETPART`` files, whose lines are
    interleaved with theirs, a step's time is its index and the root
    attribute ``time_source`` says so.  The particle files carry no
    ``active`` flag and no step count: those arrays are left out.

    ``out`` defaults to ``rundir/NAME.vtkhdf`` (NAME of the HDF5 file, or
    of the folder).  The file is built under a temporary name and renamed
    when whole; it replaces an earlier conversion, but not the file a run
    wrote itself (which has the derived fields): that is a ValueError, as
    is a folder with nothing to convert, each naming the path.
    """
    src = Path(rundir)
    if src.is_file() and src.name.endswith((".h5", ".h5.part")):
        h5, folder = src, src.parent
    elif src.is_dir():
        folder, h5 = src, _run_hdf5(src)
    elif src.exists():
        raise ValueError(f"{src}: neither a run folder nor a run's HDF5 file")
    else:
        raise ValueError(f"{src}: no such run folder")
    stem = (h5.name.removesuffix(".part").removesuffix(".h5")
            if h5 is not None else folder.resolve().name or "run")
    out = Path(out) if out is not None else folder / f"{stem}{SUFFIX}"
    if _written_by_a_run(out):
        raise ValueError(f"{out}: written by the run itself, with the fields "
                         "a conversion cannot give; give another output path")
    partial = out.with_name(out.name + ".part")
    try:
        if h5 is not None:
            _convert_hdf5(h5, partial)
        else:
            _convert_particle_files(folder, partial)
        os.replace(partial, out)
    except PermissionError as err:
        partial.unlink(missing_ok=True)
        # a read-only run folder (an archive of the original's runs)
        raise PermissionError(f"{out}: cannot be written ({err.strerror}); "
                              "give another output path") from None
    except BaseException:
        partial.unlink(missing_ok=True)
        raise
    return out


def _written_by_a_run(path: Path) -> bool:
    import h5py

    try:
        with h5py.File(path, "r", locking=False) as f:
            return f.attrs.get("source") == "run"
    except OSError:
        return False        # none there, or not an HDF5 file


def _run_hdf5(folder: Path) -> Path | None:
    """The run's HDF5 file in ``folder`` (the finished one before the
    partial one of a killed run), or None; several runs' are an error."""
    for pattern in ("*.h5", "*.h5.part"):
        found = sorted(p for p in folder.glob(pattern) if p.is_file())
        if len(found) == 1:
            return found[0]
        if found:
            raise ValueError(f"{folder}: holds the HDF5 files "
                             + ", ".join(p.name for p in found)
                             + "; give the one to convert")
    return None


def _convert_hdf5(h5: Path, out: Path) -> None:
    import h5py

    with h5py.File(h5, "r", locking=False) as f:
        if "frames" not in f or "kind" not in f:
            raise ValueError(f"{h5}: not the HDF5 file of a run (no frames)")
        kind = np.asarray(f["kind"][:], dtype=np.uint8)
        phase = (np.asarray(f["phase"][:], dtype=np.uint8) if "phase" in f
                 else None)
        names = sorted(f["frames"])
        # a run killed while it wrote a frame leaves it without some arrays
        frames = []
        for name in names:
            g = f["frames"][name]
            if not all(k in g for k in _FRAME_KEYS) or "time" not in g.attrs:
                break
            frames.append(name)
        if not frames:
            raise ValueError(f"{h5}: holds no whole frame to convert")
        arrays = {"velocity": (np.float64, 3), "density": (np.float64, 1),
                  "pressure": (np.float64, 1), "mass": (np.float64, 1),
                  "kind": (np.uint8, 1)}
        if phase is not None:
            arrays["phase"] = (np.uint8, 1)
        arrays["active"] = (np.uint8, 1)
        meta = {"creator": "sphysics2d", "source": f"converted from {h5}",
                "time_source": "the HDF5 frames",
                **{k: f.attrs[k] for k in ("name", "np", "nb", "nbf",
                                           "options") if k in f.attrs}}
        if "stopped" in f.attrs:
            meta["stopped"] = f.attrs["stopped"]
        _create(out, len(kind), arrays, ("time", "dt", "step"), meta)
        for name in frames:
            g = f["frames"][name]
            v = {k: g[k][:] for k in _FRAME_KEYS}
            point = {"velocity": np.column_stack((v["u"], v["w"],
                                                  np.zeros_like(v["u"]))),
                     "density": v["rho"], "pressure": v["p"],
                     "mass": v["mass"], "kind": kind,
                     "active": np.asarray(v["active"], dtype=np.uint8)}
            if phase is not None:
                point["phase"] = phase
            t = float(g.attrs["time"])
            fields = {"time": t, "dt": float(g.attrs.get("dt", np.nan)),
                      "step": float(g.attrs.get("itime", np.nan))}
            label = g.attrs.get("label", name)
            _append(out, t, (v["x"], v["z"]), point, fields, str(label))


def _particle_files(folder: Path) -> tuple[Path | None, list[Path],
                                           Path | None]:
    """IPART, the PART files in order, EPART (a plain file before its .gz)."""
    ipart = epart = None
    parts: dict[int, Path] = {}
    for p in sorted(folder.iterdir()):
        m = _PART.fullmatch(p.name)
        if not m or not p.is_file():
            continue
        if m.group(2) is not None:
            parts.setdefault(int(m.group(2)), p)
        elif m.group(1) == "EPART":
            epart = epart or p
        else:
            ipart = ipart or p
    return ipart, [parts[k] for k in sorted(parts)], epart


def _counts(folder: Path) -> tuple[int, int, np.ndarray | None]:
    """nb, nbf and the phases of the run in ``folder``: INDAT, else this
    port's checkpoint (TOML cases write no INDAT)."""
    from .restart import CHECKPOINT_NAME, read_checkpoint
    from .sphysics_io import read_indat

    for name in ("INDAT", "INDAT.gz"):
        if (folder / name).is_file():
            indat = read_indat(folder / name)
            return int(indat["nb"]), int(indat["nbf"]), None
    if (folder / CHECKPOINT_NAME).is_file():
        ckpt = read_checkpoint(folder / CHECKPOINT_NAME)
        phase = ckpt.init.get("phase")
        return (int(ckpt.meta["nb"]), int(ckpt.meta["nbf"]),
                None if phase is None else np.asarray(phase))
    raise ValueError(f"{folder}: has particle files but no INDAT (nor "
                     f"{CHECKPOINT_NAME}) to tell boundary particles from "
                     "fluid")


def _dt_rows(folder: Path) -> np.ndarray | None:
    from .sphysics_io import read_dt

    for name in ("DT", "DT.gz"):
        if (folder / name).is_file():
            rows = read_dt(folder / name)
            return rows if rows.ndim == 2 and rows.shape[1] >= 4 else None
    return None


def _convert_particle_files(folder: Path, out: Path) -> None:
    from .sphysics_io import read_part_file

    ipart, parts, epart = _particle_files(folder)
    if not parts and epart is None:
        raise ValueError(f"{folder}: nothing to convert: no HDF5 file of a "
                         "run (NAME.h5) and no PART_nnnn or EPART file")
    nb, nbf, phase = _counts(folder)
    files = ([ipart] if ipart else []) + parts + ([epart] if epart else [])
    # the DT line of each file written by the solver (not IPART's)
    rows = _dt_rows(folder)
    detail = any(p.name.startswith("DETPART_") for p in folder.iterdir())
    solver_files = len(parts) + (epart is not None)
    times = dts = None
    if rows is not None and not detail and len(rows) >= solver_files:
        picked = list(rows[:len(parts)]) + ([rows[-1]] if epart else [])
        times = [0.0] * bool(ipart) + [float(r[0]) for r in picked]
        dts = [np.nan] * bool(ipart) + [float(r[3]) for r in picked]
        source = "the DT file (8 digits)"
    else:
        why = ("DETPART files, whose DT lines are mixed with theirs" if detail
               else "no DT line for every particle file")
        source = f"the step's index ({why})"
    first = read_part_file(files[0])
    n = first.shape[0]
    if not 0 <= nbf <= nb <= n:
        raise ValueError(f"{folder}: INDAT gives nb = {nb}, nbf = {nbf}, "
                         f"the particle files {n} particles")
    kind = np.full(n, 2, dtype=np.uint8)
    kind[:nbf] = 0
    kind[nbf:nb] = 1
    arrays = {"velocity": (np.float64, 3), "density": (np.float64, 1),
              "pressure": (np.float64, 1), "mass": (np.float64, 1),
              "kind": (np.uint8, 1)}
    if phase is not None:
        arrays["phase"] = (np.uint8, 1)
    meta = {"creator": "sphysics2d", "source": f"converted from {folder}",
            "time_source": source, "name": folder.resolve().name,
            "np": n, "nb": nb, "nbf": nbf}
    fields = ("time", "dt") if times is not None else ()
    _create(out, n, arrays, fields, meta)
    for k, path in enumerate(files):
        table = first if k == 0 else read_part_file(path)
        if table.shape != (n, 7):
            raise ValueError(f"{path}: {table.shape[0]} rows of "
                             f"{table.shape[1] if table.ndim == 2 else 0} "
                             f"values, expected {n} of 7")
        point = {"velocity": np.column_stack((table[:, 2], table[:, 3],
                                              np.zeros(n))),
                 "density": table[:, 4], "pressure": table[:, 5],
                 "mass": table[:, 6], "kind": kind}
        if phase is not None:
            point["phase"] = phase.astype(np.uint8)
        t = times[k] if times is not None else float(k)
        values = {"time": t, "dt": dts[k]} if times is not None else {}
        label = path.name.split(".gz")[0]
        _append(out, t, (table[:, 0], table[:, 1]), point, values, label)
