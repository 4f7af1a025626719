"""The Python API: construction, views, stepping, options."""

from pathlib import Path

import numpy as np
import pytest

from sphysics2d.core import SPHError
from sphysics2d.simulation import FLUID, Simulation

CASE = Path(__file__).resolve().parents[1] / "cases" / "dambreak_box.txt"


@pytest.fixture(scope="module")
def sim():
    return Simulation.from_sphysics_case(CASE, tmax=0.01)


def test_views_are_read_only_and_shaped(sim):
    assert sim.np == 5123 and sim.nb == 801 and sim.nbf == 801
    for key in ("x", "z", "u", "w", "rho", "p", "mass"):
        view = getattr(sim, key)
        assert view.shape == (sim.np,)
        with pytest.raises(ValueError):
            view[0] = 1.0
    assert (sim.kind[sim.nb:] == FLUID).all()
    # hydrostatic start: pressure grows with depth, as the generator set it
    fluid = sim.kind == FLUID
    deep = sim.z[fluid] < 0.2
    assert sim.p[fluid][deep].mean() > sim.p[fluid][~deep].mean()


def test_step_and_run(sim):
    t0, it0 = sim.time, sim.itime
    sim.step(3)
    assert sim.itime == it0 + 3 and sim.time > t0
    events = []
    sim.run(callback=lambda s, e: events.append((e, s.time)))
    assert sim.finished and sim.time >= 0.01
    assert events[-1][0] == "done" and "part" not in {e for e, _ in events[-1:]}
    assert sim.dt > 0 and np.isfinite(sim.clock["dt_1"])


def test_run_until_stops_there():
    s = Simulation.from_sphysics_case(CASE, tmax=1.0)
    s.run(until=0.002)
    assert 0.002 <= s.time < 0.002 + 2 * s.dt and not s.finished


def test_unknown_and_bad_options_are_refused():
    with pytest.raises(ValueError, match="unknown options: cfll"):
        Simulation.from_sphysics_case(CASE, cfll=0.1)
    # a value outside the option table's range, before the core sees it
    with pytest.raises(ValueError, match="option 'kernel' = 4: kernel must be"):
        Simulation.from_sphysics_case(CASE, kernel=4)
    with pytest.raises(ValueError, match="position_precision must be 1 or 2"):
        Simulation.from_sphysics_case(CASE, position_precision=3)
    with pytest.raises(ValueError, match=r"gamma must be in \(0, 60\)"):
        Simulation.from_sphysics_case(CASE, gamma=61.0)
    # a combination the core refuses
    with pytest.raises(SPHError, match="Riemann solver cannot be combined"):
        Simulation.from_sphysics_case(CASE, riemann=1)


def test_position_precision_option():
    single = Simulation.from_sphysics_case(CASE, tmax=0.002)
    double = Simulation.from_sphysics_case(CASE, tmax=0.002, position_precision=2)
    single.run()
    double.run()
    fl = single.kind == FLUID
    xs, xd = np.asarray(single.x)[fl], np.asarray(double.x)[fl]
    assert np.array_equal(xs, xs.astype(np.float32).astype(np.float64))
    assert not np.array_equal(xd, xd.astype(np.float32).astype(np.float64))
    assert np.abs(xs - xd).max() < 1e-5


@pytest.mark.parametrize("kernel", [1, 2, 3, 5])
@pytest.mark.parametrize("algorithm", [1, 2, 3, 4])
@pytest.mark.parametrize("density_filter", [0, 1, 2])
def test_every_built_scheme_runs_stably(kernel, algorithm, density_filter):
    s = Simulation.from_sphysics_case(CASE, kernel=kernel, algorithm=algorithm,
                                      density_filter=density_filter,
                                      ndt_filter=5, ndt_verlet=40, tmax=0.01)
    e0 = s.energy()
    s.run()
    e1 = s.energy()
    assert np.isfinite(s.x).all() and s.clock["lost"] == 0
    # bounded: the weakly compressible fluid trades a little elastic energy
    # with kinetic and potential energy as it settles (the original too:
    # +0.05 % by t = 0.02 s in Case1), nothing more
    total0, total1 = e0[1] + e0[2], e1[1] + e1[2]
    assert abs(total1 - total0) <= 0.005 * total0


def test_a_water_scene_allocates_nothing_it_does_not_use():
    water = Simulation.from_sphysics_case(CASE, tmax=0.002)
    water.run()
    sps = Simulation.from_sphysics_case(CASE, tmax=0.002, viscosity=3, nu=1e-6,
                                        sps_dp=0.0212)
    sps.run()
    granular = Simulation.from_sphysics_case(CASE, tmax=0.002, viscosity=4,
                                             eta_max=1.0, grain_rho=2500.0)
    granular.run()
    mw, ms, mg = water.memory(), sps.memory(), granular.memory()
    assert mw["optional physics"] == 0
    assert ms["optional physics"] == 3 * 8 * water.np          # the SPS stress
    # the viscosities and the strain rates (the wall pairs' basal friction)
    assert mg["optional physics"] == 2 * 8 * water.np
    assert ms["rates"] > mw["rates"] and ms["sweep"] > mw["sweep"]   # gradients
    with pytest.raises(SPHError, match="does not compute"):
        water.field("eta")
