"""User limits on a run: a very stiff scene (the explicit viscous step with
a large viscosity cap collapses the viscous time step) stops at the limit
and says what finishing would cost, keeping its outputs."""

from pathlib import Path

import pytest

from sphysics2d import cli
from sphysics2d.input.case import load_case
from sphysics2d.core import RunLimitReached

CASES = Path(__file__).resolve().parents[1] / "cases"
COLLAPSE = CASES / "granular_collapse_lajeunesse_coarse.toml"


def test_step_limit_reports_the_projected_cost():
    sim = load_case(COLLAPSE).to_simulation(eta_max=5000.0, viscous_implicit=0)
    with pytest.raises(RunLimitReached) as err:
        sim.run(max_steps=300)
    msg = str(err.value)
    assert sim.itime == 300
    assert "the step limit 300" in msg and "viscous limit" in msg
    cost = sim.projected_cost()
    assert cost["limit"] == "viscous" and cost["steps"] > 1e5
    assert cost["dt_visc"] == pytest.approx(sim.dt)


def test_cli_wall_limit_exit_status(tmp_path, capsys):
    rc = cli.main(["run", str(COLLAPSE), "-o", str(tmp_path / "o"), "-q",
                   "--set", "eta_max=5000", "--set", "viscous_implicit=0",
                   "--max-wall", "0.5"])
    assert rc == cli.EXIT_LIMIT
    err = capsys.readouterr().err
    assert "wall-time limit" in err and "more steps" in err
    assert "intact" in err


def test_no_limit_no_chunking():
    sim = load_case(COLLAPSE).to_simulation(tmax=0.002)
    sim.run()
    assert sim.finished
