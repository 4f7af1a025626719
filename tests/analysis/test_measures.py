"""Profiles, runout, erosion, fronts and totals on hand-made particle sets."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import REPO
from sphysics2d.analysis import measures as ga
from sphysics2d.input.case import cell_centres

SHARED = REPO.parent / "shared"
DX = 0.01


def block(x0, x1, z0, z1, dx=DX):
    p = cell_centres(x0, x1, z0, z1, dx)
    return p[:, 0], p[:, 1]


def test_surface_profile_of_a_step_with_a_splash():
    x1, z1 = block(0.0, 0.2, 0.0, 0.1)     # 10 rows up to 0.095
    x2, z2 = block(0.2, 0.4, 0.0, 0.05)    # 5 rows up to 0.045
    x = np.r_[x1, x2, 0.305]
    z = np.r_[z1, z2, 0.3]                   # a droplet far above
    edges = ga.bin_edges(0.0, 0.4, 0.02)
    c, h = ga.surface_profile(x, z, edges=edges, max_gap=2 * DX,
                              top_offset=DX / 2)
    assert len(c) == 20 and np.allclose(c, 0.01 + 0.02 * np.arange(20))
    assert np.allclose(h[:10], 0.1) and np.allclose(h[10:], 0.05)
    # without the gap rule the droplet is the surface of its bin
    _, h_raw = ga.surface_profile(x, z, edges=edges)
    assert h_raw[15] == pytest.approx(0.3)
    # an empty bin is NaN; a mask selects particles
    _, h_m = ga.surface_profile(x, z, x < 0.2, edges=edges)
    assert np.isnan(h_m[10:]).all() and np.allclose(h_m[:10], 0.095)
    # bins from a width cover the selected particles
    c_w, h_w = ga.surface_profile(x1, z1, width=0.05)
    assert len(c_w) == 4 and np.allclose(h_w, 0.095)


def test_bed_profile_is_the_top_of_the_sediment():
    xs, zs = block(0.0, 1.0, 0.0, 0.1)
    xw, zw = block(0.0, 0.5, 0.1, 0.3)
    x, z = np.r_[xs, xw], np.r_[zs, zw]
    phase = np.r_[np.full(len(xs), 2), np.full(len(xw), 1)]
    edges = ga.bin_edges(0.0, 1.0, 0.1)
    _, bed = ga.surface_profile(x, z, phase == 2, edges=edges, top_offset=DX / 2)
    _, surf = ga.surface_profile(x, z, edges=edges, top_offset=DX / 2)
    assert np.allclose(bed, 0.1)
    assert np.allclose(surf[:5], 0.3) and np.allclose(surf[5:], 0.1)


def test_runout_and_height_of_a_symmetric_deposit():
    # a trapezoid: 10 cm plateau at 5 cm, flanks down to one layer at |x| = 0.2
    xs, zs = [], []
    for xc in np.arange(-0.195, 0.2, DX):
        top = 0.05 if abs(xc) < 0.1 else 0.05 * (0.2 - abs(xc)) / 0.1
        n = max(1, int(round(top / DX)))
        xs += [xc] * n
        zs += list(DX / 2 + DX * np.arange(n))
    x, z = np.array(xs), np.array(zs)
    assert ga.runout(x, z) == pytest.approx(0.195)
    assert ga.runout_sides(x, z) == pytest.approx((0.195, 0.195))
    # grains rolling ahead in a single layer do not count above DX
    x2, z2 = np.r_[x, 0.3], np.r_[z, DX / 2]
    assert ga.runout(x2, z2, side="right") == pytest.approx(0.3)
    assert ga.runout(x2, z2, side="right", min_height=DX) < 0.2
    assert ga.runout(x2, z2, side="left") == pytest.approx(0.195)
    # grains thrown ahead, detached by more than max_gap, do not count
    x3, z3 = np.r_[x, 0.25, 0.26], np.r_[z, 2 * DX, 2 * DX]
    assert ga.runout(x3, z3, side="right") == pytest.approx(0.26)
    assert ga.runout(x3, z3, side="right", max_gap=3 * DX) == pytest.approx(0.195)
    assert ga.runout(x3, z3, max_gap=0.1) == pytest.approx(0.26)
    assert ga.runout_sides(x3, z3, max_gap=3 * DX) == pytest.approx((0.195, 0.195))
    assert np.isnan(ga.runout(x[x < 0], z[x < 0], side="right"))
    assert ga.runout(x[x < 0], z[x < 0]) == pytest.approx(0.195)
    # shifted centre and floor
    assert ga.runout(x + 1.0, z + 0.5, x_centre=1.0, z_floor=0.5) == pytest.approx(0.195)
    assert ga.deposit_height(x, z, top_offset=DX / 2) == pytest.approx(0.05)
    assert ga.deposit_height(x, z, x_centre=0.15, half_width=0.01,
                             top_offset=DX / 2) == pytest.approx(0.03)
    with pytest.raises(ValueError, match="side"):
        ga.runout(x, z, side="up")
    # the caller's mask is left as it was (deposit_height narrows its copy)
    mask = np.ones(len(x), dtype=bool)
    ga.deposit_height(x, z, mask, half_width=0.01)
    ga.runout(x, z, mask, min_height=DX)
    assert mask.all()


def test_erosion_deposition_on_profiles():
    edges = np.linspace(0.0, 1.0, 11)
    bed0 = np.full(10, 0.1)
    bed1 = bed0.copy()
    bed1[2:4] -= 0.02      # scour 0.2 m long, 2 cm deep
    bed1[6:9] += 0.01      # deposit 0.3 m long, 1 cm high
    bed1[9] = np.nan       # unknown bins are left out
    eroded, deposited = ga.erosion_deposition(edges, bed0, bed1)
    assert eroded == pytest.approx(0.004)
    assert deposited == pytest.approx(0.003)
    with pytest.raises(ValueError, match="do not match"):
        ga.erosion_deposition(edges, bed0[:5], bed1)


def test_front_position_ignores_droplets_ahead():
    x, _ = block(-1.0, 0.8, 0.0, 0.02)
    x = np.r_[x, 1.5]
    assert ga.front_position(x, bin_width=0.05) == pytest.approx(0.795)
    assert ga.front_position(x, x_start=0.0, bin_width=1.0) == pytest.approx(1.5)
    assert ga.front_position(x, bin_width=0.05, direction=-1) == pytest.approx(-0.995)
    assert np.isnan(ga.front_position(x, x_start=2.0, bin_width=0.05))


def test_front_position_bridges_short_gaps():
    # a film broken at 0.5-0.6 m (two empty bins of 0.05 m), a drop at 1.5 m
    x = np.r_[np.arange(0.0, 0.5, 0.02), np.arange(0.61, 0.9, 0.02), 1.5]
    assert ga.front_position(x, bin_width=0.05) == pytest.approx(0.48)
    assert ga.front_position(x, bin_width=0.05, gap_bins=1) == pytest.approx(0.48)
    assert ga.front_position(x, bin_width=0.05, gap_bins=2) == pytest.approx(0.89)
    assert ga.front_position(x, bin_width=0.05, gap_bins=3) == pytest.approx(0.89)
    with pytest.raises(ValueError, match="gap_bins"):
        ga.front_position(x, bin_width=0.05, gap_bins=-1)


def test_negative_wave_on_the_ritter_profile():
    h0, t = 0.35, 0.5
    xc = np.linspace(-2.0, 2.0, 801)
    h = ga.ritter_depth(xc, t, h0)
    c0 = np.sqrt(9.81 * h0)
    assert h[xc < -c0 * t].max() == pytest.approx(h0)
    assert ga.ritter_depth([0.0], t, h0)[0] == pytest.approx(4 * h0 / 9)
    assert ga.ritter_depth([2 * c0 * t + 0.01], t, h0)[0] == 0.0
    x_neg = ga.negative_wave_position(xc, h, h0, tol=1e-6)
    assert x_neg == pytest.approx(-c0 * t, abs=0.01)
    # with a bed under the water the level is the bed plus h0
    assert ga.negative_wave_position(xc, h + 0.12, h0 + 0.12, tol=1e-6) == \
        pytest.approx(x_neg)
    # no drop: the wave is still at the gate
    assert ga.negative_wave_position(xc, np.full_like(xc, h0), h0, tol=1e-3) == 0.0


def test_phase_totals_and_conservation():
    mass = np.array([1.0, 1.0, 2.0, 2.0, 3.0])
    rho = np.array([1000.0, 1000.0, 1000.0, 1000.0, 2000.0])
    phase = np.array([0, 1, 1, 2, 2])
    t0 = ga.phase_totals(mass, rho, phase)
    assert t0 == {1: (3.0, pytest.approx(0.003)), 2: (5.0, pytest.approx(0.0035))}
    active = np.array([1, 1, 1, 1, 0], dtype=bool)
    t1 = ga.phase_totals(mass, rho * 1.01, phase, active=active)
    err = ga.conservation_error(t0, t1)
    assert err[1][0] == 0.0 and err[1][1] == pytest.approx(1 / 1.01 - 1)
    assert err[2][0] == pytest.approx(-0.6)


def test_scaling_laws_of_the_seed_case():
    L0, H0 = 0.0705, 0.0395
    # ../shared/data/granular_collapse/README.md: 0.118, 0.142, 0.157 m
    assert ga.collapse_runout_scaling(L0, H0, "lube2005") == pytest.approx(0.118, abs=1e-3)
    assert ga.collapse_runout_scaling(L0, H0, "lajeunesse2005") == pytest.approx(0.142, abs=1e-3)
    assert ga.collapse_runout_scaling(L0, H0, "mu_i_continuum") == pytest.approx(0.157, abs=1e-3)
    assert ga.collapse_runout_scaling(0.01, 0.05, "lube2005") == pytest.approx(
        0.01 * (1 + 1.9 * 5 ** (2 / 3)))
    with pytest.raises(ValueError, match="law"):
        ga.collapse_runout_scaling(L0, H0, "mine")


def test_ritter_formula_matches_the_shared_files():
    folder = SHARED / "data" / "analytic"
    if not folder.is_dir():
        pytest.skip(f"analytic references not found at {folder}")
    for t in (0.25, 0.5, 0.75, 1.0):
        data = ga.read_ritter_csv(folder / f"ritter_h0_0.35_t{t:.2f}.csv")
        assert np.allclose(ga.ritter_depth(data["x_m"], t, 0.35), data["h_m"],
                           atol=2e-4)
