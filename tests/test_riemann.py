"""The pair Riemann solvers (Vila conservative, Parshikov non-conservative).

Formula tests call the core's HLLC state and beta-minmod limiter directly and
compare with values computed by hand from the formulas of the SPHysics guide
(1.10) and Toro's HLLC; scene tests run the original's Case7 geometry (Vila
with TVD) and its Parshikov and first-order variants for a few steps.
"""

import numpy as np
import pytest

from refpaths import CASES, reference
from sphysics2d import _core
from sphysics2d.input.casefile import CaseFileError, UnsupportedFeature, parse_case_text
from sphysics2d.simulation import Simulation
from sphysics2d.input.sphysics_bridge import check_solver_support

RHO0, GAMMA = 1000.0, 7.0
C0 = 30.0
B = RHO0 * C0**2 / GAMMA


def tait_p(rho):
    return B * ((rho / RHO0) ** 7 - 1)


def tait_c(rho):
    return C0 * (rho / RHO0) ** 3


def solve(left, right, s0=0.0, eos=1, rho0=RHO0, b=B, gamma=GAMMA,
          slopes=((0.0, 0.0, 0.0),)):
    """HLLC states of a list of (rho, u, w, E) pairs; limiter of slopes."""
    left = np.atleast_2d(np.asarray(left, float))
    right = np.atleast_2d(np.asarray(right, float))
    n = len(left)
    sl = np.asarray(slopes, float)
    sl = np.resize(sl, (n, 3))
    out = _core.testing.riemann_values(eos, rho0, b, gamma, *left.T, *right.T,
                                   np.full(n, s0), 1.5, sl[:, 0], sl[:, 1],
                                   sl[:, 2])
    return [np.asarray(v) for v in out]


def energy(rho, u, w, e_int=0.0):
    return rho * (e_int + 0.5 * (u * u + w * w))


def test_equal_states_are_returned_unchanged():
    state = (1001.0, 0.3, -0.2, energy(1001.0, 0.3, -0.2))
    ra, ua, wa, ea, *_ = solve([state], [state], s0=0.3)
    assert ra[0] == pytest.approx(1001.0, rel=1e-12)
    assert ua[0] == pytest.approx(0.3, rel=1e-9)
    assert wa[0] == pytest.approx(-0.2, rel=1e-12)


def test_tait_compression_matches_hand_computed_star_state():
    # two particles approaching at 0.1 m/s each: the star state from the
    # two-rarefaction sound speed, then the HLLC star-left state
    rl, ul, rr, ur = 1000.5, 0.1, 1000.0, -0.1
    cl, cr = tait_c(rl), tait_c(rr)
    u_star = 0.5 * (ul + ur) + (cl - cr) / (GAMMA - 1)
    c_star = 0.5 * (cl + cr) + 0.25 * (GAMMA - 1) * (ul - ur)
    rho_star = RHO0 * (c_star / C0) ** (1 / 3)
    p_star = tait_p(rho_star)
    assert p_star > tait_p(rl)          # a shock on both sides
    # Tait shocks: rho_star > rho_k, so the factor q falls back to 1
    sl = ul - cl
    q = rl * (sl - ul) / (sl - u_star)
    el = energy(rl, ul, 0.0)
    e_star = q * (el / rl + (u_star - ul) * (u_star + tait_p(rl) / (rl * (sl - ul))))
    ra, ua, wa, ea, *_ = solve([(rl, ul, 0.05, energy(rl, ul, 0.05))],
                               [(rr, ur, 0.0, energy(rr, ur, 0.0))], s0=0.0)
    assert u_star >= 0
    assert ra[0] == pytest.approx(q, rel=1e-12)
    assert ua[0] == pytest.approx(u_star, rel=1e-12)
    assert wa[0] == pytest.approx(0.05, rel=1e-12)   # tangential: upwind side
    # the E check without the tangential part (tested above)
    ra2, ua2, wa2, ea2, *_ = solve([(rl, ul, 0.0, el)],
                                   [(rr, ur, 0.0, energy(rr, ur, 0.0))])
    assert ea2[0] == pytest.approx(e_star, rel=1e-12)


