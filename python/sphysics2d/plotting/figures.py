"""Figures of granular collapses and movable-bed dam breaks, against their
references (a picture of one particle state is :mod:`.pictures`).

matplotlib is imported inside the functions that draw (with the Agg
backend), so importing this module costs nothing.  The entry point is
:func:`plot_run`, which reads an HDF5 run file of
:class:`~sphysics2d.io.outputs.Hdf5Writer` (``frames/NNNNNN`` groups holding
``x z u w rho p mass`` with a ``time`` attribute, a ``kind`` dataset, and,
when the run had phases, a ``phase`` dataset) and makes:

* particles coloured by phase, by speed and by pressure at the snapshot
  times (the paper's 0.02 ... 0.12 s and the final deposit for the collapse);
* profiles against the references: the collapse's free surface as h/H0
  against x/L0 with the scaling-law runouts, or the dam break's water surface
  and bed against Ritter's solution (the files of ../shared/data/analytic when
  they match, the formula otherwise).

What the run is compared with comes from the case's ``[analysis]`` table,
stored by the writer in the file's ``parameters`` attribute as
``{"analysis": {...}}`` (see :meth:`sphysics2d.input.case.Case.summary`), or passed
as ``case=``.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ..analysis import measures

#: Colours and names of phase labels (0 boundary, 1 water, 2 sediment).
PHASE_STYLE = {0: ("0.45", "boundary"), 1: ("#2b7bba", "water"),
               2: ("#c8953c", "granular")}
#: Ritter profiles beside the repository (../shared/data/analytic).
from ..paths import shared_dir

ANALYTIC_DIR = shared_dir() / "data" / "analytic"


@dataclass
class RunFile:
    """The frames of an HDF5 run file, read on demand."""

    path: Path
    times: np.ndarray
    labels: list[str]
    kind: np.ndarray
    phase: np.ndarray
    parameters: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    name: str = "run"

    def frame(self, i: int) -> dict[str, np.ndarray]:
        """Frame i: arrays x z u w rho p mass (and active), attr time."""
        import h5py

        with h5py.File(self.path, "r") as f:
            g = f["frames"][self.labels[i]]
            out = {k: np.asarray(g[k]) for k in g.keys()}
            out["time"] = float(g.attrs["time"])
        return out

    def nearest(self, t: float) -> int:
        return int(np.argmin(np.abs(self.times - t)))

    @property
    def output_interval(self) -> float | None:
        """The run's interval between frames: its ``out`` option, else the
        median spacing of the frames."""
        out = self.options.get("out")
        if isinstance(out, (int, float)) and out > 0:
            return float(out)
        gaps = np.diff(np.unique(self.times))
        gaps = gaps[gaps > 0]
        return float(np.median(gaps)) if len(gaps) else None


def frames_at(times: np.ndarray, wanted: Sequence[float],
              interval: float | None) -> tuple[list[int], list[float]]:
    """The frames nearest the ``wanted`` times, each only when within half
    an output ``interval`` of it (any distance for a run of one frame).

    Returns the frame indices (each once, in the order asked) and the times
    that have no frame.
    """
    times = np.asarray(times, dtype=float)
    picks, missing = [], []
    if len(times) == 0:
        return picks, list(wanted)
    # a little over half, so that a time half-way between two frames has one
    reach = 0.5 * interval * (1 + 1e-9) if interval else np.inf
    for t in wanted:
        i = int(np.argmin(np.abs(times - t)))
        if abs(times[i] - t) > reach:
            missing.append(t)
        elif i not in picks:
            picks.append(i)
    return picks, missing


def no_frame_text(where, times, missing: Sequence[float],
                  interval: float | None) -> str:
    """What :func:`frames_at` found no frame for, and what the run has."""
    times = np.asarray(times, dtype=float)
    if len(times) == 0:
        have = "it has no frame"
    elif interval:
        have = (f"it has frames from t = {times.min():.6g} to "
                f"{times.max():.6g} s, every {interval:.6g} s")
    else:
        have = f"it has one frame, at t = {times[0]:.6g} s"
    return (f"{where}: no frame within half an output interval of t = "
            + ", ".join(f"{t:g}" for t in missing) + f" s ({have})")


def read_run(path: str | Path) -> RunFile:
    """Open an HDF5 run file, or the only ``*.h5`` file of a run folder."""
    import h5py

    path = Path(path)
    if path.is_dir():
        found = sorted(path.glob("*.h5"))
        if len(found) != 1:
            raise FileNotFoundError(f"{path}: expected one .h5 run file, found "
                                    f"{len(found)}")
        path = found[0]
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such run file")
    with h5py.File(path, "r") as f:
        labels = sorted(f["frames"].keys())
        times = np.array([float(f["frames"][k].attrs["time"]) for k in labels])
        kind = np.asarray(f["kind"])
        phase = np.asarray(f["phase"]) if "phase" in f else None
        params = json.loads(f.attrs.get("parameters", "{}"))
        options = json.loads(f.attrs.get("options", "{}"))
        name = str(f.attrs.get("name", path.stem))
    if phase is None:
        # a run without phases has one fluid: granular with the mu(I)
        # viscosity, water otherwise
        label = 2 if options.get("viscosity") == 4 else 1
        phase = np.where(kind == 2, label, 0).astype(np.int8)
    return RunFile(path=path, times=times, labels=labels, kind=kind,
                   phase=phase, parameters=params, options=options, name=name)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _limits(frames: Sequence[dict], kind: np.ndarray):
    xs = np.concatenate([f["x"] for f in frames])
    zs = np.concatenate([f["z"] for f in frames])
    return (float(xs.min()), float(xs.max())), (float(zs.min()), float(zs.max()))


def particle_snapshots(frames: Sequence[dict], kind, phase, path: str | Path, *,
                       colour_by: str = "phase", title: str = "",
                       xlim=None, zlim=None) -> Path:
    """Panels of particles at several frames, one under the other.

    ``colour_by``: "phase" (boundary, water, granular), "speed" (m/s) or
    "pressure" (Pa, one colour scale for all panels).
    """
    if colour_by not in ("phase", "speed", "pressure"):
        raise ValueError(f"colour_by must be phase, speed or pressure; got "
                         f"{colour_by!r}")
    plt = _plt()
    kind, phase = np.asarray(kind), np.asarray(phase)
    (x0, x1), (z0, z1) = _limits(frames, kind)
    xlim = xlim or (x0, x1)
    zlim = zlim or (z0, z1)
    span = max(xlim[1] - xlim[0], 1e-9)
    ratio = (zlim[1] - zlim[0]) / span
    width = 10.0
    panel = float(np.clip(width * ratio, 0.9, 4.0)) + 0.5
    fig, axes = plt.subplots(len(frames), 1, figsize=(width, panel * len(frames)
                                                      + 0.6),
                             dpi=110, squeeze=False, sharex=True)
    fluid = kind == 2
    n_vis = max(1, int(np.sum((frames[0]["x"] >= xlim[0])
                              & (frames[0]["x"] <= xlim[1]))))
    size = float(np.clip(4000.0 / n_vis * (panel / 2.0) ** 2, 0.2, 12.0))
    if colour_by == "speed":
        vmax = max(float(np.hypot(f["u"], f["w"])[fluid].max()) for f in frames)
        norm = dict(vmin=0.0, vmax=vmax or 1.0)
    elif colour_by == "pressure":
        vmin = min(float(f["p"][fluid].min()) for f in frames)
        vmax = max(float(f["p"][fluid].max()) for f in frames)
        norm = dict(vmin=vmin, vmax=vmax if vmax > vmin else vmin + 1.0)
    sc = None
    for ax, f in zip(axes[:, 0], frames):
        ax.scatter(f["x"][~fluid], f["z"][~fluid], s=size, c="0.45",
                   marker="s", linewidths=0)
        if colour_by == "phase":
            for label in (1, 2):
                m = fluid & (phase == label)
                if m.any():
                    colour, name = PHASE_STYLE[label]
                    ax.scatter(f["x"][m], f["z"][m], s=size, c=colour,
                               linewidths=0, label=name)
        else:
            values = (np.hypot(f["u"], f["w"]) if colour_by == "speed"
                      else f["p"])
            sc = ax.scatter(f["x"][fluid], f["z"][fluid], s=size,
                            c=values[fluid], cmap="viridis", linewidths=0,
                            **norm)
        ax.set_xlim(*xlim)
        ax.set_ylim(*zlim)
        ax.set_aspect("equal")
        ax.set_ylabel("z (m)")
        ax.text(0.01, 0.92, f"t = {f['time']:.3f} s", transform=ax.transAxes,
                va="top", fontsize=9)
    axes[-1, 0].set_xlabel("x (m)")
    if colour_by == "phase":
        handles, labels = axes[0, 0].get_legend_handles_labels()
        if handles:
            axes[0, 0].legend(loc="upper right", fontsize=8, markerscale=3)
    elif sc is not None:
        fig.colorbar(sc, ax=axes[:, 0].tolist(), shrink=0.8,
                     label="speed (m/s)" if colour_by == "speed"
                     else "pressure (Pa)")
    if title:
        fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def collapse_profiles(frames: Sequence[dict], kind, phase, analysis: dict,
                      path: str | Path, *, dx: float | None = None) -> Path:
    """Free surface h/H0 against (x - x0)/L0 at each frame, with the
    scaling-law runouts L_inf/L0 (Lube, Lajeunesse, mu(I) continuum) and the
    plateau h = H0."""
    plt = _plt()
    L0, H0 = float(analysis["length"]), float(analysis["height"])
    xc, zf = float(analysis.get("x_origin", 0.0)), float(analysis.get("z_floor", 0.0))
    kind, phase = np.asarray(kind), np.asarray(phase)
    grains = (kind == 2) & (phase != 1)
    dx = dx or L0 / 40.0
    fig, ax = plt.subplots(figsize=(8, 3.6), dpi=110)
    cmap = plt.get_cmap("viridis")
    for k, f in enumerate(frames):
        lo = float(f["x"][grains].min()) - dx
        hi = float(f["x"][grains].max()) + dx
        edges = measures.bin_edges(lo, hi, 2 * dx)
        c, h = measures.surface_profile(f["x"], f["z"], grains, edges=edges,
                                  max_gap=2.0 * dx, top_offset=0.5 * dx)
        ax.plot((c - xc) / L0, (h - zf) / H0, color=cmap(k / max(1, len(frames) - 1)),
                label=f"t = {f['time']:.3f} s")
    for law, style in (("lube2005", ":"), ("lajeunesse2005", "--"),
                       ("mu_i_continuum", "-.")):
        r = measures.collapse_runout_scaling(L0, H0, law) / L0
        for sgn in ((-1, 1) if analysis.get("released", "both") == "both" else (1,)):
            ax.axvline(sgn * r, color="k", ls=style, lw=0.8,
                       label=f"L_inf, {law}" if sgn > 0 else None)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("(x - x0) / L0")
    ax.set_ylabel("h / H0")
    ax.set_ylim(0, 1.15)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _ritter(t: float, h0: float, g: float, x: np.ndarray,
            analytic_dir: Path | None) -> tuple[np.ndarray, np.ndarray, str]:
    """Ritter's depth at time t: the stored file when it matches, else the
    formula."""
    if analytic_dir is not None and abs(h0 - 0.35) < 1e-9:
        f = analytic_dir / f"ritter_h0_0.35_t{t:.2f}.csv"
        if f.is_file() and abs(round(t, 2) - t) < 1e-9:
            data = measures.read_ritter_csv(f)
            return data["x_m"], data["h_m"], f.name
    return x, measures.ritter_depth(x, t, h0, g), "formula"


def dambreak_profiles(frames: Sequence[dict], kind, phase, analysis: dict,
                      path: str | Path, *, dx: float, gravity: float = 9.81,
                      analytic_dir: Path | None = ANALYTIC_DIR) -> Path:
    """Water surface (and bed top) at each frame against Ritter's dry-bed
    solution on the initial bed."""
    plt = _plt()
    kind, phase = np.asarray(kind), np.asarray(phase)
    water = (kind == 2) & (phase == 1)
    sediment = (kind == 2) & (phase == 2)
    if not water.any():  # a single-phase run: every fluid particle is water
        water = kind == 2
    xg = float(analysis.get("x_origin", 0.0))
    zf = float(analysis.get("z_floor", 0.0))
    h0 = float(analysis["height"])
    zb = float(analysis.get("bed_height", 0.0))
    fig, axes = plt.subplots(len(frames), 1, figsize=(9, 2.4 * len(frames) + 0.5),
                             dpi=110, squeeze=False, sharex=True)
    fluid_x = np.concatenate([f["x"][kind == 2] for f in frames])
    edges = measures.bin_edges(float(fluid_x.min()), float(fluid_x.max()) + 1e-9,
                         2 * dx)
    for ax, f in zip(axes[:, 0], frames):
        c, s = measures.surface_profile(f["x"], f["z"], water | sediment, edges=edges,
                                  max_gap=2.5 * dx, top_offset=0.5 * dx)
        ax.plot(c, s - zf, color=PHASE_STYLE[1][0], label="free surface")
        if sediment.any():
            cb, b = measures.surface_profile(f["x"], f["z"], sediment, edges=edges,
                                       max_gap=2.5 * dx, top_offset=0.5 * dx)
            ax.plot(cb, b - zf, color=PHASE_STYLE[2][0], label="bed")
        xr, hr, src = _ritter(f["time"], h0, gravity,
                              np.linspace(c.min() - xg, c.max() - xg, 600),
                              analytic_dir)
        ax.plot(np.asarray(xr) + xg, np.asarray(hr) + zb - zf, "k--", lw=0.9,
                label=f"Ritter ({src})")
        ax.text(0.01, 0.9, f"t = {f['time']:.3f} s", transform=ax.transAxes,
                va="top", fontsize=9)
        ax.set_xlim(edges[0], edges[-1])
        ax.set_ylabel("z (m)")
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("x (m)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def _analysis_of(run: RunFile, case: Any) -> dict:
    if case is not None:
        if isinstance(case, (str, Path)):
            from ..input.case import load_case

            case = load_case(case)
        return case.summary()["analysis"]
    return dict(run.parameters.get("analysis", {}))


def plot_run(run: str | Path, out_dir: str | Path, *,
             times: Sequence[float] | None = None, case: Any = None) -> list[Path]:
    """All figures of a run file (or a run folder with one ``.h5`` file).

    Parameters
    ----------
    run : path
        HDF5 file of :class:`~sphysics2d.io.outputs.Hdf5Writer`, or its folder.
    out_dir : path
        Where the PNG files go (created).
    times : sequence of float, optional
        Snapshot times: the frame nearest each is drawn when it lies within
        half an output interval (:func:`frames_at`); the times without one
        are named in a warning, and a ValueError says so when none is left.
        By default the case's ``[analysis] times`` (those past the run's end
        are left out), else six frames spread over the run.  The last frame
        is always added (the final deposit).
    case : Case or path, optional
        The case, when the file's parameters do not hold its ``analysis``.

    Returns
    -------
    list of Path
        The figures written.
    """
    r = read_run(run)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    analysis = _analysis_of(r, case)
    scene = analysis.get("scene", "none")
    if times is None:
        times = analysis.get("times") or list(np.linspace(r.times[0], r.times[-1], 6))
        picks = []
        for t in times:
            if t > r.times[-1] + 1e-9:
                continue
            i = r.nearest(t)
            if i not in picks:
                picks.append(i)
    else:
        picks, missing = frames_at(r.times, times, r.output_interval)
        if missing:
            text = no_frame_text(r.path, r.times, missing, r.output_interval)
            if not picks:
                raise ValueError(text)
            warnings.warn(text, stacklevel=2)
    last = len(r.times) - 1
    if last not in picks:
        picks.append(last)
    frames = [r.frame(i) for i in picks]
    dx = analysis.get("dx") or r.parameters.get("dx")
    if dx is None and "h" in r.options:
        dx = float(r.options["h"]) / 1.3
    dx = float(dx) if dx else None
    paths = []
    xlim = zlim = None
    if scene == "granular_collapse" and analysis.get("length"):
        L0, H0 = float(analysis["length"]), float(analysis["height"])
        x0 = float(analysis.get("x_origin", 0.0))
        reach = 1.2 * measures.collapse_runout_scaling(L0, H0, "mu_i_continuum")
        xlim = (x0 - reach if analysis.get("released", "both") == "both"
                else x0 - 0.1 * L0, x0 + reach)
        zlim = (float(analysis.get("z_floor", 0.0)) - 0.1 * H0,
                float(analysis.get("z_floor", 0.0)) + 1.3 * H0)
    for colour in ("phase", "speed", "pressure"):
        paths.append(particle_snapshots(
            frames, r.kind, r.phase, out / f"{r.name}_{colour}.png",
            colour_by=colour, title=f"{r.name}: particles by {colour}",
            xlim=xlim, zlim=zlim))
    if scene == "granular_collapse" and analysis.get("length"):
        paths.append(collapse_profiles(frames, r.kind, r.phase, analysis,
                                       out / f"{r.name}_profiles.png", dx=dx))
    elif scene == "dam_break" and analysis.get("height") and dx:
        paths.append(dambreak_profiles(frames, r.kind, r.phase, analysis,
                                       out / f"{r.name}_profiles.png", dx=dx,
                                       gravity=float(r.options.get("gravity", 9.81))))
    return paths
