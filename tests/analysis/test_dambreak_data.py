"""The experiments' band of the dam-break front (`dambreak_data`)."""

import numpy as np
import pytest

from refpaths import REFERENCE
from sphysics2d.analysis.dambreak_data import (band_excursion, front_band,
                                               front_curves)

DATA = REFERENCE.parent / "data" / "dambreak_front"


@pytest.fixture(scope="module")
def curves():
    if not DATA.is_dir():
        pytest.skip(f"validation data not found at {DATA}")
    return front_curves(DATA)


def test_every_experiment_is_read_on_the_same_axes(curves):
    assert len(curves) == 5
    for name, (t, z) in curves.items():
        assert np.all(np.diff(t) >= 0), name
        # every front starts near the column's width and grows with time
        assert 0.95 < z[0] < 1.3 and z[-1] > 2.5, name
    # at T = 2 the five fronts agree within 5 % of each other (the README's
    # envelope), so no curve was put on the wrong axes
    lo, hi, n = front_band([2.0], curves)
    assert n[0] == 5 and hi[0] / lo[0] < 1.05


def test_the_band_holds_each_experiment_and_nothing_far_from_them(curves):
    t = np.linspace(0.5, 2.5, 60)
    lo, hi, n = front_band(t, curves)
    assert np.all(lo <= hi)
    for ct, cz in curves.values():
        inside = (t >= ct[0]) & (t <= ct[-1])
        z = np.interp(t[inside], ct, cz)
        assert np.all((z >= lo[inside] - 1e-12) & (z <= hi[inside] + 1e-12))
    # the middle of the band is inside it; 10 % above its top is ahead
    mid = 0.5 * (lo + hi)
    b = band_excursion(t, mid, curves)
    assert b["inside"] == 1.0 and b["ahead"] == 0.0 and b["behind"] == 0.0
    b = band_excursion(t, 1.1 * hi, curves)
    assert b["inside"] == 0.0 and b["behind"] == 0.0
    assert b["ahead"] == pytest.approx(0.1, rel=1e-9) and 0.5 <= b["t_ahead"] <= 2.5
    b = band_excursion(t, 0.8 * lo, curves)
    assert b["behind"] == pytest.approx(0.2, rel=1e-9) and b["ahead"] == 0.0
    # half the time ahead, half inside
    half = np.where(t > 1.5, 1.05 * hi, mid)
    b = band_excursion(t, half, curves)
    assert b["inside"] == pytest.approx(np.mean(t <= 1.5))
    # beyond t_max the front is not judged
    late = np.where(t > 2.0, 2 * hi, mid)
    assert band_excursion(t, late, curves, t_max=2.0)["inside"] == 1.0
