"""The option ``precision``: the core built in single precision, per run.

Its comparison with the original is in test_against_original.py (the early
steps of every case it runs), its restarts in io/test_restart.py and its
thread invariance in test_threads.py.  Here: what it refuses, what it
saves, and that it is the double core's computation in the other kind.
"""

from __future__ import annotations

import numpy as np
import pytest

from sphysics2d import core
from sphysics2d.cli import main
from sphysics2d.input.case import CaseError, load_case, loads_case
from sphysics2d.options import OptionError, parse_option
from sphysics2d.paths import resolve_case
from sphysics2d.simulation import Simulation
from conftest import REPO
from test_option_matrix import simulation as box_simulation

EPS_SINGLE = float(np.finfo(np.float32).eps)


def test_names_and_codes():
    assert parse_option("precision", "single") == 1
    assert parse_option("precision", "double") == 2
    with pytest.raises(OptionError, match="precision"):
        parse_option("precision", "half")


def test_single_core_follows_the_double_one_to_its_round_off():
    """Case1's dam break, 40 steps: the two cores differ by the single
    core's round-off, which grows as eps n (the positions' K = 1 of
    test_against_original.py, relative to the tank's size), and by far less
    than a particle spacing."""
    runs = {}
    for p in (2, 1):
        sim = Simulation.from_sphysics_case(resolve_case("dambreak_box"),
                                            precision=p)
        sim.step(40)
        runs[p] = sim
    d, s = runs[2], runs[1]
    assert d.itime == s.itime == 40
    assert s.time == pytest.approx(d.time, rel=2 * (16 + 40) * EPS_SINGLE)
    scale = max(np.abs(d.x).max(), np.abs(d.z).max())
    for key in ("x", "z"):
        diff = np.abs(np.asarray(getattr(s, key)) - np.asarray(getattr(d, key)))
        assert diff.max() <= 2 * 40 * EPS_SINGLE * scale, key
        # single precision, not double: the difference is there
        assert diff.max() > 0, key


def test_single_core_holds_half_the_particle_memory():
    mem = {p: Simulation.from_sphysics_case(resolve_case("dambreak_box"),
                                            precision=p).memory()
           for p in (2, 1)}
    # the particle arrays are reals but for iflag (4 bytes either way)
    assert mem[1]["particles"] < 0.55 * mem[2]["particles"]
    assert mem[1]["rates"] == mem[2]["rates"] / 2


def test_riemann_solvers_are_refused_in_single():
    with pytest.raises(core.SPHError, match="Riemann solver"):
        box_simulation(1, algorithm=3, viscosity=2, nu=1e-6, riemann=1,
                       precision=1)


def test_a_core_runs_only_its_own_precision():
    """The API of each build refuses the other's runs (a caller of the flat
    API that picked the wrong module)."""
    sim = box_simulation(2, algorithm=1, viscosity=1, alpha=0.1)
    h = core.CoreHandle(sim.np, sim.nb, sim.nbf)       # the double core
    for key, value in sim.options.items():
        h.set_option(key, value)
    h.set_option("precision", 1)
    h.set_state(sim._state, sim._iflag)
    with pytest.raises(core.SPHError, match="this one computes in double"):
        h.initialise()


def test_cli_set_precision_single_runs_and_refuses_riemann(tmp_path, capsys):
    box = str(REPO / "cases" / "dambreak_box.txt")
    assert main(["run", box, "-o", str(tmp_path / "a"), "--set",
                 "precision=single", "--set", "tmax=0.002"]) == 0
    assert (tmp_path / "a" / "EPART").is_file()
    assert "thread(s) in single precision" in capsys.readouterr().out
    rc = main(["run", box, "-o", str(tmp_path / "b"), "--set",
               "precision=single", "--set", "riemann=1", "--set", "bc=1",
               "-q"])
    assert rc == 2
    assert "precision" in capsys.readouterr().err


def test_toml_precision_single_for_water_only(tmp_path):
    from input.test_case_toml import MINIMAL

    water = loads_case(MINIMAL.replace("dx = 0.01", "dx = 0.01\nprecision = "
                                       "\"single\""))
    opts, _ = water.core_options()
    assert opts["precision"] == 1
    sim = Simulation.from_case(water.to_spec())
    sim.step(5)
    assert sim.itime == 5
    text = (REPO / "cases" / "granular_collapse_lajeunesse_coarse.toml"
            ).read_text().replace("[numerics]", "[numerics]\nprecision = "
                                  "\"single\"", 1)
    path = tmp_path / "collapse.toml"
    path.write_text(text)
    with pytest.raises(CaseError, match="key 'precision' = 'single'") as err:
        load_case(path)
    assert str(path) in str(err.value)
