"""Floating (rigid) bodies: SPHysics2D Case8 against the original, the
repulsive-wall variant on small tanks, the kinematics, and bad input.

Case8 (dynamic walls, two bodies, periodic in x) is compared with the
original's outputs in ``../shared/reference``; the repulsive (Monaghan)
variant, which the original uses in Case6 with a Riemann solver, runs here
on tanks without one, against hydrostatics and against Coulomb's law.
"""

from __future__ import annotations

import gzip

import numpy as np
import pytest

from refpaths import reference
from sphysics2d.input.casefile import CaseFileError
from sphysics2d.core import SPHError
from sphysics2d.input.generator import generate
from sphysics2d.input.casefile import read_case_file
from sphysics2d.io.outputs import SphysicsWriter
from sphysics2d.simulation import Simulation
from sphysics2d.input.sphysics_bridge import solver_inputs
from sphysics2d.io.sphysics_io import (floating_bodies_restart_text,
                                    read_energy, read_floating_bodies,
                                    read_part_file)
from test_against_original import Recorder, run_case


# ---------------------------------------------------------------------------
# Case8 against the original
# ---------------------------------------------------------------------------

def body_centroid(state, first, last, x0, length):
    """Mean position of a body's particles, across the period in x."""
    x = np.asarray(state[first - 1:last, 0], dtype=float)
    z = np.asarray(state[first - 1:last, 1], dtype=float)
    x = x - length * np.round((x - x[0]) / length)
    return (x.mean() - x0) % length + x0, z.mean()


def test_case8_early_bodies_match_to_round_off():
    """Every step of Case8_early: the body particles' positions and
    velocities, and the final Floating_Bodies.RESTART, as the original's.

    (The fields of all particles and the DT lines are checked by
    test_against_original.py; here the bodies against their own velocity
    scale, some 0.02 m/s, far below the fluid's.)
    """
    folder = reference("Case8_early")
    sim, rec = run_case(folder)
    nbf, nb = sim.nbf, sim.nb
    assert (nbf, nb) == (1054, 1128) and sim.nbfm == 1054
    for fname, ours, _ in rec.frames:
        ref = read_part_file(folder / f"{fname}.gz")
        assert np.abs(ours[nbf:nb, :2] - ref[nbf:nb, :2]).max() <= 1e-7, fname
        vscale = np.abs(ref[nbf:nb, 2:4]).max()
        dv = np.abs(ours[nbf:nb, 2:4] - ref[nbf:nb, 2:4]).max()
        assert dv <= 1e-4 * vscale, (fname, dv / vscale)
    # body 1 falls freely, body 2 tips off the obstacle's edge: both moved
    b1, b2 = sim.bodies
    assert b1["wdot"] == pytest.approx(-9.81, rel=1e-6) and b1["w"] < -0.018
    assert b2["omega"] < -0.009 and b2["udot"] < 0
    nbfm, ref_bodies = read_floating_bodies(folder / "Floating_Bodies.RESTART")
    assert nbfm == 1054 and len(ref_bodies) == 2
    for ours, ref in zip(sim.bodies, ref_bodies):
        assert ours["last"] == ref["last"]
        assert ours["x_centre"] == pytest.approx(ref["x_centre"], abs=2e-7)
        assert ours["z_centre"] == pytest.approx(ref["z_centre"], abs=2e-7)
        for key in ("u", "w", "omega"):
            assert ours[key] == pytest.approx(ref[key], abs=5e-6), key


