"""CaseSpec: an original case file and a TOML case give the solver the same
kind of object, which Simulation.from_case runs."""

from __future__ import annotations

import numpy as np

from conftest import REPO
from sphysics2d.input.case import load_case
from sphysics2d.input.spec import CaseSpec, GateSpec
from sphysics2d.input.sphysics_bridge import case_file_spec
from sphysics2d.simulation import Simulation

CASES = REPO / "cases"


def test_a_case_file_becomes_a_spec():
    spec = case_file_spec(CASES / "dambreak_wet_bed_gate.txt", tmax=0.001)
    assert isinstance(spec, CaseSpec)
    assert spec.options["tmax"] == 0.001
    assert spec.generated is not None and spec.source.name == \
        "dambreak_wet_bed_gate.txt"
    assert spec.gates and all(isinstance(g, GateSpec) for g in spec.gates)
    sim = Simulation.from_case(spec)
    same = Simulation.from_sphysics_case(CASES / "dambreak_wet_bed_gate.txt",
                                         tmax=0.001)
    np.testing.assert_array_equal(sim.state_array(), same.state_array())
    assert sim.gates == same.gates and sim.options == same.options


def test_a_toml_case_becomes_a_spec():
    case = load_case(CASES / "dambreak_movable_bed_spinewine_coarse.toml")
    spec = case.to_spec(tmax=0.001)
    assert isinstance(spec, CaseSpec)
    assert spec.options["tmax"] == 0.001 and spec.generated is None
    assert spec.phase is not None and set(spec.phase_options) == {1, 2}
    assert spec.summary == case.summary()
    sim = Simulation.from_case(spec)
    same = case.to_simulation(tmax=0.001)
    np.testing.assert_array_equal(sim.state_array(), same.state_array())
    np.testing.assert_array_equal(sim.phase, same.phase)
    assert sim.gates == same.gates and sim.options == same.options


def test_simulation_arguments_leave_out_what_is_not_there():
    spec = CaseSpec({"x": np.zeros(1)}, nb=0, nbf=0, options={})
    args = spec.simulation_arguments()
    assert "phase" not in args and "backpressure" not in args
    assert args["gates"] == () and args["wall_links"] is None
