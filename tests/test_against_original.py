"""The same case file gives the original's particles, time steps and fields.

The original SPHysics2D computes in single precision (Cases 1, 2 and 8 hold
single-precision positions too); this port computes in double.  Over the
first steps the two therefore agree to the original's own round-off.  Each
tolerance below is that round-off, derived from the single-precision
epsilon eps = 2**-23 and the number n of steps taken, never from what one
machine printed; each is relative to the field's largest magnitude in the
reference.  Every step the original rounds each field to single precision
and forms its rates from sums over some twenty neighbours; the roundings
recur every step with the same bias, so their effect grows linearly, as
K eps n, where K counts what reaches the field in one step:

* x, z: K = 1 (the update x + dt u, rounded once);
* rho: K = 4 (the continuity sum and the update: a few roundings of rho);
* p = B ((rho/rho0)^gamma - 1) amplifies rho's error by
  d p / d rho times rho over the pressure's scale, rho0 c0^2 / p_scale, so
  its tolerance is rho's times that (c0 from the run; c0 = coef sqrt(g h),
  so Case8's coefficient of 20 widens it four times against Case1's 10);
* u, w: K = 1, with the velocity measured against the sound speed: the
  accelerations are sums of pressure terms of order c0^2 / h that nearly
  cancel against gravity, so an error of eps in a density moves a velocity
  by eps c0 a step: eps n c0 / u_scale;
* mass: constant, so only the 8 printed digits of the PART files: 1e-7;
* DT lines: dt_new and dt_2 come from single-precision maxima of the force
  and the sound speed, a handful of roundings: 16 eps; the time is a sum of
  such steps, each rounded again: (16 + n) eps.

The conservative Riemann form (Vila, Cases 6 and 7) forms its star state's
velocity as (c_i - c_j) / (gamma - 1) plus the mean: a difference of two sound
speeds of some 20-70 m/s against velocities of 1e-2 m/s, in single precision,
and its particle masses evolve with the density.  For it K = 16 for rho,
mass, u and w (four times the water cases' roundings per pair, as the star
state adds a reconstruction and a flux to each pair).

Measured on an AMD EPYC (Zen 5) with the native build, the errors of the
seven cases reach at most a quarter of these bounds (x, z 0.24 of theirs,
rho 0.24, u and w 0.24; 0.40 for w in the Riemann Case6): the margin is for
other CPUs and builds, whose double-precision round-off differs.

Two differences are known and left out of the velocity checks:
- by design, gate particles parked at the top of the domain are at rest
  here; the original keeps reporting the gate speed (Case2);
- the original's wedge velocity is (x - x_old) / dt with x_old a REAL*4
  copy of a REAL*8 position (an implicitly typed variable), which puts an
  error of about 1e-3 m/s on every wedge particle (Case4); here both are
  double.  The wedge particles are left out, and the fluid next to the
  wedge, which that error drives, is checked with K = 8 for u and w.

Case8's floating bodies are checked against their own velocity scale in
test_floating_bodies.py.
"""

import numpy as np
import pytest

from refpaths import CASES, reference
from sphysics2d.analysis.measures import surge_front
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import read_dt, read_energy, read_part_file

#: The single-precision epsilon of the original's arithmetic.
EPS = float(np.finfo(np.float32).eps)
COLS = ("x", "z", "u", "w", "rho", "p", "mass")
#: K of each field (see the module doc): errors grow as K eps n.
K_WATER = {"x": 1, "z": 1, "u": 1, "w": 1, "rho": 4}
#: the conservative Riemann form's star state (Cases 6, 7)
K_RIEMANN = {"x": 1, "z": 1, "u": 16, "w": 16, "rho": 16, "mass": 16}
#: next to the original's single-precision wedge velocity (Case4)
K_WEDGE = dict(K_WATER, u=8, w=8)
#: the printed digits of a constant mass
MASS_TOL = 1e-7