@pytest.mark.slow
def test_case8_first_second_energy_and_trajectories():
    """Case8 to t = 0.81 s (about 9 600 steps, 25 s): the fluid's kinetic and
    potential energy within 0.5 % RMS of the original's, each body's centre
    within 3 mm (0.1 dx) at every kept PART file.  (The bodies then go
    their chaotic ways: benchmarks/compare_case8.py runs the 3 s.)"""
    folder = reference("Case8")
    case_file = next(folder.glob("Case*.txt"))
    sim = Simulation.from_sphysics_case(case_file, tmax=0.81)
    rec = Recorder()
    sim.writers.append(rec)
    rec.energy(sim, [sim.energy()])
    sim.run()
    ours = np.array(rec.energy_lines)
    ref = read_energy(folder / "ENERGY")
    ref = ref[ref[:, 0] <= sim.time]
    for col in (1, 2):
        ours_i = np.interp(ref[:, 0], ours[:, 0], ours[:, col])
        rms = (np.sqrt(np.mean((ours_i - ref[:, col]) ** 2))
               / np.sqrt(np.mean(ref[:, col] ** 2)))
        assert rms <= 0.005, (col, rms)
    c = sim.clock
    x0, length = c["xmin_container"], c["xmax_container"] - c["xmin_container"]
    checked = 0
    for fname, state, _ in rec.frames:
        path = folder / f"{fname}.gz"
        if not path.exists() or fname == "EPART":
            continue
        refp = read_part_file(path)
        for b in sim.bodies:
            xo, zo = body_centroid(state, b["first"], b["last"], x0, length)
            xr, zr = body_centroid(refp, b["first"], b["last"], x0, length)
            dx = (xo - xr + length / 2) % length - length / 2
            assert abs(dx) <= 0.003 and abs(zo - zr) <= 0.003, (fname, dx, zo - zr)
        checked += 1
    assert checked >= 7
    # body 1 has crossed the periodic end and come back in at x ~ 0.8 m
    assert 0.5 < sim.bodies[0]["x_centre"] < 1.2


def test_floating_bodies_output_files(tmp_path):
    """Floating_Bodies.RESTART is written at every PART file in the
    original's list-directed layout; HDF5 frames hold the bodies' state."""
    h5py = pytest.importorskip("h5py")
    from sphysics2d.io.outputs import Hdf5Writer

    folder = reference("Case8_early")
    sim = Simulation.from_sphysics_case(next(folder.glob("Case*.txt")),
                                        tmax=2e-4)
    sim.writers.append(SphysicsWriter(tmp_path))
    sim.writers.append(Hdf5Writer(tmp_path / "case8.h5"))
    sim.run()
    sim.close()
    with h5py.File(tmp_path / "case8.h5") as f:
        frames = list(f["frames"].values())
        assert len(frames) >= 3
        last = frames[-1]["bodies"][()]
        assert last.shape == (2, 5)
        assert last[0, 1] == pytest.approx(sim.bodies[0]["z_centre"])
        assert last[1, 4] == pytest.approx(sim.bodies[1]["omega"])
    ours = (tmp_path / "Floating_Bodies.RESTART").read_text()
    ref = (folder / "Floating_Bodies.RESTART").read_text()
    # the same records and widths; the values at the end of a shorter run
    assert [len(l) for l in ours.splitlines()] == [len(l) for l in ref.splitlines()]
    assert ours.splitlines()[:9] == ref.splitlines()[:9]
    assert ours == floating_bodies_restart_text(1054, sim.bodies, False)
    # without bodies the original writes the empty record
    assert floating_bodies_restart_text(0, [], False) == \
        "           0\n           0\n"


#: The records of one body in Floating_Bodies.RESTART that do not change
#: during a run (number, mass, inertia, dimensions, density, specific
#: weight, friction; the centre and velocity lines 7, 8; the last particle)
CONSTANT_RECORDS = (0, 1, 2, 3, 4, 5, 6, 9)


@pytest.mark.parametrize("name", ["Case6_early", "Case8_early"])
def test_floating_bodies_restart_file_as_the_original(tmp_path, name):
    """Our full run's Floating_Bodies.RESTART against the original's: the
    layout of its full run (Case6: three bodies, REAL(8) centres; Case8:
    two, REAL(4)) line by line, the constant records as text; and its early
    run's, whose last PART file is EPART (so that the original's file at
    EPART and ours at the last PART hold the same time), the values too:
    centres within 2e-7 m (a REAL(4) rounding at 1 m; seen 6e-8), velocities
    within 5e-6 m/s, rotation rates within 1e-5 rad/s (seen 1.3e-6, 3.0e-6:
    the early runs agree to 1e-4 of the fluid's velocity scale)."""
    folder = reference(name)
    sim = Simulation.from_sphysics_case(next(folder.glob("Case*.txt")))
    sim.writers.append(SphysicsWriter(tmp_path))
    sim.run()
    double = name.startswith("Case6")
    path = tmp_path / "Floating_Bodies.RESTART"
    ours = path.read_text().splitlines()
    for ref_folder in (reference(name.split("_")[0]), folder):
        ref = (ref_folder / "Floating_Bodies.RESTART").read_text().splitlines()
        assert len(ours) == len(ref) == 2 + 10 * len(sim.bodies), ref_folder
        assert [len(l) for l in ours] == [len(l) for l in ref], ref_folder
        assert [len(l.split()) for l in ours] == [len(l.split()) for l in ref]
        assert ours[:2] == ref[:2]
        for k in range(len(sim.bodies)):
            for r in CONSTANT_RECORDS:
                line = 2 + 10 * k + r
                assert ours[line] == ref[line], (ref_folder, line + 1)
    _, mine = read_floating_bodies(path, double_centre=double)
    _, theirs = read_floating_bodies(folder / "Floating_Bodies.RESTART",
                                     double_centre=double)
    for k, (a, b) in enumerate(zip(mine, theirs)):
        for key, tol in (("x_centre", 2e-7), ("z_centre", 2e-7), ("u", 5e-6),
                         ("w", 5e-6), ("omega", 1e-5)):
            assert a[key] == pytest.approx(b[key], abs=tol), (k, key)
    # the run's bodies, as printed
    assert path.read_text() == floating_bodies_restart_text(
        sim.nbfm, sim.bodies, double)


