"""Compare two runs (ours or the original's) at the times both wrote.

A run is a folder of the original's files (``PART_nnnn`` and ``EPART``,
optionally gzip-compressed, ``DT``, ``ENERGY``), a folder holding only our
HDF5 file (``run --format hdf5``), or that ``.h5`` file itself.

Frames are matched by time, not by name: a frame of one run and one of the
other are partners when their times differ by at most a tolerance (by
default the largest time step the runs record, at most a quarter of the
output interval: both runs write an output at the first step past the same
output time).  The time of ``PART_nnnn`` is the n-th ``DT`` line and that
of ``EPART`` the last one (one line per output, as the original writes
them), or the frame's time in the run's HDF5 file.  When a run's times are
unknown (no ``DT`` matching its files) frames are matched by name, and the
report says so.

For each pair it reports, per column, the largest difference relative to
the column's largest magnitude in the reference, and the RMS difference in
the fields' units.  The ``DT`` records of the pairs are compared the same
way, and the ``ENERGY`` series by their RMS difference relative to the
reference's RMS over the time range both runs cover, ours interpolated onto
the reference's times.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from ..io.sphysics_io import read_dt, read_energy, read_part_file

COLUMNS = ("x", "z", "u", "w", "rho", "p", "mass")
UNITS = ("m", "m", "m/s", "m/s", "kg/m^3", "Pa", "kg/m")
DT_COLUMNS = ("time", "dt1", "dt2", "dt_new")
ENERGY_COLUMNS = ("KE_fluid", "PE_fluid", "TE_fluid", "KE_boundary",
                  "PE_boundary", "TE_boundary")
_PART = re.compile(r"^(PART_(\d{4,})|EPART)(\.gz)?$")
_OUTPUT_LABEL = re.compile(r"^(PART_\d{4,}|EPART)$")


@dataclass
class Frame:
    """One output of a run: its name, its time and DT record if known."""

    name: str
    time: float | None
    dt: np.ndarray | None            # time dt1 dt2 dt_new
    load: Callable[[], np.ndarray] = field(repr=False)


@dataclass
class RunOutputs:
    """What a run folder (or HDF5 file) holds, read lazily per frame."""

    path: Path
    source: str                      # how frames and times were found
    frames: list[Frame]
    energy: np.ndarray | None        # ENERGY lines (time + 6 columns)
    times_known: bool

    @property
    def t_range(self) -> tuple[float, float] | None:
        t = [f.time for f in self.frames if f.time is not None]
        return (min(t), max(t)) if t else None


@dataclass
class FrameDiff:
    name: str                        # ours, or "ours/reference" if they differ
    max_abs: np.ndarray
    rms: np.ndarray
    scale: np.ndarray
    time: float | None = None

    @property
    def max_rel(self) -> np.ndarray:
        return self.max_abs / np.where(self.scale > 0, self.scale, 1.0)


@dataclass
class Comparison:
    frames: list[FrameDiff] = field(default_factory=list)
    dt_rel: np.ndarray | None = None        # max relative difference per column
    energy_rms_rel: np.ndarray | None = None
    #: True where the reference's RMS is 0 and the value is absolute
    energy_abs: np.ndarray | None = None
    energy_range: tuple[float, float] | None = None
    energy_lines: int = 0
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    ours: RunOutputs | None = None
    reference: RunOutputs | None = None
    matched_by: str = "time"
    time_tol: float | None = None
    unmatched_ours: list[Frame] = field(default_factory=list)
    unmatched_ref: list[Frame] = field(default_factory=list)

    def worst_frame_rel(self) -> float:
        return max((float(f.max_rel.max()) for f in self.frames), default=0.0)


def _particle_files(folder: Path) -> dict[str, Path]:
    found = {}
    for p in sorted(folder.iterdir()):
        m = _PART.match(p.name)
        if m and m.group(1) not in found:
            found[m.group(1)] = p
    return found


def _h5_frames(path: Path) -> tuple[list[Frame], np.ndarray | None]:
    """The output frames (PART_nnnn, EPART) and energy lines of our HDF5
    file; the initial or restart frame is not an output of the original's
    kind and is left out."""
    import h5py

    def loader(label):
        def load():
            with h5py.File(path, "r") as f:
                g = f["frames"][label]
                return np.column_stack([np.asarray(g[k]) for k in COLUMNS])
        return load

    frames = []
    with h5py.File(path, "r") as f:
        for label in sorted(f["frames"].keys()):
            a = f["frames"][label].attrs
            name = str(a.get("label", ""))
            if not _OUTPUT_LABEL.match(name):
                continue
            dt = np.array([float(a["time"]), float(a["dt_1"]),
                           float(a["dt_2"]), float(a["dt_new"])])
            frames.append(Frame(name, float(a["time"]), dt, loader(label)))
        energy = np.asarray(f["energy"]) if "energy" in f else None
    return frames, energy


def _single_h5(folder: Path) -> Path | None:
    found = sorted(folder.glob("*.h5"))
    return found[0] if len(found) == 1 else None


def read_outputs(path: str | Path) -> RunOutputs:
    """The frames, their times and the energy series of a run.

    A folder's PART/EPART files are preferred to its HDF5 file (they are
    what the original's tools read); their times come from the HDF5 file
    when it lists them, else from DT.
    """
    path = Path(path)
    if path.is_file() and path.suffix == ".h5":
        frames, energy = _h5_frames(path)
        return RunOutputs(path, f"HDF5 file {path.name}", frames, energy, True)
    if not path.is_dir():
        raise FileNotFoundError(f"{path}: no such run folder (nor .h5 file)")
    files = _particle_files(path)
    h5 = _single_h5(path)
    energy = read_energy(path / "ENERGY") if (path / "ENERGY").exists() else None
    if not files:
        if h5 is None:
            n = len(list(path.glob("*.h5")))
            what = f"{n} .h5 files" if n else "no .h5 file"
            raise FileNotFoundError(f"{path}: no PART_nnnn or EPART file and "
                                    f"{what} (a run folder holds one of them)")
        frames, h5_energy = _h5_frames(h5)
        return RunOutputs(path, f"HDF5 file {h5.name}", frames,
                          energy if energy is not None else h5_energy, True)
    by_label = {}
    if h5 is not None:
        h5_list, h5_energy = _h5_frames(h5)
        by_label = {f.name: f for f in h5_list}
        if energy is None:
            energy = h5_energy
    dt = None
    detail = any(path.glob("DETPART_*"))
    if (path / "DT").exists() and not detail:
        # with DETPART files the DT lines of the detailed outputs are
        # interleaved and the n-th line is no longer PART_n's
        dt = read_dt(path / "DT")
        if dt.ndim != 2 or dt.shape[1] < 4:
            dt = None
    numbers = [int(_PART.match(p.name).group(2)) for k, p in files.items()
               if k != "EPART"]
    dt_fits = (dt is not None and len(dt) >= max(numbers, default=0)
               + ("EPART" in files)
               and bool(np.all(np.diff(dt[:, 0]) >= 0)))
    frames = []
    for name, p in files.items():
        t = row = None
        if name in by_label:
            row = by_label[name].dt
        elif dt_fits:
            row = dt[-1] if name == "EPART" else dt[int(name[5:]) - 1]
        if row is not None:
            t = float(row[0])
        frames.append(Frame(name, t, row, lambda p=p: read_part_file(p)))
    known = all(f.time is not None for f in frames)
    if by_label and all(f.name in by_label for f in frames):
        source = f"PART files, times from {h5.name}"
    elif known:
        source = "PART files, times from DT"
    else:
        source = "PART files, times unknown (no DT line for each)"
    return RunOutputs(path, source, frames, energy, known)


def output_interval(frames: list[Frame]) -> float | None:
    t = np.unique([f.time for f in frames if f.time is not None])
    gaps = np.diff(t)
    gaps = gaps[gaps > 0]
    return float(np.median(gaps)) if len(gaps) else None


def default_time_tolerance(a: RunOutputs, b: RunOutputs) -> float:
    """The largest time step either run records (dt_new), at most a quarter
    of the smaller output interval; 1e-6 of the runs' end times without DT."""
    steps = [float(f.dt[3]) for r in (a, b) for f in r.frames
             if f.dt is not None and np.isfinite(f.dt[3])]
    ends = [abs(f.time) for r in (a, b) for f in r.frames if f.time is not None]
    tol = max(steps + [1e-6 * max(ends, default=1.0), 1e-12])
    intervals = [i for i in (output_interval(a.frames),
                             output_interval(b.frames)) if i]
    if intervals:
        tol = min(tol, 0.25 * min(intervals))
    return tol