def test_compression_raises_and_expansion_lowers_the_density():
    ra, ua, *_ = solve([(1000.0, 0.2, 0.0, energy(1000.0, 0.2, 0.0))],
                       [(1000.0, -0.2, 0.0, energy(1000.0, -0.2, 0.0))])
    assert ra[0] > 1000.0 and abs(ua[0]) < 1e-12
    # acoustic estimate: p* - p = rho c du (du = 0.2 here)
    assert tait_p(ra[0]) == pytest.approx(RHO0 * C0 * 0.2, rel=0.05)
    ra, ua, *_ = solve([(1000.0, -0.2, 0.0, energy(1000.0, -0.2, 0.0))],
                       [(1000.0, 0.2, 0.0, energy(1000.0, 0.2, 0.0))])
    assert ra[0] < 1000.0 and abs(ua[0]) < 1e-12


def test_supersonic_ray_takes_the_upwind_state():
    left = (1000.2, 0.0, 0.0, energy(1000.2, 0.0, 0.0))
    right = (1000.0, 0.0, 0.0, energy(1000.0, 0.0, 0.0))
    ra, ua, wa, ea, *_ = solve([left], [right], s0=-2 * C0)
    assert ra[0] == left[0] and ua[0] == 0.0      # the ray left of S_L
    ra, ua, wa, ea, *_ = solve([left], [right], s0=2 * C0)
    assert ra[0] == right[0]                      # right of S_R


def test_ideal_gas_uses_the_acoustic_star_state():
    gamma = 1.4
    # Sod's states; p = rho (gamma - 1) e
    rl, pl, rr, pr = 1.0, 1.0, 0.125, 0.1
    el = energy(rl, 0.0, 0.0, pl / (rl * (gamma - 1)))
    er = energy(rr, 0.0, 0.0, pr / (rr * (gamma - 1)))
    cl, cr = np.sqrt(gamma * pl / rl), np.sqrt(gamma * pr / rr)
    u_star = (pl - pr) / (rl * cl + rr * cr)
    sl = -cl                       # a rarefaction on the left: q = 1
    q = rl * sl / (sl - u_star)
    ra, ua, wa, ea, *_ = solve([(rl, 0.0, 0.0, el)], [(rr, 0.0, 0.0, er)],
                               eos=2, rho0=1.0, b=1.0, gamma=gamma)
    assert ua[0] == pytest.approx(u_star, rel=1e-12)
    assert ra[0] == pytest.approx(q, rel=1e-12)


@pytest.mark.parametrize("a, b, d, expect", [
    (0.1, 0.1, 0.5, (0.1, 0.1)),        # smooth and equal slopes
    (0.1, 0.2, 0.5, (0.15, 0.15)),      # unequal: beta times the smaller
    (0.1, -0.1, 0.5, (0.0, 0.0)),       # an extremum: first order
    (0.4, 0.3, 0.2, (0.1, 0.0)),        # would overshoot: half of d to i
    (-0.3, -0.4, -0.2, (0.0, -0.1)),    # the same, decreasing
    (0.0, 0.0, 0.0, (0.0, 0.0)),
])
def test_beta_minmod_limiter(a, b, d, expect):
    *_, li, lj = solve([(1000.0, 0, 0, 0)], [(1000.0, 0, 0, 0)],
                       slopes=[(a, b, d)])
    # beta = 1.5: max(0, min(1.5 a, b), min(a, 1.5 b)) for b > 0
    assert (li[0], lj[0]) == pytest.approx(expect, abs=1e-15)


# ----------------------------------------------------------- scene tests
def case7(**overrides):
    folder = reference("Case7_early")
    return Simulation.from_sphysics_case(next(folder.glob("Case*.txt")),
                                         search_dirs=[CASES], **overrides)


