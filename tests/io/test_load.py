"""sphysics2d.io.dataset.load: a run (our HDF5 file, our SPHysics-format files,
an original SPHysics2D folder) as an xarray.Dataset, checked value for value
against the files it was read from."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

xr = pytest.importorskip("xarray")
h5py = pytest.importorskip("h5py")

from sphysics2d.io.dataset import load  # noqa: E402
from sphysics2d.io.sphysics_io import (read_dt, read_energy, read_indat,  # noqa: E402
                                    read_part_file)
from conftest import REPO

CASES = REPO / "cases"
REFERENCE = REPO.parent / "shared" / "reference"
COLUMNS = ("x", "z", "u", "w", "rho", "p", "mass")
ENERGY = ("KE_fluid", "PE_fluid", "TE_fluid", "KE_boundary", "PE_boundary",
          "TE_boundary")


def reference(name: str) -> Path:
    folder = REFERENCE / name
    if not folder.is_dir():
        pytest.skip(f"outputs of the original SPHysics2D not found at {folder}")
    return folder


def particle_file(folder: Path, label: str) -> Path:
    plain = folder / label
    return plain if plain.is_file() else folder / f"{label}.gz"


def check_units(ds) -> None:
    """Every data variable and numeric coordinate says its units and what it
    is; the label coordinate (text) says what it is."""
    for name, var in {**ds.data_vars, **ds.coords}.items():
        assert var.attrs.get("description"), f"{name} has no description"
        if var.dtype.kind in "biuf":
            assert isinstance(var.attrs.get("units"), str) and var.attrs["units"], \
                f"{name} has no units"
            assert var.attrs["units"] != "unknown", f"{name}: units unknown"


@pytest.fixture(scope="module")
def box_run(tmp_path_factory):
    """The box dam break to t = 0.02 s, PART files every 0.005 s, written in
    both formats into one folder."""
    from sphysics2d.io.outputs import Hdf5Writer, SphysicsWriter
    from sphysics2d.simulation import Simulation

    folder = tmp_path_factory.mktemp("box")
    sim = Simulation.from_sphysics_case(str(CASES / "dambreak_box.txt"),
                                        tmax=0.02, out=0.005)
    sim.writers.append(SphysicsWriter(folder))
    sim.writers.append(Hdf5Writer(folder / "dambreak_box.h5",
                                  {"case_file": "cases/dambreak_box.txt",
                                   "analysis": {"scene": "dam_break",
                                                "times": [0.01, 0.02]}}))
    sim.run()
    sim.close()
    return folder, sim


def check_against_hdf5(ds, file: Path) -> None:
    with h5py.File(file, "r") as f:
        names = sorted(f["frames"])
        assert ds.sizes["time"] == len(names)
        assert ds.sizes["particle"] == int(f.attrs["np"])
        for i, name in enumerate(names):
            g = f["frames"][name]
            assert ds.time.values[i] == g.attrs["time"]
            assert ds.label.values[i] == g.attrs["label"]
            assert ds.itime.values[i] == int(g.attrs["itime"])
            for key in g:
                if key == "bodies":
                    continue
                assert np.array_equal(ds[key].values[i], g[key][()], equal_nan=True), (name, key)
        assert np.array_equal(ds.kind.values, f["kind"][()])
        energy = f["energy"][()]
        assert np.array_equal(ds.energy_time.values, energy[:, 0])
        for k, col in enumerate(ENERGY, start=1):
            assert np.array_equal(ds[col].values, energy[:, k])
        # one DT record per particle file: the frames after the first
        later = [f["frames"][n] for n in names[1:]]
        assert np.array_equal(ds.dt_time.values, [g.attrs["time"] for g in later])
        for col, key in (("dt1", "dt_1"), ("dt2", "dt_2"), ("dt_new", "dt_new")):
            assert np.array_equal(ds[col].values, [g.attrs[key] for g in later])


def test_hdf5_run_folder_and_file(box_run):
    folder, sim = box_run
    file = folder / "dambreak_box.h5"
    by_folder, by_file = load(folder), load(file)
    xr.testing.assert_identical(by_folder, by_file)
    ds = by_file
    check_against_hdf5(ds, file)
    check_units(ds)
    assert ds.attrs["source_format"] == "hdf5"
    assert list(ds.label.values) == ["initial", "PART_0001", "PART_0002",
                                     "PART_0003", "EPART"]
    assert np.array_equal(ds.particle.values, np.arange(1, sim.np + 1))
    assert np.array_equal(ds.kind.values, sim.kind)
    assert (ds.kind.values[:sim.nbf] == 0).all() and (ds.kind.values[sim.nb:] == 2).all()
    assert "fixed boundary" in ds.kind.attrs["legend"]
    assert "phase" not in ds.coords        # one water phase: no phase labels
    # the final frame is the simulation's end state
    for key in COLUMNS:
        assert np.array_equal(ds[key].values[-1], getattr(sim, key))
    assert ds.time.values[-1] == sim.time
    # options and parameters: scalars as they are, nested values as JSON
    assert ds.attrs["tmax"] == 0.02 and ds.attrs["out"] == 0.005
    assert ds.attrs["kernel"] == sim.options["kernel"]
    assert ds.attrs["case_file"] == "cases/dambreak_box.txt"
    assert ds.attrs["analysis"] == '{"scene": "dam_break", "times": [0.01, 0.02]}'
    assert ds.attrs["np"] == sim.np and ds.attrs["nb"] == sim.nb
    assert all(isinstance(v, (int, float, str, np.ndarray))
               for v in ds.attrs.values())
    assert ds.x.attrs["units"] == "m" and ds.p.attrs["units"] == "Pa"
    assert ds.mass.attrs["units"] == "kg/m" and ds.KE_fluid.attrs["units"] == "J/m"


def test_sphysics_files_of_our_run(box_run):
    """The same run read from its PART files: the printed values exactly,
    the times of the DT lines, and the HDF5 values to the 8 printed digits."""
    folder, sim = box_run
    ds = load(folder, format="sphysics")
    check_units(ds)
    assert ds.attrs["source_format"] == "sphysics"
    labels = list(ds.label.values)
    assert labels == ["IPART", "PART_0001", "PART_0002", "PART_0003", "EPART"]
    for i, label in enumerate(labels):
        table = read_part_file(folder / label)
        for k, key in enumerate(COLUMNS):
            assert np.array_equal(ds[key].values[i], table[:, k]), (label, key)
    dt = read_dt(folder / "DT")
    assert np.array_equal(ds.time.values, np.r_[0.0, dt[:, 0]])
    assert np.array_equal(ds.dt_time.values, dt[:, 0])
    for k, col in enumerate(("dt1", "dt2", "dt_new"), start=1):
        assert np.array_equal(ds[col].values, dt[:, k])
    energy = read_energy(folder / "ENERGY")
    for k, col in enumerate(ENERGY, start=1):
        assert np.array_equal(ds[col].values, energy[:, k])
    assert np.array_equal(ds.kind.values, sim.kind)
    assert ds.attrs["i_kernel"] == read_indat(folder / "INDAT")["i_kernel"]
    # against the HDF5 file: PART files print 8 significant digits, DT REAL(4)
    h5 = load(folder / "dambreak_box.h5")
    np.testing.assert_allclose(ds.time.values, h5.time.values, rtol=1e-7, atol=0)
    for key in COLUMNS:
        np.testing.assert_allclose(ds[key].values[1:], h5[key].values[1:],
                                   rtol=1e-7, atol=0, err_msg=key)
    np.testing.assert_allclose(ds.KE_fluid.values, h5.KE_fluid.values, rtol=1e-7)


def test_detail_files_do_not_shift_the_part_times(tmp_path):
    """With detailed recording DT interleaves DETPART lines; each PART file
    still gets its own time (from the log), the EPART the last line."""
    from sphysics2d.io.outputs import Hdf5Writer, SphysicsWriter
    from sphysics2d.simulation import Simulation

    sim = Simulation.from_sphysics_case(str(CASES / "dambreak_box.txt"),
                                        tmax=0.012, out=0.004, t_sta_det=0.0,
                                        t_end_det=1.0, dtrec_det=0.0015)
    sim.writers += [SphysicsWriter(tmp_path), Hdf5Writer(tmp_path / "run.h5")]
    sim.run()
    sim.close()
    assert sorted(tmp_path.glob("DETPART_*"))
    ds = load(tmp_path, format="sphysics")
    h5 = load(tmp_path / "run.h5")
    dt = read_dt(tmp_path / "DT")
    assert len(dt) > ds.sizes["time"]            # the DETPART lines
    assert list(ds.label.values[1:]) == list(h5.label.values[1:])
    np.testing.assert_allclose(ds.time.values, h5.time.values, rtol=1e-7, atol=0)
    assert set(ds.time.values[1:]) <= set(dt[:, 0])
    assert ds.time.values[-1] == dt[-1, 0]
    # without the log the PART lines cannot be told from the DETPART lines
    (tmp_path / "sph.out").unlink()
    with pytest.warns(UserWarning, match="no time found for PART_0001, "
                      "PART_0002 .DT interleaves the lines of DETPART"):
        blind = load(tmp_path, format="sphysics")
    assert np.isnan(blind.time.values[1:-1]).all()
    assert blind.time.values[-1] == dt[-1, 0]


def test_original_run_early(tmp_path):
    folder = reference("Case1_early")
    ds = load(folder)
    check_units(ds)
    assert ds.attrs["source_format"] == "sphysics"
    labels = list(ds.label.values)
    parts = sorted(p.name[:9] for p in folder.glob("PART_*"))
    assert labels == ["IPART", *parts, "EPART"]
    for i, label in enumerate(labels):
        table = read_part_file(particle_file(folder, label))
        for k, key in enumerate(COLUMNS):
            assert np.array_equal(ds[key].values[i], table[:, k]), (label, key)
    dt = read_dt(folder / "DT")
    # PART_k is the k-th DT line, EPART the last
    assert np.array_equal(ds.time.values, np.r_[0.0, dt[:, 0]])
    assert np.array_equal(ds.dt_new.values, dt[:, 3])
    energy = read_energy(folder / "ENERGY")
    assert np.array_equal(ds.energy_time.values, energy[:, 0])
    assert np.array_equal(ds.TE_fluid.values, energy[:, 3])
    indat = read_indat(folder / "INDAT")
    assert ds.sizes["particle"] == indat["np"] == ds.attrs["np"]
    assert ds.attrs["h"] == indat["h"] and ds.attrs["i_periodicOBs"] == "[0, 0, 0]"
    kind = ds.kind.values
    assert (kind[:indat["nbf"]] == 0).all() and (kind[indat["nb"]:] == 2).all()
    assert "active" not in ds and "phase" not in ds.coords

    # a DETPART line in DT (with its file): the original's log, which names
    # each PART file before its "time, dt" record, still places them
    copy = tmp_path / "Case1_early"
    copy.mkdir()
    for p in folder.iterdir():
        if p.name != "DT":
            shutil.copy(p, copy / p.name)
    lines = (folder / "DT").read_text().splitlines(keepends=True)
    extra = "   6.00000000E-04   1.00000000E-02   8.50000000E-04   1.70000000E-04\n"
    (copy / "DT").write_text("".join(lines[:3] + [extra] + lines[3:]))
    shutil.copy(folder / "PART_0002.gz", copy / "DETPART_0001.gz")
    moved = load(copy)
    assert np.array_equal(moved.time.values, ds.time.values)
    assert moved.sizes["dt_time"] == ds.sizes["dt_time"] + 1


def test_original_run_thinned():
    """Case1 keeps PART 1-3 and every tenth: their times are still their
    own DT lines, and EPART (t = 3 s) is not PART_0149's."""
    folder = reference("Case1")
    ds = load(folder)
    dt = read_dt(folder / "DT")
    for label, t in zip(ds.label.values, ds.time.values):
        if label.startswith("PART_"):
            assert t == dt[int(label[5:]) - 1, 0], label
    assert ds.label.values[-1] == "EPART" and ds.time.values[-1] == dt[-1, 0]
    assert ds.time.values[-1] != dt[-2, 0]
    assert np.array_equal(ds.x.sel(time=ds.time.values[-2]).values,
                          read_part_file(folder / "PART_0140.gz")[:, 0])