def test_floating_bodies_restart_file_goes_with_restart(tmp_path):
    """Floating_Bodies.RESTART is replaced with RESTART at each PART file,
    not at EPART (the original also writes it at EPART and DETPART files,
    so that its RESTART and Floating_Bodies.RESTART then describe
    different times)."""
    folder = reference("Case8_early")
    case_file = next(folder.glob("Case*.txt"))
    sim = Simulation.from_sphysics_case(case_file, tmax=0.003, out=0.002)
    sim.writers.append(SphysicsWriter(tmp_path))
    at_part = []
    sim.run(callback=lambda s, event: at_part.append(s.bodies)
            if event == "part" else None)
    assert len(at_part) == 1 and sim.time > 0.0029
    text = (tmp_path / "Floating_Bodies.RESTART").read_text()
    assert text == floating_bodies_restart_text(1054, at_part[0], False)
    assert text != floating_bodies_restart_text(1054, sim.bodies, False)


def test_a_scene_without_bodies_pays_nothing_for_them():
    """The same Case8 particles without the bodies hold no body array and no
    boundary-pair flag; with them, only those."""
    folder = reference("Case8_early")
    gen = generate(read_case_file(next(folder.glob("Case*.txt"))))
    particles, options, gates, extras = solver_inputs(gen)
    with_bodies = Simulation(particles, nb=gen.nb, nbf=gen.nbf, options=options,
                             floating_bodies=extras["floating_bodies"])
    without = Simulation(particles, nb=gen.nb, nbf=gen.nbf, options=options)
    with_bodies.step(2)
    without.step(2)
    mw, mo = with_bodies.memory(), without.memory()
    assert mo["optional physics"] == 0 and mw["optional physics"] > 0
    assert mw["sweep"] - mo["sweep"] == 8 * gen.np_total   # the pair flag
    assert mw["rates"] == mo["rates"] and mw["particles"] == mo["particles"]
    assert without.bodies == [] and without.nbfm == 0


# ---------------------------------------------------------------------------
# Kinematics: a body in free flight, every stepping scheme
# ---------------------------------------------------------------------------

def free_flight_scene(algorithm, u=0.3, w=0.5, omega=2.0):
    """A ring of 8 body particles (no neighbour within 2h), a far fluid
    particle and four far corners of fixed wall."""
    corners = [(-5.0, -5.0), (5.0, -5.0), (-5.0, 5.0), (5.0, 5.0)]
    angles = np.arange(8) * np.pi / 4
    ring = [(0.2 * np.cos(a), 0.2 * np.sin(a)) for a in angles]
    pts = np.array(corners + ring + [(3.0, 3.0)])
    n = len(pts)
    x, z = pts[:, 0], pts[:, 1]
    uu, ww = np.zeros(n), np.zeros(n)
    uu[4:12] = u + omega * z[4:12]
    ww[4:12] = w - omega * x[4:12]
    particles = dict(x=x, z=z, u=uu, w=ww, rho=np.full(n, 1000.0),
                     mass=np.full(n, 1.0))
    options = dict(kernel=5, algorithm=algorithm, h=0.05, b=1e5, dt=1e-3,
                   variable_dt=0, tmax=10.0, out=100.0, ndt_dbc=1)
    body = dict(first=5, last=12, mass=2.0, inertia=0.08, x_centre=0.0,
                z_centre=0.0, u=u, w=w, omega=omega)
    return Simulation(particles, nb=12, nbf=4, options=options,
                      floating_bodies=[body])


