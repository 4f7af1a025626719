"""Time-stepping schemes and equations of state beyond Cases 1-2.

The four schemes of SPHysics2D solve the same equations: on the Case1 dam
break they must agree on the energies and the front after 0.2 s (measured:
kinetic energy within 0.4 %, front within 1.3 %).  The original's Beeman
never left t = 0 and its Morris EOS had no pressure (c0 unset); here both
work.
"""

from pathlib import Path

import numpy as np
import pytest

from sphysics2d.options import OptionError
from sphysics2d.simulation import FLUID, Simulation

CASE = Path(__file__).resolve().parents[1] / "cases" / "dambreak_box.txt"


def dam_break(**options):
    sim = Simulation.from_sphysics_case(CASE, **options)
    sim.run()
    fluid = sim.kind == FLUID
    return sim, sim.energy(), float(np.asarray(sim.x)[fluid].max())


@pytest.fixture(scope="module")
def reference_run():
    return dam_break(algorithm=1, tmax=0.2)


@pytest.mark.slow
@pytest.mark.parametrize("algorithm", [2, 3, 4])
def test_schemes_agree(reference_run, algorithm):
    _, e_ref, front_ref = reference_run
    sim, e, front = dam_break(algorithm=algorithm, tmax=0.2)
    assert sim.time >= 0.2 and sim.clock["lost"] == 0
    assert e[1] == pytest.approx(e_ref[1], rel=0.01)      # kinetic
    assert e[2] == pytest.approx(e_ref[2], rel=0.005)     # potential
    assert front == pytest.approx(front_ref, rel=0.03)


def test_beeman_advances_time():
    sim = Simulation.from_sphysics_case(CASE, algorithm=4, tmax=1.0)
    sim.step(5)
    assert sim.time > 4 * 1e-4 * 0.9


def test_morris_equation_of_state_holds_the_water(reference_run):
    _, _, front_ref = reference_run
    sim, e, front = dam_break(eos=3, tmax=0.2)
    assert sim.clock["lost"] == 0
    assert front == pytest.approx(front_ref, rel=0.05)
    # P = c0^2 (rho - rho0)
    fluid = sim.kind == FLUID
    c0 = sim.clock["c0"]
    rho0 = sim.options["rho0"]
    np.testing.assert_allclose(np.asarray(sim.p)[fluid],
                               c0**2 * (np.asarray(sim.rho)[fluid] - rho0),
                               rtol=1e-9, atol=1e-6)


def test_ideal_gas_pressure():
    from sphysics2d.input.scenes import lattice

    pts = lattice(0, 0.1, 0, 0.1, 0.01)
    n = len(pts)
    rho = np.full(n, 1.2)
    te = np.full(n, 2.5e5)            # specific internal energy (J/kg)
    sim = Simulation(dict(x=pts[:, 0], z=pts[:, 1], u=np.zeros(n),
                          w=np.zeros(n), rho=rho, mass=rho * 1e-4, te=te),
                     nb=0, nbf=0, options=dict(h=0.013, b=1.0, rho0=1.2,
                                               gamma=1.4, eos=2, gravity=0.0,
                                               tmax=0.001, out=0.001))
    np.testing.assert_allclose(sim.p, 1.2 * 0.4 * 2.5e5, rtol=1e-12)
    np.testing.assert_allclose(sim.field("cs"), np.sqrt(1.4 * 1.2e5 / 1.2),
                               rtol=1e-12)
    with pytest.raises(OptionError, match="eos must be 1, 2 or 3"):
        Simulation(dict(x=pts[:, 0], z=pts[:, 1], u=np.zeros(n), w=np.zeros(n),
                        rho=rho, mass=rho * 1e-4), nb=0, nbf=0,
                   options=dict(h=0.013, b=1.0, rho0=1.2, eos=5, tmax=0.001,
                                out=0.001))


def test_kernel_correction_normalises_xsph(reference_run):
    """i_kernelcorrection = 1: XSPH divided by the Shepard sum; in the bulk
    the sum is 1, so the flow barely changes; at the free surface it is
    below 1 and the correction grows."""
    _, e_ref, front_ref = reference_run
    sim, e, front = dam_break(kernel_correction=1, tmax=0.2)
    assert sim.clock["lost"] == 0
    assert e[1] == pytest.approx(e_ref[1], rel=0.02)
    assert front == pytest.approx(front_ref, rel=0.03)
    # the Shepard sum (with the particle itself) is 1 inside the fluid
    fluid = sim.kind == FLUID
    w0 = 0.557 / sim.clock["h"] ** 2                 # Wendland W(0)
    total = sim.field("swab") + w0 * np.asarray(sim.mass) / np.asarray(sim.rho)
    deep = fluid & (np.asarray(sim.z) > 0.2) & (np.asarray(sim.z) < 0.6) \
        & (np.asarray(sim.x) > 0.2) & (np.asarray(sim.x) < 0.8)
    assert np.median(total[deep]) == pytest.approx(1.0, abs=0.02)
    with pytest.raises(OptionError, match="kernel_correction must be 0, 1 or 2"):
        Simulation.from_sphysics_case(CASE, kernel_correction=3, tmax=0.01)


def test_vorticity_of_a_rigid_rotation(tmp_path):
    """i_vort = 1: VORT_nnnn holds the y component of the curl, as the
    original: omega_y = du/dz - dw/dx (x, y, z right-handed, y into the
    page).  A counter-clockwise rigid rotation at Omega has omega_y = -2 Omega;
    the SPH sum gives it to 3 % on this lattice (first-order gradient)."""
    from sphysics2d.input.scenes import lattice
    from sphysics2d.io.outputs import SphysicsWriter
    from sphysics2d.io.sphysics_io import read_part_file

    omega = 0.5
    pts = lattice(-0.2, 0.2, -0.2, 0.2, 0.01)
    n = len(pts)
    rho = np.full(n, 1000.0)
    sim = Simulation(dict(x=pts[:, 0], z=pts[:, 1], u=-omega * pts[:, 1],
                          w=omega * pts[:, 0], rho=rho, mass=rho * 1e-4),
                     nb=0, nbf=0,
                     options=dict(h=0.013, b=1000 * 20.0**2 / 7, rho0=1000.0,
                                  gravity=0.0, vorticity=1, variable_dt=0,
                                  dt=1e-5, out=1e-6, tmax=2.5e-5))
    sim.writers.append(SphysicsWriter(tmp_path))
    sim.run()
    vort = read_part_file(tmp_path / "VORT_0001")[:, 0]
    inside = (np.abs(pts[:, 0]) < 0.15) & (np.abs(pts[:, 1]) < 0.15)
    np.testing.assert_allclose(vort[inside], -2 * omega, rtol=0.03)
