"""A run that blows up stops with a clear message and keeps its last good output."""

import re

import numpy as np
import pytest

from refpaths import CASES, reference
from sphysics2d import cli
from sphysics2d.core import SPHBlowUp
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import read_part_file


#: Case1 as bundled (cases/dambreak_box.txt)
BUNDLED_CASE1 = __import__("pathlib").Path(__file__).resolve().parents[1] / "cases" / "dambreak_box.txt"


def case1():
    reference("Case1")          # skip cleanly where ../shared is absent
    return CASES / "Case1.txt"


def test_fixed_dt_far_above_the_limit_stops_with_a_named_guard(tmp_path, capsys):
    out = tmp_path / "run"
    # the stable step is ~1.7e-4 s; 2e-3 s fixed is twelve times over it
    rc = cli.main(["run", str(case1()), "-o", str(out), "-q",
                   "--set", "variable_dt=0", "--set", "dt=0.002",
                   "--set", "out=0.002", "--set", "tmax=1.0"])
    err = capsys.readouterr().err
    assert rc == cli.EXIT_BLOWUP
    assert re.search(r'guard "(non-finite|density|lost particles|energy)": step \d+, t = ', err)
    assert "intact" in err
    log = (out / "sph.out").read_text()
    assert "STOPPED: guard" in log
    parts = sorted(out.glob("PART_*"))
    assert parts, "the steps before the blow-up wrote PART files"
    for p in parts:                       # every file written is whole
        data = read_part_file(p)
        assert data.shape == (5123, 7) and np.isfinite(data).all()
    assert not list(out.glob(".*.tmp")), "no half-written temporary file left"
    h5 = out / "Case1.h5"
    assert h5.exists() and not (out / "Case1.h5.part").exists()
    import h5py

    with h5py.File(h5) as f:
        assert "guard" in f.attrs["stopped"]
        assert len(f["frames"]) == len(parts) + 1     # initial + PARTs


def test_guard_raises_from_python_api():
    sim = Simulation.from_sphysics_case(case1(), variable_dt=0, dt=0.01,
                                        tmax=1.0)
    x_before = np.array(sim.x)
    with pytest.raises(SPHBlowUp, match="guard"):
        sim.run()
    # the Python-side state is the last good one, not the blown-up one
    assert np.isfinite(sim.x).all()
    assert sim.x.shape == x_before.shape


def test_good_run_trips_no_guard():
    sim = Simulation.from_sphysics_case(case1(), tmax=0.01)
    sim.run()
    assert sim.finished and np.isfinite(sim.x).all()


def test_energy_guard_fires_where_the_scheme_creates_energy():
    """Symplectic at CFL 2 on the dam break creates energy without any NaN or
    wild density: the energy guard stops it."""
    from sphysics2d.analysis.reports import _dam_break_case

    coarse = _dam_break_case(0.06)           # Case1 at dx = 0.06 m
    sim = Simulation.from_sphysics_case(coarse, algorithm=3, cfl=2.0, tmax=0.3)
    with pytest.raises(SPHBlowUp, match='guard "energy"'):
        sim.run()
    # with the guard off the same run goes on, and has gained energy
    sim = Simulation.from_sphysics_case(coarse, algorithm=3, cfl=2.0, tmax=0.3,
                                        max_energy_growth=0.0)
    e0 = sim.energy()
    sim.run()
    e1 = sim.energy()
    assert sim.finished and e1[1] + e1[2] > 1.1 * (e0[1] + e0[2])


def test_a_nan_in_a_boundary_density_mid_run_stops_it_cleanly(tmp_path):
    """A boundary particle's density gone NaN (the guards watch the fluid)
    reaches the fluid's forces and then its positions: the neighbour grid
    stops the run naming the particle, instead of indexing a cell from a
    NaN.  In a child process, so that a crash fails only this test."""
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent(f"""
        import numpy as np
        from sphysics2d.core import SPHBlowUp
        from sphysics2d.simulation import Simulation
        sim = Simulation.from_sphysics_case({str(BUNDLED_CASE1)!r}, tmax=0.01)
        state, iflag = sim._state.copy(order="F"), sim._iflag.copy()
        state[4, 4] = np.nan            # rho of boundary particle 5
        sim._core.set_state(state, iflag)
        try:
            sim.step(5)
        except SPHBlowUp as err:
            print("stopped:", err)
        """)
    for threads in ("1", "2"):
        proc = subprocess.run([sys.executable, "-c", script], cwd=tmp_path,
                              capture_output=True, text=True, timeout=300,
                              env=dict(__import__("os").environ,
                                       OMP_NUM_THREADS=threads))
        assert proc.returncode == 0, proc.stderr[-2000:]
        assert proc.stdout.startswith("stopped:"), proc.stdout