@pytest.mark.parametrize("algorithm", [1, 2, 3, 4])
def test_free_flight_is_explicit_euler_of_the_body(algorithm):
    """Away from everything, a body keeps U and Omega, falls at g, and its
    particles move with U + Omega x r; it stays put in the first step (as
    the original), then takes two Euler half steps per step (predictor-
    corrector, symplectic) or one full step (Verlet, Beeman)."""
    sim = free_flight_scene(algorithm)
    g, dt, n = 9.81, 1e-3, 50
    sim.step(n)
    b = sim.bodies[0]
    moved = (n - 1) * dt
    assert b["u"] == pytest.approx(0.3, abs=1e-12)
    assert b["omega"] == pytest.approx(2.0, abs=1e-12)
    assert b["w"] == pytest.approx(0.5 - g * moved, abs=1e-10)
    assert b["x_centre"] == pytest.approx(0.3 * moved, abs=1e-10)
    sub = 2 if algorithm in (1, 3) else 1
    w, zc = 0.5, 0.0
    for _ in range(sub * (n - 1)):
        zc += dt / sub * w
        w -= g * dt / sub
    assert b["z_centre"] == pytest.approx(zc, abs=1e-10)
    x, z = np.asarray(sim.x[4:12]), np.asarray(sim.z[4:12])
    assert np.allclose(sim.u[4:12], b["u"] + b["omega"] * (z - b["z_centre"]),
                       atol=1e-12)
    assert np.allclose(sim.w[4:12], b["w"] - b["omega"] * (x - b["x_centre"]),
                       atol=1e-12)
    # the particles turned with the body, about 0.1 rad, and kept their
    # distance to its centre (to the first order of an Euler advection)
    r = np.hypot(x - b["x_centre"], z - b["z_centre"])
    assert np.allclose(r, 0.2, rtol=2e-3)
    angle = np.arctan2(z[0] - b["z_centre"], x[0] - b["x_centre"])
    assert angle == pytest.approx(-2.0 * moved, rel=2e-3)


# ---------------------------------------------------------------------------
# The repulsive-wall (Monaghan) variant on small tanks
# ---------------------------------------------------------------------------

