"""A run as an :class:`xarray.Dataset`: :func:`load`.

``load(path)`` reads either

* this project's HDF5 run file (:class:`~sphysics2d.io.outputs.Hdf5Writer`:
  ``frames/NNNNNN`` groups, the ``kind`` and ``phase`` datasets, the
  ``energy`` table, the ``options`` and ``parameters`` attributes), given as
  the file or as the run folder holding one ``*.h5``; or
* the files of an original SPHysics2D run folder (or of this port's
  :class:`~sphysics2d.io.outputs.SphysicsWriter`): ``IPART``, ``PART_nnnn``,
  ``EPART`` (plain or ``.gz``), ``DT``, ``ENERGY``, ``INDAT``.

Both give the same layout:

* dimensions ``time`` (frames) and ``particle``;
* per-particle fields over ``(time, particle)``: ``x z u w rho p mass`` and
  whatever else the frames hold (``active``, ...);
* coordinates ``time`` (s), ``label`` (the frame's file: ``PART_0001``, ...),
  ``particle`` (1-based, the row of the PART files), ``kind`` (0 fixed
  boundary, 1 moving boundary, 2 fluid) and, where the run has phases,
  ``phase`` (0 boundary, 1 water, 2 granular);
* the ENERGY series over ``energy_time`` (``KE_fluid PE_fluid TE_fluid
  KE_boundary PE_boundary TE_boundary``) and the DT series over ``dt_time``
  (``dt1 dt2 dt_new``);
* the run's options and case parameters in ``ds.attrs``, scalars as they
  are and nested values as JSON strings.

Every variable and numeric coordinate carries ``units`` and ``description``.
Values are those of the files: float64 of the HDF5 file, the printed 8
digits of a PART file.  xarray is imported only inside :func:`load`.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["load", "FIELD_INFO", "KIND_LEGEND", "PHASE_LEGEND",
           "ENERGY_COLUMNS", "DT_COLUMNS"]

#: Per-particle fields: name -> (units, description).  A field a frame holds
#: that is not listed takes the ``units``/``description`` attributes of its
#: HDF5 dataset when it has them.
FIELD_INFO: dict[str, tuple[str, str]] = {
    "x": ("m", "horizontal position"),
    "z": ("m", "vertical position (z up, gravity in -z)"),
    "u": ("m/s", "horizontal velocity"),
    "w": ("m/s", "vertical velocity"),
    "rho": ("kg/m^3", "density"),
    "p": ("Pa", "pressure"),
    "mass": ("kg/m", "mass per metre of span (V rho in the conservative "
                     "Riemann form, where it evolves)"),
    "active": ("1", "1 while the particle is in the domain, 0 once it has "
                    "left it"),
    "te": ("J/kg", "specific thermal energy"),
    "eta": ("Pa s", "apparent viscosity (granular mu(I) rheology)"),
    "conc": ("1", "solid volume concentration"),
    "p_back": ("Pa", "back (pore water) pressure added to the equation of "
                     "state"),
    "cs": ("m/s", "sound speed"),
    "ax": ("m/s^2", "horizontal acceleration of the particle interactions"),
    "az": ("m/s^2", "vertical acceleration of the particle interactions"),
    "ar": ("kg/m^3/s", "rate of change of density"),
    "dudx": ("1/s", "velocity gradient du/dx"),
    "dudz": ("1/s", "velocity gradient du/dz"),
    "dwdx": ("1/s", "velocity gradient dw/dx"),
    "dwdz": ("1/s", "velocity gradient dw/dz"),
    "vort": ("1/s", "vorticity (y component)"),
}
#: The columns of a PART file, in order.
PART_COLUMNS = ("x", "z", "u", "w", "rho", "p", "mass")
#: Columns of ENERGY after its time: name -> description (units J/m: per
#: metre of span, as the masses).
ENERGY_COLUMNS: dict[str, str] = {
    "KE_fluid": "kinetic energy of the fluid particles",
    "PE_fluid": "potential energy (m g z) of the fluid particles",
    "TE_fluid": "thermal energy of the fluid particles",
    "KE_boundary": "kinetic energy of the boundary particles (0 with "
                   "repulsive boundaries)",
    "PE_boundary": "potential energy of the boundary particles (0 with "
                   "repulsive boundaries)",
    "TE_boundary": "thermal energy of the boundary particles (0 with "
                   "repulsive boundaries)",
}
#: Columns of DT after its time (one line per particle file written).
DT_COLUMNS: dict[str, str] = {
    "dt1": "time step of the force criterion, sqrt(h / |a|max)",
    "dt2": "time step of the sound speed and viscosity criterion",
    "dt_new": "time step taken next, CFL min(dt1, dt2)",
}
#: Particle kinds (rows 1..nbf, nbf+1..nb, nb+1..np of a PART file).
KIND_LEGEND = {0: "fixed boundary", 1: "moving boundary", 2: "fluid"}
#: Phase labels of multi-phase runs (sphysics2d.input.case).
PHASE_LEGEND = {0: "boundary", 1: "water", 2: "granular"}
#: Bodies' state per HDF5 frame: column -> (variable, units, description).
_BODY_COLUMNS = (("body_x_centre", "m", "horizontal position of the body's "
                  "centre"),
                 ("body_z_centre", "m", "vertical position of the body's "
                  "centre"),
                 ("body_u", "m/s", "horizontal velocity of the body"),
                 ("body_w", "m/s", "vertical velocity of the body"),
                 ("body_omega", "rad/s", "rotation rate of the body"))

_PARTICLE_FILE = re.compile(r"^(IPART|EPART|PART_(\d{4,}))(\.gz)?$")
_DETAIL_FILE = re.compile(r"^DETPART_\d{4,}(\.gz)?$")
_LOOKED_FOR = ("an HDF5 run file (*.h5) or the original's particle files "
               "(IPART, PART_nnnn, EPART, plain or .gz)")


def load(path: str | Path, *, format: str | None = None):
    """The run at ``path`` (a run folder or an HDF5 run file) as an
    :class:`xarray.Dataset` (layout in the module doc).

    A folder with one ``*.h5`` file is read from it; without one, from the
    original's files.  ``format="sphysics"`` reads the original's files of a
    folder that also has an HDF5 file, ``format="hdf5"`` insists on the
    HDF5 file.

    Raises
    ------
    ImportError
        xarray is not installed.
    FileNotFoundError
        ``path`` does not exist.
    ValueError
        Nothing at ``path`` can be loaded (the message says what was looked
        for), or its files disagree (particle counts, columns).
    """
    try:
        import xarray as xr
    except ImportError as err:
        raise ImportError("sphysics2d.load needs xarray: pip install xarray "
                          "(or pip install 'sphysics2d[xarray]')") from err
    if format not in (None, "hdf5", "sphysics"):
        raise ValueError(f"format must be None, 'hdf5' or 'sphysics'; got "
                         f"{format!r}")
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such file or folder; load() "
                                f"reads a run folder or an HDF5 run file")
    if path.is_file():
        if format == "sphysics":
            raise ValueError(f"{path}: a file; format='sphysics' reads a run "
                             "folder (give the folder)")
        return _from_hdf5(xr, path)
    h5_files = sorted(path.glob("*.h5"))
    if format != "sphysics":
        if len(h5_files) > 1:
            raise ValueError(f"{path}: {len(h5_files)} HDF5 files ("
                             + ", ".join(p.name for p in h5_files)
                             + "); give the one to load")
        if h5_files:
            return _from_hdf5(xr, h5_files[0])
        if format == "hdf5":
            raise ValueError(f"{path}: no HDF5 run file (*.h5)"
                             + _partial_hint(path))
    return _from_sphysics_folder(xr, path)


def _partial_hint(folder: Path) -> str:
    """A run still going, or killed, has only its ``NAME.h5.part``."""
    partial = sorted(folder.glob("*.h5.part"))
    return (f"; there is {partial[0].name}, the HDF5 file of a run not "
            "finished: give that file to read it" if partial else "")


# --------------------------------------------------------------------------
# attributes
# --------------------------------------------------------------------------

def _attr_value(value: Any):
    """A value an attribute can hold (and netCDF can write): numbers and
    strings as they are, booleans as 0/1, anything else as JSON."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (int, float, str, np.integer, np.floating)):
        return value.item() if isinstance(value, np.generic) else value
    if isinstance(value, np.ndarray):
        value = value.tolist()
    return json.dumps(value, sort_keys=True, default=str)


