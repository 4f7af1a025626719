"""Threads: the pair sweep gives the same fields to the last bit for any
number of threads.

The sweep runs chunks of whole cell rows or columns, the odd chunks at
once and then the even ones (``plan_chunks`` in fortran/sweep/sweep.f90); the
chunks come from the grid, never from the thread count, so every
particle's sums are added in the same order (and the lists the chunks
make are read in chunk order).  Each scene here runs the same steps on 1,
2 and 3 threads (more threads than the CI machine's cores also run) and
the states must be equal, not close.  The scenes cover every kind of sweep: the SPHysics
water cases, repulsive and dynamic walls, the Riemann solvers, kernel
gradient correction, SPS, periodic grids, floating bodies, mu(I) with its
implicit pairs, and the two-phase loop.
"""

from __future__ import annotations

import numpy as np
import pytest

from refpaths import CASES
from sphysics2d import core
from sphysics2d.thread_policy import (SPIN_COUNT, ThreadGovernor,
                                       configure_openmp_environment)
from sphysics2d.input.case import load_case
from sphysics2d.simulation import Simulation
from test_option_matrix import simulation as box_simulation

THREADS = (1, 2, 3)


@pytest.fixture(autouse=True)
def restore_threads():
    n, _ = core.threads()
    yield
    core.set_threads(n)


def states_on_threads(make, steps):
    """The final (state, iflag) of `make()` run `steps` steps on each of
    THREADS."""
    out = []
    for n in THREADS:
        core.set_threads(n)
        sim = make()
        sim.adaptive_threads = False        # exactly n threads throughout
        sim.step(steps)
        out.append((np.column_stack([sim.x, sim.z, sim.u, sim.w, sim.rho,
                                     sim.p]), sim.time))
    return out


def assert_same_bits(runs):
    (ref, t_ref) = runs[0]
    for n, (state, t) in zip(THREADS[1:], runs[1:]):
        assert t == t_ref, f"{n} threads: time {t!r} against {t_ref!r}"
        diff = np.flatnonzero((state != ref).any(axis=1))
        assert diff.size == 0, (
            f"{n} threads: {diff.size} particles differ from one thread, "
            f"first {diff[:5]}; largest difference "
            f"{np.abs(state - ref).max():.3e}")


def test_core_has_openmp_and_takes_the_count():
    n, with_openmp = core.threads()
    assert n >= 1
    core.set_threads(3)
    assert core.threads()[0] == (3 if with_openmp else 1)


def test_zero_threads_is_refused():
    with pytest.raises(ValueError, match="from 1 to 1024, not 0"):
        core.set_threads(0)
    # the core refuses it too, when called past the Python check
    with pytest.raises(core.SPHError, match="1 to 1024, not 0"):
        core.check(*core._api.set_threads(0))


BOX_SCENES = {
    # (boundaries 1 repulsive / 2 dynamic, options of the tiny box)
    "dynamic, Verlet, artificial viscosity, Shepard": (
        2, dict(algorithm=1, viscosity=1, alpha=0.1, density_filter=1,
                ndt_filter=10, ndt_verlet=40)),
    "repulsive, symplectic, SPS, MLS": (
        1, dict(algorithm=4, viscosity=3, nu=1e-6, sps_dp=0.0141,
                density_filter=2, ndt_filter=10)),
    "dynamic, predictor-corrector, laminar, KGC": (
        2, dict(algorithm=3, viscosity=2, nu=1e-6, kernel_correction=2)),
    "mDBC no-slip, symplectic, laminar, delta-SPH": (
        2, dict(algorithm=3, viscosity=2, nu=1e-6, mdbc=1,
                density_diffusion=0.1)),
    "mDBC free slip, predictor-corrector, artificial viscosity": (
        2, dict(algorithm=1, viscosity=1, alpha=0.1, mdbc=2)),
    "repulsive, Vila, TVD": (
        1, dict(algorithm=3, viscosity=2, nu=1e-6, riemann=1, tvd=1,
                beta_lim=1.5)),
    "repulsive, Parshikov, TVD, kernel correction": (
        1, dict(algorithm=4, viscosity=2, nu=1e-6, riemann=2, tvd=1,
                beta_lim=1.5, kernel_correction=1)),
}


