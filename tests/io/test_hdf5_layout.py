"""The HDF5 run file describes itself and run_summary.json says what a run
was and what it cost.

HDF5: every dataset has ``units`` and ``description``; the ENERGY columns
are named; ``kind`` and ``phase`` carry their legends (the case's phase
names); the options are stored by name with their units and the names of
coded values; the format version and the package version (and git
revision) are in the root attributes; granular scenes store eta, the
inertial number and the effective pressure at every frame, water scenes
none of them.  Nothing of the earlier layout moved.
"""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from sphysics2d import __version__, _core
from sphysics2d.input.case import load_case
from sphysics2d.core import RunLimitReached, SPHBlowUp, threads
from sphysics2d.options import OPTIONS, PHASE_OPTIONS
from sphysics2d.io.outputs import (GRANULAR_FIELDS, HDF5_FORMAT,
                                HDF5_FORMAT_VERSION, RUN_SUMMARY_NAME,
                                Hdf5Writer, RunSummaryWriter,
                                clean_stale_temporaries, git_revision)
from sphysics2d.simulation import Simulation
from conftest import REPO

h5py = pytest.importorskip("h5py")

CASES = REPO / "cases"
WATER_CASE = CASES / "dambreak_box.txt"
COLLAPSE_CASE = CASES / "granular_collapse_lajeunesse_coarse.toml"
MOVABLE_BED_CASE = CASES / "dambreak_movable_bed_spinewine_coarse.toml"
ENERGY_NAMES = ["time", "KE_fluid", "PE_fluid", "TE_fluid", "KE_boundary",
                "PE_boundary", "TE_boundary"]


def _run(sim, folder: Path, h5_name: str, parameters=None):
    sim.writers += [Hdf5Writer(folder / h5_name, parameters),
                    RunSummaryWriter(folder)]
    sim.run()
    sim.close()
    return sim, folder / h5_name


@pytest.fixture(scope="module")
def water(tmp_path_factory):
    """A short dam break (about 60 steps, two PART files and EPART)."""
    sim = Simulation.from_sphysics_case(WATER_CASE, tmax=0.01, out=0.005)
    return _run(sim, tmp_path_factory.mktemp("water"), "dambreak_box.h5",
                {"case_file": str(WATER_CASE)})


@pytest.fixture(scope="module")
def collapse(tmp_path_factory):
    """The coarse granular collapse, about 20 steps (one granular phase)."""
    case = load_case(COLLAPSE_CASE)
    return _run(case.to_simulation(tmax=0.002, out=0.001),
                tmp_path_factory.mktemp("collapse"), "collapse.h5",
                case.summary())


@pytest.fixture(scope="module")
def movable_bed(tmp_path_factory):
    """The coarse two-phase dam break over sand with backpressure, a few
    steps."""
    case = load_case(MOVABLE_BED_CASE)
    return _run(case.to_simulation(tmax=3e-4, out=1e-4),
                tmp_path_factory.mktemp("bed"), "bed.h5", case.summary())


def _datasets(f) -> dict:
    found = {}
    f.visititems(lambda name, obj: found.__setitem__(name, obj)
                 if isinstance(obj, h5py.Dataset) else None)
    return found


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _summary(folder: Path) -> dict:
    return json.loads((folder / RUN_SUMMARY_NAME).read_text())


# ------------------------------------------------------------ HDF5 layout

@pytest.mark.parametrize("run", ["water", "collapse", "movable_bed"])
def test_every_dataset_has_units_and_a_description(run, request):
    sim, path = request.getfixturevalue(run)
    with h5py.File(path) as f:
        datasets = _datasets(f)
        # frames, kind, energy and an option at least
        assert len(datasets) > 3 * 8 + len(sim.options)
        lacking = [name for name, d in datasets.items()
                   if not (_text(d.attrs.get("units", "")).strip()
                           and _text(d.attrs.get("description", "")).strip())]
        assert lacking == []
        assert _text(f["frames/000000/u"].attrs["units"]) == "m/s"
        assert _text(f["frames/000000/rho"].attrs["units"]) == "kg/m^3"
        assert _text(f["frames/000000/mass"].attrs["units"]) == "kg/m"
        # the frames' attributes are described once, on the frames group
        described = json.loads(_text(f["frames"].attrs["attributes"]))
        assert set(f["frames/000000"].attrs) <= set(described)
        assert described["time"]["units"] == "s"


