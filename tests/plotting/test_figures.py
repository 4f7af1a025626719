"""The figures of a run file: a synthetic two-phase dam break in the
Hdf5Writer layout, drawn by plot_run."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sphysics2d.input.case import cell_centres

DX = 0.01


def block(x0, x1, z0, z1, dx=DX):
    p = cell_centres(x0, x1, z0, z1, dx)
    return p[:, 0], p[:, 1]


def test_figures_of_a_synthetic_dam_break_run(tmp_path):
    """A hand-made two-phase run file in the Hdf5Writer layout -> plot_run."""
    h5py = pytest.importorskip("h5py")
    pytest.importorskip("matplotlib")
    from sphysics2d.plotting.figures import plot_run, read_run

    dx = 0.02
    xb, zb = block(-1.0, 1.0, -0.06, 0.0, dx)
    xs, zs = block(-1.0, 1.0, 0.0, 0.12, dx)
    xw, zw = block(-1.0, 0.0, 0.12, 0.47, dx)
    x = np.r_[xb, xs, xw]
    z0 = np.r_[zb, zs, zw]
    n, nb = len(x), len(xb)
    kind = np.r_[np.zeros(nb, np.int8), np.full(n - nb, 2, np.int8)]
    phase = np.r_[np.zeros(nb, np.int8), np.full(len(xs), 2, np.int8),
                  np.full(len(xw), 1, np.int8)]
    path = tmp_path / "run.h5"
    analysis = {"scene": "dam_break", "x_origin": 0.0, "z_floor": 0.0,
                "length": 1.0, "height": 0.35, "bed_height": 0.12,
                "times": [0.25, 0.5]}
    with h5py.File(path, "w") as f:
        f.attrs["name"] = "synthetic"
        f.attrs["options"] = json.dumps({"h": 1.3 * dx, "gravity": 9.81})
        f.attrs["parameters"] = json.dumps({"analysis": analysis, "dx": dx})
        f.create_dataset("kind", data=kind)
        f.create_dataset("phase", data=phase)
        frames = f.create_group("frames")
        for k, t in enumerate((0.0, 0.25, 0.5)):
            g = frames.create_group(f"{k:06d}")
            g.attrs["time"] = t
            # water slumps along Ritter's profile (crudely: sheared forward)
            z = z0.copy()
            water = phase == 1
            x_t = x.copy()
            x_t[water] += t * (z0[water] - 0.12) * 4.0
            for key, v in (("x", x_t), ("z", z), ("u", np.full(n, t)),
                           ("w", np.zeros(n)), ("rho", np.full(n, 1000.0)),
                           ("p", 1000 * 9.81 * (0.47 - z)),
                           ("mass", np.full(n, 0.4))):
                g.create_dataset(key, data=v)
    run = read_run(path)
    assert list(run.times) == [0.0, 0.25, 0.5]
    assert (run.phase == phase).all()
    paths = plot_run(path, tmp_path / "figs")
    assert [p.name for p in paths] == ["synthetic_phase.png", "synthetic_speed.png",
                                      "synthetic_pressure.png",
                                      "synthetic_profiles.png"]
    assert all(p.stat().st_size > 1000 for p in paths)
    with pytest.raises(FileNotFoundError):
        read_run(tmp_path / "nothing.h5")
