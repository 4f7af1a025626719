"""The coarse dam break over a movable bed (Spinewine & Zech 2007 set-up)
through the two-phase core, to t = 0.75 s, against the physical proxies of
../shared/data/movable_bed/README.md and against the same flume with a fixed
bed (cases/dambreak_fixed_bed_spinewine_coarse.toml).

Coarse (dx = 0.02 m, 18 particles over the 0.35 m depth): the checks are
the ones a coarse run can meet, stated with each.  Finer runs are in
docs/validation/movable_bed.md.
"""

from pathlib import Path

import numpy as np
import pytest

from sphysics2d.input.case import load_case
from sphysics2d.analysis.measures import (bin_edges, erosion_deposition,
                                          front_position,
                                          negative_wave_position, phase_totals,
                                          surface_profile)

# the coarse movable-bed dam break, run to 0.75 s (minutes)
pytestmark = pytest.mark.slow

CASES = Path(__file__).resolve().parents[1] / "cases"
G = 9.81
H0 = 0.35
BED = 0.12
TIMES = (0.25, 0.5, 0.75)


def run_case(name, tmax):
    case = load_case(CASES / name)
    sim = case.to_simulation(tmax=tmax)
    frames = {}

    def keep(s, event):
        for t in TIMES:
            if t not in frames and s.time >= t - 0.5 * s.dt:
                frames[t] = (np.array(s.x), np.array(s.z))

    initial = (np.array(sim.x), np.array(sim.z))
    before = (phase_totals(sim.mass, sim.rho, sim.phase)
              if case.is_two_phase else None)
    sim.run(callback=keep)
    keep(sim, "done")
    return sim, frames, before, initial


@pytest.fixture(scope="module")
def movable():
    return run_case("dambreak_movable_bed_spinewine_coarse.toml", 0.75)


@pytest.fixture(scope="module")
def fixed_fronts():
    sim, frames, _, _ = run_case("dambreak_fixed_bed_spinewine_coarse.toml",
                                 0.75)
    water = np.asarray(sim.kind) == 2
    assert water.sum() > 1000
    return {t: front_position(x, water, x_start=0.0, bin_width=0.06, gap_bins=1)
            for t, (x, z) in frames.items()}


def test_runs_stably_and_conserves_volumes(movable):
    sim, frames, before, _ = movable
    assert sim.finished and np.isfinite(np.asarray(sim.x)).all()
    assert sim.clock["lost"] == 0
    after = phase_totals(sim.mass, sim.rho, sim.phase)
    for k in before:
        assert after[k][0] == pytest.approx(before[k][0])          # mass
        assert after[k][1] == pytest.approx(before[k][1], rel=5e-3)  # volume


def test_negative_wave_travels_at_shallow_water_speed(movable):
    sim, frames, _, _ = movable
    water = np.asarray(sim.phase) == 1
    c0 = np.sqrt(G * H0)
    assert set(frames) == set(TIMES)
    for t, (x, z) in frames.items():
        centres, surf = surface_profile(x, z, water, width=0.06)[:2]
        wave = negative_wave_position(centres, surf, level=BED + H0, tol=0.03)
        # within 10 % of sqrt(g h0) t (measured 0.95, 0.93, 0.92 of it)
        assert -1.1 * c0 * t < wave < -0.9 * c0 * t, (t, wave, -c0 * t)


