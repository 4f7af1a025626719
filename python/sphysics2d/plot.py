"""Pictures of particles (matplotlib is imported only when a picture is made)."""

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


def picture_of_part_file(part: str | Path, nb: int, path: str | Path,
                         title: str = "") -> Path:
    """A PART/EPART file (first nb rows boundary), coloured by speed."""
    from .sphysics_io import read_part_file

    data = read_part_file(part)
    kind = np.full(len(data), 2)
    kind[:nb] = 0
    return particle_picture(data[:, 0], data[:, 1],
                            np.hypot(data[:, 2], data[:, 3]), kind, path,
                            title=title or Path(part).name)