@pytest.mark.parametrize("label", list(BOX_SCENES))
def test_tiny_box_is_bit_identical_on_any_thread_count(label):
    bc, options = BOX_SCENES[label]
    assert_same_bits(states_on_threads(lambda: box_simulation(bc, **options),
                                       60))


def test_dam_break_case1_is_bit_identical_on_any_thread_count():
    from sphysics2d.paths import resolve_case

    path = resolve_case("dambreak_box")
    assert_same_bits(states_on_threads(
        lambda: Simulation.from_sphysics_case(path), 60))


def test_single_precision_core_is_bit_identical_on_any_thread_count():
    from sphysics2d.paths import resolve_case

    path = resolve_case("dambreak_box")
    assert_same_bits(states_on_threads(
        lambda: Simulation.from_sphysics_case(path, precision=1), 60))


@pytest.mark.parametrize("name", ["Case6", "Case8"])
def test_original_floating_body_cases_are_bit_identical(name):
    """Case6: repulsive walls, floating bodies, Riemann solver; Case8:
    dynamic walls, floating bodies, periodic in x."""
    path = CASES / f"{name}.txt"
    if not path.exists():
        pytest.skip(f"original case files not found at {CASES}")
    assert_same_bits(states_on_threads(
        lambda: Simulation.from_sphysics_case(path, search_dirs=[CASES]), 40))


@pytest.mark.parametrize("name", ["granular_collapse_lajeunesse_coarse",
                                  "dambreak_movable_bed_spinewine_coarse"])
def test_paper_cases_are_bit_identical_on_any_thread_count(name):
    """mu(I) with the implicit viscous step (its pairs come from the
    chunks' lists, read in chunk order), and the two-phase loop."""
    from sphysics2d.paths import resolve_case

    case = load_case(resolve_case(name))
    assert_same_bits(states_on_threads(case.to_simulation, 60))


def test_periodic_incline_is_bit_identical_on_any_thread_count():
    from sphysics2d.input.scenes import inclined_layer

    assert_same_bits(states_on_threads(
        lambda: inclined_layer(25.0, 0.01, 0.001, tmax=0.3), 60))


def test_run_command_takes_the_thread_count(tmp_path, capsys):
    """``run --threads N``: the run's summary and its HDF5 file say N; the
    same run on another count writes the same last frame; N < 1 is bad
    input with a message that names it."""
    import h5py

    from sphysics2d import cli
    from sphysics2d.paths import resolve_case

    case = str(resolve_case("dambreak_box"))
    frames = []
    for n in (1, 2):
        out = tmp_path / f"t{n}"
        assert cli.main(["run", case, "-o", str(out), "--until", "0.01",
                         "--threads", str(n), "--format", "hdf5"]) == 0
        used = n if core.threads()[1] else 1   # (a core without OpenMP: 1)
        assert f"on {used} thread(s)" in capsys.readouterr().out
        with h5py.File(out / "dambreak_box.h5") as f:
            assert f.attrs["threads"] == used
            last = sorted(f["frames"])[-1]
            frames.append({k: f["frames"][last][k][()]
                           for k in f["frames"][last]})
    assert frames[0].keys() == frames[1].keys()
    for k in frames[0]:
        assert np.array_equal(frames[0][k], frames[1][k]), k
    with pytest.raises(SystemExit) as stop:     # refused by the option parser
        cli.main(["run", case, "-o", str(tmp_path / "bad"), "--threads", "0"])
    assert stop.value.code == cli.EXIT_BAD_INPUT
    assert "--threads: 0: must be 1 to 1024" in capsys.readouterr().err