TANK = """\
0  \t\t\tChoose Starting options:  0=new, 1=restart, 2=new with CheckPointg, 3=restart with CheckPointing
2  \t\t\tKernel: 1=gaussian, 2=quadratic; 3=cubic; 5=Wendland
3  \t\t\tTime-stepping algorithm: 1=predictor-corrector, 2=verlet, 3=symplectic, 4=Beeman
0  \t\t\tDensity Filter: 0=none, 1=Shepard filter, 2=MLS
0  \t\t\tKernel correction 0=None, 1=Kernel correction, 2=Gradient kernel Correction
1   \t\t\tViscosity treatment: 1=artificial; 2=laminar; 3=laminar + SPS
0.1   \t\tViscosity value( if visc.treatment=1 it's alpha, if not kinem. visc approx 1.e-6)
0                       vorticity printing ? (1=yes)
1    \t\t\tEquation of State: 1=Tait's equation, 2=Ideal Gas, 3= Morris
0.4     \t\tMaximum Depth (h_SWL) to calculate B
16     \t\t\tCoefficient of speed of sound (recommended 10 - 40 ) ??
1    \t\t\tBoundary Conditions: 1=Repulsive Force; 2=Dalrymple
0.0   \t\t\tWall viscosity value for Repulsive Force BC
1  \t\t\tGeometry of the zone:  1=BOX, 2=BEACH, 3=COMPLEX GEOMETRY
1  \t\t\tInitial Fluid Particle Structure: 1= SC, 2= BCC
1.0,0.6      \t\tBox dimension LX,LZ?
0.02,0.02   \t    \tSpacing dx,dz?
0    \t\t\tInclination of floor in X ( beta ) ??
0,0,0                   Periodic Lateral boundaries in X, Y, & Z-Directions ? (1=yes)
0    \t\t\tAdd wall
0     \t\t\tAdd obstacle (1=y)
0     \t\t\tAdd wavemaker (1=y)
0     \t\t\tAdd gate (1=y)
1   \t\t\tAdd Floating Body (1=yes)
1  \t\t\tType of Floating Object: (1) Square, (2) Antifer, (3) Other
{size}   \t\tEnter X & Z cylinderDimensions
{weight}    \t\t\tEnter specific Weight
{corner}   \t\tEnter x,z of Bottom Left Corner (x_BottomLeft, z_BottomLeft)
0.0, 0.0   \t\tEnter (x,z) shift of Centre of Gravity for use in Parallel Axis Theorem
{uw}   \t\tEnter initial U,W velocity of Object
0.0, 0.0   \t\tEnter initial Body Angle and Rotation Rate (Omega)  - Positive anticlockwise
{friction}   \t\t\tEnter coefficient of Friction
0    \t\t\tAdd another Floating Body (1=yes)
2      \t\t\tInitial conditions: 2) particles on a staggered grid
0      \t\t\tCorrect pressure at boundaries ?? (1=y)
{water_x}     \t\tCube containing particles :  XMin, Xmax ??
{water_z}    \t        Cube containing particles :  ZMin, Zmax ??
0     \t\t\tFill a new region
{tmax},0.05      \t        Input the tmax and out
0.   \t\t\tinitial time of outputting general data
0.0005,1.0,-1.0    \tFor detailed recording during RUN: out_detail, start, end
0.0001,1     \t\tInput dt?? , i_var_dt ??
0.2    \t\t\tCFL number (0.1-0.5)
0.92     \t\th=coefficient*sqrt(dx*dx+dz*dz):  coefficient ???
0   \t\t\tUse of Riemann Solver: 0=None, 1=Conservative (Vila), 2=NonConservative (Parshikov)
1  \t\t\tWhich compiler is desired: 1=gfortran, 2=ifort, 3=win_ifort, 4=Silverfrost FTN95
2  \t\t\tPrecision of XYZ Variables: 1=Single, 2=Double
"""

DX = 0.02


def tank(tmp_path, name, *, size="0.32, 0.12", weight="0.5",
         corner="0.34, 0.36", uw="0.0, 0.0", friction="0.0",
         water_x="0.02,0.98", water_z="0.02,0.4", tmax="2.0", **overrides):
    """A 1 m x 0.6 m tank of repulsive walls (SC lattice, dx = 2 cm, still
    water 0.4 m deep) with one rectangular body."""
    path = tmp_path / f"{name}.txt"
    path.write_text(TANK.format(size=size, weight=weight, corner=corner, uw=uw,
                                friction=friction, water_x=water_x,
                                water_z=water_z, tmax=tmax))
    return Simulation.from_sphysics_case(path, **overrides)


def history(sim, until=None):
    """(t, xc, zc, omega) of the body at every output time."""
    rows = []

    def record(s, event):
        b = s.bodies[0]
        rows.append((s.time, b["x_centre"], b["z_centre"], b["omega"]))

    sim.run(until=until, callback=record)
    return np.array(rows)


def equilibrium_centre(sim, width, height, weight, standoff):
    """Where Archimedes puts the body's centre in this tank: the fluid and
    the body's submerged part, each widened by the repulsive walls'
    stand-off (the fluid keeps about dx/2 off a wall of particles: the
    generator fills from dx above the floor, and 0.99 dx off a body), fill
    the tank to the water level; the body floats with weight / rho0 of it
    below that level."""
    n_fluid = int((np.asarray(sim.kind) == 2).sum())
    fluid_area = n_fluid * DX * DX
    tank_width = 0.98                    # fluid columns 0.02 .. 0.98
    submerged = weight * width * height  # m^2 of water displaced
    level = DX / 2 + (fluid_area + submerged) / tank_width
    draft = submerged / (width + 2 * standoff)
    bottom = level - draft + standoff    # the line of bottom particles
    return bottom + height / 2


