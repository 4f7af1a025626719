"""The same case file gives the original's particles, time steps and fields.

The original SPHysics2D computes in single precision (Cases 1 and 2 use
single-precision positions); this port computes in double.  Over the first
steps the two therefore agree to the original's own round-off, which is
what these tolerances state (each relative to the field's largest
magnitude in the reference):

* x, z: 5e-7 (both runs hold positions in single precision, the case's
  "Precision of XYZ variables"; one float32 spacing at x = 4 m is 6e-8 of
  the field's scale, and the seen differences are 3e-8 to 2e-7);
* u, w: 1e-4 (the accelerations are sums of large pressure terms that
  nearly cancel against gravity: single-precision cancellation);
* rho: 2e-6; p: 2e-4 (p amplifies rho's relative error by gamma rho0/...);
* mass: 1e-7 (only the 8 printed digits of the PART files);
* DT lines: time to 1e-6 (the original sums single-precision steps),
  dt_new and dt2 to 2e-6 relative.

Two differences are known and left out of the velocity checks:
- by design, gate particles parked at the top of the domain are at rest
  here; the original keeps reporting the gate speed (Case2);
- the original's wedge velocity is (x - x_old) / dt with x_old a REAL*4
  copy of a REAL*8 position (an implicitly typed variable), which puts an
  error of about 1e-3 m/s on every wedge particle (Case4); here both are
  double.  The fluid next to the wedge then differs by up to 2.3e-4 of the
  largest velocity, so Case4's fluid velocities are checked to 5e-4.

Case8 (floating bodies) has a sound-speed coefficient of 20, Case1's 10:
the pressure noise that the single-precision density (5e-8 relative) makes,
c0^2 d rho, is four times larger against the hydrostatic pressure, and so
are the velocity and pressure differences it drives (9e-5 and 1.7e-4 of
the scales by step 22, largest in the fluid against the dense obstacle
wall); Case8's u, w are checked to 2e-4 and p to 4e-4.  Its floating
bodies are checked against their own velocity scale in
test_floating_bodies.py.

Case7 runs the conservative Riemann solver (Vila, with TVD): the star state's
velocity is (c_i - c_j) / (gamma - 1) plus the mean, a difference of two sound
speeds of about 30 m/s that the original forms in single precision (about
2e-6 m/s of round-off on velocities of 1e-2 m/s), and its particle masses
evolve.  Its tolerances (``CASE_TOL``) are wider for that reason: u, w, p 2e-3,
rho 3e-6, mass 5e-6 (seen: 7e-4, 1e-3, 2e-6, 2e-6); positions and time steps
keep the common ones.
"""

import numpy as np
import pytest

from refpaths import CASES, reference
from sphysics2d.analysis import surge_front
from sphysics2d.simulation import Simulation
from sphysics2d.sphysics_io import read_dt, read_energy, read_part_file

TOL = {"x": 5e-7, "z": 5e-7, "u": 1e-4, "w": 1e-4, "rho": 2e-6, "p": 2e-4,
       "mass": 1e-7}
COLS = ("x", "z", "u", "w", "rho", "p", "mass")
#: per case, where the module doc says why
CASE_TOL = {"Case7_early": {"u": 2e-3, "w": 2e-3, "p": 2e-3, "rho": 3e-6,
                            "mass": 5e-6},
            "Case8_early": {"u": 2e-4, "w": 2e-4, "p": 4e-4},
            # Case6: Vila + TVD with three floating bodies (seen: u 1.1e-4,
            # w 3.5e-4, p 3.1e-4, rho 1.5e-6, mass 1.6e-6 over 34 steps)
            "Case6_early": {"u": 5e-4, "w": 1e-3, "p": 1e-3, "rho": 3e-6,
                            "mass": 5e-6}}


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


@pytest.mark.parametrize("name", ["Case1_early", "Case2_early", "Case3_early",
                                  "Case4_early", "Case6_early", "Case7_early", "Case8_early"])
def test_early_steps_match_to_round_off(name):
    folder = reference(name)
    sim, rec = run_case(folder)
    wedge = np.zeros(sim.np, dtype=bool)
    for wg in getattr(sim, "_wedges", ()):
        wedge[wg["first"] - 1:wg["last"]] = True
    tols = dict(TOL, **CASE_TOL.get(name, {}))
    vel_tol = 5e-4 if wedge.any() else tols["u"]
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
        scale = np.abs(ref).max(axis=0)
        for c, key in enumerate(COLS):
            diff = np.abs(ours[:, c] - ref[:, c])
            tol = tols[key]
            if key == "w":
                top = parked & (ref[:, 1] >= clock["zmax_ini"] - 1e-6)
                diff = np.where(top, 0.0, diff)
            if key in ("u", "w"):
                diff = np.where(wedge, 0.0, diff)
                tol = vel_tol
            assert diff.max() <= tol * scale[c], (fname, key, diff.max() / scale[c])
        t, dt1, dt2, dt_new = ref_dt[k]
        assert clock["time"] == pytest.approx(t, rel=1e-6)
        assert clock["dt_new"] == pytest.approx(dt_new, rel=2e-6)
        assert clock["dt_2"] == pytest.approx(dt2, rel=2e-6)


def energy_rms_error(rec, folder, col):
    """RMS difference of ENERGY column col, relative to the reference's RMS."""
    ours = np.array(rec.energy_lines)
    ref = read_energy(folder / "ENERGY")
    ours_i = np.interp(ref[:, 0], ours[:, 0], ours[:, col])
    return (np.sqrt(np.mean((ours_i - ref[:, col]) ** 2))
            / np.sqrt(np.mean(ref[:, col] ** 2)))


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


def test_case2_full_run_energy():
    """Case2 (gate, wet bed) to 1.2 s: fluid energies within 1 % RMS."""
    folder = reference("Case2")
    sim, rec = run_case(folder)
    for col in (1, 2):
        assert energy_rms_error(rec, folder, col) <= 0.01, col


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
    from sphysics2d.granular_analysis import surface_profile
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
