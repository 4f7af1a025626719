"""Restarting a run that stopped: exact checkpoints, and the original's restart.

Two ways to continue a run, which differ in what they promise:

* **Checkpoint** (this port's own, exact).  :func:`save_checkpoint` writes one
  ``.npz`` file, atomically (a temporary file in the same folder, fsync'ed,
  then renamed) under a SHA-256 checksum of its arrays and metadata,
  holding every array and counter the core carries from one step to the
  next in double precision (the list is
  ``fortran/io/checkpoint.f90``: particle state, the schemes' history, lagged
  SPS stress and granular viscosity, wall normals, moving objects, lost
  particles, every clock and counter, and where the sweep's pair list was
  made, since the order of each particle's sums follows it), the inputs that built the run and the
  writers' counters.  :func:`restore_checkpoint` puts it back into a new
  Simulation of the same case: the run continues bit for bit, and the
  writers cut their files (``DT``, ``ENERGY``, the HDF5 frames) back to what
  they held at the checkpoint, so that the files end up equal to those of an
  uninterrupted run.  A checkpoint of another case is refused, the mismatch
  named; so is one that is damaged, edited since it was written, of another
  format version, or whose values are not those of a run (NaN, negative
  counters, wrong shapes): :func:`read_checkpoint` checks it whole before
  anything reaches the core.
* **The original's restart** (SPHysics2D ``i_restartRun`` = 1 or 3, and 2
  when a run is launched again): :func:`resume_from_sphysics_output` reads
  the ``RESTART`` record of a run folder (step, time, output index, dt, as
  ``(i8,e16.8,i8,e16.8)``) and the ``PART_nnnn`` it names, as the original's
  reader does: x z u w rho p mass to their 8 printed digits (and single
  precision, as the bridge reads ``IPART``), p and cs from the equation of
  state, thermal energy zero, every particle active, the schemes' history and
  the DBC and Verlet counters reset, the wall normals recomputed, an
  ``ENERGY`` line at the restart time.  The continued run is close to an
  uninterrupted one, not equal.  Where the original's restart loses what its
  files still hold, this one keeps it: the ``ENERGY`` and ``DT`` lines before
  the restart (the original starts ``ENERGY`` over, and ``DT`` too with
  ``i_restartRun = 2``), the ``DETPART`` numbering, the density filter due
  at the restart step (the original skips it), and the paddle's and wedge's
  initial positions (the original takes those of the PART file).  Floating
  bodies are read back from ``Floating_Bodies.RESTART`` as the original
  does (centre, velocity and rotation rate; the offsets of their particles
  from the PART file; the friction state of the last move zero), checked
  to be the case's bodies at the PART file's time.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import inspect
import io
import json
import math
import os
import re
import stat
import tempfile
import zipfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import core
from .sphysics_io import _fsync_folder

#: File name of the checkpoint in a run folder (the CLI writes it there).
CHECKPOINT_NAME = "checkpoint.npz"
FORMAT = "sphysics2d-checkpoint"
#: Format version of the checkpoints written, and the only one read.
VERSION = 2
#: The array holding the SHA-256 of all the others (:func:`_digest`).
CHECKSUM_KEY = "checksum"

#: Options a restored run may change: the end, the output intervals, the
#: guards and the implicit solve's tolerance, iteration limit and SSOR factor
#: (how closely it solves, not what).  Any other difference means another
#: case and is refused.
MAY_DIFFER = frozenset({"tmax", "out", "dtrec_det", "t_sta_det", "t_end_det",
                        "rho_min_ratio", "rho_max_ratio", "max_lost_fraction",
                        "dt_min", "max_energy_growth", "implicit_tol",
                        "implicit_maxit", "implicit_omega"})


#: Where the dataclasses that checkpoints name (``module:qualname``, in the
#: inputs that built the run) are defined now, for the names that
#: checkpoints of this format version hold but that are no longer where they
#: say: a module of the package now at another path, or one type now in
#: another module.  The loader looks a name up here before importing it.
ALIASES = {
    # the only dataclass among Simulation's arguments (its gates)
    "sphysics2d.simulation:GateSpec": "sphysics2d.input.spec:GateSpec",
    **{f"sphysics2d.{old}": f"sphysics2d.{new}" for old, new in (
        ("casefile", "input.casefile"), ("generator", "input.generator"),
        ("sphysics_bridge", "input.sphysics_bridge"), ("case", "input.case"),
        ("scenes", "input.scenes"),
        ("sphysics_io", "io.sphysics_io"), ("outputs", "io.outputs"),
        ("vtkhdf", "io.vtkhdf"), ("restart", "io.restart"),
        ("dataset", "io.dataset"), ("granular_analysis", "analysis.measures"),
        ("compare", "analysis.compare"), ("reports", "analysis.reports"),
        ("plot", "plotting.pictures"), ("figures", "plotting.figures"))},
}


def current_type_name(name: str) -> str:
    """The ``module:qualname`` where the type a checkpoint names as
    ``name`` is defined now (:data:`ALIASES`; ``name`` itself if it has
    not moved)."""
    if name in ALIASES:
        return ALIASES[name]
    module, sep, qualname = name.partition(":")
    return f"{ALIASES.get(module, module)}{sep}{qualname}"


class CheckpointError(ValueError):
    """A checkpoint or restart file that cannot be used for this run."""


# --------------------------------------------------------------------------
# exact checkpoints
# --------------------------------------------------------------------------

def save_checkpoint(sim, path: str | Path) -> Path:
    """Write the exact checkpoint of ``sim`` to ``path`` (see module doc)."""
    arrays: dict[str, np.ndarray] = {}
    for k, name, n, flags in sim._core.checkpoint_entries():
        if n < 0:
            continue              # not used by this run
        values = sim._core.checkpoint_get(k, n)
        if flags & core.CK_INTEGER:
            values = values.astype(np.int64)
        arrays["core/" + name] = values
    init = _encode(sim._init_args, arrays)
    meta = {"format": FORMAT, "version": VERSION, "name": sim.name,
            "np": sim.np, "nb": sim.nb, "nbf": sim.nbf,
            "options": sim.options, "init": init,
            "started": sim._started, "finished": sim.finished,
            "energy_lines": sim._n_energy}
    arrays["meta"] = np.array(json.dumps(meta))
    return save_checkpoint_arrays(path, arrays)


def save_checkpoint_arrays(path: str | Path,
                           arrays: Mapping[str, np.ndarray]) -> Path:
    """Write the arrays of a checkpoint to ``path`` under a new checksum.

    ``arrays`` are those :func:`save_checkpoint` makes, or those
    ``dict(numpy.load(path))`` reads back from a checkpoint, changed on
    purpose (a checksum they carry is replaced).  The file is written
    atomically: a temporary file in the same folder, fsync'ed, then renamed
    over ``path``.
    """
    path = Path(path)
    arrays = {key: np.asarray(value) for key, value in arrays.items()
              if key != CHECKSUM_KEY}
    for key, value in arrays.items():
        if value.dtype.hasobject:
            raise CheckpointError(f"{path}: cannot save {key!r}, an array of "
                                  "Python objects, in a checkpoint")
    arrays[CHECKSUM_KEY] = np.array(_digest(arrays))
    if path.is_dir():
        # os.replace would fail only after the temporary file is written
        raise CheckpointError(f"{path}: is a directory; the checkpoint is "
                              "written as a file of that name (move the "
                              "directory away)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                               dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            np.savez(handle, **arrays)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)
    return path


def _digest(arrays: Mapping[str, np.ndarray]) -> str:
    """SHA-256 over every array but the checksum, in name order: each one's
    name, dtype and shape, then its bytes (C order)."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name == CHECKSUM_KEY:
            continue
        a = np.asarray(arrays[name])
        # the header fixes the length of the bytes that follow it
        h.update(json.dumps([name, a.dtype.str, list(a.shape)]).encode())
        h.update(a.tobytes(order="C"))
    return h.hexdigest()


