"""Quantities extracted from particle states: fronts, energies."""

from __future__ import annotations

import numpy as np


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