def match_frames(a: list[Frame], b: list[Frame], tol: float):
    """Pairs (frame of a, frame of b) whose times differ by at most tol: each
    frame of a takes the nearest of b (the one of the same name among those
    within tol, so that a last PART file and EPART of the same time keep
    their names); each frame of b is used once.  Returns the pairs and the
    frames of a and b without partner."""
    pairs, used = [], set()
    for fa in a:
        near = [(abs(fb.time - fa.time), k) for k, fb in enumerate(b)
                if k not in used and abs(fb.time - fa.time) <= tol]
        if not near:
            continue
        same = [k for _, k in near if b[k].name == fa.name]
        k = same[0] if same else min(near)[1]
        used.add(k)
        pairs.append((fa, b[k]))
    paired = {id(fa) for fa, _ in pairs}
    return (pairs, [f for f in a if id(f) not in paired],
            [f for k, f in enumerate(b) if k not in used])


def _energy(c: Comparison, a: np.ndarray | None, b: np.ndarray | None) -> None:
    if a is None or b is None:
        return
    if a.ndim != 2 or b.ndim != 2 or len(a) == 0 or len(b) == 0:
        c.notes.append("ENERGY: empty in " + ("ours" if len(a) == 0
                                              else "the reference"))
        return
    lo, hi = max(a[0, 0], b[0, 0]), min(a[-1, 0], b[-1, 0])
    # ENERGY files print times to 8 digits, the HDF5 file in full: the same
    # instant may differ by that rounding
    eps = 1e-6 * max(abs(lo), abs(hi))
    t = b[:, 0]
    keep = (t >= lo - eps) & (t <= hi + eps)
    if not keep.any():
        c.notes.append(f"ENERGY: no common time range (ours {a[0, 0]:.6g} to "
                       f"{a[-1, 0]:.6g} s, the reference {b[0, 0]:.6g} to "
                       f"{b[-1, 0]:.6g} s); not compared")
        return
    rel, absolute = [], []
    for col in range(1, 7):
        ai = np.interp(t[keep], a[:, 0], a[:, col])
        bi = b[keep, col]
        norm = np.sqrt(np.mean(bi * bi))
        err = np.sqrt(np.mean((ai - bi) ** 2))
        rel.append(err / norm if norm > 0 else err)
        absolute.append(not norm > 0)
    c.energy_rms_rel = np.array(rel)
    c.energy_abs = np.array(absolute)
    c.energy_range = (float(t[keep][0]), float(t[keep][-1]))
    c.energy_lines = int(keep.sum())