def _merge_attrs(attrs: dict, items: dict, prefix: str) -> None:
    """Add ``items`` to ``attrs``; a name already there with another value
    is kept under ``prefix + name``."""
    for key, value in items.items():
        value = _attr_value(value)
        if key in attrs and attrs[key] != value:
            key = prefix + key
        attrs[key] = value


def _option_units(names) -> str:
    from ..options import OPTIONS, PHASE_OPTIONS

    table = {**PHASE_OPTIONS, **OPTIONS}
    return json.dumps({k: table[k].unit for k in sorted(names) if k in table})


def _kind_attrs() -> dict:
    return _code_attrs(KIND_LEGEND, "1", "particle kind: " + ", ".join(
        f"{k} {v}" for k, v in KIND_LEGEND.items()))


def _code_attrs(legend: dict, units: str, description: str) -> dict:
    return {"units": units, "description": description,
            "legend": json.dumps({str(k): v for k, v in legend.items()}),
            "flag_values": np.array(sorted(legend), dtype=np.int8),
            "flag_meanings": " ".join(legend[k].replace(" ", "_")
                                      for k in sorted(legend))}


def _field_attrs(name: str, stored: dict | None = None) -> dict:
    stored = stored or {}
    units, description = FIELD_INFO.get(name, (None, None))
    units = _text(stored.get("units", units))
    description = _text(stored.get("description", description))
    if units is None:
        # a field of a newer writer: say so rather than guess its units
        units = "unknown"
        description = description or f"per-particle field {name!r} of the run file"
    return {"units": str(units), "description": str(description)}