def test_format_and_versions(water):
    _, path = water
    with h5py.File(path) as f:
        assert _text(f.attrs["format"]) == HDF5_FORMAT == "sphysics2d-hdf5"
        assert int(f.attrs["format_version"]) == HDF5_FORMAT_VERSION == 2
        assert _text(f.attrs["sphysics2d_version"]) == __version__
        rev = git_revision()
        if rev is None:
            assert "git_revision" not in f.attrs
        else:
            assert re.fullmatch(r"[0-9a-f]{40}|[0-9a-f]{64}", rev)
            assert _text(f.attrs["git_revision"]) == rev
        # the layout before format 2 is all there
        for key in ("name", "np", "nb", "nbf", "threads", "options",
                    "parameters"):
            assert key in f.attrs, key
        assert {"frames", "kind", "energy"} <= set(f)


@pytest.mark.skipif(shutil.which("git") is None
                    or not (REPO / ".git").exists(),
                    reason="the source tree is not a git checkout")
def test_git_revision_of_a_checkout_and_of_an_installed_copy():
    """The commit when the package is imported from the repository's own
    python/ folder; None for an installed copy (a wheel in a virtual
    environment, even one inside the checkout, is not that revision)."""
    import sphysics2d
    from conftest import REPO

    package = Path(sphysics2d.__file__).resolve().parent
    if package == (REPO / "python" / "sphysics2d").resolve() and (REPO / ".git").exists():
        assert re.fullmatch(r"[0-9a-f]{40}|[0-9a-f]{64}", git_revision() or "")
    else:
        assert git_revision() is None


def test_energy_columns_are_named_and_hold_what_they_say(water):
    sim, path = water
    with h5py.File(path) as f:
        e = f["energy"]
        columns = [_text(c) for c in e.attrs["columns"]]
        assert columns == ENERGY_NAMES and e.shape[1] == len(columns)
        units = [_text(u) for u in e.attrs["column_units"]]
        assert units == ["s"] + ["J/m"] * 6
        assert len(e.attrs["column_descriptions"]) == 7
        energy = e[()]
        # the ENERGY line at the first PART file, from that frame's fields
        frame = f["frames/000001"]
        row = energy[np.argmin(np.abs(energy[:, 0] - frame.attrs["time"]))]
        assert row[columns.index("time")] == frame.attrs["time"]
        fluid = np.asarray(f["kind"]) == 2
        m, u, w, z = (frame[k][()][fluid] for k in ("mass", "u", "w", "z"))
        g = sim.options["gravity"]
        assert row[columns.index("KE_fluid")] == pytest.approx(
            np.sum(0.5 * m * (u**2 + w**2)), rel=1e-12)
        assert row[columns.index("PE_fluid")] == pytest.approx(
            np.sum(g * m * z), rel=1e-12)


def test_kind_legend(water):
    sim, path = water
    with h5py.File(path) as f:
        kind = f["kind"]
        legend = json.loads(_text(kind.attrs["legend"]))
        assert legend == {"0": "fixed boundary", "1": "moving boundary",
                          "2": "fluid"}
        assert list(kind.attrs["flag_values"]) == [0, 1, 2]
        assert _text(kind.attrs["flag_meanings"]).split() == [
            "fixed_boundary", "moving_boundary", "fluid"]
        values = kind[()]
        assert np.array_equal(values, sim.kind)
        assert {str(v) for v in np.unique(values)} <= set(legend)
        # a scene without phases has no phase dataset nor legend
        assert "phase" not in f


def test_phase_legends_name_the_case_phases(collapse, movable_bed):
    sim, path = collapse
    with h5py.File(path) as f:
        phase = f["phase"]
        assert json.loads(_text(phase.attrs["legend"])) == {
            "0": "boundary", "2": "glass_beads"}
        assert json.loads(_text(phase.attrs["phase_kinds"])) == {
            "2": "granular"}
        values = phase[()]
        assert np.array_equal(values, sim.phase_labels)
        assert (values[np.asarray(sim.kind) == 2] == 2).all()
    sim, path = movable_bed
    with h5py.File(path) as f:
        phase = f["phase"]
        assert json.loads(_text(phase.attrs["legend"])) == {
            "0": "boundary", "1": "water", "2": "sand"}
        assert json.loads(_text(phase.attrs["phase_kinds"])) == {
            "1": "water", "2": "granular"}
        assert _text(phase.attrs["flag_meanings"]) == "boundary water sand"
        assert np.array_equal(phase[()], sim.phase)