def compare_runs(ours: str | Path, ref: str | Path, *,
                 time_tol: float | None = None) -> Comparison:
    """Differences between the outputs of runs ``ours`` and ``ref`` (folders
    or HDF5 files) at the times both wrote; ``time_tol`` (s) overrides the
    default tolerance of :func:`default_time_tolerance`."""
    a, b = read_outputs(ours), read_outputs(ref)
    result = Comparison(ours=a, reference=b)
    if a.times_known and b.times_known:
        tol = time_tol if time_tol is not None else default_time_tolerance(a, b)
        result.time_tol = tol
        # EPART after a PART file of the same time, as they were written
        order = lambda f: (f.time, f.name == "EPART")  # noqa: E731
        pairs, result.unmatched_ours, result.unmatched_ref = match_frames(
            sorted(a.frames, key=order), sorted(b.frames, key=order), tol)
    else:
        result.matched_by = "name"
        names = {f.name: f for f in b.frames}
        pairs = [(f, names[f.name]) for f in a.frames if f.name in names]
        result.unmatched_ours = [f for f in a.frames if f.name not in names]
        mine = {f.name for f in a.frames}
        result.unmatched_ref = [f for f in b.frames if f.name not in mine]
    if not pairs:
        result.problems.append("no frame of ours has a partner in the "
                               "reference" + (" at the same time"
                                              if result.matched_by == "time"
                                              else " of the same name"))
    dt_a, dt_b = [], []
    for fa, fb in pairs:
        label = fa.name if fa.name == fb.name else f"{fa.name}/{fb.name}"
        da, db = fa.load(), fb.load()
        if da.shape != db.shape:
            result.problems.append(f"{label}: {da.shape[0]} particles here, "
                                   f"{db.shape[0]} in the reference")
            continue
        d = da - db
        result.frames.append(FrameDiff(
            label, np.abs(d).max(axis=0), np.sqrt((d * d).mean(axis=0)),
            np.abs(db).max(axis=0), fb.time))
        if fa.dt is not None and fb.dt is not None:
            dt_a.append(fa.dt)
            dt_b.append(fb.dt)
    if dt_a:
        da, db = np.array(dt_a), np.array(dt_b)
        scale = np.abs(db).max(axis=0)
        result.dt_rel = (np.abs(da - db).max(axis=0)
                         / np.where(scale > 0, scale, 1.0))
    _energy(result, a.energy, b.energy)
    return result