@pytest.mark.slow
def test_repulsive_body_at_rest_stays_at_equilibrium(tmp_path):
    """A flat box (32 x 12 cm, specific weight 0.5, stable in roll) floating
    where Archimedes puts it stays there for 2 s: its centre within 0.25 dx
    at every output and, on average, within 0.15 dx of the equilibrium;
    no drift, no roll."""
    sim = tank(tmp_path, "rest")
    zeq = equilibrium_centre(sim, 0.32, 0.12, 0.5, DX / 2)
    # (starts 3 mm below it: the generator's lattice puts its bottom at 0.36)
    assert abs(sim.bodies[0]["z_centre"] - zeq) < 0.2 * DX
    h = history(sim)
    assert h[-1, 0] >= 2.0
    assert np.abs(h[:, 2] - zeq).max() <= 0.25 * DX
    assert abs(h[h[:, 0] > 0.5, 2].mean() - zeq) <= 0.15 * DX
    assert np.abs(h[:, 1] - 0.5).max() <= 0.05 * DX
    assert np.abs(h[:, 3]).max() <= 0.05


@pytest.mark.slow
def test_repulsive_body_dropped_in_settles(tmp_path):
    """The same box let go from 1 dx above the water falls in, heaves, and
    settles: after 2 s the heave is below a quarter of the drop and the
    centre between the equilibria of a fluid keeping 0 and dx/2 off it."""
    sim = tank(tmp_path, "drop", corner="0.34, 0.42")
    z0 = sim.bodies[0]["z_centre"]
    z_far = equilibrium_centre(sim, 0.32, 0.12, 0.5, DX / 2)
    z_near = equilibrium_centre(sim, 0.32, 0.12, 0.5, 0.0)
    h = history(sim)
    late = h[h[:, 0] > 1.5, 2]
    settled = late.mean()
    assert h[:, 2].min() < settled - 0.25 * (z0 - settled)   # it fell in
    assert late.max() - late.min() <= 0.25 * (z0 - settled)  # and settles
    assert z_near - 0.1 * DX <= settled <= z_far + 0.1 * DX
    assert np.abs(h[:, 1] - 0.5).max() <= 0.1 * DX


@pytest.mark.parametrize("friction", [0.0, 0.5])
def test_repulsive_body_slides_on_the_floor_with_coulomb_friction(tmp_path,
                                                                  friction):
    """A heavy box (specific weight 2) set down on a dry floor at 0.3 m/s:
    the floor's contact force catches it (it sinks into the contact layer
    at a few cm/s, not at g), and it slides on freely without friction or
    stops at the Coulomb rate mu g with mu = 0.5."""
    sim = tank(tmp_path, "slide", weight="2.0", corner="0.1, 0.04",
               uw="0.3, 0.0", friction=str(friction), water_x="0.8,0.98",
               water_z="0.02,0.1", tmax="0.2", out=0.01)
    rows = []
    sim.run(callback=lambda s, e: rows.append(
        (s.time, s.bodies[0]["u"], s.bodies[0]["w"], s.bodies[0]["z_centre"])))
    h = np.array(rows)
    # caught by the floor: free fall from 2 dx would reach 0.87 m/s
    assert np.abs(h[:, 2]).max() < 0.1
    assert h[:, 3].min() - 0.06 > 0.0              # the bottom above the floor
    if friction == 0.0:
        assert np.abs(h[:, 1] - 0.3).max() < 1e-3
    else:
        t_stop = h[np.argmax(h[:, 1] < 0.01), 0]
        assert t_stop == pytest.approx(0.3 / (0.5 * 9.81), rel=0.25)
        # decelerating at about mu g while it slides
        sliding = h[(h[:, 1] > 0.05) & (h[:, 1] < 0.25)]
        rate = -np.polyfit(sliding[:, 0], sliding[:, 1], 1)[0]
        assert rate == pytest.approx(0.5 * 9.81, rel=0.2)


# ---------------------------------------------------------------------------
# Bad input: the message names the file, the line and the value
# ---------------------------------------------------------------------------

GOOD_FB = """\
           1
        1054
           1
   62.5000000
  0.651041687
  0.250000000      0.250000000
   1000.00000
   1.00000000
  0.200000003
   3.62500000      0.625000000
   0.00000000       0.00000000       0.00000000
        1090
           2
   62.5000000
  0.651041687
  0.250000000      0.250000000
   1000.00000
   1.00000000
   0.00000000
   1.00000000       2.13499999
   0.00000000       0.00000000       0.00000000
        1128
"""