def test_thread_count_changing_mid_run_keeps_the_bits():
    """The thread chooser may switch between one thread and all of them
    between any two steps: a run that switches every few steps ends with
    the bits of a run on one thread."""
    make = lambda: box_simulation(2)
    core.set_threads(1)
    ref = make()
    ref.adaptive_threads = False
    ref.step(60)
    core.set_threads(2)
    sim = make()
    sim.adaptive_threads = False
    for k in range(12):
        core.set_threads(1 + k % 2)
        sim.step(5)
    assert sim.time == ref.time
    assert np.array_equal(sim.state_array(), ref.state_array())


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def drive(gov, clock, seconds_per_step, stretches):
    """Run `stretches` stretches through the governor, each as long as it
    asks, at the given speed per thread count; the thread counts used."""
    used = []
    for _ in range(stretches):
        span = gov.before()
        n = gov._current
        steps = max(int(span / seconds_per_step[n]), 1)
        clock.t += steps * seconds_per_step[n]
        gov.after(steps, steps * seconds_per_step[n])
        used.append(n)
    return used


def test_governor_keeps_all_threads_when_they_are_faster():
    clock, calls = FakeClock(), []
    gov = ThreadGovernor(2, calls.append, clock=clock)
    used = drive(gov, clock, {1: 1e-3, 2: 0.6e-3}, 9)
    # a probe (one thread, then two in three short stretches, any of which
    # could have ended it), a period on two threads, a probe ...
    assert used == [1, 2, 2, 2, 2, 1, 2, 2, 2]
    assert gov.chosen == 2
    gov.finish()
    assert calls[-1] == 2


def test_governor_falls_back_to_one_thread_on_a_loaded_machine():
    clock, calls = FakeClock(), []
    gov = ThreadGovernor(2, calls.append, clock=clock, period=5.0)
    used = drive(gov, clock, {1: 1e-3, 2: 4e-3}, 3)
    assert used == [1, 2, 1] and gov.chosen == 1
    # the load goes away: the next probe, after `period`, finds it
    used = drive(gov, clock, {1: 1e-3, 2: 0.5e-3}, 4)
    assert used[:3] == [1, 2, 2] and gov.chosen == 2
    assert gov.summary()["seconds_on"]["1"] > 0
    gov.finish()
    assert calls[-1] == 2


def test_a_losing_probe_stops_early_and_probes_grow_rarer():
    """On a loaded machine the probe of all threads stops after a fifth of
    its time, and while one thread keeps winning the probes come at twice
    the interval each time, up to eight periods."""
    clock, calls = FakeClock(), []
    gov = ThreadGovernor(2, calls.append, clock=clock, period=5.0)
    rate = {1: 1e-3, 2: 4e-3}
    probes, last = [], None
    while clock.t < 200:
        span = gov.before()
        n = gov._current
        if n == 2:
            probes.append(clock.t)
        steps = max(int(span / rate[n]), 1)
        clock.t += steps * rate[n]
        gov.after(steps, steps * rate[n])
        last = n
    assert last == 1 and gov.chosen == 1
    # each probe of two threads is one short stretch
    assert gov.summary()["seconds_on"]["2"] <= len(probes) * (
        gov.early_share * gov.probe_seconds + rate[2])
    gaps = np.diff(probes)
    period = gov.period
    assert np.allclose(gaps[:4], [period, 2 * period, 4 * period,
                                  8 * period], atol=2 * gov.probe_seconds)
    assert np.allclose(gaps[4:], 8 * period, atol=2 * gov.probe_seconds)
    # on two threads less than 1 % of the run, against 5 % without
    assert gov.summary()["seconds_on"]["2"] < 0.01 * clock.t


def test_governor_with_one_thread_does_nothing():
    calls = []
    gov = ThreadGovernor(1, calls.append)
    assert gov.before() == float("inf")
    gov.after(10, 1.0)
    gov.finish()
    assert calls == [] and not gov.active


def test_openmp_barrier_spin_is_short_unless_the_user_chose():
    env = {}
    configure_openmp_environment(env)
    assert env == {"GOMP_SPINCOUNT": SPIN_COUNT}
    env = {"OMP_WAIT_POLICY": "active"}
    configure_openmp_environment(env)
    assert env == {"OMP_WAIT_POLICY": "active"}