def tolerances(sim, ref, n):
    """The tolerance of each column after n steps (the module doc)."""
    if sim.options.get("riemann", 0) == 1:
        k = K_RIEMANN
    elif getattr(sim, "_wedges", ()):
        k = K_WEDGE
    else:
        k = K_WATER
    scale = np.abs(ref).max(axis=0)
    c0 = sim.clock["c0"]
    tol = {key: k[key] * EPS * n for key in ("x", "z", "rho")}
    for c, key in ((2, "u"), (3, "w")):
        tol[key] = k[key] * EPS * n * c0 / scale[c]
    tol["p"] = tol["rho"] * sim.options["rho0"] * c0**2 / scale[5]
    tol["mass"] = k["mass"] * EPS * n if "mass" in k else MASS_TOL
    return tol


class Recorder:
    """Keeps every PART/EPART state and its clock in memory."""

    def __init__(self):
        self.frames = []
        self.energy_lines = []

    def start(self, sim): pass
    def detail(self, sim, index): pass
    def log(self, sim, line): pass
    def stopped(self, sim, message): pass
    def close(self, sim): pass

    def energy(self, sim, lines):
        self.energy_lines.extend(np.asarray(lines).tolist())

    def part(self, sim, index):
        self.frames.append((f"PART_{index:04d}", sim.state_array(), sim.clock))

    def final(self, sim):
        self.frames.append(("EPART", sim.state_array(), sim.clock))


def run_case(folder, **overrides):
    case_file = next(folder.glob("Case*.txt"))
    sim = Simulation.from_sphysics_case(case_file, search_dirs=[CASES], **overrides)
    rec = Recorder()
    sim.writers.append(rec)
    rec.energy(sim, [sim.energy()])
    sim.run()
    return sim, rec


EARLY = ["Case1_early", "Case2_early", "Case3_early", "Case4_early",
         "Case6_early", "Case7_early", "Case8_early"]
#: the cases the single-precision core runs (no Riemann solver)
EARLY_SINGLE = ["Case1_early", "Case2_early", "Case3_early", "Case4_early",
                "Case8_early"]


@pytest.mark.parametrize("name, precision",
                         [(n, "double") for n in EARLY]
                         + [(n, "single") for n in EARLY_SINGLE])
def test_early_steps_match_to_round_off(name, precision):
    """Against the original to its round-off; the single-precision core
    has round-off of its own as large, so its bounds are twice as wide."""
    folder = reference(name)
    single = precision == "single"
    sim, rec = run_case(folder, **({"precision": 1} if single else {}))
    widen = 2.0 if single else 1.0
    wedge = np.zeros(sim.np, dtype=bool)
    for wg in getattr(sim, "_wedges", ()):
        wedge[wg["first"] - 1:wg["last"]] = True
    ref_dt = read_dt(folder / "DT")
    n_part = len(list(folder.glob("PART_*.gz")))
    assert len(rec.frames) == n_part + 1          # PART files and EPART
    assert len(ref_dt) == len(rec.frames)
    parked = np.zeros(sim.np, dtype=bool)
    for g in sim.gates:
        parked[g.first - 1:g.last] = True
    for k, (fname, ours, clock) in enumerate(rec.frames):
        ref = read_part_file(folder / f"{fname}.gz")
        assert ours.shape == ref.shape
        n = max(clock["itime"], 1)
        tols = {key: widen * v for key, v in tolerances(sim, ref, n).items()}
        scale = np.abs(ref).max(axis=0)
        for c, key in enumerate(COLS):
            diff = np.abs(ours[:, c] - ref[:, c])
            if key == "w":
                top = parked & (ref[:, 1] >= clock["zmax_ini"] - 1e-6)
                diff = np.where(top, 0.0, diff)
            if key in ("u", "w"):
                diff = np.where(wedge, 0.0, diff)
            assert diff.max() <= tols[key] * scale[c], (
                fname, key, n, diff.max() / scale[c], tols[key])
        t, dt1, dt2, dt_new = ref_dt[k]
        assert clock["time"] == pytest.approx(t, rel=widen * (16 + n) * EPS)
        assert clock["dt_new"] == pytest.approx(dt_new, rel=widen * 16 * EPS)
        assert clock["dt_2"] == pytest.approx(dt2, rel=widen * 16 * EPS)