def test_granular_collapse_phase(tmp_path):
    """A TOML run of one granular phase: the file holds no phase dataset;
    the fluid is labelled granular (2), as the figures label it."""
    from sphysics2d.input.case import load_case
    from sphysics2d.io.outputs import Hdf5Writer

    case = load_case(CASES / "granular_collapse_lajeunesse_coarse.toml")
    sim = case.to_simulation(tmax=1e-3, out=2.5e-4)
    sim.writers.append(Hdf5Writer(tmp_path / "collapse.h5", case.summary()))
    sim.run()
    sim.close()
    ds = load(tmp_path)
    check_against_hdf5(ds, tmp_path / "collapse.h5")
    check_units(ds)
    assert ds.sizes["time"] >= 3
    assert np.array_equal(ds.phase.values, sim.phase_labels)
    assert "glass_beads" in ds.phase.attrs["legend"]
    assert ds.attrs["viscosity"] == 4 and ds.attrs["eta_max"] == 5000.0
    assert "glass_beads" in ds.attrs["phases"]          # nested: JSON
    assert ds.attrs["name"] == "granular_collapse_lajeunesse_coarse"


def test_two_phase_run_phase(tmp_path):
    """A water-sediment run: its phase dataset is the phase coordinate."""
    from sphysics2d.input.case import load_case
    from sphysics2d.io.outputs import Hdf5Writer

    case = load_case(CASES / "dambreak_movable_bed_spinewine_coarse.toml")
    sim = case.to_simulation(tmax=6e-4, out=2e-4)
    sim.writers.append(Hdf5Writer(tmp_path / "bed.h5", case.summary()))
    sim.run()
    sim.close()
    ds = load(tmp_path / "bed.h5")
    check_against_hdf5(ds, tmp_path / "bed.h5")
    check_units(ds)
    with h5py.File(tmp_path / "bed.h5", "r") as f:
        assert np.array_equal(ds.phase.values, f["phase"][()])
    assert set(np.unique(ds.phase.values)) == {0, 1, 2}
    assert np.array_equal(ds.phase.values, sim.phase)
    water = ds.where(ds.phase == 1, drop=True)
    assert water.sizes["particle"] == int((sim.phase == 1).sum())
    assert (water.kind.values == 2).all()


