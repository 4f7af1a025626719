"""The ghost point of each wall particle, for modified dynamic boundaries.

mDBC (English et al. 2022, Comp. Part. Mech. 9,
doi 10.1007/s40571-021-00403-3) gives each wall particle the state the
fluid has at its mirror image across the wall surface.  The wall surface
lies half a particle spacing beyond the wall's outermost layer on the fluid
side.  This module finds, for each wall particle, the vector to its
ghost (twice its distance to that surface, along the wall normal) from the
particles alone, so that it serves every geometry a case file or a TOML
case can make:

1. the normal of a wall particle on a wall's face points away from its
   wall neighbours (the gradient of a smooth weight of them);
2. a face is wet when the point one spacing along that normal lies in the
   empty space that the initial fluid reaches without crossing a wall
   (a raster of half-spacing cells, flood-filled from the fluid, inside
   the walls' extent, so the outside of a container is never wet); the
   fill counts the straight legs of the way from the fluid, so the far
   side of a wall, reached over its top, takes more legs than its near
   side;
3. every wall particle takes the normal of the nearest particle on a
   face the fluid reaches in the fewest legs (give or take two) among
   those within reach, and its distance to the surface is that face particle's half
   cell along the normal (half a spacing across a flat face, half a
   diagonal at a corner) plus its own depth behind it.

A wall particle with no wet face within four spacings (deep inside a
thick block, or a wall no fluid can reach) gets no ghost and stays a
dynamic boundary particle.
"""

from __future__ import annotations

import numpy as np

#: how far (in spacings) a wall particle looks for the face it belongs to
FACE_SEARCH = 4.0