def energy_rms_error(rec, folder, col):
    """RMS difference of ENERGY column col, relative to the reference's RMS."""
    ours = np.array(rec.energy_lines)
    ref = read_energy(folder / "ENERGY")
    ours_i = np.interp(ref[:, 0], ours[:, 0], ours[:, col])
    return (np.sqrt(np.mean((ours_i - ref[:, col]) ** 2))
            / np.sqrt(np.mean(ref[:, col] ** 2)))


@pytest.mark.slow
def test_case1_full_run_energy_and_front():
    """Case1 to 3 s: ENERGY within 1 % RMS, surge front within 0.5 dx before impact."""
    folder = reference("Case1")
    sim, rec = run_case(folder)
    for col in (1, 2):   # fluid kinetic and potential energy
        assert energy_rms_error(rec, folder, col) <= 0.01, col
    dx = 0.03
    kinds = np.asarray(sim.kind)
    checked = 0
    for fname, state, clock in rec.frames:
        path = folder / f"{fname}.gz"
        if not path.exists():
            continue
        refp = read_part_file(path)
        front_ref = surge_front(refp[:, 0], refp[:, 1], kinds)
        if front_ref > 4.0 - 0.03 - 2 * dx:     # the front has reached the wall
            break
        front = surge_front(state[:, 0], state[:, 1], kinds)
        assert abs(front - front_ref) <= 0.5 * dx, (fname, front, front_ref)
        checked += 1
    assert checked >= 3
    # the original lost one particle through the right wall at t = 0.7527 s
    assert sim.clock["lost"] <= 2


@pytest.mark.slow
def test_case2_full_run_energy():
    """Case2 (gate, wet bed) to 1.2 s: fluid energies within 1 % RMS."""
    folder = reference("Case2")
    sim, rec = run_case(folder)
    for col in (1, 2):
        assert energy_rms_error(rec, folder, col) <= 0.01, col


@pytest.mark.slow
def test_case7_energy_through_the_paddle_table_switch():
    """Case7 (Vila + TVD, file-driven piston, trapezoid) to 0.45 s: past the
    time (0.40 s) where FocusWavePaddle.dat's second table takes over (the
    original's lookup takes the last interval that holds t).  Kinetic,
    potential and thermal energy of the fluid within 0.1 % RMS of the
    original's ENERGY over that window (the whole 3 s run, in
    benchmarks/bench_agreement.py, gives 0.03 %, 2e-6 and 0.03 %), and the
    free surface the piston drives at 0.40 s."""
    folder = reference("Case7")
    sim, rec = run_case(folder, tmax=0.45)
    # the paddle-driven free surface at t = 0.40 s (PART_0010): within 0.5 mm
    # RMS of the original's, on bins of 2 dx
    from sphysics2d.analysis.measures import surface_profile
    ours = dict((f, st) for f, st, _ in rec.frames)["PART_0010"]
    theirs = read_part_file(folder / "PART_0010.gz")
    fluid = np.arange(sim.np) >= sim.nb
    edges = np.arange(0.0, 10.0, 0.04)
    _, a = surface_profile(ours[:, 0], ours[:, 1], fluid, edges=edges)
    _, b = surface_profile(theirs[:, 0], theirs[:, 1], fluid, edges=edges)
    both = np.isfinite(a) & np.isfinite(b)
    assert both.sum() > 200
    assert np.sqrt(np.mean((a[both] - b[both]) ** 2)) < 5e-4
    ref = read_energy(folder / "ENERGY")
    ours = np.array(rec.energy_lines)
    keep = ref[:, 0] <= ours[-1, 0]
    for col in (1, 2, 3):
        o = np.interp(ref[keep, 0], ours[:, 0], ours[:, col])
        rms = np.sqrt(np.mean((o - ref[keep, col]) ** 2)) \
            / np.sqrt(np.mean(ref[keep, col] ** 2))
        assert rms <= 1e-3, (col, rms)