def test_front_follows_the_fixed_bed_front(movable, fixed_fronts):
    """Ritter's front 2 sqrt(g h0) t is the frictionless asymptote; the
    fixed bed at this resolution reaches 0.47, 0.62 and 0.69 of it at
    0.25, 0.5 and 0.75 s (Martin & Moyce's experiment: 0.40, 0.60, 0.68).
    The front: water connected by gaps of at most one empty 6 cm bin (at
    this resolution the surge over the eroding bed is a particle or two
    thick, and sand breaks through it).  The sand takes momentum from the
    surge: measured 0.47, 0.61 and 0.51 of Ritter, 1.0, 0.98 and 0.74 of
    the fixed bed's front (the target band, 60-100 % of Ritter, is met at
    0.5 s only; docs/validation/movable_bed.md).  With eta_max 50 Pa s and
    the initial water column's pore pressure held fixed the front is at
    0.45 and 0.48 of Ritter at 0.25 and 0.5 s (docs/design.md)."""
    sim, frames, _, _ = movable
    water = np.asarray(sim.phase) == 1
    for t, (x, z) in frames.items():
        ritter = 2 * np.sqrt(G * H0) * t
        front = front_position(x, water, x_start=0.0, bin_width=0.06, gap_bins=1)
        assert front < ritter
        assert 0.65 * fixed_fronts[t] < front < 1.05 * fixed_fronts[t], \
            (t, front, fixed_fronts[t])
    t = 0.5
    front = front_position(frames[t][0], water, x_start=0.0, bin_width=0.06,
                           gap_bins=1)
    assert front > 0.55 * 2 * np.sqrt(G * H0) * t


def test_scour_at_the_gate_and_deposit_downstream(movable):
    """The surge erodes the bed near the gate and carries the sand on: at
    0.75 s the bed surface within 0.4 m downstream of the gate is lowered
    by more than a particle spacing somewhere, and the sand raised above
    the initial bed lies downstream of that scour."""
    sim, frames, _, (x0, z0) = movable
    sand = np.asarray(sim.phase) == 2
    edges = bin_edges(-1.0, 2.0, 0.06)
    bed0 = surface_profile(x0, z0, sand, edges=edges, max_gap=0.04)[1]
    x, z = frames[0.75]
    centres, bed = surface_profile(x, z, sand, edges=edges, max_gap=0.04)[:2]
    near = (centres > 0) & (centres < 0.4)
    assert np.nanmin(bed[near] - bed0[near]) < -0.02
    eroded, deposited = erosion_deposition(edges, bed0, bed)
    assert eroded > 0 and deposited > 0
    i_scour = np.nanargmin(np.where(near, bed - bed0, np.inf))
    i_heap = np.nanargmax(bed - bed0)
    assert centres[i_heap] > centres[i_scour]


@pytest.mark.parametrize("mode", ["current", "initial"])
def test_pore_pressure_follows_the_water_column(mode):
    """backpressure: the sand's pore pressure rho_w g (eta - z) below the
    top eta of the fluid column above it.  At the start both modes give the
    lattice's columns (away from the gate, where "current" averages over
    2h; "current" measures a column by its particles' volumes m / rho,
    which the weight above compresses by up to 0.1 %); after 0.15 s the draining reservoir has unloaded the bed
    behind the gate in "current" mode, while "initial" holds the start's."""
    case = load_case(CASES / "dambreak_movable_bed_spinewine_coarse.toml")
    case = case.with_overrides({"interface.pore_pressure": mode})
    sim = case.to_simulation(tmax=0.15)
    x, z = np.array(sim.x), np.array(sim.z)
    sand = np.asarray(sim.phase) == 2
    rho_w = 1000.0
    pb = np.asarray(sim.field("p_back"))
    up = sand & (x < -0.2)
    down = sand & (x > 0.2)
    rtol = 1e-12 if mode == "initial" else 2e-3
    np.testing.assert_allclose(pb[up], rho_w * G * (BED + 0.36 - z[up]),
                               rtol=rtol)
    np.testing.assert_allclose(pb[down], rho_w * G * (BED - z[down]),
                               rtol=rtol)
    assert (pb[~sand] == 0).all()
    start = pb.copy()
    sim.run()
    pb = np.asarray(sim.field("p_back"))
    # grains just behind the gate, deep in the bed (they barely move)
    near = sand & (x > -0.15) & (x < -0.03) & (z < 0.05)
    if mode == "initial":
        np.testing.assert_array_equal(pb, start)
    else:
        # the water there has fallen by 0.1-0.17 m in Ritter's solution
        drop = (start[near] - pb[near]).mean() / (rho_w * G)
        assert 0.03 < drop < 0.25, drop