def _pairs_within(p: np.ndarray, q: np.ndarray, radius: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index pairs (i, j) with |p_i - q_j| < radius, and the separations
    p_i - q_j (cell lists of side radius, vectorised)."""
    if not len(p) or not len(q):
        empty = np.zeros(0, dtype=np.intp)
        return empty, empty, np.zeros((0, 2))
    origin = np.minimum(p.min(axis=0), q.min(axis=0))
    cp = np.floor((p - origin) / radius).astype(np.int64)
    cq = np.floor((q - origin) / radius).astype(np.int64)
    width = int(max(cp[:, 0].max(), cq[:, 0].max())) + 3
    kq = (cq[:, 1] + 1) * width + cq[:, 0] + 1
    order = np.argsort(kq, kind="stable")
    sorted_keys = kq[order]
    found_i, found_j = [], []
    for oz in (-1, 0, 1):
        for ox in (-1, 0, 1):
            key = (cp[:, 1] + 1 + oz) * width + cp[:, 0] + 1 + ox
            lo = np.searchsorted(sorted_keys, key, "left")
            hi = np.searchsorted(sorted_keys, key, "right")
            count = hi - lo
            i = np.repeat(np.arange(len(p)), count)
            offsets = np.arange(len(i)) - np.repeat(np.cumsum(count) - count,
                                                    count)
            j = order[np.repeat(lo, count) + offsets]
            found_i.append(i)
            found_j.append(j)
    i = np.concatenate(found_i)
    j = np.concatenate(found_j)
    d = p[i] - q[j]
    near = np.einsum("ij,ij->i", d, d) < radius * radius
    return i[near], j[near], d[near]


def _face_normals(walls: np.ndarray, spacing: float) -> np.ndarray:
    """Unit vector away from the wall neighbours within two spacings
    (zero where they balance)."""
    rc = 2.0 * spacing
    i, j, d = _pairs_within(walls, walls, rc)
    keep = i != j
    i, d = i[keep], d[keep]
    r = np.sqrt(np.einsum("ij,ij->i", d, d))
    weight = (1 - r / rc) ** 2 / r
    grad = np.zeros_like(walls)
    np.add.at(grad, i, d * weight[:, None])
    size = np.hypot(grad[:, 0], grad[:, 1])
    normal = np.zeros_like(walls)
    ok = size > 1e-6 * size.max(initial=0.0)
    normal[ok] = grad[ok] / size[ok, None]
    return normal


def _fill_runs(wet: np.ndarray, empty: np.ndarray) -> np.ndarray:
    """Along each row of the raster, every run of empty cells that holds a
    wet cell becomes wet."""
    rows, cols = empty.shape
    flat_empty = empty.ravel()
    starts = flat_empty.copy()
    starts[1:] &= ~flat_empty[:-1]
    starts[::cols] = flat_empty[::cols]
    run = np.cumsum(starts) - 1
    run_wet = np.zeros(int(run[-1]) + 2 if len(run) else 1, dtype=bool)
    hit = flat_empty & wet.ravel()
    run_wet[run[hit]] = True
    out = flat_empty & run_wet[np.maximum(run, 0)]
    return out.reshape(rows, cols)


def _wet_raster(walls: np.ndarray, fluid: np.ndarray, spacing: float,
                box: tuple[float, float, float, float]):
    """The cells (side spacing / 2) that the fluid reaches, and the map
    from a point to its cell."""
    x0, x1, z0, z1 = box
    side = 0.5 * spacing
    nx = int(np.floor((x1 - x0) / side)) + 1
    nz = int(np.floor((z1 - z0) / side)) + 1
    empty = np.ones((nz, nx), dtype=bool)
    reach = 0.75 * spacing
    steps = int(np.ceil(reach / side))
    ix = np.floor((walls[:, 0] - x0) / side).astype(np.int64)
    iz = np.floor((walls[:, 1] - z0) / side).astype(np.int64)
    for oz in range(-steps, steps + 1):
        for ox in range(-steps, steps + 1):
            cx, cz = ix + ox, iz + oz
            centre_x = x0 + (cx + 0.5) * side
            centre_z = z0 + (cz + 0.5) * side
            close = (np.hypot(centre_x - walls[:, 0], centre_z - walls[:, 1])
                     <= reach) & (cx >= 0) & (cx < nx) & (cz >= 0) & (cz < nz)
            empty[cz[close], cx[close]] = False
    wet = np.zeros_like(empty)
    fx = np.floor((fluid[:, 0] - x0) / side).astype(np.int64)
    fz = np.floor((fluid[:, 1] - z0) / side).astype(np.int64)
    inside = (fx >= 0) & (fx < nx) & (fz >= 0) & (fz < nz)
    wet[fz[inside], fx[inside]] = True
    wet &= empty
    # each cell's level: 1 for a fluid cell, one more for each straight
    # leg (along a row, then a column, ...) of the way from the fluid: a
    # container's inside is reached in at most two legs, the far side of
    # its wall in at least four (up, across the top, down)
    level = np.where(wet, 1, 0)
    leg, still = 1, 0
    while still < 2:
        if leg % 2:
            grown = _fill_runs(wet, empty)
        else:
            grown = _fill_runs(wet.T.copy(), empty.T.copy()).T
        leg += 1
        new = grown & ~wet
        still = 0 if new.any() else still + 1
        level[new] = leg
        wet = grown

    def wet_level(points: np.ndarray) -> np.ndarray:
        px = np.floor((points[:, 0] - x0) / side).astype(np.int64)
        pz = np.floor((points[:, 1] - z0) / side).astype(np.int64)
        ok = (px >= 0) & (px < nx) & (pz >= 0) & (pz < nz)
        out = np.zeros(len(points), dtype=np.int64)
        out[ok] = level[pz[ok], px[ok]]
        return out

    return wet_level


def wall_ghosts(x, z, nb: int, spacing: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """For each of the ``nb`` wall particles the vector (gx, gz) to its
    ghost point, zero for a wall particle without one.

    ``x``, ``z``: every particle's initial position, the ``nb`` wall
    particles first, then the fluid; ``spacing``: the particle spacing (the
    square root of a fluid particle's area).  A wall that translates
    carries its ghosts with it; one that turns needs others (the caller
    leaves those out).
    """
    pts = np.column_stack([np.asarray(x, float), np.asarray(z, float)])
    walls, fluid = pts[:nb], pts[nb:]
    gx, gz = np.zeros(nb), np.zeros(nb)
    if nb == 0 or not len(fluid) or not spacing > 0:
        return gx, gz
    normal = _face_normals(walls, spacing)
    x_lo, x_hi = walls[:, 0].min(), walls[:, 0].max()
    z_lo = walls[:, 1].min()
    z_hi = max(walls[:, 1].max(), fluid[:, 1].max()) + spacing
    wet_level = _wet_raster(walls, fluid, spacing, (x_lo, x_hi, z_lo, z_hi))
    has_normal = np.hypot(normal[:, 0], normal[:, 1]) > 0
    level = np.where(has_normal, wet_level(walls + spacing * normal), 0)
    faces = np.flatnonzero(level > 0)
    if not len(faces):
        return gx, gz
    i, k, d = _pairs_within(walls, walls[faces], FACE_SEARCH * spacing)
    if not len(i):
        return gx, gz
    r2 = np.einsum("ij,ij->i", d, d)
    # of each wall particle's faces those the fluid reaches in the fewest
    # legs, give or take two (the inside of a container, not the outside
    # of its wall), of these the nearest (ties: the first)
    legs = level[faces[k]]
    fewest = np.full(nb, np.iinfo(np.int64).max)
    np.minimum.at(fewest, i, legs)
    near = legs <= fewest[i] + 2
    i, k, d, r2 = i[near], k[near], d[near], r2[near]
    order = np.lexsort((faces[k], r2, i))
    i, k, d = i[order], k[order], d[order]
    first = np.ones(len(i), dtype=bool)
    first[1:] = i[1:] != i[:-1]
    i, k, d = i[first], k[first], d[first]
    n = normal[faces[k]]
    # depth behind the face: (x_face - x_b) . n = -d . n
    depth = np.maximum(-np.einsum("ij,ij->i", d, n), 0.0)
    # the face particle's half cell along n: half a spacing across a flat
    # face, half a diagonal at a corner
    half = 0.5 * spacing / np.maximum(np.abs(n[:, 0]), np.abs(n[:, 1]))
    distance = half + depth
    gx[i] = 2 * distance * n[:, 0]
    gz[i] = 2 * distance * n[:, 1]
    return gx, gz
