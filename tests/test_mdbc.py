"""Modified dynamic boundaries (mDBC) and delta-SPH in water scenes.

The ghosts come from the geometry (`sphysics2d.input.wall_ghosts`): each is
the wall particle's mirror across the wall surface, half a spacing beyond
the outer fluid-side layer.  The walls then take the fluid's state there:
in a tank at rest, the hydrostatic pressure continued linearly below the
floor and beyond the side walls.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphysics2d import core
from sphysics2d.input.case import loads_case
from sphysics2d.input.scenes import lattice
from sphysics2d.input.wall_ghosts import wall_ghosts
from sphysics2d.simulation import FLUID, Simulation

G = 9.81


def tank_particles(dx: float, width: float = 0.4, depth: float = 0.2,
                   layers: int = 3):
    """Wall layers at half-spacing offsets from the planes x = 0,
    x = width, z = 0; the fluid at half a spacing inside them."""
    far = (layers - 0.5) * dx
    walls = np.vstack([
        lattice(-far, width + far, -far, -0.5 * dx, dx),
        lattice(-far, -0.5 * dx, 0.5 * dx, depth + 0.1, dx),
        lattice(width + 0.5 * dx, width + far, 0.5 * dx, depth + 0.1, dx)])
    fluid = lattice(dx / 2, width - dx / 2, dx / 2, depth - dx / 2, dx)
    return walls, fluid


def ghosts_of(walls, fluid, dx):
    pts = np.vstack([walls, fluid])
    gx, gz = wall_ghosts(pts[:, 0], pts[:, 1], len(walls), dx)
    return np.column_stack([gx, gz])


def at(walls, x, z):
    return int(np.argmin(np.hypot(walls[:, 0] - x, walls[:, 1] - z)))


def test_ghosts_mirror_each_layer_across_the_wall_surface():
    dx = 0.01
    walls, fluid = tank_particles(dx)
    g = ghosts_of(walls, fluid, dx) / dx
    # floor: layers at -dx/2, -3dx/2, -5dx/2 mirror across z = 0
    for depth in (0.5, 1.5, 2.5):
        np.testing.assert_allclose(g[at(walls, 0.2, -depth * dx)],
                                   [0, 2 * depth], atol=1e-12)
    # left and right walls across x = 0 and x = width
    np.testing.assert_allclose(g[at(walls, -1.5 * dx, 0.1)], [3, 0],
                               atol=1e-12)
    np.testing.assert_allclose(g[at(walls, 0.4 + 0.5 * dx, 0.1)], [-1, 0],
                               atol=1e-12)
    # the corner particles mirror through the corner point
    np.testing.assert_allclose(g[at(walls, -0.5 * dx, -0.5 * dx)], [1, 1],
                               atol=1e-12)
    np.testing.assert_allclose(g[at(walls, -2.5 * dx, -2.5 * dx)], [5, 5],
                               atol=1e-12)


def test_ghosts_never_point_out_of_the_container_or_into_a_sealed_gap():
    dx = 0.01
    walls, fluid = tank_particles(dx)
    # a box of wall particles beside the tank, its hollow inside sealed
    shell = lattice(0.6, 0.7, 0.0, 0.1, dx)
    hollow = ((np.abs(shell[:, 0] - 0.65) < 0.03)
              & (np.abs(shell[:, 1] - 0.05) < 0.03))
    box = shell[~hollow]
    g = ghosts_of(np.vstack([walls, box]), fluid, dx)
    tank_g = g[:len(walls)]
    # below the water line every ghost lies inside the tank (above it the
    # far side of a wall, reached over its top, may take its outer layer)
    low = walls[:, 1] < 0.2
    ghost = (walls + tank_g)[low]
    assert (ghost[:, 0] >= -0.5 * dx - 1e-12).all()
    assert (ghost[:, 0] <= 0.4 + 0.5 * dx + 1e-12).all()
    assert (ghost[:, 1] >= -0.5 * dx - 1e-12).all()
    assert (np.hypot(*tank_g[low].T) > 0).all()
    # no ghost of the box falls into its sealed inside
    end = box + g[len(walls):]
    inside = (np.abs(end[:, 0] - 0.65) < 0.03) & (np.abs(end[:, 1] - 0.05)
                                                 < 0.03)
    assert not inside.any()


def scene(walls, fluid, dx, rho, options) -> Simulation:
    pts = np.vstack([walls, fluid])
    n = len(pts)
    particles = {"x": pts[:, 0], "z": pts[:, 1], "u": np.zeros(n),
                 "w": np.zeros(n), "rho": rho, "mass": np.full(n, 1000 * dx**2)}
    return Simulation(particles, nb=len(walls), nbf=len(walls),
                      options=options)


def hydrostatic_tank(dx, mdbc, depth=0.2, width=0.4, wall_rho=None, **extra):
    """A tank at rest, the fluid (and unless wall_rho is given, the walls)
    at the Tait density of the hydrostatic pressure."""
    rho0, c0 = 1000.0, 10 * math.sqrt(G * depth)
    b_tait = rho0 * c0**2 / 7
    walls, fluid = tank_particles(dx, width, depth)
    z = np.concatenate([walls[:, 1], fluid[:, 1]])
    rho = rho0 * (1 + rho0 * G * np.maximum(depth - z, 0) / b_tait) ** (1 / 7)
    if wall_rho is not None:
        rho[:len(walls)] = wall_rho
    options = dict(h=1.3 * dx, b=b_tait, rho0=rho0, gravity=G, viscosity=1,
                   alpha=0.01, kernel=5, algorithm=3, tmax=1.0, out=1.0,
                   **extra)
    if mdbc:
        options["mdbc"] = mdbc
    return scene(walls, fluid, dx, rho, options), walls


@pytest.mark.parametrize("mdbc", [1, 2])
def test_walls_continue_the_hydrostatic_pressure(mdbc):
    """One step from a hydrostatic start: the walls' pressure is the
    fluid's, continued linearly to their depth (the first-order
    extrapolation is exact for a linear field; the Tait density is linear
    in z to 1e-4 here)."""
    dx, depth = 0.01, 0.2
    # the walls start at rest density: mDBC must not read their own
    sim, walls = hydrostatic_tank(dx, mdbc, depth, wall_rho=1000.0)
    sim.step(1)
    p = np.asarray(sim.p)[:len(walls)]
    rho_g_h = 1000.0 * G * depth
    for x, z in ((0.2, -0.5 * dx), (0.2, -2.5 * dx), (0.1, -1.5 * dx),
                 (-0.5 * dx, 0.05), (-2.5 * dx, 0.1), (0.4 + 1.5 * dx, 0.1)):
        k = at(walls, x, z)
        expected = 1000.0 * G * (depth - walls[k, 1])
        assert abs(p[k] - expected) < 0.01 * rho_g_h, (x, z, p[k], expected)
    # above the water the walls are at rest density, never pulling
    dry = walls[:, 1] > depth + 2 * dx
    assert (p[dry] == 0).all()


@pytest.mark.parametrize("extra, words", [
    (dict(bc=1, h_swl=0.05, coef=10.0), "needs bc 2"),
    (dict(riemann=2, viscosity=2), "no Riemann solver"),
    (dict(noslip_walls=1), "leave noslip_walls unset")])
def test_mdbc_is_refused_where_it_does_not_apply(extra, words):
    walls, fluid = tank_particles(0.01, 0.1, 0.05)
    rho = np.full(len(walls) + len(fluid), 1000.0)
    with pytest.raises(core.SPHError, match=words):
        scene(walls, fluid, 0.01, rho,
              dict(h=0.013, b=1e5, rho0=1000.0, mdbc=1, **extra))


def test_density_diffusion_is_refused_with_a_riemann_solver():
    walls, fluid = tank_particles(0.01, 0.1, 0.05)
    rho = np.full(len(walls) + len(fluid), 1000.0)
    with pytest.raises(core.SPHError, match="not for the Riemann solvers"):
        scene(walls, fluid, 0.01, rho,
              dict(h=0.013, b=1e5, rho0=1000.0, riemann=2, viscosity=2,
                   bc=1, h_swl=0.05, coef=10.0, density_diffusion=0.1))


def noisy_box(delta, steps=200):
    """Water without gravity in a box, its densities scrambled by 1 %."""
    dx = 0.01
    walls, fluid = tank_particles(dx, 0.2, 0.2)
    options = dict(h=1.3 * dx, b=1000.0 * 10.0**2 / 7, rho0=1000.0,
                   gravity=0.0, viscosity=1, alpha=0.01, kernel=5,
                   algorithm=3, tmax=1.0, out=1.0)
    if delta:
        options["density_diffusion"] = delta
    rho = np.full(len(walls) + len(fluid), 1000.0)
    rho[len(walls):] += np.random.default_rng(7).uniform(-10.0, 10.0,
                                                       len(fluid))
    sim = scene(walls, fluid, dx, rho, options)
    sim.step(steps)
    fl = np.asarray(sim.kind) == FLUID
    return float(np.std(np.asarray(sim.rho)[fl]))


def test_density_diffusion_damps_the_noise_of_a_water_scene():
    plain, diffused = noisy_box(0.0), noisy_box(0.1)
    assert diffused < 0.5 * plain, (plain, diffused)


def test_density_diffusion_leaves_water_at_rest_alone():
    """The hydrostatic correction: a tank at rest in balance sees no
    diffusion (the interior's density rates with and without it agree)."""
    a, walls = hydrostatic_tank(0.01, 0, density_diffusion=0.1)
    b, _ = hydrostatic_tank(0.01, 0)
    a.step(5)
    b.step(5)
    fl = np.asarray(a.kind) == FLUID
    z = np.asarray(a.z)
    x = np.asarray(a.x)
    inside = fl & (z > 0.04) & (z < 0.15) & (x > 0.04) & (x < 0.36)
    diff = np.abs(np.asarray(a.rho) - np.asarray(b.rho))[inside]
    assert diff.max() < 1e-6 * 1000.0, diff.max()


def test_still_water_stays_still():
    """The report's closed tank at rest (1 m x 0.5 m, mDBC, delta-SPH 0.1,
    h = 2 dx) at dx = 2 cm after 1.5 s: the lowest row's pressure within
    1 % of rho0 g (H - z) and the largest speed below 2e-3 sqrt(gH) (at
    dx = 1 cm: 0.5 % and 6e-4, docs/validation/accuracy.md).  At h = 1.7 dx
    its square lattice rearranges near the floor: 4e-3 sqrt(gH) here."""
    from sphysics2d.analysis.reports import still_water

    r = still_water(0.02, mdbc=1)
    speed = float(r.note.split()[2])
    assert r.error < 0.01, r.error
    assert speed < 2e-3, r.note


def test_toml_water_case_takes_mdbc_and_density_diffusion():
    text = """
[run]
tmax = 0.1
out = 0.05
[numerics]
dx = 0.02
boundary_condition = "mdbc_slip"
density_diffusion = 0.1
[[phase]]
name = "water"
kind = "water"
rho0 = 1000.0
c0 = 15.0
[[block]]
phase = "water"
x0 = 0.0
x1 = 0.4
z0 = 0.0
z1 = 0.2
[boundary]
x0 = 0.0
x1 = 1.0
height = 0.4
side_walls = "both"
"""
    case = loads_case(text)
    opts, _ = case.core_options()
    assert opts["mdbc"] == 2 and opts["density_diffusion"] == 0.1
    sim = Simulation.from_case(case.to_spec())
    sim.run(until=0.02)
    assert sim.itime > 0


def poiseuille(n, mdbc, t_end=1.5):
    from sphysics2d.analysis import reports

    sim = reports.poiseuille_scene(n, t_end=t_end, mdbc=mdbc)
    sim.run()
    return sim


def test_mdbc_no_slip_walls_carry_poiseuille_flow():
    """The no-slip plane of mDBC is the wall surface: the profile's error
    falls several times below the dynamic walls' at one resolution."""
    from sphysics2d.analysis.reports import poiseuille_error

    dbc = poiseuille_error(poiseuille(10, 0), 10)
    mdbc = poiseuille_error(poiseuille(10, 1), 10)
    assert mdbc < 0.06 and mdbc < 0.25 * dbc, (dbc, mdbc)


def test_mdbc_free_slip_walls_hold_no_shear():
    """Free-slip plates: the body force accelerates the whole channel
    alike, u = g t, with a flat profile."""
    t = 0.2
    sim = poiseuille(10, 2, t_end=t)
    fl = np.asarray(sim.kind) == FLUID
    u = np.asarray(sim.u)[fl]
    g = 0.1
    assert abs(u.mean() - g * t) < 0.03 * g * t, u.mean()
    assert u.max() - u.min() < 0.05 * g * t, (u.min(), u.max())


def test_a_smaller_eta_takes_the_bias_out_of_the_viscous_term():
    """h = 1.7 dx and eta = 0.01 h (option eta_h): at 20 across the mDBC
    Poiseuille profile is within 1.5 % of the start-up solution, where
    eta = 0.1 h leaves it a uniform 2-3 % too fast."""
    from sphysics2d.analysis import reports

    errors = {}
    for eta in (0.1, 0.01):
        sim = reports.poiseuille_scene(20, mdbc=1, h_factor=1.7, eta_h=eta)
        sim.run()
        errors[eta] = reports.poiseuille_error(sim, 20)
    assert errors[0.01] < 0.015 and errors[0.01] < 0.7 * errors[0.1], errors


def test_poiseuille_reference_is_the_start_up_flow():
    from sphysics2d.analysis.reports import poiseuille_profile

    z = np.linspace(0.0, 0.05, 11)
    steady = 0.1 / (2 * 1e-3) * z * (0.05 - z)
    np.testing.assert_allclose(poiseuille_profile(z, 0.0, 0.05, 0.1, 1e-3),
                               0.0, atol=1e-6 * steady.max())
    late = poiseuille_profile(z, 100.0, 0.05, 0.1, 1e-3)
    np.testing.assert_allclose(late, steady, atol=1e-9)
    # the slowest mode decays as exp(-pi^2 nu t / W^2)
    mid = poiseuille_profile([0.025], 1.0, 0.05, 0.1, 1e-3)[0]
    gap = steady[5] - mid
    first = 4 * 0.1 * 0.05**2 / (1e-3 * math.pi**3) * math.exp(
        -(math.pi / 0.05) ** 2 * 1e-3)
    assert abs(gap - first) < 1e-3 * first


def test_couette_reference_is_the_start_up_flow():
    from sphysics2d.analysis.reports import couette_profile

    z = np.linspace(0.0, 0.05, 11)
    # at rest at t = 0 (the series, cut at 400 terms, converges slowly only
    # next to the moving plate)
    at_rest = couette_profile(z[1:9], 0.0, 0.05, 0.02, 1e-3)
    assert np.abs(at_rest).max() < 5e-3 * 0.02
    np.testing.assert_allclose(couette_profile(z, 100.0, 0.05, 0.02, 1e-3),
                               0.02 * z / 0.05, atol=1e-12)


def test_mdbc_gives_a_moving_plate_its_ghosts():
    """Couette flow under a plate moving as a gate: with mDBC the plate's
    particles have ghosts (they translate) and the profile is several
    times closer to the start-up flow than with dynamic walls."""
    from sphysics2d.analysis import reports

    dbc = reports.couette(10, t_end=0.5)
    mdbc = reports.couette(10, t_end=0.5, mdbc=1)
    assert mdbc.error < 0.5 * dbc.error, (dbc.error, mdbc.error)
    sim = reports.couette_scene(10, t_end=0.5, mdbc=1)
    ghosts = sim._wall_ghosts(sim.nb, (), ())
    lid = slice(sim.nbf, sim.nb)
    assert (ghosts[1][lid] < 0).all()      # the lid's ghosts point down
    assert (ghosts[1][:sim.nbf] > 0).all()  # the floor's up