def test_nothing_to_load(tmp_path):
    with pytest.raises(ValueError, match="nothing to load") as err:
        load(tmp_path)
    assert str(tmp_path) in str(err.value) and "PART_nnnn" in str(err.value)
    assert "*.h5" in str(err.value)
    with pytest.raises(ValueError, match="no HDF5 run file"):
        load(tmp_path, format="hdf5")
    # a run not finished has only its NAME.h5.part: named, and readable
    partial = tmp_path / "run.h5.part"
    with h5py.File(partial, "w") as f:
        f.attrs["np"] = 2
        f.create_group("frames")
    with pytest.raises(ValueError, match="run.h5.part, the HDF5 file of a run"):
        load(tmp_path)
    assert load(partial).sizes == {"time": 0, "particle": 2,
                                   "energy_time": 0, "dt_time": 0}
    partial.unlink()
    (tmp_path / "notes.h5").write_text("not hdf5")
    with pytest.raises(ValueError, match="not an HDF5 file"):
        load(tmp_path)
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = [1.0]
    with pytest.raises(ValueError, match="2 HDF5 files"):
        load(tmp_path)
    with pytest.raises(ValueError, match="no 'frames' group"):
        load(tmp_path / "other.h5")
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "missing")
    with pytest.raises(ValueError, match="format"):
        load(tmp_path, format="netcdf")


