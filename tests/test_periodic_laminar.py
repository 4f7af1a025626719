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

from sphysics2d.input.scenes import SceneBuilder, lattice
from sphysics2d.analysis.reports import POISEUILLE, poiseuille_error, poiseuille_scene

H = 0.05
C0, RHO0 = POISEUILLE["c0"], POISEUILLE["rho0"]


def poiseuille(n_across: int, t_end: float = 1.5):
    """The report's Poiseuille scene, run; its L2 error and initial mass."""
    sim = poiseuille_scene(n_across, H, t_end)
    mass0 = float(np.sum(sim.mass))
    sim.run()
    return sim, poiseuille_error(sim, n_across, H), mass0, 20 * H / n_across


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


def test_a_viscous_fluid_steps_within_the_explicit_viscous_limit():
    """dt <= c_nu h^2 / nu once that is shorter than the sound and force
    limits (40 across: half the CFL step), and not before (20 across)."""
    nu = POISEUILLE["nu"]
    for n, binds in ((20, False), (40, True)):
        sim = poiseuille_scene(n, H, 0.01)
        sim.step(5)
        c = sim.clock
        limit = 0.125 * (1.3 * H / n) ** 2 / nu
        assert c["dt_visc"] == pytest.approx(limit, rel=1e-12)
        assert c["dt"] <= limit * (1 + 1e-12)
        assert (sim.projected_cost()["limit"] == "viscous") == binds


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