@pytest.mark.parametrize("algorithm, tol", [(1, 1e-13), (3, 1e-10)])
def test_vila_conserves_mass_and_evolves_particle_masses(algorithm, tol):
    # pair fluxes are antisymmetric: predictor-corrector keeps the total mass
    # to round-off; the original's symplectic corrector updates the mass as
    # m_old (2 m + dm dt)/(2 m - dm dt), which conserves it to second order
    sim = case7(algorithm=algorithm)
    m0 = sim.mass[sim.nb:].copy()
    sim.step(10)
    m = sim.mass[sim.nb:]
    assert abs(m.sum() - m0.sum()) <= tol * m0.sum()
    assert np.abs(m - m0).max() > 1e-7          # while the particles' change
    assert sim.memory()["optional physics"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("solver, tvd, tol", [(2, 1, 0.01), (1, 0, 0.1),
                                              (2, 0, 0.1)])
def test_variants_agree_with_vila_tvd_over_the_first_steps(solver, tvd, tol):
    # the same physics over 20 steps: Parshikov with TVD follows Vila with
    # TVD to 1 % of the largest velocity (a bottom particle where the flat
    # floor meets the slope, pushed by the repulsive walls); the first-order
    # variants, more dissipative, to 10 % for 99 % of the particles
    ref = case7()
    ref.step(20)
    sim = case7(riemann=solver, tvd=tvd)
    sim.step(20)
    scale = np.abs(ref.u[ref.nb:]).max()
    assert scale > 1e-2
    diff = np.abs(sim.u[sim.nb:] - ref.u[ref.nb:])
    measure = diff.max() if tvd else np.percentile(diff, 99)
    assert measure < tol * scale
    assert np.isfinite(sim.p).all()


def test_parshikov_runs_with_laminar_plus_sps():
    sim = case7(riemann=2, viscosity=3)
    sim.step(5)
    assert np.isfinite(sim.u).all() and sim.field("dudx").any()


def _case7_with(line_no, answer):
    """Case7_early's text with the answer on line line_no (1-based) replaced."""
    lines = next(reference("Case7_early").glob("Case*.txt")).read_text().splitlines()
    prompt = lines[line_no - 1].split(None, 1)[1]
    lines[line_no - 1] = f"{answer}  {prompt}"
    return "\n".join(lines) + "\n"


def test_case_files_the_original_refuses_are_refused_with_the_line():
    # line 3: the time-stepping algorithm; Vila with Verlet makes the
    # original's generator stop
    # (the original's generator writes the input files, then stops)
    case = parse_case_text(_case7_with(3, "2\n40  ndt_VerletPerform"),
                           "Case7v.txt")
    with pytest.raises(CaseFileError, match="Verlet") as err:
        check_solver_support(case)
    assert "Case7v.txt:58" in str(err.value)
    # line 6: SPS with Vila
    with pytest.raises(CaseFileError, match="SPS"):
        check_solver_support(parse_case_text(_case7_with(6, 3), "Case7s.txt"))


def test_vila_with_dynamic_boundaries_is_refused_with_the_reason():
    # line 12: dynamic boundaries; line 13 then asks for ndt_DBCPerform
    text = _case7_with(13, 1).splitlines()
    text[11] = "2  " + text[11].split(None, 1)[1]
    case = parse_case_text("\n".join(text) + "\n", "Case7d.txt")
    with pytest.raises(UnsupportedFeature, match="dynamic boundaries"):
        check_solver_support(case)


def test_core_refuses_combinations_the_solvers_do_not_have():
    with pytest.raises(Exception, match="repulsive boundaries"):
        case7(bc=2, ndt_dbc=1)
    with pytest.raises(Exception, match="predictor-corrector or symplectic"):
        case7(algorithm=2, ndt_verlet=40)
    with pytest.raises(Exception, match="no SPS"):
        case7(viscosity=3)
    with pytest.raises(Exception, match="beta_lim"):
        case7(beta_lim=3.0)


def test_parshikov_with_floating_bodies_follows_vila():
    """Case6's three bodies in waves with Parshikov's form in place of
    Vila's: over 30 steps the bodies fall as with Vila, to 1 %."""
    folder = reference("Case6_early")
    case = next(folder.glob("Case*.txt"))
    runs = []
    for solver in (1, 2):
        sim = Simulation.from_sphysics_case(case, search_dirs=[CASES],
                                            riemann=solver)
        sim.step(30)
        runs.append(np.array([[b["w"], b["z_centre"]] for b in sim.bodies]))
    vila, parshikov = runs
    assert np.abs(vila[:, 0]).min() > 0.01            # the bodies move
    assert np.abs(parshikov[:, 0] - vila[:, 0]).max() < 0.01 * np.abs(vila[:, 0]).max()
