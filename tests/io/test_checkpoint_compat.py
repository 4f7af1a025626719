"""A checkpoint kept as a file loads and continues as it did when written.

``data/checkpoint_v2_sediment_gate.npz`` is the checkpoint of a small
two-phase dam break over a movable bed after 20 steps
(``sediment_bed_dam_break(bed_length=0.12, bed_height=0.016,
reservoir_length=0.048, reservoir_depth=0.032, dx=0.004, gate=0.5,
tmax=0.05, out=0.01).to_simulation()``: 456 particles, the gate lifted at
0.5 m/s, so the checkpoint names the dataclass of its gate by module and
qualified name); ``data/checkpoint_v2_sediment_gate_step50.npz``
holds its state 30 steps after it was restored, from the build that wrote
it.  A later build must read the file (the type names it holds resolve
through :data:`sphysics2d.io.restart.ALIASES` where they have moved) and
continue to the same state: equal to round-off, since another compiler or
``-march`` may order the sums differently.
"""

from __future__ import annotations

import dataclasses
import importlib
import json
from pathlib import Path

import numpy as np
import pytest

from sphysics2d.input.spec import GateSpec
from sphysics2d.io import restart
from sphysics2d.simulation import Simulation

DATA = Path(__file__).resolve().parent / "data"
CHECKPOINT = DATA / "checkpoint_v2_sediment_gate.npz"
EXPECTED = DATA / "checkpoint_v2_sediment_gate_step50.npz"


def test_the_file_names_its_gate_type():
    meta = json.loads(str(np.load(CHECKPOINT)["meta"]))
    assert '"__dataclass__": "sphysics2d.simulation:GateSpec"' in json.dumps(meta)


def test_a_kept_checkpoint_restores_and_continues():
    sim = Simulation.from_checkpoint(CHECKPOINT)
    assert (sim.np, sim.nb, sim.itime) == (456, 240, 20)
    (gate,) = sim.gates
    assert type(gate) is GateSpec
    assert (gate.first, gate.last, gate.vx, gate.vz, gate.t0) == (
        205, 240, 0.0, 0.5, 0.0)
    assert sim.phase is not None and set(np.unique(sim.phase)) == {0, 1, 2}
    sim.step(30)
    want = np.load(EXPECTED)
    assert sim.itime == int(want["itime"]) == 50
    np.testing.assert_array_equal(sim.active, want["active"])
    np.testing.assert_allclose(sim.time, float(want["time"]), rtol=1e-10)
    np.testing.assert_allclose(sim.state_array(), want["state"], rtol=1e-9,
                               atol=1e-12)
    np.testing.assert_allclose(sim.energy(), want["energy"], rtol=1e-9,
                               atol=1e-12)


def test_a_new_checkpoint_names_where_the_gate_type_is(tmp_path):
    sim = Simulation.from_checkpoint(CHECKPOINT)
    meta = json.loads(str(np.load(sim.checkpoint(tmp_path / "c.npz"))["meta"]))
    assert '"__dataclass__": "sphysics2d.input.spec:GateSpec"' in json.dumps(meta)


@pytest.mark.parametrize("old", sorted(restart.ALIASES))
def test_every_alias_names_what_is_there(old):
    new = restart.current_type_name(old)
    module, _, qualname = new.partition(":")
    obj = importlib.import_module(module)
    for part in filter(None, qualname.split(".")):
        obj = getattr(obj, part)
    if qualname:
        assert dataclasses.is_dataclass(obj) and isinstance(obj, type)


def test_a_type_of_a_moved_module_decodes_from_its_old_name():
    saved = {"__dataclass__": "sphysics2d.restart:RestartRecord",
             "fields": {"itime": 3, "time": 0.5, "ngrab": 1, "dt": 1e-4}}
    record = restart._decode(saved, {}, Path("c.npz"), "")
    assert record == restart.RestartRecord(3, 0.5, 1, 1e-4)
    assert restart.current_type_name("sphysics2d.case:Phase") == \
        "sphysics2d.input.case:Phase"
