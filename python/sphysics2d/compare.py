"""Compare two run folders (ours or the original's) frame by frame.

For every particle file present in both folders (``PART_nnnn``, optionally
gzip-compressed, and ``EPART``) it reports, per column, the largest and the
RMS difference, each also relative to the column's largest magnitude in the
reference.  The ``DT`` lines are compared row by row, and the ``ENERGY``
series as RMS differences relative to the RMS of the reference, after
interpolating ours onto the reference times.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .sphysics_io import read_dt, read_energy, read_part_file

COLUMNS = ("x", "z", "u", "w", "rho", "p", "mass")
ENERGY_COLUMNS = ("KE_fluid", "PE_fluid", "TE_fluid", "KE_boundary",
                  "PE_boundary", "TE_boundary")
_PART = re.compile(r"^(PART_\d{4}|EPART)(\.gz)?$")


@dataclass
class FrameDiff:
    name: str
    max_abs: np.ndarray
    rms: np.ndarray
    scale: np.ndarray

    @property
    def max_rel(self) -> np.ndarray:
        return self.max_abs / np.where(self.scale > 0, self.scale, 1.0)


@dataclass
class Comparison:
    frames: list[FrameDiff] = field(default_factory=list)
    dt_rel: np.ndarray | None = None        # max relative difference per column
    energy_rms_rel: np.ndarray | None = None
    problems: list[str] = field(default_factory=list)

    def worst_frame_rel(self) -> float:
        return max((float(f.max_rel.max()) for f in self.frames), default=0.0)


def _particle_files(folder: Path) -> dict[str, Path]:
    found = {}
    for p in sorted(folder.iterdir()):
        m = _PART.match(p.name)
        if m and m.group(1) not in found:
            found[m.group(1)] = p
    return found


def compare_runs(ours: str | Path, ref: str | Path) -> Comparison:
    """Differences between the outputs in folder ``ours`` and ``ref``."""
    ours, ref = Path(ours), Path(ref)
    for folder in (ours, ref):
        if not folder.is_dir():
            raise FileNotFoundError(f"{folder}: no such run folder")
    result = Comparison()
    a_files, b_files = _particle_files(ours), _particle_files(ref)
    common = [k for k in b_files if k in a_files]
    if not common:
        result.problems.append("no particle file (PART_nnnn, EPART) in both folders")
    for name in common:
        a = read_part_file(a_files[name])
        b = read_part_file(b_files[name])
        if a.shape != b.shape:
            result.problems.append(f"{name}: {a.shape[0]} particles here, "
                                   f"{b.shape[0]} in the reference")
            continue
        d = a - b
        result.frames.append(FrameDiff(
            name, np.abs(d).max(axis=0), np.sqrt((d * d).mean(axis=0)),
            np.abs(b).max(axis=0)))
    if (ours / "DT").exists() and (ref / "DT").exists():
        a, b = read_dt(ours / "DT"), read_dt(ref / "DT")
        n = min(len(a), len(b))
        if len(a) != len(b):
            result.problems.append(f"DT: {len(a)} lines here, {len(b)} in "
                                   "the reference")
        if n:
            scale = np.abs(b[:n]).max(axis=0)
            result.dt_rel = (np.abs(a[:n] - b[:n]).max(axis=0)
                             / np.where(scale > 0, scale, 1.0))
    if (ours / "ENERGY").exists() and (ref / "ENERGY").exists():
        a, b = read_energy(ours / "ENERGY"), read_energy(ref / "ENERGY")
        if len(a) >= 2 and len(b) >= 1:
            t = b[:, 0]
            keep = (t >= a[0, 0]) & (t <= a[-1, 0])
            rel = []
            for col in range(1, 7):
                ai = np.interp(t[keep], a[:, 0], a[:, col])
                bi = b[keep, col]
                norm = np.sqrt(np.mean(bi * bi)) if keep.any() else 0.0
                err = np.sqrt(np.mean((ai - bi) ** 2)) if keep.any() else 0.0
                rel.append(err / norm if norm > 0 else err)
            result.energy_rms_rel = np.array(rel)
    return result


def format_report(c: Comparison) -> str:
    """A fixed-width text report of a comparison."""
    lines = []
    head = "frame       " + "".join(f"{k:>10s}" for k in COLUMNS)
    lines.append("max |difference| relative to the reference's largest |value|")
    lines.append(head)
    for f in c.frames:
        lines.append(f"{f.name:12s}" + "".join(f"{v:10.2e}" for v in f.max_rel))
    lines.append("RMS difference")
    lines.append(head)
    for f in c.frames:
        lines.append(f"{f.name:12s}" + "".join(f"{v:10.2e}" for v in f.rms))
    if c.dt_rel is not None:
        lines.append("DT lines, max relative difference: "
                     + "  ".join(f"{k} {v:.2e}" for k, v in
                                 zip(("time", "dt1", "dt2", "dt_new"), c.dt_rel)))
    if c.energy_rms_rel is not None:
        lines.append("ENERGY, RMS difference relative to the reference's RMS: "
                     + "  ".join(f"{k} {v:.2e}" for k, v in
                                 zip(ENERGY_COLUMNS, c.energy_rms_rel)))
    lines.extend("problem: " + p for p in c.problems)
    return "\n".join(lines)
