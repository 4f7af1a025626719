"""Pictures of one particle state: a live run or a PART file, fluid coloured
by speed, boundaries in grey, as a PNG (``sphysics2d run --picture``,
``sphysics2d plot RUN PART_nnnn``).

A run's figures against references (several frames, profiles, the case's
``[analysis]`` table) are :mod:`.figures`; these need only the particles.
matplotlib is imported only when a picture is made.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def particle_picture(x, z, values, kind, path: str | Path, *,
                     title: str = "", label: str = "speed (m/s)",
                     cmap: str = "viridis") -> Path:
    """Fluid particles coloured by ``values``, boundaries in grey; saves a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, z, values, kind = map(np.asarray, (x, z, values, kind))
    fluid = kind == 2
    span_x = float(np.ptp(x)) or 1.0
    span_z = float(np.ptp(z)) or 1.0
    width = 9.0
    height = max(2.5, min(9.0, width * span_z / span_x + 1.0))
    fig, ax = plt.subplots(figsize=(width, height), dpi=110)
    size = max(0.3, 6000.0 / max(len(x), 1))
    ax.scatter(x[~fluid], z[~fluid], s=size, c="0.45", marker="s",
               linewidths=0, label="boundary")
    sc = ax.scatter(x[fluid], z[fluid], s=size, c=values[fluid], cmap=cmap,
                    linewidths=0)
    fig.colorbar(sc, ax=ax, label=label, shrink=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    ax.set_title(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def picture_of_simulation(sim, path: str | Path) -> Path:
    """The current particles of a Simulation, coloured by speed."""
    speed = np.hypot(sim.u, sim.w)
    return particle_picture(sim.x, sim.z, speed, sim.kind, path,
                            title=f"{sim.name}: t = {sim.time:.3f} s")


def picture_of_part_file(part: str | Path, kind, path: str | Path,
                         title: str = "", *, data=None) -> Path:
    """A PART/EPART file coloured by speed.  ``kind``: each particle's kind
    (0 fixed, 1 moving boundary, 2 fluid), or the number nb of boundary
    particles, which come first; ``data``: the file's rows, if already
    read."""
    from ..io.sphysics_io import read_part_file

    if data is None:
        data = read_part_file(part)
    if np.ndim(kind) == 0:
        nb = int(kind)
        kind = np.full(len(data), 2)
        kind[:nb] = 0
    elif len(kind) != len(data):
        raise ValueError(f"{part}: {len(data)} particles, but {len(kind)} "
                         "kinds were given")
    return particle_picture(data[:, 0], data[:, 1],
                            np.hypot(data[:, 2], data[:, 3]), kind, path,
                            title=title or Path(part).name)


def part_file_kinds(folder: str | Path, n: int) -> tuple[np.ndarray | None, str]:
    """The kind of each of the ``n`` particles of a run folder's PART files
    and where it was found: the nb of INDAT (written for a SPHysics case
    file), else the ``kind`` of the run's HDF5 file (a TOML case writes no
    INDAT), else the nb of its checkpoint.  ``(None, reason)`` when none of
    them describes ``n`` particles."""
    folder = Path(folder)
    tried = []
    if (folder / "INDAT").exists():
        from ..io.sphysics_io import read_indat

        nb = int(read_indat(folder / "INDAT")["nb"])
        if 0 <= nb <= n:
            kind = np.full(n, 2)
            kind[:nb] = 0
            return kind, f"{folder / 'INDAT'} (nb = {nb})"
        tried.append(f"INDAT has nb = {nb}")
    found = sorted(folder.glob("*.h5"))
    if len(found) == 1:
        import h5py

        with h5py.File(found[0], "r") as f:
            kind = np.asarray(f["kind"]) if "kind" in f else None
        if kind is not None and len(kind) == n:
            return kind, str(found[0])
        tried.append(f"{found[0].name} has {0 if kind is None else len(kind)}"
                     " particles")
    from ..io.restart import CHECKPOINT_NAME, CheckpointError, read_checkpoint

    if (folder / CHECKPOINT_NAME).is_file():
        try:
            meta = read_checkpoint(folder / CHECKPOINT_NAME).meta
        except CheckpointError as err:
            tried.append(str(err))
        else:
            if meta["np"] == n and 0 <= meta["nb"] <= n:
                kind = np.full(n, 2)
                kind[:meta["nb"]] = 0
                return kind, f"{folder / CHECKPOINT_NAME} (nb = {meta['nb']})"
            tried.append(f"{CHECKPOINT_NAME} has {meta['np']} particles")
    return None, ("; ".join(tried) + " for " if tried else "no INDAT, HDF5 "
                  "file or checkpoint for ") + f"{n} particles"


def parse_times(text: str) -> list[float]:
    """``--times T1,T2,...``: finite numbers (s), naming any that is not."""
    import math

    out = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        try:
            t = float(item)
        except ValueError:
            raise ValueError(f"--times {text}: {item!r} is not a number "
                             "(give times in s, e.g. --times 0.1,0.5)") from None
        if not math.isfinite(t):
            raise ValueError(f"--times {text}: {item!r} is not a finite time")
        out.append(t)
    if not out:
        raise ValueError(f"--times {text!r}: no time given")
    return out