@pytest.mark.parametrize("run", ["water", "collapse", "movable_bed"])
def test_options_by_name_match_the_simulation(run, request):
    sim, path = request.getfixturevalue(run)
    with h5py.File(path) as f:
        group = f["options"]
        assert set(group) == set(sim.options)
        for name, value in sim.options.items():
            d, opt = group[name], OPTIONS[name]
            assert d[()] == value, name
            assert _text(d.attrs["units"]) == (opt.unit or "1"), name
            assert _text(d.attrs["description"]) == opt.meaning, name
            words = {code: word for word, code in opt.names}
            if int(value) in words and opt.names:
                assert _text(d.attrs["value_name"]) == words[int(value)]
                assert json.loads(_text(d.attrs["legend"])) == {
                    str(c): w for c, w in words.items()}
            else:
                assert "value_name" not in d.attrs, name
        # the JSON attribute of the earlier layout still holds them
        assert json.loads(_text(f.attrs["options"])) == sim.options
        if run == "water":
            assert _text(group["kernel"].attrs["value_name"]) == "wendland"
            assert _text(group["h"].attrs["units"]) == "m"
        else:
            assert _text(group["viscosity"].attrs["value_name"]) == "granular"
            assert _text(group["algorithm"].attrs["value_name"]) == (
                "symplectic")
        if run == "movable_bed":
            _, phase_options = load_case(MOVABLE_BED_CASE).core_options()
            stored = f["phase_options"]
            assert set(stored) == {str(k) for k in phase_options}
            for label, po in phase_options.items():
                g = stored[str(label)]
                assert set(g) == set(po)
                for name, value in po.items():
                    assert g[name][()] == value
                    assert _text(g[name].attrs["units"]) == (
                        PHASE_OPTIONS[name].unit or "1")
            assert _text(stored["2"].attrs["name"]) == "sand"
        else:
            assert "phase_options" not in f


def test_water_frames_hold_no_granular_fields(water):
    _, path = water
    with h5py.File(path) as f:
        assert len(f["frames"]) == 3
        for name, g in f["frames"].items():
            assert not set(GRANULAR_FIELDS) & set(g), name


def test_granular_fields_at_every_frame(collapse):
    sim, path = collapse
    eta_max = sim.options["eta_max"]
    with h5py.File(path) as f:
        frames = f["frames"]
        assert [_text(frames[k].attrs["label"]) for k in sorted(frames)] == [
            "initial", "PART_0001", "EPART"]
        fluid = np.asarray(f["kind"]) == 2
        for name in frames:
            g = frames[name]
            assert set(GRANULAR_FIELDS) <= set(g), name
            for key in GRANULAR_FIELDS:
                assert g[key].shape == (sim.np,)
            assert _text(g["eta"].attrs["units"]) == "Pa s"
            assert _text(g["p_eff"].attrs["units"]) == "Pa"
            assert _text(g["inertial_number"].attrs["units"]) == "1"
            eta = g["eta"][()][fluid]
            assert (eta > 0).all() and (eta <= eta_max).all()
            # one granular phase without pore pressure: p_eff is p
            assert np.array_equal(g["p_eff"][()][fluid], g["p"][()][fluid])
            assert np.isnan(g["p_eff"][()][~fluid]).all()
            inertial = g["inertial_number"][()]
            assert np.isnan(inertial[~fluid]).all()
            assert (inertial[fluid] >= 0).all()
        last = frames[sorted(frames)[-1]]
        assert np.array_equal(last["eta"][()], sim.field("eta"))
        # the inertial number as the core's rheology computes it
        grads = {k: sim.field(k) for k in ("dudx", "dudz", "dwdx", "dwdz")}
        gamma = np.sqrt(2 * grads["dudx"]**2 + 2 * grads["dwdz"]**2
                        + (grads["dudz"] + grads["dwdx"])**2)
        o = sim.options
        core_i, _, _ = _core.testing.granular_values(
            gamma, np.asarray(sim.p, dtype=float), o["mu_s"], o["mu_2"],
            o["i0"], o["grain_d"], o["grain_rho"], o["alpha_r"], eta_max)
        stored = last["inertial_number"][()]
        pressed = fluid & (np.asarray(sim.p) > 0)
        assert pressed.sum() > 0.9 * fluid.sum()
        assert np.allclose(stored[pressed], core_i[pressed], rtol=1e-12,
                           atol=0)
        assert np.isinf(stored[fluid & ~pressed]).all()
        # moving grains: the inertial number is not zero everywhere
        assert stored[pressed].max() > 1e-4