# --------------------------------------------------------------------------
# assembling the Dataset
# --------------------------------------------------------------------------

def _dataset(xr, *, npart: int, time, labels, fields: dict, kind, phase,
             energy: np.ndarray, dt: np.ndarray, attrs: dict,
             time_note: str, dt_note: str, extra_vars: dict | None = None,
             extra_coords: dict | None = None):
    coords = {
        "time": ("time", np.asarray(time, dtype=np.float64),
                 {"units": "s", "description": "time of the frame "
                  + time_note}),
        "label": ("time", np.asarray(labels, dtype=str),
                  {"description": "the frame's particle file (PART_nnnn, "
                   "EPART, ...) or its label in the HDF5 run file"}),
        "particle": ("particle", np.arange(1, npart + 1, dtype=np.int64),
                     {"units": "1", "description": "particle number as "
                      "SPHysics numbers them (1-based: the row of the PART "
                      "files)"}),
    }
    if kind is not None:
        coords["kind"] = ("particle", np.asarray(kind, dtype=np.int8),
                          _kind_attrs())
    if phase is not None:
        values, legend, note = phase
        coords["phase"] = ("particle", np.asarray(values, dtype=np.int8),
                           _code_attrs(legend, "1", "phase label: " + ", ".join(
                               f"{k} {v}" for k, v in legend.items()) + note))
    energy = np.asarray(energy, dtype=np.float64).reshape(-1, 7)
    coords["energy_time"] = ("energy_time", energy[:, 0],
                             {"units": "s", "description": "time of the "
                              "ENERGY record"})
    dt = np.asarray(dt, dtype=np.float64).reshape(-1, 4)
    coords["dt_time"] = ("dt_time", dt[:, 0],
                         {"units": "s", "description": "time of the DT record "
                          + dt_note})
    coords.update(extra_coords or {})
    data_vars = {}
    for name, (values, stored) in fields.items():
        data_vars[name] = (("time", "particle"), values,
                           _field_attrs(name, stored))
    for k, (name, text) in enumerate(ENERGY_COLUMNS.items(), start=1):
        data_vars[name] = ("energy_time", energy[:, k],
                           {"units": "J/m", "description": text
                            + ", per metre of span"})
    for k, (name, text) in enumerate(DT_COLUMNS.items(), start=1):
        data_vars[name] = ("dt_time", dt[:, k], {"units": "s",
                                                  "description": text})
    data_vars.update(extra_vars or {})
    return xr.Dataset(data_vars, coords=coords, attrs=attrs)


