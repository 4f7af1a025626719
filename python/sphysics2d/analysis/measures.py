"""Measurements of particle states: dam-break fronts, granular collapses,
dam breaks over movable beds.

All functions take plain arrays of particle positions (and masks that say
which particles count), so they work alike on a live
:class:`~sphysics2d.simulation.Simulation`, on frames of an HDF5 run file and
on hand-made particle sets.  Lengths are in metres; profiles are sampled on
bins of x.

* :func:`surface_profile`: the upper envelope of a set of particles (free
  surface of the fluid, or with the sediment mask the top of the bed);
  ``max_gap`` stops at the first hole in a column, so splashes and
  suspended grains do not count.
* :func:`runout`, :func:`deposit_height`: the collapse's runout and height.
* :func:`erosion_deposition`: eroded and deposited areas between two bed
  profiles.
* :func:`surge_front`: the farthest fluid particle (the dam-break front
  of the comparisons with the original).
* :func:`front_position`, :func:`negative_wave_position`: the surge front
  and the upstream-travelling negative wave of a dam break.
* :func:`phase_totals`, :func:`conservation_error`: mass and volume per phase.
* References: :func:`ritter_depth`, :func:`read_ritter_csv`,
  :func:`collapse_runout_scaling`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: The coefficient lambda1 of Delta L / L0 = lambda1 a (a below a0) and
#: lambda2 of lambda2 a^(2/3) above, with a0, from
#: ../shared/data/granular_collapse/README.md.
RUNOUT_LAWS = {
    "lube2005": (1.2, 1.9, 2.3),
    "lajeunesse2005": (1.8, 2.3, 3.0),
    "mu_i_continuum": (2.2, None, None),
}


def _mask(n: int, mask) -> np.ndarray:
    """A boolean copy of ``mask`` (all True if None): the callers narrow it
    in place, which must not change the caller's array."""
    if mask is None:
        return np.ones(n, dtype=bool)
    mask = np.array(mask, dtype=bool)
    if mask.shape != (n,):
        raise ValueError(f"mask has shape {mask.shape}, expected ({n},)")
    return mask


def bin_edges(x0: float, x1: float, width: float) -> np.ndarray:
    """Edges of bins of ``width`` covering [x0, x1] (the last may be short)."""
    if not (x1 > x0 and width > 0):
        raise ValueError(f"need x1 > x0 and width > 0; got {x0}, {x1}, {width}")
    n = max(1, math.ceil((x1 - x0) / width - 1e-9))
    return np.minimum(x0 + width * np.arange(n + 1), x1)