def test_granular_fields_of_a_two_phase_scene(movable_bed):
    sim, path = movable_bed
    with h5py.File(path) as f:
        phase = f["phase"][()]
        sand, water = phase == 2, phase == 1
        for name, g in f["frames"].items():
            assert set(GRANULAR_FIELDS) <= set(g), name
        last = f["frames"][sorted(f["frames"])[-1]]
        p, p_eff = last["p"][()], last["p_eff"][()]
        # the sand's effective pressure is p less its pore water pressure
        p_back = sim.field("p_back")
        assert p_back[sand].max() > 100.0
        assert np.allclose(p_eff[sand], p[sand] - p_back[sand], rtol=0,
                           atol=1e-9 * np.abs(p).max())
        assert np.isnan(p_eff[water]).all()
        inertial = last["inertial_number"][()]
        assert np.isnan(inertial[water]).all()
        assert not np.isnan(inertial[sand]).any()
        assert np.array_equal(last["eta"][()], sim.field("eta"))


# ------------------------------------------------------------ run summary

def test_run_summary_of_a_water_run(water):
    sim, path = water
    folder = path.parent
    s = _summary(folder)
    assert s["status"] == "finished"
    assert s["case"]["name"] == "dambreak_box"
    assert Path(s["case"]["file"]).name == "dambreak_box.txt"
    assert s["sphysics2d_version"] == __version__
    assert s["git_revision"] == git_revision()
    assert s["particles"] == {"total": sim.np, "fixed_boundary": sim.nbf,
                              "moving_boundary": sim.nb - sim.nbf,
                              "fluid": sim.np - sim.nb,
                              "fluid_active": sim.np - sim.nb}
    assert sum(s["particles"][k] for k in ("fixed_boundary",
                                           "moving_boundary",
                                           "fluid")) == sim.np
    assert s["steps"] == {"total": sim.itime, "since_start": sim.itime}
    assert sim.itime > 20
    assert s["time"]["end"] == sim.time and s["time"]["tmax"] == 0.01
    dt = s["dt"]
    assert 0 < dt["min"] <= sim.options["dt"] <= dt["max"] < 1e-2
    assert dt["mean"] == pytest.approx(sim.time / sim.itime)
    assert dt["min"] / 2 < dt["mean"] < 2 * dt["max"]
    assert dt["samples"] >= 4
    assert s["wall_time_s"] > 0 and s["cpu_time_s"] >= 0
    assert s["threads"] == threads()[0] and s["openmp"] == threads()[1]
    assert s["stop"] is None and s["guards"]["stopped_by"] is None
    assert s["guards"]["particles_lost"] == 0
    assert "viscosity_capped" not in s["guards"]
    assert {k: v["value"] for k, v in s["options"].items()} == sim.options
    assert s["options"]["kernel"] == {"value": 5, "name": "wendland"}
    assert s["options"]["h"]["unit"] == "m"
    assert s["restarted"] is None and s["starts"] == 1
    # written through a temporary file that is gone
    assert not [p for p in os.listdir(folder) if p.endswith(".tmp")]


def test_run_summary_of_a_granular_run(collapse, movable_bed):
    sim, path = collapse
    s = _summary(path.parent)
    assert s["status"] == "finished"
    assert s["case"]["name"] == "granular_collapse_lajeunesse_coarse"
    assert s["particles"]["by_phase"] == {"glass_beads": sim.np - sim.nb}
    assert s["guards"]["viscosity_capped"] == int(sim.clock["eta_capped"]) > 0
    assert s["options"]["viscosity"]["name"] == "granular"
    sim, path = movable_bed
    s = _summary(path.parent)
    phase = np.asarray(sim.phase)
    assert s["particles"]["by_phase"] == {
        "water": int((phase == 1).sum()), "sand": int((phase == 2).sum())}