def test_floating_bodies_file_reads_as_the_original():
    nbfm, bodies = read_floating_bodies("Floating_Bodies.txt", GOOD_FB,
                                        nbf=1054, nb=1128)
    assert nbfm == 1054 and [(b["first"], b["last"]) for b in bodies] == \
        [(1055, 1090), (1091, 1128)]
    assert bodies[0]["friction"] == float(np.float32(0.2))
    assert bodies[1]["z_centre"] == float(np.float32(2.135))


@pytest.mark.parametrize("line, new, message", [
    (22, "        1200", "Floating_Bodies.txt:22: body 2 ends at particle 1200"),
    (12, "        1054", "Floating_Bodies.txt:12: body 1 ends at particle 1054"),
    (13, "           3", "Floating_Bodies.txt:13: body number 3: body 2 expected"),
    (15, "  -0.651041687", "Floating_Bodies.txt:15: body 2: the inertia must "
                           "be positive; got -0.651"),
    (9, "  -0.2", "Floating_Bodies.txt:9: body 1: the friction coefficient"),
    (2, "        1200", "Floating_Bodies.txt:2: nbfm = 1200"),
    (10, "   3.6250000", "Floating_Bodies.txt:10: body 1: centre: 2 value"),
    (11, "   0.0  x  0.0", "Floating_Bodies.txt:11: body 1: velocity: cannot read"),
])
def test_a_wrong_floating_bodies_file_names_line_and_value(line, new, message):
    lines = GOOD_FB.splitlines()
    lines[line - 1] = new
    with pytest.raises(CaseFileError) as err:
        read_floating_bodies("Floating_Bodies.txt", "\n".join(lines) + "\n",
                             nbf=1054, nb=1128)
    assert str(err.value).startswith(message), str(err.value)


def test_bad_bodies_through_the_api_are_refused_with_their_values():
    base = free_flight_scene(1)
    particles = {k: np.array(getattr(base, k)) for k in ("x", "z", "u", "w",
                                                         "rho", "mass")}
    options = dict(kernel=5, h=0.05, b=1e5, dt=1e-3, tmax=1.0)
    body = dict(first=5, last=12, mass=2.0, inertia=0.08, x_centre=0.0,
                z_centre=0.0)
    with pytest.raises(SPHError, match=r"floating body 1: particles 3\.\.12 "
                       r"are not two or more of the moving boundary particles "
                       r"5\.\.12"):
        Simulation(particles, nb=12, nbf=4, options=options,
                   floating_bodies=[dict(body, first=3)])
    with pytest.raises(SPHError, match="floating body 1 needs a positive mass"):
        Simulation(particles, nb=12, nbf=4, options=options,
                   floating_bodies=[dict(body, mass=0.0)])
    with pytest.raises(SPHError, match=r"floating body 2 \(particles 10\.\.12\) "
                       r"must start right after body 1, which ends at "
                       r"particle 8"):
        Simulation(particles, nb=12, nbf=4, options=options,
                   floating_bodies=[dict(body, last=8),
                                    dict(body, first=10, last=12)])
    from sphysics2d.simulation import GateSpec
    with pytest.raises(SPHError, match=r"the gate particles 5\.\.8 overlap the "
                       r"floating bodies' particles 7\.\.12"):
        Simulation(particles, nb=12, nbf=4, options=options,
                   gates=[GateSpec(5, 8, 0.0, 1.0)],
                   floating_bodies=[dict(body, first=7)])


def test_a_bad_body_in_a_case_file_names_its_line(tmp_path):
    path = tmp_path / "tank.txt"
    path.write_text(TANK.format(size="0.32, 0.12", weight="0.5",
                                corner="0.34, 0.36", uw="0.0, 0.0",
                                friction="-0.2", water_x="0.02,0.98",
                                water_z="0.02,0.4", tmax="1.0"))
    with pytest.raises(CaseFileError, match=r"tank\.txt:32: coefficient of "
                       r"friction must be zero or positive; got '-0\.2'"):
        Simulation.from_sphysics_case(path)
    path.write_text(TANK.format(size="0.01, 0.12", weight="0.5",
                                corner="0.34, 0.36", uw="0.0, 0.0",
                                friction="0.0", water_x="0.02,0.98",
                                water_z="0.02,0.4", tmax="1.0"))
    with pytest.raises(CaseFileError, match=r"tank\.txt:26: the floating body "
                       r"0\.01 x 0\.12 does not span one particle spacing"):
        Simulation.from_sphysics_case(path)