def surface_profile(x, z, mask=None, *, edges=None, width: float | None = None,
                    max_gap: float | None = None,
                    top_offset: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The upper envelope z_s(x) of the selected particles on bins of x.

    Parameters
    ----------
    x, z : array_like
        Particle positions.
    mask : array_like of bool, optional
        Particles that count (default all).
    edges : array_like, optional
        Bin edges; or ``width`` to cover the selected particles with bins
        of that width.
    max_gap : float, optional
        In each bin, follow the particles up from the lowest and stop at the
        first vertical gap larger than this (1.5 to 2 spacings is a good
        choice): the top of the connected column, not of a splash above it.
    top_offset : float
        Added to the highest particle centre (dx/2 gives the top of its
        cell, the surface of a block at rest).

    Returns
    -------
    centres, heights : ndarray
        Bin centres and the envelope; NaN where a bin holds no particle.
    """
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    sel = _mask(len(x), mask)
    xs, zs = x[sel], z[sel]
    if edges is None:
        if width is None:
            raise ValueError("give edges or width")
        if len(xs) == 0:
            return np.zeros(0), np.zeros(0)
        lo, hi = float(xs.min()), float(xs.max())
        edges = bin_edges(lo, hi + 1e-9 * max(1.0, abs(hi)), width)
    edges = np.asarray(edges, dtype=float)
    centres = 0.5 * (edges[1:] + edges[:-1])
    heights = np.full(len(centres), np.nan)
    idx = np.searchsorted(edges, xs, side="right") - 1
    # a particle on the last edge belongs to the last bin
    idx[xs == edges[-1]] = len(centres) - 1
    inside = (idx >= 0) & (idx < len(centres))
    idx, zs = idx[inside], zs[inside]
    order = np.lexsort((zs, idx))
    idx, zs = idx[order], zs[order]
    starts = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]])
    ends = np.r_[starts[1:], len(idx)]
    for s, e in zip(starts, ends):
        col = zs[s:e]
        if max_gap is not None and len(col) > 1:
            gaps = np.flatnonzero(np.diff(col) > max_gap)
            top = col[gaps[0]] if len(gaps) else col[-1]
        else:
            top = col[-1]
        heights[idx[s]] = top + top_offset
    return centres, heights


def runout(x, z, mask=None, *, x_centre: float = 0.0, z_floor: float = 0.0,
           min_height: float = 0.0, side: str = "both",
           max_gap: float | None = None) -> float:
    """Largest distance ``|x - x_centre|`` of the selected particles that lie
    more than ``min_height`` above the floor.

    ``min_height`` (a fraction of a spacing up to one spacing) leaves out
    single grains rolling ahead on the floor.  ``max_gap``: the deposit ends
    at the first gap along ``|x - x_centre|`` wider than this (a few grains
    thrown ahead of the front, detached from it, do not count); None: no
    such cut.  ``side`` = "right" or "left" measures one side only; "both"
    gives the larger (a symmetric release should give both the same: see
    :func:`runout_sides`).
    """
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    sel = _mask(len(x), mask) & (z - z_floor > min_height)
    d = x[sel] - x_centre
    if side == "both":
        both = [runout(x, z, mask, x_centre=x_centre, z_floor=z_floor,
                       min_height=min_height, side=s, max_gap=max_gap)
                for s in ("left", "right")]
        return float("nan") if np.isnan(both).all() else float(np.nanmax(both))
    if side == "right":
        d = d[d >= 0]
    elif side == "left":
        d = -d[d <= 0]
    else:
        raise ValueError(f"side must be 'both', 'left' or 'right'; got {side!r}")
    if not len(d):
        return float("nan")
    if max_gap is None:
        return float(d.max())
    d = np.sort(d)
    gaps = np.nonzero(np.diff(d) > max_gap)[0]
    return float(d[gaps[0]] if len(gaps) else d[-1])


def runout_sides(x, z, mask=None, **kw) -> tuple[float, float]:
    """Runouts to the left and to the right (see :func:`runout`)."""
    return (runout(x, z, mask, side="left", **kw),
            runout(x, z, mask, side="right", **kw))


def deposit_height(x, z, mask=None, *, x_centre: float = 0.0,
                   z_floor: float = 0.0, half_width: float | None = None,
                   top_offset: float = 0.0) -> float:
    """Height above the floor of the highest selected particle within
    ``half_width`` of the centre (everywhere by default), plus
    ``top_offset`` (dx/2 for the top of its cell)."""
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    sel = _mask(len(x), mask)
    if half_width is not None:
        sel &= np.abs(x - x_centre) <= half_width
    if not sel.any():
        return float("nan")
    return float(z[sel].max() - z_floor + top_offset)


def erosion_deposition(edges, bed_initial, bed_now) -> tuple[float, float]:
    """Eroded and deposited areas (m^2 per metre of width) between two bed
    profiles on the same bins.

    Bins where either profile is NaN are left out.  The eroded area sums
    ``max(0, initial - now)`` times the bin width, the deposited one
    ``max(0, now - initial)``; for a closed system of sediment at constant
    packing they are equal.
    """
    edges = np.asarray(edges, dtype=float)
    b0 = np.asarray(bed_initial, dtype=float)
    b1 = np.asarray(bed_now, dtype=float)
    if not (b0.shape == b1.shape == (len(edges) - 1,)):
        raise ValueError(f"profiles of shape {b0.shape}, {b1.shape} do not "
                         f"match {len(edges) - 1} bins")
    w = np.diff(edges)
    ok = np.isfinite(b0) & np.isfinite(b1)
    d = (b1 - b0)[ok]
    return float(np.sum(np.maximum(-d, 0) * w[ok])), \
        float(np.sum(np.maximum(d, 0) * w[ok]))


def surge_front(x, z, kind, *, z_below: float = np.inf, active=None) -> float:
    """Largest x of the fluid particles below ``z_below`` (the dam-break front).

    Parameters
    ----------
    x, z : arrays of positions; kind : particle kinds (2 = fluid);
    z_below : only fluid particles with z < z_below count;
    active : optional mask of particles still in the domain.
    """
    x, z, kind = map(np.asarray, (x, z, kind))
    mask = (kind == 2) & (z < z_below)
    if active is not None:
        mask &= np.asarray(active, dtype=bool)
    if not mask.any():
        return float("nan")
    return float(x[mask].max())


def front_position(x, mask=None, *, x_start: float = 0.0, bin_width: float,
                   direction: int = 1, gap_bins: int = 0) -> float:
    """Position of a surge front: walk bins of ``bin_width`` from ``x_start``
    in ``direction`` (+1 downstream, -1 upstream) while they hold selected
    particles; the front is the farthest particle of the last such bin.

    Droplets thrown ahead of the front, beyond more than ``gap_bins``
    consecutive empty bins, do not count (``gap_bins`` > 0 for a surge a
    particle or two thick over a rough bed, which grains break through).
    NaN if the bin at ``x_start`` is empty.
    """
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1; got {direction!r}")
    x = np.asarray(x, dtype=float)
    xs = x[_mask(len(x), mask)]
    d = direction * (xs - x_start)
    d = d[d >= 0]
    if len(d) == 0:
        return float("nan")
    k = np.floor(d / bin_width).astype(np.int64)
    occupied = np.zeros(int(k.max()) + 2, dtype=bool)
    occupied[k] = True
    if not occupied[0]:
        return float("nan")
    if gap_bins < 0:
        raise ValueError(f"gap_bins must be >= 0; got {gap_bins!r}")
    last, empty = 0, 0
    for b in range(1, len(occupied)):
        if occupied[b]:
            last, empty = b, 0
        else:
            empty += 1
            if empty > gap_bins:
                break
    return float(x_start + direction * d[k == last].max())


def negative_wave_position(centres, surface, level: float, *,
                           x_gate: float = 0.0, tol: float) -> float:
    """Position of the negative wave travelling upstream from the gate.

    Walk the surface profile from far upstream towards the gate; the wave is
    at the first bin whose surface lies more than ``tol`` below the initial
    level (NaN bins are skipped).  Returns ``x_gate`` if the surface has not
    dropped anywhere upstream.
    """
    xc = np.asarray(centres, dtype=float)
    zs = np.asarray(surface, dtype=float)
    up = (xc < x_gate) & np.isfinite(zs)
    xc, zs = xc[up], zs[up]
    order = np.argsort(xc)
    xc, zs = xc[order], zs[order]
    dropped = np.flatnonzero(zs < level - tol)
    return float(xc[dropped[0]]) if len(dropped) else float(x_gate)


def phase_totals(mass, rho, phase, active=None) -> dict[int, tuple[float, float]]:
    """Mass and volume (sum of m/rho) per phase label (boundaries, label 0,
    left out), counting only active particles if ``active`` is given."""
    mass, rho = np.asarray(mass, dtype=float), np.asarray(rho, dtype=float)
    phase = np.asarray(phase)
    sel = _mask(len(mass), active)
    out = {}
    for label in np.unique(phase[sel]):
        if label == 0:
            continue
        m = sel & (phase == label)
        out[int(label)] = (float(mass[m].sum()), float((mass[m] / rho[m]).sum()))
    return out


def conservation_error(initial: dict, now: dict) -> dict[int, tuple[float, float]]:
    """Relative change of mass and volume per phase between two
    :func:`phase_totals` (a phase absent now has lost everything)."""
    out = {}
    for label, (m0, v0) in initial.items():
        m1, v1 = now.get(label, (0.0, 0.0))
        out[label] = ((m1 - m0) / m0 if m0 else 0.0,
                      (v1 - v0) / v0 if v0 else 0.0)
    return out


# ---------------------------------------------------------------- references
def ritter_depth(x, t: float, h0: float, g: float = 9.81) -> np.ndarray:
    """Ritter's dry-bed dam-break depth, dam at x = 0, depth h0 for x < 0."""
    x = np.asarray(x, dtype=float)
    if t <= 0:
        return np.where(x <= 0, h0, 0.0)
    c0 = math.sqrt(g * h0)
    h = (2 * c0 - x / t) ** 2 / (9 * g)
    return np.where(x <= -c0 * t, h0, np.where(x >= 2 * c0 * t, 0.0, h))


def read_ritter_csv(path: str | Path) -> dict[str, np.ndarray]:
    """A Ritter profile file of ../shared/data/analytic (x_m, h_m, u_mps)."""
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {name: np.asarray(data[name]) for name in data.dtype.names}


def collapse_runout_scaling(L0: float, H0: float, law: str = "lajeunesse2005"
                            ) -> float:
    """Final runout L_inf = L0 (1 + Delta L / L0) of a 2-D collapse by a
    scaling law of :data:`RUNOUT_LAWS`."""
    try:
        lam1, lam2, a0 = RUNOUT_LAWS[law]
    except KeyError:
        raise ValueError(f"law must be one of {', '.join(RUNOUT_LAWS)}; "
                         f"got {law!r}") from None
    a = H0 / L0
    if lam2 is None or a < a0:
        return L0 * (1.0 + lam1 * a)
    return L0 * (1.0 + lam2 * a ** (2.0 / 3.0))