@dataclasses.dataclass
class Checkpoint:
    """A checkpoint as read: its metadata, the core's entries, the inputs."""

    path: Path
    meta: dict
    entries: dict[str, np.ndarray]
    init: dict

    @property
    def time(self) -> float:
        return float(self.entries["time"][0])

    @property
    def itime(self) -> int:
        return int(self.entries["itime"][0])


def read_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint and check it whole before anything uses it.

    A missing file is a FileNotFoundError; any other fault is a
    :class:`CheckpointError` naming the file and what is wrong with it: not
    a regular file, not a readable ``.npz``, another format or version, a
    checksum that does not match (the file changed since it was written),
    metadata missing or mistyped, entries of the wrong shape or dtype,
    values that are not finite, counters out of range.
    """
    path = Path(path)
    _check_regular_file(path)
    arrays = _read_npz(path)
    meta = _read_meta(path, arrays)
    _check_checksum(path, arrays)
    _check_meta(path, meta)
    for key in arrays:
        if not (key.startswith(("core/", "init/"))
                or key in ("meta", CHECKSUM_KEY)):
            raise CheckpointError(f'{path}: holds an array "{key}" that is '
                                  "not part of a checkpoint")
    entries = {k[5:]: v for k, v in arrays.items() if k.startswith("core/")}
    _check_entries(path, entries, meta)
    init = _decode(meta["init"], arrays, path, "")
    if not isinstance(init, dict) or not all(isinstance(k, str) for k in init):
        raise CheckpointError(f'{path}: metadata "init" is not a mapping of '
                              "argument names to values")
    return Checkpoint(path, meta, entries, init)


def _check_regular_file(path: Path) -> None:
    try:
        st = path.stat()
    except FileNotFoundError:
        raise FileNotFoundError(
            f"{path}: no checkpoint there (a run writes {CHECKPOINT_NAME} "
            "into its output folder at every PART file and where it "
            "stops)") from None
    except OSError as err:
        raise CheckpointError(f"{path}: cannot be read "
                              f"({err.strerror or err})") from None
    if stat.S_ISDIR(st.st_mode):
        raise CheckpointError(f"{path}: is a directory, not a file: not a "
                              "checkpoint (a run writes its checkpoint as a "
                              "file)")
    if not stat.S_ISREG(st.st_mode):
        raise CheckpointError(f"{path}: not a regular file, so not a "
                              "checkpoint")
    if st.st_size == 0:
        raise CheckpointError(f"{path}: empty (0 bytes): not a readable "
                              "sphysics2d checkpoint")


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """Every array of the ``.npz`` file ``path``; whatever zipfile or numpy
    raise on a damaged file becomes a CheckpointError saying what."""
    def unreadable(what: str) -> CheckpointError:
        # one line, whatever the library's message
        return CheckpointError(f"{path}: not a readable sphysics2d checkpoint "
                               f"({' '.join(what.split())})")

    arrays: dict[str, np.ndarray] = {}
    try:
        with open(path, "rb") as handle:
            size = os.fstat(handle.fileno()).st_size
            with zipfile.ZipFile(handle) as archive:
                for info in archive.infolist():
                    name = info.filename
                    key = name[:-4]
                    if not name.endswith(".npy") or key in arrays:
                        raise unreadable(f"member {name!r} is not one array "
                                         "of a .npz file")
                    # refused before reading: zipfile would raise
                    # RuntimeError or zlib's, lzma's, bz2's errors
                    if info.flag_bits & 0x1:
                        raise unreadable(f"member {name!r} is encrypted")
                    if info.compress_type != zipfile.ZIP_STORED:
                        raise unreadable(f"member {name!r} has compression "
                                         f"method {info.compress_type}; a "
                                         "checkpoint's arrays are stored")
                    if max(info.file_size, info.compress_size) > size:
                        raise unreadable(f"member {name!r} claims "
                                         f"{info.file_size} bytes, the file "
                                         f"has {size}")
                    try:
                        arrays[key] = _parse_npy(archive.read(info))
                    except (EOFError, ValueError, NotImplementedError,
                            zipfile.BadZipFile) as err:
                        raise unreadable(f"member {name!r}: {err}") from None
    except CheckpointError:
        raise
    except (OSError, EOFError, ValueError, NotImplementedError,
            zipfile.BadZipFile, zipfile.LargeZipFile) as err:
        raise unreadable(f"{type(err).__name__}: {err}") from None
    return arrays


def _parse_npy(data: bytes) -> np.ndarray:
    """The array of a ``.npy`` file's bytes, after checking that its header
    describes as many bytes as follow it (numpy would allocate first)."""
    fmt = np.lib.format
    buf = io.BytesIO(data)
    version = fmt.read_magic(buf)
    if version == (1, 0):
        shape, _, dtype = fmt.read_array_header_1_0(buf)
    elif version == (2, 0):
        shape, _, dtype = fmt.read_array_header_2_0(buf)
    else:
        raise ValueError(f".npy format version {version}")
    if dtype.hasobject:
        raise ValueError("holds Python objects")
    want = math.prod(shape) * dtype.itemsize
    have = len(data) - buf.tell()
    if have != want:
        raise ValueError(f"its header gives {want} bytes ({dtype} of shape "
                         f"{shape}), {have} follow it")
    buf.seek(0)
    return fmt.read_array(buf, allow_pickle=False)


def _read_meta(path: Path, arrays: Mapping[str, np.ndarray]) -> dict:
    """The metadata, checked to be of this format and version."""
    raw = arrays.get("meta")
    if raw is None:
        raise CheckpointError(f'{path}: not a {FORMAT} file (it has no '
                              'metadata array "meta")')
    if raw.ndim != 0 or raw.dtype.kind != "U":
        raise CheckpointError(f'{path}: metadata "meta" is a {raw.dtype} '
                              f"array of shape {raw.shape}, not a text")
    try:
        meta = json.loads(str(raw))
    except (ValueError, RecursionError) as err:
        raise CheckpointError(f'{path}: metadata "meta" is not JSON '
                              f"({err})") from None
    if not isinstance(meta, dict):
        raise CheckpointError(f'{path}: metadata "meta" is a '
                              f"{type(meta).__name__}, not a mapping")
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not a {FORMAT} file (format "
                              f"{meta.get('format')!r})")
    version = meta.get("version")
    if type(version) is not int:
        raise CheckpointError(f'{path}: metadata "version" = {version!r} is '
                              "not a format version")
    if version != VERSION:
        by = "an older" if version < VERSION else "a newer"
        raise CheckpointError(f"{path}: a checkpoint of format version "
                              f"{version}, written by {by} sphysics2d; this "
                              f"one reads version {VERSION} only (continue "
                              "that run with the version that wrote it, or "
                              "start it again)")
    return meta


def _check_checksum(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    stored = arrays.get(CHECKSUM_KEY)
    if stored is None:
        raise CheckpointError(
            f'{path}: has no checksum (array "{CHECKSUM_KEY}"), which every '
            f"checkpoint of version {VERSION} has: it has been changed or "
            "damaged since it was written")
    text = str(stored) if stored.ndim == 0 and stored.dtype.kind == "U" else ""
    if not re.fullmatch(r"[0-9a-f]{64}", text):
        raise CheckpointError(
            f'{path}: its checksum "{CHECKSUM_KEY}" is not a SHA-256 hex '
            f"digest ({stored.dtype} of shape {stored.shape}): it has been "
            "changed or damaged since it was written")
    if text != _digest(arrays):
        raise CheckpointError(f"{path}: has been changed or damaged since it "
                              "was written (its SHA-256 checksum does not "
                              "match its contents); restart from another copy "
                              "or start the run again")


#: The metadata entries and their JSON types.
_META_TYPES = {"format": str, "version": int, "name": str, "np": int,
               "nb": int, "nbf": int, "options": dict, "init": dict,
               "started": bool, "finished": bool, "energy_lines": int}
_KIND_NAMES = {str: "a text", int: "an integer", dict: "a mapping",
               bool: "true or false"}


def _check_meta(path: Path, meta: Mapping) -> None:
    for key, kind in _META_TYPES.items():
        if key not in meta:
            raise CheckpointError(f'{path}: metadata "{key}" is missing')
        # type(...) is: a bool is not taken for an int, nor 1 for True
        if type(meta[key]) is not kind:
            raise CheckpointError(f'{path}: metadata "{key}" = {meta[key]!r} '
                                  f"is not {_KIND_NAMES[kind]}")
    unknown = sorted(set(meta) - set(_META_TYPES))
    if unknown:
        raise CheckpointError(f"{path}: unknown metadata "
                              + ", ".join(f'"{k}"' for k in unknown))
    n, nb, nbf = meta["np"], meta["nb"], meta["nbf"]
    if not 0 <= nbf <= nb <= n:
        raise CheckpointError(f'{path}: metadata "np" = {n}, "nb" = {nb}, '
                              f'"nbf" = {nbf}: not 0 <= nbf <= nb <= np')
    if meta["energy_lines"] < 0:
        raise CheckpointError(f'{path}: metadata "energy_lines" = '
                              f"{meta['energy_lines']} is negative")
    for key, value in meta["options"].items():
        if type(value) not in (int, float) or value != value:
            raise CheckpointError(f'{path}: metadata "options" gives {key} = '
                                  f"{value!r}, not a number")


#: Entries every run has: one value per particle, or one value.
_PARTICLE_ENTRIES = ("x", "z", "u", "w", "rho", "p", "mass", "te", "cs",
                     "iflag")
_SCALAR_ENTRIES = ("time", "dt", "dt_1", "dt_2", "dt_new", "itime", "ngrab",
                   "ngrab_det", "nstep_dbc", "nstep_verlet", "resume_at",
                   "output_step", "lost_count", "lost_logged", "capped")
#: Those of them that are integers (the core's CK_INTEGER entries).
_INTEGER_ENTRIES = frozenset({"iflag", "itime", "ngrab", "ngrab_det",
                              "nstep_dbc", "nstep_verlet", "resume_at",
                              "output_step", "lost_count", "lost_logged",
                              "capped"})
#: Integer entries the core keeps in 64 bits; the others are 32-bit.
_LONG_ENTRIES = frozenset({"itime", "capped"})
#: Entries a checkpoint may lack: the sweep's pair list (whether it is in use
#: and where it was made).  Without them the restored run makes a new list
#: at its first step, and goes on equal to round-off, not to the bit.
_OPTIONAL_ENTRIES = frozenset({"pair_list_made", "pair_list_at"})


def _check_entries(path: Path, entries: Mapping[str, np.ndarray],
                   meta: Mapping) -> None:
    """Shapes, dtypes, finite values and counters in range, before any value
    reaches the core (a NaN density there ends in a segmentation fault)."""
    def fail(what: str):
        raise CheckpointError(f"{path}: {what}")

    for name, v in entries.items():
        if v.ndim != 1:
            fail(f'"{name}" has shape {v.shape}; a checkpoint entry is a '
                 "list of values")
        if v.dtype == np.float64:
            bad = np.flatnonzero(~np.isfinite(v))
            if bad.size:
                more = f" ({bad.size} values are not)" if bad.size > 1 else ""
                fail(f'"{name}"[{bad[0]}] = {v[bad[0]].item()!r}: not a '
                     f"finite number{more}")
        elif v.dtype == np.int64:
            # they reach the core through doubles, and into 32 bits but for
            # the step counters
            top = 2**53 if name in _LONG_ENTRIES else 2**31
            bad = np.flatnonzero((v < 0) | (v >= top))
            if bad.size:
                i = bad[0]
                fail(f'"{name}"[{i}] = {v[i]}: '
                     + ("negative" if v[i] < 0 else f"more than {top - 1}"))
        else:
            fail(f'"{name}" has dtype {v.dtype}; checkpoint entries are '
                 "float64 or int64")
    for name in _PARTICLE_ENTRIES + _SCALAR_ENTRIES:
        if name not in entries:
            fail(f'"{name}" is missing')
        v = entries[name]
        want = np.dtype(np.int64 if name in _INTEGER_ENTRIES else np.float64)
        if v.dtype != want:
            fail(f'"{name}" has dtype {v.dtype}, not {want}')
        if name in _PARTICLE_ENTRIES and v.size != meta["np"]:
            fail(f'"{name}" has {v.size} values for {meta["np"]} particles '
                 '(metadata "np")')
        if name in _SCALAR_ENTRIES and v.size != 1:
            fail(f'"{name}" has {v.size} values, not one')
    for name in ("iflag", "resume_at", "output_step"):
        bad = np.flatnonzero(entries[name] > 1)
        if bad.size:
            fail(f'"{name}"[{bad[0]}] = {entries[name][bad[0]]}: not 0 or 1')
    value = {name: entries[name][0].item() for name in _SCALAR_ENTRIES}
    for name in ("time", "dt_1", "dt_2", "dt_new"):
        if value[name] < 0:
            fail(f'"{name}" = {value[name]!r} is negative')
    if not value["dt"] > 0:
        fail(f'"dt" = {value["dt"]!r}: the time step must be positive')
    if value["lost_logged"] > value["lost_count"]:
        fail(f'"lost_logged" = {value["lost_logged"]} is more than '
             f'"lost_count" = {value["lost_count"]}')
    lost = entries.get("lost_index")
    if lost is not None and lost.size and lost.max() > meta["np"]:
        fail(f'"lost_index" names particle {lost.max()}; there are '
             f'{meta["np"]}')


def simulation_from_checkpoint(cls, path: str | Path, **overrides):
    """A Simulation rebuilt from the inputs in checkpoint ``path``, then
    restored; ``overrides`` may change the options of :data:`MAY_DIFFER`."""
    ckpt = read_checkpoint(path)
    bad = sorted(set(overrides) - MAY_DIFFER)
    if bad:
        raise CheckpointError(f"{ckpt.path}: a restored run may change only "
                              f"{', '.join(sorted(MAY_DIFFER))}; not "
                              f"{', '.join(bad)}")
    args = dict(ckpt.init)
    params = inspect.signature(cls).parameters
    unknown = sorted(set(args) - set(params))
    missing = sorted(k for k, p in params.items() if k not in args
                     and p.default is p.empty
                     and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD))
    if unknown or missing or not isinstance(args.get("options"), dict):
        raise CheckpointError(
            f'{ckpt.path}: metadata "init" does not fit this build\'s '
            f"{cls.__name__} (unknown: {', '.join(unknown) or 'none'}; "
            f"missing: {', '.join(missing) or 'none'})")
    args["options"] = {**args["options"], **overrides}
    try:
        sim = cls(**args)
    except ValueError as err:
        raise CheckpointError(f'{ckpt.path}: metadata "init" does not build '
                              f"a run: {err}") from err
    restore_checkpoint(sim, ckpt)
    return sim


def restore_checkpoint(sim, ckpt: Checkpoint) -> None:
    """Continue the run of ``ckpt`` in the new Simulation ``sim``."""
    src = ckpt.path
    if sim._started or sim.itime != 0:
        raise CheckpointError(f"{src}: a checkpoint is restored into a new "
                              "Simulation, before it runs")
    meta = ckpt.meta
    sizes = [f"{key} = {meta[key]} in the checkpoint, {getattr(sim, key)} "
             "here" for key in ("np", "nb", "nbf")
             if meta[key] != getattr(sim, key)]
    if sizes:
        raise CheckpointError(f"{src}: written by another case: particle "
                              "counts differ (" + "; ".join(sizes) + ")")
    diffs = _option_differences(meta["options"], sim.options)
    if diffs:
        raise CheckpointError(f"{src}: written by another case: options "
                              "differ (" + "; ".join(diffs) + "); only "
                              + ", ".join(sorted(MAY_DIFFER))
                              + " may change on a restart")
    for key in sorted(set(ckpt.init) | set(sim._init_args)):
        if key in ("options", "name", "generated"):
            continue
        what = _difference(ckpt.init.get(key), sim._init_args.get(key), key)
        if what:
            raise CheckpointError(f"{src}: written by another case: {what}")
    target = {name: (k, n, flags)
              for k, name, n, flags in sim._core.checkpoint_entries()}
    problems = []
    for name, (k, n, flags) in target.items():
        if n >= 0 and name not in ckpt.entries and not (
                name in _OPTIONAL_ENTRIES
                and _OPTIONAL_ENTRIES.isdisjoint(ckpt.entries)):
            problems.append(f'"{name}" is used by this run but not saved')
    for name, values in ckpt.entries.items():
        if name not in target:
            problems.append(f'"{name}" is unknown to this build')
            continue
        k, n, flags = target[name]
        want = np.dtype(np.int64 if flags & core.CK_INTEGER else np.float64)
        if n < 0:
            problems.append(f'"{name}" is saved but this run does not use it')
        elif values.dtype != want:
            problems.append(f'"{name}" holds {values.dtype}, this run {want}')
        elif flags & core.CK_RESIZABLE:
            # the core indexes these by particle once they are not empty
            if values.size not in (0, sim.np):
                problems.append(f'"{name}" has {values.size} values, this run '
                                f"0 or {sim.np}")
        elif values.size != n:
            problems.append(f'"{name}" has {values.size} values, this run {n}')
    ind = ckpt.entries.get("paddle_ind")
    if ind is not None and ind.size == len(sim._paddles):
        # the index of the piston's current frequency, into its table
        for j, (i, pd) in enumerate(zip(ind, sim._paddles)):
            top = max(1, np.size(pd.get("t_start", [0.0])))
            if not 1 <= i <= top:
                problems.append(f'"paddle_ind"[{j}] = {i}: paddle {j + 1} has '
                                f"{top} frequencies")
    if problems:
        raise CheckpointError(f"{src}: does not fit this run (another scheme, "
                              "other physics or another version?): "
                              + "; ".join(problems))
    for name, values in ckpt.entries.items():
        sim._core.checkpoint_put(target[name][0], values)
    sim._sync()
    if not meta["started"]:
        return                       # saved before the first step: a new run
    finished = bool(meta["finished"]) and not sim.time < sim.options.get(
        "tmax", math.inf)
    sim.finished = finished
    sim._n_energy = int(meta["energy_lines"])
    c = sim.clock
    parts, details = int(c["ngrab"]), int(c["ngrab_det"])
    sim._resume = {
        "kind": "checkpoint", "time": sim.time, "itime": sim.itime,
        "dt_lines": parts + details + int(finished),
        "energy_lines": sim._n_energy,
        "h5_frames": 1 + parts + int(finished),
        "energy_line": False,
        "message": (f"Restarted from the checkpoint {src} at step "
                    f"{sim.itime}, t = {sim.time:.8g} s (exact)")}


def _option_differences(saved: Mapping, here: Mapping) -> list[str]:
    out = []
    for key in sorted(set(saved) | set(here)):
        if key in MAY_DIFFER:
            continue
        a, b = saved.get(key), here.get(key)
        if a is None or b is None:
            if a is not b:
                out.append(f"{key} = {a!r} in the checkpoint, {b!r} here"
                           .replace("None", "unset"))
        elif float(a) != float(b):
            out.append(f"{key} = {a!r} in the checkpoint, {b!r} here")
    return out


def _difference(a: Any, b: Any, where: str) -> str | None:
    """What differs between two construction inputs, or None."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        if a.shape != b.shape:
            return f"{where} has shape {a.shape} in the checkpoint, {b.shape} here"
        same = (a == b) | ((a != a) & (b != b)) if a.dtype.kind == "f" else a == b
        if not np.all(same):
            i = int(np.flatnonzero(~np.asarray(same).ravel())[0])
            return (f"{where} differs (first at index {i}: "
                    f"{a.ravel()[i]!r} in the checkpoint, {b.ravel()[i]!r} here)")
        return None
    if dataclasses.is_dataclass(a) and dataclasses.is_dataclass(b):
        if type(a) is not type(b):
            return f"{where}: {type(a).__name__} against {type(b).__name__}"
        for f in dataclasses.fields(a):
            d = _difference(getattr(a, f.name), getattr(b, f.name),
                            f"{where}.{f.name}")
            if d:
                return d
        return None
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for key in sorted(set(a) | set(b), key=str):
            if key not in a or key not in b:
                return f"{where}[{key!r}] is only in the " + (
                    "checkpoint" if key in a else "run here")
            d = _difference(a[key], b[key], f"{where}[{key!r}]")
            if d:
                return d
        return None
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return f"{where} has {len(a)} items in the checkpoint, {len(b)} here"
        for i, (x, y) in enumerate(zip(a, b)):
            d = _difference(x, y, f"{where}[{i}]")
            if d:
                return d
        return None
    if a is None or b is None:
        return None if a is b else (f"{where} is set only in the "
                                    + ("checkpoint" if b is None else "run here"))
    if isinstance(a, (int, float, np.number)) and isinstance(b, (int, float, np.number)):
        if float(a) == float(b) or (a != a and b != b):
            return None
    elif a == b:
        return None
    return f"{where} = {a!r} in the checkpoint, {b!r} here"