def _names(frames: list[Frame], most: int = 6) -> str:
    """'PART_0004 (t = 0.04 s), EPART (t = 0.045 s)', shortened when long."""
    def one(f):
        return f.name + (f" (t = {f.time:.6g} s)" if f.time is not None else "")
    if len(frames) <= most:
        return ", ".join(one(f) for f in frames)
    return (", ".join(one(f) for f in frames[:3]) + f", ... ({len(frames) - 5}"
            " more), " + ", ".join(one(f) for f in frames[-2:]))


def _table(c: Comparison, values) -> list[str]:
    width = max([12] + [len(f.name) + 1 for f in c.frames])
    lines = [f"{'frame':{width}s}{'t (s)':>11s}"
             + "".join(f"{k:>10s}" for k in COLUMNS)]
    for f in c.frames:
        t = f"{f.time:11.5g}" if f.time is not None else f"{'?':>11s}"
        lines.append(f"{f.name:{width}s}{t}"
                     + "".join(f"{v:10.2e}" for v in values(f)))
    return lines


def format_report(c: Comparison) -> str:
    """A short fixed-width text report of a comparison."""
    lines = []
    for who, r in (("ours", c.ours), ("reference", c.reference)):
        if r is not None:
            span = (f", t = {r.t_range[0]:.6g} to {r.t_range[1]:.6g} s"
                    if r.t_range else "")
            lines.append(f"{who + ':':11s}{r.path} ({len(r.frames)} frames, "
                         f"{r.source}{span})")
    n = len(c.frames)
    if c.matched_by == "time":
        span = ""
        if c.frames:
            t = [f.time for f in c.frames]
            span = f", t = {min(t):.6g} to {max(t):.6g} s"
        lines.append(f"compared: {n} frame(s) at the same time (within "
                     f"{c.time_tol:.2g} s){span}")
    else:
        lines.append(f"compared: {n} frame(s) of the same name (the times of "
                     "a run are unknown)")
    if c.unmatched_ours:
        lines.append("  without partner in the reference: "
                     + _names(c.unmatched_ours))
    if c.unmatched_ref:
        lines.append("  without partner in ours: " + _names(c.unmatched_ref))
    if c.frames:
        lines.append("max |difference| relative to the reference's largest "
                     "|value| of the field, per frame (relative)")
        lines.extend(_table(c, lambda f: f.max_rel))
        lines.append("RMS difference, per frame (absolute: "
                     + ", ".join(UNITS) + ")")
        lines.extend(_table(c, lambda f: f.rms))
    if c.dt_rel is not None:
        lines.append("DT at the compared frames, max |difference| relative to "
                     "the reference's largest: "
                     + "  ".join(f"{k} {v:.2e}" for k, v in
                                 zip(DT_COLUMNS, c.dt_rel)))
    if c.energy_rms_rel is not None:
        lo, hi = c.energy_range
        lines.append(f"ENERGY over t = {lo:.6g} to {hi:.6g} s, the range both "
                     f"runs cover ({c.energy_lines} lines of the reference): "
                     "RMS difference relative to the reference's RMS"
                     + ("; abs: absolute, where that RMS is 0"
                        if c.energy_abs.any() else ""))
        lines.append("  " + "  ".join(
            f"{k} {v:.2e}" + (" abs" if absolute else "")
            for k, v, absolute in zip(ENERGY_COLUMNS, c.energy_rms_rel,
                                      c.energy_abs)))
    lines.extend("note: " + p for p in c.notes)
    lines.extend("problem: " + p for p in c.problems)
    return "\n".join(lines)
