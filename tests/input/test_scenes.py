"""Scene builders: counts, spacing, phase labels, hydrostatic initial density."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphysics2d.input.case import (KIND_FIXED, KIND_FLUID, KIND_MOVING, PHASE_SEDIMENT,
                             PHASE_WATER, Interface, cell_centres, load_case)
from sphysics2d.input.scenes import (GLASS_BEADS_LAJEUNESSE, SAND_SPINEWINE, WATER,
                               granular_column, sediment_bed_dam_break)
from conftest import REPO

G = 9.81


def tait_pressure(rho, rho0, b, gamma=7.0):
    return b * ((rho / rho0) ** gamma - 1.0)


def test_cell_centres_tile_and_centre():
    pts = cell_centres(0.0, 0.1, 0.0, 0.05, 0.01)
    assert len(pts) == 50
    assert np.allclose(np.unique(pts[:, 0]), 0.005 + 0.01 * np.arange(10))
    assert np.allclose(np.unique(pts[:, 1]), 0.005 + 0.01 * np.arange(5))
    # 2.5 cells in x: rounded half up to 3, centred on the rectangle
    odd = cell_centres(0.0, 0.025, 0.0, 0.01, 0.01)
    assert np.allclose(np.sort(odd[:, 0]), [0.0025, 0.0125, 0.0225])


def test_granular_column_both_sides():
    L0, H0, dx = 0.0705, 0.0395, 0.0025
    case = granular_column(L0, H0, dx)
    ps = case.particles()
    fluid = ps.kind == KIND_FLUID
    nx, nz = round(2 * L0 / dx), math.floor(H0 / dx + 0.5)
    assert fluid.sum() == nx * nz == 56 * 16
    x, z = ps.x[fluid], ps.z[fluid]
    # on a lattice of spacing dx, symmetric about x = 0, first row dx/2 up
    assert np.allclose(np.diff(np.unique(np.round(x, 12))), dx)
    assert np.allclose(np.diff(np.unique(np.round(z, 12))), dx)
    assert x.min() == pytest.approx(-x.max())
    assert z.min() == pytest.approx(dx / 2)
    # dry granular: phase 2, no moving boundary (walls removed at t = 0)
    assert (ps.phase[fluid] == PHASE_SEDIMENT).all()
    assert ps.nb == ps.nbf and (ps.kind[:ps.nb] == KIND_FIXED).all()
    # the floor: 3 layers below z = 0, one dx from the first fluid row
    floor = ps.z[:ps.nb]
    assert np.allclose(np.unique(np.round(floor, 12)), [-2.5 * dx, -1.5 * dx, -0.5 * dx])
    mass = GLASS_BEADS_LAJEUNESSE.rho0 * dx * dx
    assert np.allclose(ps.mass[fluid], mass)
    assert case.analysis.scene == "granular_collapse"
    opts, per_phase = case.core_options()
    assert per_phase == {} and opts["viscosity"] == 4
    assert opts["mu_2"] == pytest.approx(math.tan(math.radians(32.76)))


def test_granular_column_hydrostatic_density():
    L0, H0, dx = 0.05, 0.04, 0.005
    case = granular_column(L0, H0, dx)
    ps = case.particles()
    fluid = ps.kind == KIND_FLUID
    ph = case.phases[0]
    b = case.tait_b(ph)
    assert math.sqrt(7 * b / ph.rho0) == pytest.approx(10 * math.sqrt(G * H0))
    p = tait_pressure(ps.rho[fluid], ph.rho0, b)
    expected = ph.rho0 * G * (H0 - ps.z[fluid])
    assert np.allclose(p, expected, rtol=1e-9, atol=1e-9)
    assert np.allclose(ps.p[fluid], expected)
    assert ps.rho[fluid].max() > ph.rho0


def test_granular_column_right_release_with_lifted_gate():
    case = granular_column(0.1, 0.05, 0.01, released="right", walls=2.0)
    ps = case.particles()
    fluid = ps.kind == KIND_FLUID
    assert ps.x[fluid].min() == pytest.approx(0.005)
    assert ps.x[fluid].max() == pytest.approx(0.095)
    moving = ps.kind == KIND_MOVING
    assert moving.sum() == 3 * round(1.5 * 0.05 / 0.01 + 1e-9)
    assert np.allclose(np.unique(np.round(ps.x[moving], 12)), [0.105, 0.115, 0.125])
    (gate,) = case.gate_specs(ps)
    assert (gate.first, gate.last) == (ps.nbf + 1, ps.nb)
    assert gate.vz == 2.0 and gate.vx == 0.0 and gate.t0 == 0.0
    # the back wall at x = 0
    back = (ps.kind == KIND_FIXED) & (ps.z > 0)
    assert np.allclose(np.unique(np.round(ps.x[back], 12)), [-0.025, -0.015, -0.005])
    with pytest.raises(ValueError, match="lift speed"):
        granular_column(0.1, 0.05, 0.01, walls="slowly")
    with pytest.raises(ValueError, match="released"):
        granular_column(0.1, 0.05, 0.01, released="left")


def test_material_mapping_changes_the_default():
    case = granular_column(0.1, 0.05, 0.01, material={"eta_max": 20.0})
    assert case.phases[0].eta_max == 20.0
    assert case.phases[0].mu_s == GLASS_BEADS_LAJEUNESSE.mu_s
    # the beads' cap is 5000 Pa s (with the implicit viscous step it costs
    # iterations, not time steps; 50 let the collapse's plateau creep)
    assert GLASS_BEADS_LAJEUNESSE.eta_max == 5000.0
    with pytest.raises(ValueError, match="has kind 'water'; expected 'granular'"):
        granular_column(0.1, 0.05, 0.01, material=WATER)


@pytest.mark.parametrize("backpressure", [True, False])
def test_sediment_bed_dam_break(backpressure):
    dx = 0.01
    case = sediment_bed_dam_break(1.0, 0.05, 0.4, 0.2, dx,
                                  interface=Interface(backpressure=backpressure))
    ps = case.particles()
    fluid = ps.kind == KIND_FLUID
    water = fluid & (ps.phase == PHASE_WATER)
    sand = fluid & (ps.phase == PHASE_SEDIMENT)
    assert sand.sum() == 100 * 5 and water.sum() == 40 * 20
    assert (ps.phase[~fluid] == 0).all()
    assert ps.x[water].max() == pytest.approx(-dx / 2)
    assert ps.z[water].min() == pytest.approx(0.05 + dx / 2)
    assert ps.z[sand].max() == pytest.approx(0.05 - dx / 2)
    assert ps.x[sand].min() == pytest.approx(-0.4 + dx / 2)
    assert ps.x[sand].max() == pytest.approx(0.6 - dx / 2)
    wat, sed = case.phases
    assert np.allclose(ps.mass[sand], sed.rho0 * dx * dx)
    assert np.allclose(ps.mass[water], wat.rho0 * dx * dx)
    # hydrostatic water
    pw = tait_pressure(ps.rho[water], wat.rho0, case.tait_b(wat))
    assert np.allclose(pw, wat.rho0 * G * (0.25 - ps.z[water]), atol=1e-8)
    # sand under the reservoir carries the water and the sand above it
    ps_eos = tait_pressure(ps.rho[sand], sed.rho0, case.tait_b(sed))
    under = ps.x[sand] < 0
    depth = 0.05 - ps.z[sand]
    total = sed.rho0 * G * depth + wat.rho0 * G * 0.2 * under
    assert np.allclose(ps.p[sand], total)
    # with backpressure the hydrostatic pore pressure goes to p_back and the
    # EOS carries the buoyant weight of the sand
    pore = wat.rho0 * G * (depth + 0.2 * under)
    if backpressure:
        assert np.allclose(ps.p_back[sand], pore)
        assert np.allclose(ps_eos, (sed.rho0 - wat.rho0) * G * depth,
                           rtol=1e-9, atol=1e-8)
    else:
        assert (ps.p_back == 0).all()
        assert np.allclose(ps_eos, total, rtol=1e-9, atol=1e-8)
    assert (ps.p_back[~sand] == 0).all()
    # gate removed at t = 0; flume walls at both ends
    assert ps.nb == ps.nbf
    assert case.gates[0].removal == "instant"
    assert case.analysis.scene == "dam_break" and case.analysis.bed_height == 0.05


def test_sediment_bed_dam_break_gate_lift_and_errors():
    case = sediment_bed_dam_break(1.0, 0.05, 0.4, 0.2, 0.01, gate=1.5)
    ps = case.particles()
    (g,) = case.gate_specs(ps)
    gate = ps.kind == KIND_MOVING
    assert g.last - g.first + 1 == gate.sum()
    assert ps.z[gate].min() == pytest.approx(0.05 + 0.005)
    assert ps.x[gate].min() == pytest.approx(0.005)
    with pytest.raises(ValueError, match="bed_length > reservoir_length"):
        sediment_bed_dam_break(1.0, 0.05, 2.0, 0.2, 0.01)
    with pytest.raises(ValueError, match="flume_height"):
        sediment_bed_dam_break(1.0, 0.05, 0.4, 0.2, 0.01, flume_height=0.1)


def test_builders_match_bundled_files():
    cases = REPO / "cases"
    built = sediment_bed_dam_break(dx=0.02, flume_height=0.65,
                                   name="dambreak_movable_bed_spinewine_coarse")
    bundled = load_case(cases / "dambreak_movable_bed_spinewine_coarse.toml")
    a, b = built.particles(), bundled.particles()
    assert a.np == b.np == 5616
    assert np.allclose(a.x, b.x) and np.allclose(a.z, b.z)
    assert np.allclose(a.rho, b.rho) and (a.phase == b.phase).all()
    assert bundled.phases[1].rho0 == SAND_SPINEWINE.rho0 == 1892.0
    assert built.core_options() == bundled.core_options()
    coll = load_case(cases / "granular_collapse_lajeunesse.toml")
    fluid = coll.particles().kind == KIND_FLUID
    assert fluid.sum() == 178 * 50
    assert coll.phases[0].mu_s == pytest.approx(math.tan(math.radians(20.9)))
