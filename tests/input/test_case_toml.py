"""The TOML case format: parsing, errors that say where, the chain to a run."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from sphysics2d.input.case import (CaseError, Gate, load_case, loads_case,
                             KIND_FLUID, PHASE_SEDIMENT, PHASE_WATER)
from conftest import REPO

CASES = REPO / "cases"
BUNDLED = ("granular_collapse_lajeunesse", "granular_collapse_lajeunesse_coarse",
           "dambreak_movable_bed_spinewine",
           "dambreak_movable_bed_spinewine_coarse")

MINIMAL = textwrap.dedent("""\
    [run]
    name = "tank"
    tmax = 0.1
    out = 0.01

    [numerics]
    dx = 0.01

    [[phase]]
    name = "water"
    kind = "water"
    rho0 = 1000.0
    c0 = 20.0

    [[block]]
    phase = "water"
    x0 = 0.0
    x1 = 0.1
    z0 = 0.0
    z1 = 0.05

    [boundary]
    x0 = 0.0
    x1 = 0.1
    height = 0.1
    """)


def write(tmp_path: Path, text: str, name: str = "case.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_minimal_case_defaults():
    case = loads_case(MINIMAL)
    assert case.run.kernel == "wendland" and case.run.stepping == "symplectic"
    assert case.numerics.smoothing_length == pytest.approx(0.013)
    assert case.phases[0].viscosity == "laminar"
    assert case.phases[0].nu == 1e-6
    opts, per_phase = case.core_options()
    assert per_phase == {}
    assert opts["viscosity"] == 2 and opts["kernel"] == 5
    assert opts["algorithm"] == 3 and opts["bc"] == 2
    assert opts["b"] == pytest.approx(1000.0 * 20.0**2 / 7.0)
    # dt not given: a tenth of h / c0
    assert opts["dt"] == pytest.approx(0.1 * 0.013 / 20.0)


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_cases_load_and_round_trip(name):
    case = load_case(CASES / f"{name}.toml")
    assert case.run.name == name
    again = loads_case(case.to_toml(), source=case.source)
    assert again == case


def test_unknown_key_names_file_table_key_and_value(tmp_path):
    path = write(tmp_path, MINIMAL.replace('rho0 = 1000.0', 'rho0 = 1000.0\nrh0 = 3'))
    with pytest.raises(CaseError) as err:
        load_case(path)
    msg = str(err.value)
    assert str(path) in msg and "[[phase]] 1 ('water')" in msg
    assert "unknown key 'rh0' = 3" in msg and "known:" in msg


def test_unknown_table(tmp_path):
    with pytest.raises(CaseError, match=r"unknown table \[solver\]"):
        load_case(write(tmp_path, MINIMAL + "\n[solver]\ncfl = 0.1\n"))


@pytest.mark.parametrize("old,new,pattern", [
    ("rho0 = 1000.0", "rho0 = -1.0", r"\[\[phase\]\] 1 \('water'\): key 'rho0' = -1.0: must be > 0"),
    ("rho0 = 1000.0", 'rho0 = "heavy"', r"key 'rho0' = 'heavy': must be a number"),
    ('kind = "water"', 'kind = "mud"', r"key 'kind' = 'mud': must be one of 'water', 'granular'"),
    ("tmax = 0.1", "tmax = 0", r"\[run\]: key 'tmax' = 0: must be > 0"),
    ("z1 = 0.05", "z1 = -0.05", r"\[\[block\]\] 1: key 'z1' = -0.05: must be > z0"),
    ('phase = "water"', 'phase = "sand"', r"key 'phase' = 'sand': no such phase"),
    ("dx = 0.01", "dx = 0.01\nndt_dbc = 1.5", r"key 'ndt_dbc' = 1.5: must be an integer"),
    ("c0 = 20.0", "c0 = 20.0\nmu_s = 0.4", r"key 'mu_s' = 0.4: is a key of granular phases"),
    ("c0 = 20.0", "c0 = 20.0\ngamma = 70", r"key 'gamma' = 70: must be in \(0, 60\)"),
    ("c0 = 20.0", "c0 = 20.0\nsound_speed_coefficient = 10",
     r"key 'c0' = 20.0: give c0 or sound_speed_coefficient, not both"),
])
def test_bad_values(tmp_path, old, new, pattern):
    assert old in MINIMAL
    path = write(tmp_path, MINIMAL.replace(old, new, 1))
    with pytest.raises(CaseError, match=pattern) as err:
        load_case(path)
    assert str(err.value).startswith(str(path))


@pytest.mark.parametrize("table", ["run", "numerics", "phase", "block"])
def test_missing_table(tmp_path, table):
    text = MINIMAL
    start = text.index(f"[{table}]") if f"[[{table}]]" not in text else text.index(f"[[{table}]]")
    end = text.find("\n[", start + 3)
    text = text[:start] + (text[end + 1:] if end >= 0 else "")
    with pytest.raises(CaseError, match=r"missing table \[+" + table):
        load_case(write(tmp_path, text))


def test_missing_key_and_bad_toml(tmp_path):
    with pytest.raises(CaseError, match=r"\[numerics\]: key 'dx' is required"):
        loads_case(MINIMAL.replace("dx = 0.01", "h = 0.013"))
    with pytest.raises(CaseError, match="not valid TOML"):
        loads_case(MINIMAL + "\n[run\n")
    with pytest.raises(CaseError, match="cannot read"):
        load_case(tmp_path / "absent.toml")


def test_overlap_and_gate_rules():
    wall = "\n[[wall]]\nx0 = 0.05\nx1 = 0.08\nz0 = 0.0\nz1 = 0.03\n"
    with pytest.raises(CaseError, match=r"\[\[wall\]\] 1: overlaps \[\[block\]\] 1"):
        loads_case(MINIMAL + wall)
    gate = "\n[[gate]]\nx0 = 0.1\nx1 = 0.13\nz0 = 0.0\nz1 = 0.1\nt0 = 0.1\n"
    with pytest.raises(CaseError, match="instant removal happens at t = 0"):
        loads_case(MINIMAL.replace("x1 = 0.1\nheight", "x1 = 0.2\nheight") + gate)
    with pytest.raises(CaseError, match="lift_speed' = None: is required"):
        Gate(x0=0, x1=1, z0=0, z1=1, removal="lift")


def test_interface_needs_two_phases():
    with pytest.raises(CaseError, match=r"\[interface\]: needs a water and a granular"):
        loads_case(MINIMAL + "\n[interface]\nk = 0.05\n")


def test_overrides():
    case = loads_case(MINIMAL)
    new = case.with_overrides({"run.tmax": 0.5, "phase.water.c0": 30.0,
                               "block.1.z1": 0.06})
    assert new.run.tmax == 0.5 and new.phases[0].c0 == 30.0
    assert new.blocks[0].z1 == 0.06
    assert case.run.tmax == 0.1 and case.blocks[0].z1 == 0.05
    with pytest.raises(CaseError, match="unknown key 'tend'"):
        case.with_overrides({"run.tend": 1.0})
    with pytest.raises(CaseError, match="'tmax' = -1: must be > 0"):
        case.with_overrides({"run.tmax": -1})


def test_two_phase_options_and_labels():
    case = load_case(CASES / "dambreak_movable_bed_spinewine_coarse.toml")
    opts, per_phase = case.core_options()
    # the core's multi-phase mode: per-phase models, the water's EOS global
    assert opts["viscosity"] == 4 and opts["rho0"] == 1000.0
    assert opts["interface_k"] == 0.05
    # the pore pressure of the water column above now (2); "initial" holds
    # the start's fixed (1)
    assert opts["backpressure"] == 2 and opts["owen"] == 1
    assert opts["density_diffusion"] == 0.1 and opts["viscous_implicit"] == 1
    assert "granular_form" not in opts
    initial = case.with_overrides({"interface.pore_pressure": "initial"})
    assert initial.core_options()[0]["backpressure"] == 1
    off = case.with_overrides({"interface.backpressure": False})
    assert off.core_options()[0]["backpressure"] == 0
    water, sand = per_phase[PHASE_WATER], per_phase[PHASE_SEDIMENT]
    assert water == {"granular": 0, "rho0": 1000.0, "gamma": 7.0, "nu": 1e-6,
                     "b": pytest.approx(1000.0 * 40.0**2 / 7.0)}
    assert sand["granular"] == 1 and sand["rho0"] == 1892.0
    assert sand["mu_s"] == pytest.approx(np.tan(np.radians(30.5)))
    assert sand["b"] == pytest.approx(1892.0 * 40.0**2 / 7.0)
    ps = case.particles()
    fluid = ps.kind == KIND_FLUID
    assert set(np.unique(ps.phase[fluid])) == {PHASE_WATER, PHASE_SEDIMENT}
    assert (ps.phase[~fluid] == 0).all()
    assert (ps.p_back[ps.phase != PHASE_SEDIMENT] == 0).all()
    assert (ps.p_back[ps.phase == PHASE_SEDIMENT] > 0).all()
    # the gate is removed at t = 0: no moving boundary particles
    assert ps.nb == ps.nbf and case.gate_specs(ps) == []


def test_two_phase_water_must_be_laminar():
    text = (CASES / "dambreak_movable_bed_spinewine_coarse.toml").read_text()
    assert 'viscosity = "laminar"\nnu = 1.0e-6' in text
    text = text.replace('viscosity = "laminar"\nnu = 1.0e-6',
                        'viscosity = "artificial"\nalpha = 0.1')
    with pytest.raises(CaseError, match="two-phase case needs 'laminar' water"):
        loads_case(text)


def test_two_phase_dam_break_starts():
    """The coarse movable-bed case through the two-phase core, 100 steps."""
    import inspect

    from sphysics2d.analysis.measures import phase_totals
    from sphysics2d.simulation import Simulation

    if "backpressure" not in inspect.signature(Simulation.__init__).parameters:
        pytest.skip("this build's Simulation has no two-phase interface")
    case = load_case(CASES / "dambreak_movable_bed_spinewine_coarse.toml")
    sim = case.to_simulation()
    before = phase_totals(sim.mass, sim.rho, sim.phase)
    sim.step(100)
    assert sim.itime == 100 and np.isfinite(np.asarray(sim.x)).all()
    after = phase_totals(sim.mass, sim.rho, sim.phase)
    for label in (PHASE_WATER, PHASE_SEDIMENT):
        assert after[label][0] == pytest.approx(before[label][0])
        assert after[label][1] == pytest.approx(before[label][1], rel=5e-3)
    # the reservoir has started to move past the gate, the bed has not left
    phase = np.asarray(sim.phase)
    assert np.asarray(sim.u)[phase == PHASE_WATER].max() > 0.1
    assert np.asarray(sim.z)[phase == PHASE_SEDIMENT].max() < 0.12 + 0.02


def test_coarse_collapse_runs_through_the_chain(tmp_path):
    """load_case -> to_simulation -> a few hundred steps -> HDF5 -> figures."""
    pytest.importorskip("h5py")
    from sphysics2d.plotting.figures import plot_run, read_run
    from sphysics2d.analysis.measures import phase_totals
    from sphysics2d.io.outputs import Hdf5Writer

    case = load_case(CASES / "granular_collapse_lajeunesse_coarse.toml")
    sim = case.to_simulation(tmax=0.03)
    assert sim.options["viscosity"] == 4 and sim.options["tmax"] == 0.03
    ps = case.particles()
    assert sim.np == ps.np and sim.nb == ps.nb
    before = phase_totals(sim.mass, sim.rho, sim.phase_labels)
    sim.writers.append(Hdf5Writer(tmp_path / "run" / "collapse.h5",
                                  case.summary()))
    sim.run()
    sim.close()
    # about 300 steps of 1e-4 s: the sound speed sets dt (the implicit
    # viscous step); the explicit viscous limit of eta_max 50 took 750
    assert 100 <= sim.itime <= 5000
    fluid = np.asarray(sim.kind) == 2
    x, z = np.asarray(sim.x)[fluid], np.asarray(sim.z)[fluid]
    assert np.isfinite(x).all() and np.isfinite(z).all()
    # the released column spreads a little on both sides and stays on the floor
    assert np.abs(x).max() > 0.0705 and z.min() > 0.0
    after = phase_totals(sim.mass, sim.rho, sim.phase_labels)
    assert after[2][0] == pytest.approx(before[2][0])
    assert after[2][1] == pytest.approx(before[2][1], rel=0.02)
    run = read_run(tmp_path / "run")
    assert run.times[-1] == pytest.approx(0.03, abs=1e-3)
    assert (run.phase[run.kind == 2] == 2).all()
    paths = plot_run(tmp_path / "run", tmp_path / "figs")
    names = {p.name for p in paths}
    assert {"granular_collapse_lajeunesse_coarse_phase.png",
            "granular_collapse_lajeunesse_coarse_profiles.png"} <= names
    assert all(p.stat().st_size > 1000 for p in paths)


def test_readme_example_is_a_valid_case():
    text = (CASES / "README_toml.md").read_text()
    example = text.split("```toml")[1].split("```")[0]
    case = loads_case(example, "README_toml.md")
    ps = case.particles()
    (gate,) = case.gate_specs(ps)
    assert gate.vz == 1.0 and gate.last == ps.nb
    assert case.is_two_phase and case.interface.backpressure
