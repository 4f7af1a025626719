"""The measured surge fronts of a dam break of a column twice as tall as
wide, and the band they span.

Every curve is Z = x_front / L against T = t sqrt(2 g / L), L the column's
width, x from the back wall (``../shared/data/dambreak_front``, README
there for each file's source):

* Koshizuka & Oka (1996), as digitised by PySPH and by DualSPHysics (the
  latter rescaled to a 1 m column, time in s and x in m);
* Martin & Moyce (1952), n^2 = 2, columns of a = 1.125 in and 2.25 in
  (PySPH's digitisation), and as digitised by TrixiParticles.jl (time in
  t sqrt(g / L)).

The two digitisations of each experiment differ by up to 5 % below T = 2.2,
and Martin & Moyce's fronts run ahead of Koshizuka & Oka's: the band from
the lowest to the highest curve at each T is the experimental envelope a
computed front is held to.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

#: the curve of Koshizuka & Oka that the report's RMS error is taken against
KOSHIZUKA_OKA = "Koshizuka & Oka (PySPH)"

#: (file, the factor that makes its first column T; its second is Z) for a
#: column of width 1 (the DualSPHysics file is for L = 1 m already)
_CURVES = {
    KOSHIZUKA_OKA: ("koshizuka_oka_1996_exp_front.csv", 1.0),
    "Koshizuka & Oka (DualSPHysics)":
        ("koshizuka_oka_1996_front_rescaled_L1m_dualsphysics.txt",
         math.sqrt(2 * 9.81)),
    "Martin & Moyce, a = 1.125 in": ("martin_moyce_1952_a1.125in_n2_2.csv", 1.0),
    "Martin & Moyce, a = 2.25 in": ("martin_moyce_1952_a2.25in_n2_2.csv", 1.0),
    "Martin & Moyce (TrixiParticles)":
        ("martin_moyce_1952_surge_front_trixiparticles.csv", math.sqrt(2)),
}


def front_curves(data_dir: str | Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Each experimental front as (T, Z) arrays, sorted by T (the files are
    comma- or tab-separated, with header or title lines)."""
    out = {}
    for name, (fname, t_scale) in _CURVES.items():
        path = Path(data_dir) / fname
        with open(path, encoding="latin-1") as f:
            rows = []
            for line in f:
                parts = line.replace(",", " ").split()
                try:
                    rows.append((float(parts[0]), float(parts[1])))
                except (ValueError, IndexError):
                    continue            # a header or a title line
        if len(rows) < 2:
            raise ValueError(f"{path}: fewer than two (T, Z) rows")
        a = np.array(sorted(rows))
        out[name] = (a[:, 0] * t_scale, a[:, 1])
    return out


def front_band(t, curves: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The band's lower and upper Z at each T of ``t`` and how many curves
    span that T (a curve is used only inside its own range of T)."""
    t = np.asarray(t, dtype=float)
    vals = np.full((len(curves), len(t)), np.nan)
    for k, (ct, cz) in enumerate(curves.values()):
        inside = (t >= ct[0]) & (t <= ct[-1])
        vals[k, inside] = np.interp(t[inside], ct, cz)
    missing = np.isnan(vals)
    count = np.sum(~missing, axis=0)
    lo = np.min(np.where(missing, np.inf, vals), axis=0)
    hi = np.max(np.where(missing, -np.inf, vals), axis=0)
    lo[count == 0] = hi[count == 0] = np.nan
    return lo, hi, count


def band_excursion(t, z, curves: dict, t_max: float = 2.5,
                   min_curves: int = 2) -> dict:
    """How a computed front (T, Z) stands against the band, over the T
    where at least ``min_curves`` experiments overlap, up to ``t_max``:
    ``inside`` the fraction of those times it lies in the band, ``ahead``
    and ``behind`` its largest relative distance beyond the top and below
    the bottom (0 if never), ``t_ahead`` and ``t_behind`` where."""
    t = np.asarray(t, dtype=float)
    z = np.asarray(z, dtype=float)
    lo, hi, count = front_band(t, curves)
    use = (count >= min_curves) & (t <= t_max)
    if not use.any():
        raise ValueError("the front's times do not overlap the experiments'")
    ahead = np.where(use, (z - hi) / hi, -np.inf)
    behind = np.where(use, (lo - z) / lo, -np.inf)
    i_a, i_b = int(np.argmax(ahead)), int(np.argmax(behind))
    out = {"inside": float(np.mean((ahead <= 0)[use] & (behind <= 0)[use])),
           "ahead": 0.0, "t_ahead": float("nan"),
           "behind": 0.0, "t_behind": float("nan")}
    if ahead[i_a] > 0:
        out.update(ahead=float(ahead[i_a]), t_ahead=float(t[i_a]))
    if behind[i_b] > 0:
        out.update(behind=float(behind[i_b]), t_behind=float(t[i_b]))
    return out
