"""Laminar viscosity and periodicity in x: Poiseuille flow between plates.

A body force g along x drives fluid between two walls of dynamic boundary
particles, periodic in x.  The steady profile is the parabola
u(z) = g / (2 nu) (z - z_b)(z_t - z), with the walls taken halfway between
the last boundary row and the first fluid row.  Dynamic boundaries put the
no-slip plane about one spacing further out, an error that must fall at
first order with the spacing (measured: L2 30 %, 18 %, 11 % for 10, 20, 40
particles across).
"""

import numpy as np
import pytest

from sphysics2d.builder import SceneBuilder, lattice

H, NU, G, C0, RHO0 = 0.05, 1e-3, 0.1, 0.5, 1000.0


def poiseuille(n_across: int, t_end: float = 1.5):
    dx = H / n_across
    length = 20 * dx
    b = SceneBuilder(dx, RHO0)
    b.add_boundary(lattice(0, length - dx, -3 * dx, -dx, dx))
    b.add_boundary(lattice(0, length - dx, H + dx, H + 3 * dx, dx))
    b.add_fluid(lattice(0, length - dx, 0.0, H, dx))
    sim = b.build(h=1.3 * dx, b=RHO0 * C0**2 / 7, rho0=RHO0, gravity=0.0,
                  body_force_x=G, kernel=5, algorithm=3, viscosity=2, nu=NU,
                  bc=2, ndt_dbc=1, periodic_x=1, period_gap=dx, eps_xsph=0.0,
                  cfl=0.2, dt=1e-4, tmax=t_end, out=t_end)
    mass0 = float(np.sum(sim.mass))
    sim.run()
    fluid = sim.kind == 2
    z, u = np.asarray(sim.z)[fluid], np.asarray(sim.u)[fluid]
    exact = G / (2 * NU) * (z + dx / 2) * (H + dx / 2 - z)
    l2 = np.sqrt(np.mean((u - exact) ** 2) / np.mean(exact**2))
    return sim, l2, mass0, length


def test_poiseuille_profile_converges():
    errors = []
    for n in (10, 20):
        sim, l2, mass0, length = poiseuille(n)
        fluid = sim.kind == 2
        x = np.asarray(sim.x)[fluid]
        assert sim.clock["lost"] == 0
        assert x.min() >= 0 and x.max() < length        # wrapped into the period
        assert float(np.sum(sim.mass)) == mass0
        w = np.asarray(sim.w)[fluid]
        assert np.abs(w).max() < 0.05 * np.abs(np.asarray(sim.u)[fluid]).max()
        errors.append(l2)
    assert errors[0] < 0.35 and errors[1] < 0.2
    assert errors[1] < 0.7 * errors[0]                 # first order or better


def test_periodic_domain_too_short_is_refused():
    from sphysics2d.core import SPHError

    dx = H / 10
    b = SceneBuilder(dx, RHO0)
    b.add_boundary(lattice(0, 2 * dx, -dx, -dx, dx))
    b.add_fluid(lattice(0, 2 * dx, 0.0, H, dx))
    sim = b.build(h=1.3 * dx, b=RHO0 * C0**2 / 7, rho0=RHO0, gravity=0.0,
                  periodic_x=1, period_gap=dx, tmax=0.01, out=0.01)
    with pytest.raises(SPHError, match="periodic length"):
        sim.run()
