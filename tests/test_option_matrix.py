"""Every combination of the original's options on a tiny box.

kernel x stepping x filter x kernel correction x viscosity x boundaries x
Riemann solver: each combination either runs 50 steps with finite fields,
no particle lost and its mechanical energy bounded, or is refused with a
message that names the conflict, where the original refuses it (or, for
Vila's form with dynamic boundaries, where the original builds a scheme
that divides every force by rho: see ``sphysics_bridge``).

One combination the original runs is unstable: Parshikov with Verlet (see
the test).
"""

import itertools
import re

import numpy as np
import pytest

from sphysics2d.input.casefile import parse_case_text
from sphysics2d.core import SPHError
from sphysics2d.simulation import Simulation

# every combination of the original's options: about a minute
pytestmark = pytest.mark.slow

BOX = """0   start
5   kernel
1   time stepping
0   density filter
0   kernel correction
1   viscosity
0.1 alpha
0   vorticity
1   equation of state
0.2 h_SWL
10  coef
{bc_lines}
1   geometry: box
1   lattice
0.4,0.4    LX, LZ
0.02,0.02  dx, dz
0   slope
0,0,0   periodic
0   wall
0   obstacle
0   wavemaker
0   gate
0   floating body
2   fluid blocks
0   boundary pressure correction
0.02,0.2   x from / to
0.02,0.2   z from / to
0   another region
1.0,0.5    tmax, out
0.   first output
0.5,1.0,-1.0  detailed output
0.0001,1   dt, variable
0.2  CFL
0.92 h coefficient
0    Riemann solver
1    compiler
2    precision
"""

BC_LINES = {1: "1   repulsive\n2.0e-4  wall viscosity", 2: "2   dynamic\n1   ndt_DBC"}


def simulation(bc, **options):
    case = parse_case_text(BOX.format(bc_lines=BC_LINES[bc]), f"box_bc{bc}.txt")
    return Simulation.from_sphysics_case(case, **options)


def expected_refusal(riemann, viscosity, density_filter, bc, algorithm):
    """The pattern of the message a refused combination must give, or None."""
    if riemann == 0:
        return None
    if viscosity == 1:
        return "artificial viscosity"
    if density_filter:
        return "density filter"
    if bc == 2:
        return "repulsive boundaries"
    if riemann == 1 and algorithm in (2, 4):
        return "predictor-corrector or symplectic"
    if riemann == 1 and viscosity == 3:
        return "no SPS"
    return None


def mechanical_energy(sim):
    e = sim.energy()
    return e[1] + e[2]


@pytest.mark.parametrize("bc, riemann", [(1, 0), (2, 0), (1, 1), (2, 1),
                                         (1, 2), (2, 2)])
def test_every_combination_runs_or_is_refused(bc, riemann):
    failures = []
    ran = refused = 0
    for kernel, algorithm, density_filter, correction, viscosity in \
            itertools.product((1, 2, 3, 5), (1, 2, 3, 4), (0, 1, 2), (0, 1, 2),
                              (1, 2, 3)):
        label = (f"kernel {kernel} stepping {algorithm} filter {density_filter} "
                 f"correction {correction} viscosity {viscosity}")
        options = dict(kernel=kernel, algorithm=algorithm,
                       density_filter=density_filter, ndt_filter=10,
                       kernel_correction=correction, viscosity=viscosity,
                       riemann=riemann, tvd=1 if riemann else 0, beta_lim=1.5,
                       ndt_verlet=40, sps_dp=0.0141)
        options["alpha" if viscosity == 1 else "nu"] = 0.1 if viscosity == 1 else 1e-6
        refusal = expected_refusal(riemann, viscosity, density_filter, bc,
                                   algorithm)
        try:
            sim = simulation(bc, **options)
        except SPHError as err:
            if refusal is None or not re.search(refusal, str(err)):
                failures.append(f"{label}: refused ({err})")
            refused += 1
            continue
        if refusal is not None:
            failures.append(f"{label}: ran, but should be refused ({refusal})")
            continue
        e0 = mechanical_energy(sim)
        # Parshikov's dissipative pair terms integrated by Verlet's leapfrog
        # (phi(n+1) = phi(n-1) + 2 dt dphi/dt) grow: a central step of a
        # diffusion is unstable; the original runs it too.  It must grow or
        # be stopped by a guard (energy or density), never run on silently.
        leapfrog = riemann == 2 and algorithm == 2
        try:
            sim.step(50)
        except SPHError as err:
            if not (leapfrog and re.search('guard "(energy|density)"', str(err))):
                failures.append(f"{label}: stopped: {err}")
            ran += 1
            continue
        ran += 1
        if leapfrog:
            if not mechanical_energy(sim) > e0:
                failures.append(f"{label}: Parshikov + Verlet did not grow")
            continue
        fields = np.concatenate([sim.x, sim.z, sim.u, sim.w, sim.rho, sim.p])
        if not np.isfinite(fields).all():
            failures.append(f"{label}: non-finite fields")
        elif sim.clock["lost"]:
            failures.append(f"{label}: {sim.clock['lost']} particles lost")
        elif not abs(mechanical_energy(sim) - e0) <= 0.01 * e0:
            failures.append(f"{label}: energy {e0:.5g} -> "
                            f"{mechanical_energy(sim):.5g}")
    assert not failures, f"{len(failures)} of {ran + refused + len(failures)}:\n" \
        + "\n".join(failures[:20])
    assert ran + refused == 4 * 4 * 3 * 3 * 3
    if riemann == 0 or bc == 1:
        assert ran > 0
