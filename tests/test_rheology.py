"""The granular and two-phase formulas of model.md sections 2-3 (fortran/models/rheology.f90,
fortran/sweep/pair_loops.inc two_phase_loop) against hand-computed values."""

import numpy as np
import pytest

from sphysics2d import _core
from sphysics2d.simulation import Simulation

MU_S, MU_2, I0, D, RHO_S, ALPHA, ETA_MAX = 0.38, 0.64, 0.279, 1.15e-3, 2500.0, 1e-6, 50.0


def granular(g, p, eta_max=ETA_MAX):
    i, mu, eta = _core.testing.granular_values(np.atleast_1d(np.asarray(g, float)),
                                           np.atleast_1d(np.asarray(p, float)),
                                           MU_S, MU_2, I0, D, RHO_S, ALPHA, eta_max)
    return i, mu, eta


def test_inertial_number_and_friction():
    g, p = 20.0, 300.0
    i, mu, eta = granular(g, p, eta_max=1e9)
    i_hand = g * D / np.sqrt(p / RHO_S)                     # eq. 13
    mu_hand = MU_S + (MU_2 - MU_S) / (1 + I0 / i_hand)        # eq. 14
    assert i[0] == pytest.approx(i_hand, rel=1e-12)
    assert mu[0] == pytest.approx(mu_hand, rel=1e-12)
    # eq. 16 equals mu(I) p / |gamma_dot| when |gamma_dot| >> alpha_r
    assert eta[0] == pytest.approx(mu_hand * p / g, rel=1e-9)


def test_viscosity_clip_and_cap():
    # negative pressure is clipped at zero: no strength, no viscosity
    _, _, eta = granular([5.0, 5.0], [-100.0, 0.0])
    assert eta[0] == 0.0 and eta[1] == 0.0
    # at rest the regularised viscosity mu_s p / alpha_r is huge: capped
    _, _, eta = granular([0.0], [100.0], eta_max=ETA_MAX)
    assert eta[0] == ETA_MAX
    _, _, eta = granular([0.0], [100.0], eta_max=1e12)
    assert eta[0] == pytest.approx(MU_S * 100.0 / ALPHA, rel=1e-9)


def one_step(points, phases, rho0s, extra=None, steps=1):
    """A tiny multi-phase scene without gravity; returns the Simulation."""
    pts = np.asarray(points, float)
    n = len(pts)
    dx = 0.01
    rho = np.array([rho0s[k - 1] for k in phases])
    w = np.asarray((extra or {}).get("w", np.zeros(n)), float)
    parts = dict(x=pts[:, 0], z=pts[:, 1], u=np.zeros(n), w=w,
                 rho=rho * np.asarray((extra or {}).get("compress", 1.0)),
                 mass=rho * dx * dx)
    b = [1000.0 * 10.0**2 / 7, 2000.0 * 10.0**2 / 7]
    opts = {k + 1: dict(granular=int(k == 1), rho0=rho0s[k], b=b[k], nu=1e-3,
                        mu_s=MU_S, mu_2=MU_2, i0=I0, grain_d=D, grain_rho=RHO_S,
                        eta_max=ETA_MAX) for k in range(2)}
    sim = Simulation(parts, nb=0, nbf=0, phase=np.asarray(phases),
                     phase_options=opts,
                     backpressure=(extra or {}).get("p_back"),
                     options=dict(h=1.3 * dx, rho0=1000.0, b=b[0], gravity=0.0,
                                  viscosity=4, variable_dt=0, dt=1e-6, tmax=1.0,
                                  out=1.0, eps_xsph=0.0,
                                  interface_k=(extra or {}).get("k", 0.05),
                                  backpressure=int((extra or {}).get("p_back")
                                                   is not None),
                                  rho_min_ratio=0.1, rho_max_ratio=10.0))
    sim.step(steps)
    return sim


def test_interface_term_conserves_momentum_and_repels():
    # two particles of different phases, compressed so that P > 0
    sim = one_step([[0.0, 0.0], [0.012, 0.0]], [1, 2], [1000.0, 2000.0],
                   {"compress": 1.01})
    ax = sim.field("ax")
    m = np.asarray(sim.mass)
    assert abs(m[0] * ax[0] + m[1] * ax[1]) < 1e-12 * abs(m[0] * ax[0])
    # same pair with K = 0: the R_ij part alone is a repulsion
    sim0 = one_step([[0.0, 0.0], [0.012, 0.0]], [1, 2], [1000.0, 2000.0],
                    {"compress": 1.01, "k": 0.0})
    d_ax = ax - sim0.field("ax")
    assert d_ax[0] < 0 < d_ax[1]


def test_solid_concentration():
    # a water particle with two sediment and one water neighbour at the
    # same distance: C = 2/3 (eq. 19)
    r = 0.012
    pts = [[0, 0], [r, 0], [-r, 0], [0, r]]
    sim = one_step(pts, [1, 2, 2, 1], [1000.0, 2000.0])
    conc = sim.field("conc")
    assert conc[0] == pytest.approx(2 / 3, rel=1e-12)
    # the sediment particle at +r sees water at 0 (distance r) and the
    # other sediment particle at 2r, beyond 2h = 0.026? no, 0.024 < 0.026
    assert 0 < conc[1] < 1


def test_backpressure_enters_the_eos():
    p_back = np.array([0.0, 500.0])
    sim = one_step([[0.0, 0.0], [0.05, 0.0]], [1, 2], [1000.0, 2000.0],
                   {"p_back": p_back}, steps=0)
    assert sim.p[0] == pytest.approx(0.0, abs=1e-9)
    assert sim.p[1] == pytest.approx(500.0, rel=1e-12)


def test_harmonic_mean_between_granular_particles():
    """Eq. 17: a granular particle without strength (p <= 0, eta = 0) takes
    no viscous stress from its neighbour, whatever the neighbour's eta; an
    arithmetic mean would pass half of it."""
    pts = [[0.0, 0.0], [0.012, 0.0]]
    shear = {"w": [0.0, 0.1], "k": 0.0}
    # both compressed: both have strength, the z-velocity difference drags
    both = one_step(pts, [2, 2], [1000.0, 2000.0], {**shear, "compress": [1.01, 1.01]})
    assert abs(both.field("az")[0]) > 0
    # one stretched (negative pressure, clipped to zero): no viscous drag
    one = one_step(pts, [2, 2], [1000.0, 2000.0], {**shear, "compress": [1.01, 0.99]})
    # (what is left is the pressure term: after half a step the particles
    # are 5e-8 m apart in z)
    assert abs(one.field("az")[0]) < 1e-3 * abs(both.field("az")[0])