# --------------------------------------------------------------------------
# HDF5 run files
# --------------------------------------------------------------------------

def _from_hdf5(xr, file: Path):
    import h5py

    if not h5py.is_hdf5(file):
        raise ValueError(f"{file}: not an HDF5 file; load() reads "
                         f"{_LOOKED_FOR} (give the run folder for the "
                         "original's files)")
    with h5py.File(file, "r") as f:
        if "frames" not in f:
            raise ValueError(f"{file}: not an sphysics2d run file: no "
                             "'frames' group (Hdf5Writer writes frames/NNNNNN "
                             "with x z u w rho p mass)")
        frames = f["frames"]
        groups = [frames[k] for k in sorted(frames, key=_frame_number)]
        npart = _particle_count(f, groups, file)
        time = np.array([float(g.attrs["time"]) for g in groups])
        labels = [str(g.attrs.get("label", g.name.rsplit("/", 1)[-1]))
                  for g in groups]
        fields, extra_vars, extra_coords = _hdf5_frame_fields(groups, npart,
                                                             file)
        if groups and all("itime" in g.attrs for g in groups):
            extra_vars["itime"] = ("time", np.array(
                [int(g.attrs["itime"]) for g in groups], dtype=np.int64),
                {"units": "1", "description": "steps taken"})
        options = json.loads(_text(f.attrs.get("options", "{}")))
        parameters = json.loads(_text(f.attrs.get("parameters", "{}")))
        nb = int(f.attrs["nb"]) if "nb" in f.attrs else None
        nbf = int(f.attrs["nbf"]) if "nbf" in f.attrs else None
        if "kind" in f:
            kind = np.asarray(f["kind"])
        elif nb is not None and nbf is not None:
            kind = _kinds(npart, nb, nbf)
        else:
            kind = None
        phase = _hdf5_phase(f, kind, options, parameters)
        for name in f:
            # particle data of the whole run besides kind and phase
            if name not in ("frames", "kind", "phase", "energy"):
                d = f[name]
                if isinstance(d, h5py.Dataset) and d.shape == (npart,):
                    extra_vars[name] = ("particle", np.asarray(d),
                                        _field_attrs(name, dict(d.attrs)))
        energy = (np.asarray(f["energy"], dtype=np.float64) if "energy" in f
                  else np.empty((0, 7)))
        if energy.size and energy.shape[1] != 7:
            raise ValueError(f"{file}: the energy table has {energy.shape[1]} "
                             "columns, 7 expected (time and six energies)")
        # DT has a line per particle file written: the frames but the first
        # (the initial state, or the restart point of a restarted run)
        written = [i for i, g in enumerate(groups)
                   if str(g.attrs.get("label", "")) not in ("initial",
                                                            "restart")]
        dt = np.array([[float(groups[i].attrs.get(k, math.nan))
                        for k in ("time", "dt_1", "dt_2", "dt_new")]
                       for i in written]).reshape(-1, 4)
        attrs = {"source": str(file), "source_format": "hdf5"}
        for key, value in f.attrs.items():
            if key not in ("options", "parameters"):
                attrs[key] = _attr_value(_text(value))
        attrs["options"] = json.dumps(options, sort_keys=True)
        attrs["parameters"] = json.dumps(parameters, sort_keys=True,
                                         default=str)
        attrs["option_units"] = _option_units(options)
        _merge_attrs(attrs, options, "option_")
        _merge_attrs(attrs, parameters, "case_")
    return _dataset(xr, npart=npart, time=time, labels=labels, fields=fields,
                    kind=kind, phase=phase, energy=energy, dt=dt, attrs=attrs,
                    time_note="(the run's clock, float64)",
                    dt_note="(one per frame after the first: the HDF5 file "
                            "holds no DETPART frames)",
                    extra_vars=extra_vars, extra_coords=extra_coords)