def _encode(value: Any, arrays: dict) -> Any:
    """JSON form of a construction input; arrays go to ``arrays``."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, np.ndarray):
        key = f"init/{sum(k.startswith('init/') for k in arrays)}"
        arrays[key] = value
        return {"__array__": key}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        cls = type(value)
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: _encode(getattr(value, f.name), arrays)
                           for f in dataclasses.fields(value)}}
    if isinstance(value, Mapping):
        return {"__dict__": [[_encode(k, arrays), _encode(v, arrays)]
                             for k, v in value.items()]}
    if isinstance(value, (list, tuple)):
        return {"__tuple__" if isinstance(value, tuple) else "__list__":
                [_encode(v, arrays) for v in value]}
    raise CheckpointError(f"cannot save a {type(value).__name__} in a "
                          "checkpoint (extend restart._encode)")


def _decode(value: Any, arrays: Mapping, src: Path, where: str) -> Any:
    """The construction input that :func:`_encode` wrote as ``value``; an
    entry it could not have written is a CheckpointError naming its place
    in the metadata ``init`` (``where``)."""
    def fail(what: str):
        raise CheckpointError(f'{src}: metadata "init"{where}: {what}')

    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, dict) and set(value) == {"__dataclass__", "fields"}:
        return _decode_dataclass(value["__dataclass__"], value["fields"],
                                 arrays, src, where)
    if not (isinstance(value, dict) and len(value) == 1):
        fail(f"{value!r} is not a value a checkpoint holds")
    (tag, body), = value.items()
    if tag == "__array__":
        if not (isinstance(body, str) and body.startswith("init/")
                and body in arrays):
            fail(f"names the array {body!r}, which is not in the file")
        return np.array(arrays[body])
    if tag in ("__tuple__", "__list__", "__dict__") and not isinstance(body,
                                                                        list):
        fail(f"{tag} holds a {type(body).__name__}, not a list")
    if tag == "__tuple__":
        return tuple(_decode(v, arrays, src, f"{where}[{i}]")
                     for i, v in enumerate(body))
    if tag == "__list__":
        return [_decode(v, arrays, src, f"{where}[{i}]")
                for i, v in enumerate(body)]
    if tag == "__dict__":
        out = {}
        for i, item in enumerate(body):
            if not (isinstance(item, list) and len(item) == 2):
                fail(f"item {i} of a mapping is not a [key, value] pair")
            key = _decode(item[0], arrays, src, f"{where} key {i}")
            try:
                hash(key)
            except TypeError:
                fail(f"the key {key!r} of item {i} is not hashable")
            out[key] = _decode(item[1], arrays, src, f"{where}[{key!r}]")
        return out
    fail(f"unknown tag {tag!r}")


def _decode_dataclass(name: Any, fields: Any, arrays: Mapping, src: Path,
                      where: str) -> Any:
    def fail(what: str):
        raise CheckpointError(f'{src}: metadata "init"{where}: {what}')

    package = __name__.split(".")[0]
    module, _, qualname = current_type_name(name).partition(":") \
        if isinstance(name, str) else ("", "", "")
    # public names only: importing a private module such as __main__
    # would run it
    if not (re.fullmatch(rf"{package}(\.[a-z][a-z0-9_]*)*", module)
            and re.fullmatch(r"[A-Za-z]\w*(\.[A-Za-z]\w*)*", qualname)):
        fail(f"names the type {name!r}, not one of {package}'s")
    try:
        cls = importlib.import_module(module)
    except ImportError:
        fail(f"names the type {name!r}, whose module is not in this build")
    for part in qualname.split("."):
        cls = getattr(cls, part, None)
    if not (isinstance(cls, type) and dataclasses.is_dataclass(cls)):
        fail(f"names the type {name!r}, not a dataclass of this build")
    if not isinstance(fields, dict):
        fail(f"the fields of {name} are not a mapping")
    known = {f.name: f for f in dataclasses.fields(cls) if f.init}
    required = {k for k, f in known.items()
                if f.default is dataclasses.MISSING
                and f.default_factory is dataclasses.MISSING}
    unknown, missing = sorted(set(fields) - set(known)), sorted(
        required - set(fields))
    if unknown or missing:
        fail(f"{name} has fields {', '.join(unknown) or 'none'} unknown to "
             f"this build and lacks {', '.join(missing) or 'none'}")
    kwargs = {k: _decode(v, arrays, src, f"{where}.{k}")
              for k, v in fields.items()}
    try:
        return cls(**kwargs)
    except ValueError as err:
        fail(f"not a valid {name}: {err}")


# --------------------------------------------------------------------------
# the original's restart: RESTART and PART_nnnn
# --------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class RestartRecord:
    """The ``RESTART`` file: the state of the last PART file written."""

    itime: int
    time: float
    ngrab: int
    dt: float


def read_restart_file(path: str | Path) -> RestartRecord:
    """Read ``RESTART`` ``(i8,e16.8,i8,e16.8)``: step count, time, output
    index, dt (as the original's reader, or whitespace-separated)."""
    path = Path(path)
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    if not lines:
        raise CheckpointError(f"{path}: empty; a RESTART record is "
                              "(i8,e16.8,i8,e16.8): step, time, output, dt")
    line = lines[0]
    try:
        rec = RestartRecord(int(line[0:8]), float(line[8:24]),
                            int(line[24:32]), float(line[32:48]))
    except ValueError:
        try:
            a, b, c, d = line.split()
            rec = RestartRecord(int(a), float(b), int(c), float(d))
        except ValueError:
            raise CheckpointError(f"{path}: not a RESTART record "
                                  f"(i8,e16.8,i8,e16.8): {line!r}") from None
    if rec.itime < 0 or rec.ngrab < 0 or not rec.dt > 0:
        raise CheckpointError(f"{path}: step {rec.itime}, output {rec.ngrab}, "
                              f"dt {rec.dt}: not the record of a run")
    return rec


def resume_from_sphysics_output(sim, folder: str | Path) -> bool:
    """Restart ``sim`` (new, built from its case) as SPHysics2D does, from
    run folder ``folder`` (see module doc).  Returns False, leaving ``sim``
    as it is, when RESTART records no step yet (the original then starts a
    new run from IPART)."""
    from .sphysics_io import as_printed_e16_8, read_part_file

    folder = Path(folder)
    if sim._started or sim.itime != 0:
        raise CheckpointError("a restart is made on a new Simulation, before "
                              "it runs")
    rpath = folder / "RESTART"
    if not rpath.is_file():
        raise FileNotFoundError(f"{rpath}: no such file; restarting a run "
                                "(i_restartRun = 1 or 3) needs the RESTART "
                                "file and the last PART file that the run "
                                "left in its folder")
    rec = read_restart_file(rpath)
    if rec.itime == 0:
        return False
    part = folder / f"PART_{rec.ngrab:04d}"
    if not part.is_file() and part.with_name(part.name + ".gz").is_file():
        part = part.with_name(part.name + ".gz")
    if not part.is_file():
        raise FileNotFoundError(f"{part}: no such file; {rpath} records "
                                f"step {rec.itime} at output {rec.ngrab}, and "
                                "the restart reads the particles from it")
    table = read_part_file(part)
    if table.ndim != 2 or table.shape != (sim.np, 7):
        raise CheckpointError(f"{part}: {table.shape[0]} particles of "
                              f"{table.shape[1] if table.ndim == 2 else '?'} "
                              f"columns; this case has {sim.np} particles of "
                              "7 (x z u w rho p mass): another case's run?")
    # as the original reads them: x, z REAL*8 in "double" cases
    real8 = int(sim.options.get("position_precision", 2)) == 2
    xz = as_printed_e16_8(table[:, :2], real8=real8)
    table = as_printed_e16_8(table)
    table[:, :2] = xz
    mass0 = np.asarray(sim.mass)
    # Vila's form evolves the masses (V rho, its PART column 7)
    rtol = 1e-2 if int(sim.options.get("riemann", 0)) == 1 else 1e-6
    if not np.allclose(table[:, 6], mass0, rtol=rtol, atol=0.0):
        i = int(np.flatnonzero(~np.isclose(table[:, 6], mass0, rtol=rtol,
                                           atol=0.0))[0])
        raise CheckpointError(f"{part}: particle {i + 1} has mass "
                              f"{table[i, 6]:.8g}, the case gives "
                              f"{mass0[i]:.8g}: another case's run?")
    bodies = (_read_bodies_restart(sim, folder / "Floating_Bodies.RESTART",
                                   part, table, real8)
              if getattr(sim, "_has_bodies", False) else [])
    state, iflag = core.new_state(sim.np)
    for col, key in enumerate(("x", "z", "u", "w", "rho", "p", "mass")):
        state[:, core.FIELDS.index(key)] = table[:, col]
    state[:, core.FIELDS.index("te")] = 0.0     # as the original's reader
    n_dt = _dt_lines_before(folder / "DT", rec)
    ngrab_det = max(0, n_dt - rec.ngrab)
    sim._core.set_state(state, iflag)
    sim._core.restart_from_output(rec.itime, rec.time, rec.ngrab, rec.dt,
                                  ngrab_det)
    for k, body in enumerate(bodies):
        sim._core.set_floating_body(k, body)
    sim._sync()
    n_energy = _energy_lines_before(folder / "ENERGY", rec.time)
    sim._n_energy = n_energy
    sim._resume = {
        "kind": "sphysics", "time": rec.time, "itime": rec.itime,
        "dt_lines": n_dt, "energy_lines": n_energy,
        "h5_frames": 1 + rec.ngrab, "energy_line": True,
        "message": (f"Restarted as SPHysics2D does from {part} and {rpath}: "
                    f"step {rec.itime}, t = {rec.time:.8g} s, dt = "
                    f"{rec.dt:.8g} s (8 printed digits, history reset)")}
    return True


def _read_bodies_restart(sim, path: Path, part: Path, table: np.ndarray,
                         real8: bool) -> list[dict]:
    """The floating bodies of ``sim``'s case as ``path``
    (Floating_Bodies.RESTART) gives them, checked against the case and
    against the particles of ``part`` (``table``, as read): the same bodies
    (particle ranges, masses, inertias, friction), and a state of the same
    time as the PART file (each body particle's velocity U + Omega x r from
    the centre, to the printed digits; its distance from the centre the
    initial one, within 0.1 h)."""
    from .sphysics_io import read_floating_bodies

    if not path.is_file():
        raise FileNotFoundError(
            f"{path}: no such file; restarting a run with floating bodies "
            f"(i_restartRun = 1 or 3) reads their state at {part.name} from "
            "it (or restart from the exact checkpoint: sphysics2d run "
            "--restart)")
    lines: dict = {}
    nbfm, bodies = read_floating_bodies(path, nbf=sim.nbf, nb=sim.nb,
                                        double_centre=real8, lines_of=lines)
    case = sim.bodies
    if nbfm != sim.nbfm or len(bodies) != len(case):
        raise CheckpointError(
            f"{path}:{lines.get('nbfm', 1)}: {len(bodies)} bodies after "
            f"particle {nbfm}; this case has {len(case)} after particle "
            f"{sim.nbfm}: another case's run?")
    for k, (ours, theirs) in enumerate(zip(case, bodies)):
        for key in ("last", "mass", "inertia", "friction"):
            if not math.isclose(theirs[key], ours[key], rel_tol=1e-6,
                                abs_tol=1e-12):
                raise CheckpointError(
                    f"{path}:{lines[k, key]}: body {k + 1} has {key} "
                    f"{theirs[key]:.9g}, the case gives {ours[key]:.9g}: "
                    "another case's run?")
    c = sim.clock
    length = c["xmax_container"] - c["xmin_container"]
    periodic = int(sim.options.get("periodic_x", 0)) == 1
    x0, z0 = np.asarray(sim.x), np.asarray(sim.z)
    h = float(c["h"])
    for k, (ours, b) in enumerate(zip(case, bodies)):
        s = slice(b["first"] - 1, b["last"])
        xr = table[s, 0] - b["x_centre"]
        zr = table[s, 1] - b["z_centre"]
        xr0 = x0[s] - ours["x_centre"]
        if periodic:
            xr = xr - length * np.round(xr / length)
            xr0 = xr0 - length * np.round(xr0 / length)
        # the velocity of a rigid body's particle, as the run sets it
        du = np.hypot(table[s, 2] - (b["u"] + b["omega"] * zr),
                      table[s, 3] - (b["w"] - b["omega"] * xr))
        scale = max(float(np.abs(table[s, 2:4]).max()), abs(b["u"]),
                    abs(b["w"]), abs(b["omega"]) * float(np.hypot(xr, zr).max()))
        if not du.max() <= 1e-5 * scale + 1e-9:
            i = int(np.argmax(du))
            raise CheckpointError(
                f"{path}:{lines[k, 'u']}: body {k + 1} moving at (u, w, omega) "
                f"= ({b['u']:.9g}, {b['w']:.9g}, {b['omega']:.9g}) gives its "
                f"particle {b['first'] + i} a velocity {du[i]:.3g} m/s away "
                f"from the one in {part}: the bodies were written at another "
                "time than the particles (the original writes them at every "
                "particle file, EPART and DETPART included); restart from the "
                "exact checkpoint (sphysics2d run --restart)")
        r = np.hypot(xr, zr)
        r0 = np.hypot(xr0, z0[s] - ours["z_centre"])
        if not np.abs(r - r0).max() <= 0.1 * h:
            i = int(np.argmax(np.abs(r - r0)))
            raise CheckpointError(
                f"{path}:{lines[k, 'x_centre']}: body {k + 1} centred at "
                f"({b['x_centre']:.9g}, {b['z_centre']:.9g}) puts its particle "
                f"{b['first'] + i} of {part} {r[i]:.6g} m from the centre; "
                f"it started {r0[i]:.6g} m from it: the bodies were written "
                "at another time than the particles, or by another case")
    return bodies


def restart_record_step(folder: str | Path) -> int | None:
    """The step a run folder's RESTART records, or None without one."""
    path = Path(folder) / "RESTART"
    return read_restart_file(path).itime if path.is_file() else None


def _dt_lines_before(path: Path, rec: RestartRecord) -> int:
    """DT data lines up to the restart's PART file (the first line at its
    time; times are printed as REAL*4, the RESTART time with 8 digits)."""
    if not path.is_file():
        return 0
    lines = path.read_text().splitlines()[1:]
    tol = 2e-7 * abs(rec.time)
    kept = 0
    for line in lines:
        try:
            t = float(line.split()[0])
        except (ValueError, IndexError):
            break
        if t < rec.time - tol:
            kept += 1
        else:
            if abs(t - rec.time) <= tol:
                kept += 1
            break
    return kept


def _energy_lines_before(path: Path, time: float) -> int:
    """ENERGY lines strictly before the restart time (both printed e16.8)."""
    if not path.is_file():
        return 0
    kept = 0
    for line in path.read_text().splitlines():
        try:
            t = float(line[:16])
        except ValueError:
            break
        if not t < time:
            break
        kept += 1
    return kept