def test_part_files_that_disagree(tmp_path):
    rows = "".join("  0.10000000E+01" * 7 + "\n" for _ in range(3))
    (tmp_path / "PART_0001").write_text(rows)
    (tmp_path / "PART_0002").write_text(rows + rows)
    with pytest.raises(ValueError, match="PART_0002: 6 particles"):
        load(tmp_path)
    (tmp_path / "PART_0002").unlink()
    with pytest.warns(UserWarning) as caught:
        ds = load(tmp_path)
    messages = " | ".join(str(w.message) for w in caught)
    assert "no kind coordinate" in messages
    assert "no time found for PART_0001 (DT has no line for them)" in messages
    assert "kind" not in ds.coords and ds.sizes["particle"] == 3
    assert np.isnan(ds.time.values).all()


def test_without_xarray(monkeypatch, box_run):
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match="pip install xarray"):
        load(box_run[0])


def test_floating_bodies_over_time(tmp_path):
    """The bodies' rows of each HDF5 frame: variables over (time, body)."""
    from sphysics2d.io.outputs import Hdf5Writer
    from sphysics2d.simulation import Simulation

    folder = reference("Case8_early")
    sim = Simulation.from_sphysics_case(next(folder.glob("Case*.txt")),
                                        tmax=2e-4)
    sim.writers.append(Hdf5Writer(tmp_path / "case8.h5"))
    sim.run()
    sim.close()
    ds = load(tmp_path)
    check_units(ds)
    assert list(ds.body.values) == [1, 2]
    with h5py.File(tmp_path / "case8.h5", "r") as f:
        rows = np.stack([f["frames"][n]["bodies"][()] for n in sorted(f["frames"])])
    for k, name in enumerate(("body_x_centre", "body_z_centre", "body_u",
                              "body_w", "body_omega")):
        assert ds[name].dims == ("time", "body")
        assert np.array_equal(ds[name].values, rows[:, :, k]), name
    assert ds.body_omega.values[-1, 1] == sim.bodies[1]["omega"]
    kind = ds.kind.values
    assert (kind[:sim.nbf] == 0).all() and (kind[sim.nbf:sim.nb] == 1).all()
