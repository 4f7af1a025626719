"""Kernel corrections and the options a case file hands to the core.

The kernel gradient correction (KGC, i_kernelcorrection = 2) replaces each
side's kernel gradient by L_i grad W with L_i = M_i^-1, M_i = -sum_j V_j
grad W (x) r_ij: then the SPH gradient of a linear field is exact, also at
a free surface where the plain sum misses half of its neighbours.
"""

import numpy as np
import pytest

from sphysics2d.input.casefile import parse_case_text
from sphysics2d.input.sphysics_bridge import solver_inputs
from sphysics2d.input.generator import generate
from sphysics2d.simulation import FLUID, Simulation

from test_option_matrix import BOX, BC_LINES


def linear_flow_gradients(kernel_correction, kernel=5):
    """du/dx ... of the linear flow u = 0.3 x + 0.1 z, w = -0.2 x - 0.3 z
    on a block of still water, from the SPS scene's velocity gradients."""
    case = parse_case_text(BOX.format(bc_lines=BC_LINES[2]), "box.txt")
    gen = generate(case)
    particles, options, gates, extras = solver_inputs(gen)
    x, z = particles["x"], particles["z"]
    fluid = np.arange(len(x)) >= gen.nb
    particles["u"] = np.where(fluid, 0.3 * x + 0.1 * z, 0.0)
    particles["w"] = np.where(fluid, -0.2 * x - 0.3 * z, 0.0)
    options.update(viscosity=3, nu=1e-6, kernel=kernel, variable_dt=0,
                   dt=1e-8, kernel_correction=kernel_correction,
                   max_energy_growth=0)
    sim = Simulation(particles, nb=gen.nb, nbf=gen.nbf, options=options)
    sim.step(1)
    grads = np.stack([sim.field(k) for k in ("dudx", "dudz", "dwdx", "dwdz")])
    return grads[:, np.asarray(sim.kind) == FLUID], np.asarray(sim.z)[
        np.asarray(sim.kind) == FLUID]


@pytest.mark.parametrize("kernel", [2, 3, 5])
def test_kgc_makes_the_gradient_of_a_linear_field_exact(kernel):
    exact = np.array([0.3, 0.1, -0.2, -0.3])[:, None]
    plain, _ = linear_flow_gradients(0, kernel)
    kgc, _ = linear_flow_gradients(2, kernel)
    err_plain = np.abs(plain - exact).max(axis=0)
    err_kgc = np.abs(kgc - exact).max(axis=0)
    # the walls (dynamic boundaries at rest) are not part of the linear
    # field, so particles within 2h of them are off either way; the others
    # (about 60 of the 100) are exact with the correction, to the asymmetry
    # of M that the original's symmetrised M leaves (seen: 3e-6), and none
    # is without it (the free surface and the lattice's edges)
    n = err_plain.size
    assert np.sum(err_kgc < 1e-4) >= 0.5 * n
    assert np.sum(err_plain < 1e-4) <= 0.05 * n
    assert np.median(err_kgc) < 1e-5 < 1e-2 < np.median(err_plain)


def test_kgc_runs_the_dam_break_and_conserves_mass():
    case = parse_case_text(BOX.format(bc_lines=BC_LINES[2]), "box.txt")
    sim = Simulation.from_sphysics_case(case, kernel_correction=2)
    e0 = sim.energy()
    sim.step(50)
    assert np.isfinite(sim.u).all()
    e1 = sim.energy()
    assert abs((e1[1] + e1[2]) - (e0[1] + e0[2])) < 0.01 * (e0[1] + e0[2])


def test_case_file_options_reach_the_core():
    text = BOX.format(bc_lines=BC_LINES[2])
    lines = text.splitlines()
    lines[2] = "2   time stepping: Verlet\n17  ndt_VerletPerform"
    lines[4] = "2   kernel correction: gradient"
    lines[7] = "1   vorticity"
    lines[8] = "3   equation of state: Morris"
    case = parse_case_text("\n".join(lines) + "\n", "box.txt")
    sim = Simulation.from_sphysics_case(case)
    opts = sim.options
    assert (opts["algorithm"], opts["ndt_verlet"], opts["kernel_correction"],
            opts["vorticity"], opts["eos"]) == (2, 17, 2, 1, 3)