def _frame_number(name: str):
    return (0, int(name)) if name.isdigit() else (1, name)


def _text(value):
    return value.decode() if isinstance(value, bytes) else value


def _particle_count(f, groups, file: Path) -> int:
    if "np" in f.attrs:
        return int(f.attrs["np"])
    if "kind" in f:
        return int(f["kind"].shape[0])
    if groups and "x" in groups[0]:
        return int(groups[0]["x"].shape[0])
    raise ValueError(f"{file}: no particle count (attribute np, dataset kind "
                     "or a frame's x)")


def _hdf5_frame_fields(groups, npart: int, file: Path):
    """The frames' datasets stacked over time: per-particle fields, the
    floating bodies' state and anything else of a fixed shape."""
    names: list[str] = list(PART_COLUMNS)
    for g in groups:
        for name in g:
            if name not in names:
                names.append(name)
    fields: dict[str, tuple[np.ndarray, dict]] = {}
    extra_vars: dict = {}
    extra_coords: dict = {}
    nt = len(groups)
    for name in names:
        present = [g[name] for g in groups if name in g]
        if name == "bodies":
            _body_vars(groups, extra_vars, extra_coords)
            continue
        shapes = {d.shape for d in present}
        if len(shapes) > 1:
            raise ValueError(f"{file}: frames hold {name!r} of shapes "
                             f"{sorted(shapes)}")
        shape = shapes.pop() if shapes else (npart,)
        stored = dict(present[0].attrs) if present else {}
        if len(present) == nt:
            values = (np.stack([np.asarray(d) for d in present]) if nt
                      else np.empty((0, *shape)))
        else:
            # a field some frames lack (written by another version): NaN there
            values = np.full((nt, *shape), np.nan)
            for i, g in enumerate(groups):
                if name in g:
                    values[i] = np.asarray(g[name])
        if shape == (npart,):
            fields[name] = (values, stored)
        else:
            dims = ("time",) + tuple(f"{name}_dim{k}" for k in range(len(shape)))
            extra_vars[name] = (dims, values, _field_attrs(name, stored))
    return fields, extra_vars, extra_coords


def _body_vars(groups, extra_vars: dict, extra_coords: dict) -> None:
    """Per-frame rows of the bodies (centre, velocity, rotation rate) as
    variables over (time, body); frames without them hold NaN."""
    rows = [np.asarray(g["bodies"]) if "bodies" in g else None for g in groups]
    nbody = max(r.shape[0] for r in rows if r is not None)
    table = np.full((len(groups), nbody, len(_BODY_COLUMNS)), np.nan)
    for i, r in enumerate(rows):
        if r is not None:
            table[i, :r.shape[0]] = r[:, :len(_BODY_COLUMNS)]
    extra_coords["body"] = ("body", np.arange(1, nbody + 1, dtype=np.int64),
                            {"units": "1", "description": "floating body "
                             "number (1-based, in particle order)"})
    for k, (name, units, text) in enumerate(_BODY_COLUMNS):
        extra_vars[name] = (("time", "body"), table[:, :, k],
                            {"units": units, "description": text})


def _hdf5_phase(f, kind, options: dict, parameters: dict):
    """(labels, legend, note) of the phase coordinate, or None for a run
    without phases.  A single granular phase (the mu(I) viscosity) is
    labelled 2 as figures.read_run labels it."""
    legend = dict(PHASE_LEGEND)
    phases = parameters.get("phases")
    for ph in phases if isinstance(phases, list) else []:
        # the case's phase names (Case.summary) beside the labels
        if isinstance(ph, dict) and "name" in ph:
            label = 1 if ph.get("kind") == "water" else 2
            legend[label] = f"{legend[label]} ({ph['name']})"
    if "phase" in f:
        values = np.asarray(f["phase"])
        for v in np.unique(values):
            legend.setdefault(int(v), f"phase {int(v)}")
        return values, legend, ""
    if kind is not None and int(options.get("viscosity", 0)) == 4:
        return (np.where(np.asarray(kind) == 2, 2, 0), {0: legend[0],
                                                        2: legend[2]},
                " (one granular fluid: the run file has no phase dataset)")
    return None


