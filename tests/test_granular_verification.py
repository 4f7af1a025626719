"""mu(I) against known answers: the Bagnold profile of a layer on a periodic
incline, a layer at rest below mu_s, the granular collapse at a = 0.56 (coarse),
and the pieces of the granular numerics one at a time (the implicit viscous
step against the explicit one, the div(eta grad v^T) term, the hydrostatic
part of the delta-SPH diffusion).

Numbers measured (docs/validation/granular.md, docs/design.md): Bagnold
H = 1 cm, dx = 1 mm, 25 deg: L2 0.093 at 1.5 s,
steady to 0.7 % over the last 0.25 s; collapse dx = 2.5 mm at 0.6 s: final
height 0.979 H0, runout 0.123 m.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sphysics2d.analysis.measures import deposit_height, runout_sides
from sphysics2d.input.scenes import (GLASS_BEADS_LAJEUNESSE, bagnold_error,
                                     bagnold_velocity, granular_column,
                                     inclined_layer, lattice)
from sphysics2d.options import OptionError

# validation runs of mu(I): the Bagnold incline, the collapse, a layer at rest
pytestmark = pytest.mark.slow

BEADS = GLASS_BEADS_LAJEUNESSE
G = 9.81


def fluid(sim):
    return np.asarray(sim.kind) == 2


def test_bagnold_velocity_formula():
    # I = I0 (tan - mu_s) / (mu_2 - tan), u_s = (2/3) (I / d) sqrt(rho g cos / rho_s) H^1.5
    t = math.tan(math.radians(25))
    inertial = BEADS.i0 * (t - BEADS.mu_s) / (BEADS.mu_2 - t)
    us = (2 / 3) * inertial / BEADS.grain_d * math.sqrt(
        BEADS.rho0 * G * math.cos(math.radians(25)) / BEADS.grain_rho) * 0.01 ** 1.5
    assert bagnold_velocity(0.01, 0.01, 25, BEADS) == pytest.approx(us)
    assert bagnold_velocity(0.0, 0.01, 25, BEADS) == 0.0
    assert np.all(bagnold_velocity([0.0, 0.005], 0.01, 15, BEADS) == 0)
    with pytest.raises(ValueError, match="no steady flow"):
        bagnold_velocity(0.0, 0.01, 35, BEADS)


def test_bagnold_incline_reaches_the_steady_profile():
    """The continuum mu(I) layer of 1 cm is steady by 1.5 s (a 1D solve of
    the same rheology from rest: L2 0.02 at 1 s, 0.003 at 1.5 s); the SPH
    layer must be steady too, at the Bagnold profile.  Without the
    delta-SPH diffusion, the implicit step and eta_max = 5000 (the former
    defaults) this layer is at L2 0.09 at 0.5 s and then breaks into
    pressure rows and accelerates (L2 0.97 at 1 s, 2.2 at 1.5 s)."""
    sim = inclined_layer(25.0, 0.01, 0.001, tmax=1.5)
    f = fluid(sim)
    sim.run(until=1.25)
    u_before = float(np.mean(np.asarray(sim.u)[f]))
    sim.run()
    u = np.asarray(sim.u)[f]
    z = np.asarray(sim.z)[f]
    assert sim.clock["lost"] == 0
    # steady: the mean speed changes by less than 2 % over the last 0.25 s
    assert abs(u.mean() - u_before) < 0.02 * u.mean()
    # the Bagnold profile (0.093 measured: the lattice normalisations of
    # the laminar term and of the gradients make the layer 1.5 % too
    # strong, 9 % too slow; README)
    l2 = bagnold_error(sim)
    assert l2 < 0.12
    exact = bagnold_velocity(z, 0.01, 25.0, BEADS)
    assert 0.85 < u.mean() / exact.mean() < 1.05
    # the flow is along the slope, the bed no-slip (the bottom row moves at
    # about the Bagnold speed of its height, not with a slip velocity)
    assert np.abs(np.asarray(sim.w)[f]).max() < 0.01 * u.max()
    bottom = z < 0.001
    assert u[bottom].mean() < 1.5 * exact[bottom].mean()
    assert sim.clock["cg_iters_max"] > 0       # every implicit solve converged


def test_layer_below_mu_s_stays_at_rest():
    sim = inclined_layer(15.0, 0.01, 0.001, tmax=0.5)
    sim.run()
    speed = np.hypot(np.asarray(sim.u), np.asarray(sim.w))[fluid(sim)]
    assert speed.max() < 1e-3


def test_implicit_viscous_step_matches_the_explicit_one():
    """The same layer with the viscous term explicit (eta_max 50, so that
    the explicit viscous limit is affordable) and implicit: the same flow."""
    profiles = []
    for implicit in (0, 1):
        sim = inclined_layer(25.0, 0.01, 0.001, tmax=0.3,
                             material={"eta_max": 50.0},
                             viscous_implicit=implicit)
        sim.run()
        f = fluid(sim)
        order = np.lexsort((np.asarray(sim.x)[f], np.asarray(sim.z)[f]))
        profiles.append(np.asarray(sim.u)[f][order])
        assert (sim.clock["cg_iters_max"] > 0) == bool(implicit)
    explicit, implicit = profiles
    assert np.sqrt(np.mean((implicit - explicit) ** 2)) < 0.02 * np.sqrt(
        np.mean(explicit ** 2))


def test_implicit_solve_does_not_depend_on_its_preconditioner():
    """The SSOR factor changes how fast the conjugate gradients converge,
    not what they converge to; outside (0, 2) SSOR is not a preconditioner
    and the scene is refused."""
    fields, iters = [], []
    for omega in (0.6, 1.0, 1.7):
        sim = inclined_layer(25.0, 0.01, 0.001, tmax=0.02,
                             implicit_omega=omega)
        sim.run()
        fields.append(sim.state_array()[:, :4])
        iters.append(sim.clock["cg_iters_max"])
    assert min(iters) > 0
    speed = np.abs(fields[0][:, 2:4]).max()
    assert speed > 1e-3
    for other in fields[1:]:
        assert np.abs(other[:, 2:4] - fields[0][:, 2:4]).max() < 1e-6 * speed
    with pytest.raises(OptionError, match=r"implicit_omega must be in \(0, 2\)"):
        inclined_layer(25.0, 0.01, 0.001, tmax=0.02, implicit_omega=2.0)


def _extension_scene(form: int):
    """A block of grains in pure extension u = e x, w = -e z (no walls, no
    gravity), its pressure rising along x, so that eta = mu(I) p / |D|
    rises along x too."""
    from sphysics2d.simulation import Simulation

    dx, e = 1.0e-3, 1.0
    rho0, c0 = 1550.0, 10.0
    b_tait = rho0 * c0 ** 2 / 7
    pts = lattice(0.0, 0.04, 0.0, 0.03, dx)
    p = 100.0 + 4000.0 * pts[:, 0]
    state = {"x": pts[:, 0], "z": pts[:, 1], "u": e * pts[:, 0],
             "w": -e * pts[:, 1], "rho": rho0 * (1 + p / b_tait) ** (1 / 7),
             "mass": np.full(len(pts), rho0 * dx * dx)}
    options = dict(h=1.3 * dx, b=b_tait, rho0=rho0, gravity=0.0, kernel=5,
                   algorithm=3, viscosity=4, mu_s=BEADS.mu_s, mu_2=BEADS.mu_2,
                   i0=BEADS.i0, grain_d=BEADS.grain_d,
                   grain_rho=BEADS.grain_rho, eta_max=5000.0, eps_xsph=0.0,
                   variable_dt=0, dt=1e-9, tmax=1.0, out=1.0,
                   granular_form=form, viscous_implicit=0)
    return Simulation(state, nb=0, nbf=0, options=options), pts, e


def test_full_stress_adds_div_eta_grad_v_transpose():
    """d_b(eta d_a v_b) in pure extension with eta rising along x: the
    full form's x acceleration exceeds the laminar form's by e d(eta)/dx /
    rho (the laminar term alone gives a spreading flow half its stress), and
    the z accelerations agree."""
    acc = {}
    for form in (1, 2):
        sim, pts, e = _extension_scene(form)
        sim.step(1)     # eta and its stresses from the initial field
        acc[form] = (sim.field("ax"), sim.field("az"))
        eta, rho = sim.field("eta"), np.asarray(sim.rho)
    inner = ((pts[:, 0] > 0.008) & (pts[:, 0] < 0.032)
             & (pts[:, 1] > 0.008) & (pts[:, 1] < 0.022))
    # d(eta)/dx from the viscosity the core computed (linear fit)
    slope = np.polyfit(pts[inner, 0], eta[inner], 1)[0]
    assert slope > 0
    expected = e * slope / rho[inner]
    extra_x = acc[2][0][inner] - acc[1][0][inner]
    extra_z = acc[2][1][inner] - acc[1][1][inner]
    assert np.median(extra_x / expected) == pytest.approx(1.0, abs=0.08)
    assert np.abs(extra_z).max() < 0.05 * np.abs(expected).max()


def test_density_diffusion_leaves_a_hydrostatic_layer_alone():
    """The delta-SPH term without its hydrostatic part: at rest in
    hydrostatic balance it adds nothing to d(rho)/dt, not even at the free
    surface (the Molteni-Colagrossi form without the correction would give
    there about delta rho g / c0 = 15 kg/m^3/s)."""
    rates = {}
    for delta in (0.0, 0.1):
        sim = inclined_layer(0.0, 0.01, 0.001, tmax=1.0, variable_dt=0,
                             dt=1e-9, density_diffusion=delta)
        sim.step(1)
        rates[delta] = sim.field("ar")[fluid(sim)]
        c0 = sim.clock["c0"]
    scale = 0.1 * BEADS.rho0 * G / c0
    assert np.abs(rates[0.1] - rates[0.0]).max() < 0.05 * scale


def test_coarse_collapse_keeps_its_plateau():
    """a = 0.56 at dx = 2.5 mm (CI): the centre stays at H0 within 3 %, the
    deposit stops, both sides alike, mass conserved; the runout within the
    range of the scaling laws (0.118 m Lube, 0.142 m Lajeunesse, 0.157 m
    mu(I) continuum).  Measured: 0.979 H0, 0.123 m (-13 % of 0.142 m at
    this resolution; 0.129 m, -9.5 %, at dx = 1.41 mm;
    docs/validation/granular.md)."""
    L0, H0, dx = 0.0705, round(0.56 * 0.0705, 6), 0.0025
    sim = granular_column(L0, H0, dx, tmax=0.6, out=0.6).to_simulation()
    mass0 = float(np.sum(sim.mass))
    sim.run()
    f = fluid(sim)
    x, z = np.asarray(sim.x), np.asarray(sim.z)
    height = deposit_height(x, z, f, half_width=0.25 * L0, top_offset=0.5 * dx)
    assert abs(height - H0) < 0.03 * H0
    left, right = runout_sides(x, z, f, min_height=0.5 * dx, max_gap=3 * dx)
    assert abs(left - right) < 2 * dx
    assert 0.118 - dx < max(left, right) < 0.157
    speed = np.hypot(np.asarray(sim.u), np.asarray(sim.w))[f]
    assert speed.mean() < 1e-3 * math.sqrt(G * H0)
    assert float(np.sum(sim.mass)) == mass0 and sim.clock["lost"] == 0


def test_a_non_converged_implicit_solve_stops_the_run():
    from sphysics2d.core import SPHBlowUp

    sim = inclined_layer(25.0, 0.01, 0.001, tmax=0.01, implicit_maxit=2)
    with pytest.raises(SPHBlowUp, match="implicit viscosity.*did not converge"):
        sim.run()