def test_run_summary_names_the_guard_that_stopped_the_run(tmp_path):
    # every time step is below dt_min: the guard stops the first step
    sim = Simulation.from_sphysics_case(WATER_CASE, tmax=0.01, dt_min=1.0)
    sim.writers += [Hdf5Writer(tmp_path / "run.h5"),
                    RunSummaryWriter(tmp_path)]
    with pytest.raises(SPHBlowUp, match='guard "time step"'):
        sim.run()
    sim.close()
    s = _summary(tmp_path)
    assert s["status"] == "stopped"
    assert s["stop"]["by"] == "guard" and s["stop"]["name"] == "time step"
    assert 'guard "time step"' in s["stop"]["message"]
    assert s["guards"]["stopped_by"] == "time step"
    with h5py.File(tmp_path / "run.h5") as f:
        assert _text(f.attrs["stopped"]) == s["stop"]["message"]
        assert int(f.attrs["format_version"]) == HDF5_FORMAT_VERSION


def test_run_summary_of_a_run_at_its_step_limit_then_resumed(tmp_path,
                                                            water):
    """Stopped at --max-steps, continued from its checkpoint: the summary
    says both, the HDF5 file keeps its description (retrofitted to a file
    that lacked it) and ends as the uninterrupted run's."""
    full, full_path = water
    sim = Simulation.from_sphysics_case(WATER_CASE, tmax=0.01, out=0.005)
    sim.writers += [Hdf5Writer(tmp_path / "run.h5"),
                    RunSummaryWriter(tmp_path)]
    with pytest.raises(RunLimitReached):
        sim.run(max_steps=40)
    sim.close()
    ckpt = sim.checkpoint(tmp_path / "checkpoint.npz")
    first = _summary(tmp_path)
    assert first["status"] == "stopped"
    assert first["stop"] == {"by": "user limit", "name": "step limit",
                             "message": first["stop"]["message"]}
    assert first["stop"]["message"].startswith("stopped at the step limit 40")
    assert first["guards"]["stopped_by"] is None
    assert first["steps"]["total"] == 40
    # a file of the earlier layout: no descriptions, no options group
    with h5py.File(tmp_path / "run.h5", "a") as f:
        for d in _datasets(f).values():
            for key in ("units", "description"):
                if key in d.attrs:
                    del d.attrs[key]
        del f["options"], f.attrs["format_version"]
    again = Simulation.from_checkpoint(ckpt)
    again.writers += [Hdf5Writer(tmp_path / "run.h5"),
                      RunSummaryWriter(tmp_path)]
    again.run()
    again.close()
    s = _summary(tmp_path)
    assert s["status"] == "finished" and s["stop"] is None
    assert s["restarted"].startswith("Restarted from the checkpoint")
    assert s["starts"] == 2
    assert s["steps"] == {"total": full.itime,
                          "since_start": full.itime - 40}
    assert s["wall_time_s"] > s["wall_time_since_start_s"] > 0
    assert s["dt"]["min"] <= first["dt"]["min"]
    assert s["dt"]["max"] >= first["dt"]["max"]
    with h5py.File(tmp_path / "run.h5") as f, h5py.File(full_path) as ref:
        assert int(f.attrs["format_version"]) == HDF5_FORMAT_VERSION
        assert set(f["options"]) == set(full.options)
        assert sorted(f["frames"]) == sorted(ref["frames"])
        for name, d in _datasets(f).items():
            assert _text(d.attrs.get("units", "")), name
            assert _text(d.attrs.get("description", "")), name
        for name in ref["frames"]:
            assert np.array_equal(f["frames"][name]["x"][()],
                                  ref["frames"][name]["x"][()])


def test_stale_summary_temporaries_are_cleaned(tmp_path):
    (tmp_path / f".{RUN_SUMMARY_NAME}.k2j_9x0a.tmp").write_text("{")
    (tmp_path / RUN_SUMMARY_NAME).write_text("{}")
    assert clean_stale_temporaries(tmp_path) == [
        tmp_path / f".{RUN_SUMMARY_NAME}.k2j_9x0a.tmp"]
    assert (tmp_path / RUN_SUMMARY_NAME).read_text() == "{}"