def _kinds(npart: int, nb: int, nbf: int) -> np.ndarray:
    kind = np.full(npart, 2, dtype=np.int8)
    kind[:nbf] = 0
    kind[nbf:nb] = 1
    return kind


# --------------------------------------------------------------------------
# the original's run folder
# --------------------------------------------------------------------------

def _from_sphysics_folder(xr, folder: Path):
    from .sphysics_io import read_dt, read_energy, read_indat, read_part_file

    found: dict[str, Path] = {}
    for p in sorted(folder.iterdir()):
        m = _PARTICLE_FILE.match(p.name)
        if m and m.group(1) not in found and p.is_file():
            found[m.group(1)] = p      # the plain file before its .gz
    if not found:
        raise ValueError(f"{folder}: nothing to load: no {_LOOKED_FOR}"
                         + _partial_hint(folder))
    parts = sorted(int(k[5:]) for k in found if k.startswith("PART_"))
    names = ((["IPART"] if "IPART" in found else [])
             + [f"PART_{k:04d}" for k in parts]
             + (["EPART"] if "EPART" in found else []))
    indat_path = _existing(folder, "INDAT")
    indat = read_indat(indat_path) if indat_path else None
    dt_path = _existing(folder, "DT")
    dt = read_dt(dt_path) if dt_path else np.empty((0, 4))
    dt = dt.reshape(-1, 4) if dt.size else np.empty((0, 4))
    if dt.size and dt.shape[1] != 4:
        raise ValueError(f"{dt_path}: {dt.shape[1]} columns, 4 expected "
                         "(time dt1 dt2 dt_new)")
    energy_path = _existing(folder, "ENERGY")
    energy = read_energy(energy_path) if energy_path else np.empty((0, 7))
    if energy.size and energy.shape[1] != 7:
        raise ValueError(f"{energy_path}: {energy.shape[1]} columns, 7 "
                         "expected (time and six energies)")
    energy = energy.reshape(-1, 7) if energy.size else np.empty((0, 7))

    tables = []
    for name in names:
        table = read_part_file(found[name])
        if table.ndim != 2 or table.shape[1:] != (7,):
            raise ValueError(f"{found[name]}: {table.shape[1] if table.ndim == 2 else 0} "
                             "columns, 7 expected (x z u w rho p mass)")
        if tables and table.shape[0] != tables[0].shape[0]:
            raise ValueError(f"{found[name]}: {table.shape[0]} particles, "
                             f"{found[names[0]]} has {tables[0].shape[0]}")
        tables.append(table)
    npart = tables[0].shape[0]
    counts = _counts(folder, indat)
    if counts is not None and counts[0] != npart:
        raise ValueError(f"{found[names[0]]}: {npart} particles; "
                         f"{counts[3]} gives np = {counts[0]}")
    times, why = _part_times(folder, names, parts, dt, indat, any(
        _DETAIL_FILE.match(p.name) for p in folder.iterdir()))
    missing = [n for n, t in zip(names, times) if math.isnan(t)]
    if missing:
        warnings.warn(f"{folder}: no time found for {', '.join(missing)} "
                      f"({why}); their time is NaN", stacklevel=3)
    stack = np.stack(tables)
    fields = {col: (stack[:, :, k], {}) for k, col in enumerate(PART_COLUMNS)}
    kind = None
    if counts is not None:
        kind = _kinds(npart, counts[1], counts[2])
    else:
        warnings.warn(f"{folder}: no INDAT or matlabin, so nb and nbf are "
                      "unknown: the dataset has no kind coordinate",
                      stacklevel=3)
    attrs: dict = {"source": str(folder), "source_format": "sphysics",
                   "name": folder.name, "np": npart}
    if counts is not None:
        attrs["nb"], attrs["nbf"] = counts[1], counts[2]
    if indat is not None:
        _merge_attrs(attrs, indat, "indat_")
    return _dataset(xr, npart=npart, time=times, labels=names, fields=fields,
                    kind=kind, phase=None, energy=energy, dt=dt, attrs=attrs,
                    time_note="(IPART 0; PART_nnnn and EPART from their DT "
                              "line, printed as REAL(4))",
                    dt_note="(one per particle file written: PART_nnnn, "
                            "DETPART_nnnn, EPART)")


def _existing(folder: Path, name: str) -> Path | None:
    for candidate in (folder / name, folder / f"{name}.gz"):
        if candidate.is_file():
            return candidate
    return None


def _counts(folder: Path, indat: dict | None):
    """(np, nb, nbf, the file that gave them) from INDAT, else from
    matlabin, else None."""
    if indat is not None:
        return int(indat["np"]), int(indat["nb"]), int(indat["nbf"]), "INDAT"
    path = folder / "matlabin"
    if path.is_file():
        tokens = path.read_text(encoding="ascii", errors="replace").split()
        try:
            # matlabin: np, vlx, vly, vlz, out, nb, nbf
            return int(tokens[0]), int(tokens[5]), int(tokens[6]), "matlabin"
        except (IndexError, ValueError):
            raise ValueError(f"{path}: not np vlx vly vlz out nb nbf") from None
    return None


def _part_times(folder: Path, names, parts, dt: np.ndarray,
                indat: dict | None, has_detail_files: bool):
    """The time of each frame, and why those without one have none.  DT has
    one line per particle file in the order written (PART_nnnn,
    DETPART_nnnn, EPART last).  Without detailed recording PART_k is line k
    and EPART the line after the last PART; with it, the log (sph.out)
    names each PART file with its time, which picks its line."""
    n = len(dt)
    ngrab = max([_restart_ngrab(folder), *parts, 0])
    detail = has_detail_files
    if indat is not None and n:
        t0, t1 = float(indat["t_sta_det"]), float(indat["t_end_det"])
        detail = detail or bool(np.any((dt[:, 0] >= t0) & (dt[:, 0] <= t1)))
    line: dict[str, int] = {}
    why = "DT has no line for them"
    if not detail:
        for k in parts:
            if k <= n:
                line[f"PART_{k:04d}"] = k - 1
        if n > ngrab:
            line["EPART"] = ngrab
    else:
        logged = _logged_part_times(folder)
        why = ("DT interleaves the lines of DETPART files and sph.out "
               + ("does not name these" if logged else "is missing or names "
                  "no PART file"))
        j = 0
        for k in sorted(logged):
            t = logged[k]
            # the first line at the logged time: a DETPART of the same step
            # is written after its PART
            while j < n and not abs(dt[j, 0] - t) <= 2e-7 * abs(t) + 1e-12:
                j += 1
            if j == n:
                break
            line[f"PART_{k:04d}"] = j
            j += 1
        if n:
            line["EPART"] = n - 1
    times = []
    for name in names:
        if name == "IPART":
            times.append(0.0)
        elif name in line:
            times.append(float(dt[line[name], 0]))
        else:
            times.append(math.nan)
    return times, why


def _restart_ngrab(folder: Path) -> int:
    """The output index of the last PART file, from RESTART (0 without)."""
    path = folder / "RESTART"
    if not path.is_file():
        return 0
    from .restart import read_restart_file

    try:
        return read_restart_file(path).ngrab
    except Exception:           # a RESTART that is not a record: no help
        return 0


def _logged_part_times(folder: Path) -> dict[int, float]:
    """PART index -> time from sph.out: the original writes the file name,
    then poute's "time, dt" record; this port "PART_nnnn at t = T s"."""
    path = folder / "sph.out"
    if not path.is_file():
        return {}
    out: dict[int, float] = {}
    pending = None
    for line in path.read_text(encoding="ascii", errors="replace").splitlines():
        text = line.strip()
        m = re.match(r"PART_(\d+) at t = (\S+) s", text)
        if m:
            out[int(m.group(1))] = float(m.group(2))
            continue
        m = re.fullmatch(r"PART_(\d+)", text)
        if m:
            pending = int(m.group(1))
            continue
        m = re.match(r"time, dt\s+(\S+)", text)
        if m and pending is not None:
            try:
                out[pending] = float(m.group(1))
            except ValueError:
                pass
            pending = None
    return out
