"""The ParaView output (sphysics2d.io.vtkhdf), read back with VTK's own reader.

Every check reads the file with ``vtk.vtkHDFReader`` (the reader ParaView
uses), walks its time steps and compares the point and field arrays with the
frames of the run's HDF5 file (the same float64 values, so exactly) or with
the particle files a conversion started from.
"""

from __future__ import annotations

import shutil
import subprocess
import sys

import h5py
import numpy as np
import pytest
from refpaths import reference

from sphysics2d.input.case import load_case
from sphysics2d.io.outputs import CheckpointWriter, Hdf5Writer, SphysicsWriter
from sphysics2d.io.restart import CHECKPOINT_NAME
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import read_dt, read_part_file
from sphysics2d.io.vtkhdf import VtkHdfWriter, convert_run, step_count, truncate
from conftest import REPO

ROOT = REPO
CASES = ROOT / "cases"
BOX = dict(tmax=0.02, out=0.005)


# ------------------------------------------------------------------ helpers
def read_steps(path, by_time: bool = False) -> list[dict]:
    """Every step of a VTKHDF file as VTK reads it: points, point arrays,
    field arrays.  ``by_time``: ask for each step by its time value (as
    ParaView's time slider does) instead of by its index."""
    hdf = pytest.importorskip("vtkmodules.vtkIOHDF",
                              reason="needs the vtk package (test extra)")
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonExecutionModel import \
        vtkStreamingDemandDrivenPipeline as sdp

    reader = hdf.vtkHDFReader()
    reader.SetFileName(str(path))
    reader.UpdateInformation()
    times = reader.GetOutputInformation(0).Get(sdp.TIME_STEPS())
    n = reader.GetNumberOfSteps()
    out = []
    for i in range(n):
        if by_time:
            reader.UpdateTimeStep(times[i])
        else:
            reader.SetStep(i)
            reader.Update()
        poly = reader.GetOutput()
        pd, fd = poly.GetPointData(), poly.GetFieldData()
        step = {"index": reader.GetStep(),
                "time": None if times is None else times[i],
                "points": vtk_to_numpy(poly.GetPoints().GetData()).copy(),
                "verts": poly.GetNumberOfVerts(),
                "vert_offsets": vtk_to_numpy(
                    poly.GetVerts().GetOffsetsArray()).copy(),
                "vert_ids": vtk_to_numpy(
                    poly.GetVerts().GetConnectivityArray()).copy(),
                "arrays": {pd.GetArrayName(k):
                           vtk_to_numpy(pd.GetArray(k)).copy()
                           for k in range(pd.GetNumberOfArrays())},
                "fields": {fd.GetArrayName(k):
                           vtk_to_numpy(fd.GetArray(k)).copy()
                           for k in range(fd.GetNumberOfArrays())}}
        out.append(step)
    return out


def h5_frames(path) -> list[dict]:
    with h5py.File(path, "r") as f:
        kind = f["kind"][:]
        phase = f["phase"][:] if "phase" in f else None
        frames = []
        for name in sorted(f["frames"]):
            g = f["frames"][name]
            frame = {k: g[k][:] for k in g}
            frame.update({k: g.attrs[k] for k in g.attrs})
            frame["kind"], frame["phase"] = kind, phase
            frames.append(frame)
    return frames


def assert_step_is_frame(step, frame):
    """A VTK step holds the HDF5 frame, value for value: points (x, z, 0),
    velocity (u, w, 0), density, pressure, mass, kind, active; and a
    vertex cell for each particle."""
    check = np.testing.assert_array_equal
    a = step["arrays"]
    check(step["points"][:, 0], frame["x"])
    check(step["points"][:, 1], frame["z"])
    assert not step["points"][:, 2].any()
    check(a["velocity"][:, 0], frame["u"])
    check(a["velocity"][:, 1], frame["w"])
    assert not a["velocity"][:, 2].any()
    check(a["density"], frame["rho"])
    check(a["pressure"], frame["p"])
    check(a["mass"], frame["mass"])
    check(a["kind"], frame["kind"])
    check(a["active"], frame["active"])
    # one vertex cell per particle, so that ParaView draws every one
    n = len(frame["x"])
    assert step["verts"] == n
    check(step["vert_offsets"], np.arange(n + 1))
    check(step["vert_ids"], np.arange(n))


def box_simulation(**overrides) -> Simulation:
    return Simulation.from_sphysics_case(CASES / "dambreak_box.txt",
                                         **(BOX | overrides))


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def box_run(tmp_path_factory):
    """The dam-break box to t = 0.02 s, PART files every 0.005 s, with the
    original's files, the HDF5 file and the VTKHDF file side by side."""
    folder = tmp_path_factory.mktemp("box")
    sim = box_simulation()
    sim.writers += [SphysicsWriter(folder), Hdf5Writer(folder / "box.h5"),
                    VtkHdfWriter(folder / "box.vtkhdf")]
    sim.run()
    sim.close()
    return folder


@pytest.fixture(scope="module")
def movable_bed(tmp_path_factory):
    """Three PART frames of the two-phase dam break over a sand bed."""
    folder = tmp_path_factory.mktemp("bed")
    case = load_case(CASES / "dambreak_movable_bed_spinewine_coarse.toml")
    sim = case.to_simulation(tmax=0.003, out=0.001)
    # and in a folder of its own the PART files and the checkpoint, which a
    # TOML case writes instead of INDAT
    sim.writers += [Hdf5Writer(folder / "bed.h5"),
                    VtkHdfWriter(folder / "bed.vtkhdf"),
                    SphysicsWriter(folder / "sphysics"),
                    CheckpointWriter(folder / "sphysics" / CHECKPOINT_NAME)]
    sim.run()
    sim.close()
    return sim, folder


# ------------------------------------------------------------------ a run
def test_every_frame_is_a_time_step_with_the_hdf5_values(box_run):
    frames = h5_frames(box_run / "box.h5")
    steps = read_steps(box_run / "box.vtkhdf")
    assert len(frames) == len(steps) >= 5       # initial, 3 PART, EPART
    for step, frame in zip(steps, frames):
        assert step["time"] == frame["time"]
        assert_step_is_frame(step, frame)
        assert step["fields"]["time"][0] == frame["time"]
        assert step["fields"]["dt"][0] == frame["dt"]
        assert step["fields"]["step"][0] == frame["itime"]
    # the time values increase, so the time slider walks the frames in order
    times = [s["time"] for s in steps]
    assert times == sorted(times) and times[0] == 0.0
    with h5py.File(box_run / "box.vtkhdf", "r") as f:
        labels = [x.decode() for x in f["sphysics2d/label"][:]]
    assert labels == [str(fr["label"]) for fr in frames]
    assert labels[0] == "initial" and labels[-1] == "EPART"
    # readable by other users, as the run's other outputs
    assert (box_run / "box.vtkhdf").stat().st_mode & 0o777 == 0o644


def test_the_time_slider_reaches_every_frame(box_run):
    frames = h5_frames(box_run / "box.h5")
    for step, frame in zip(read_steps(box_run / "box.vtkhdf", by_time=True),
                           frames):
        assert step["fields"]["Time"][0] == frame["time"]
        assert_step_is_frame(step, frame)


def test_the_boundary_the_gate_and_the_fluid_are_told_apart(tmp_path):
    sim = Simulation.from_sphysics_case(CASES / "dambreak_wet_bed_gate.txt",
                                        tmax=0.002, out=0.001, vorticity=1)
    sim.writers.append(VtkHdfWriter(tmp_path / "gate.vtkhdf"))
    sim.run()
    sim.close()
    steps = read_steps(tmp_path / "gate.vtkhdf")
    kind = steps[-1]["arrays"]["kind"]
    assert 0 < sim.nbf < sim.nb < sim.np
    np.testing.assert_array_equal(np.flatnonzero(kind == 0),
                                  np.arange(sim.nbf))
    np.testing.assert_array_equal(np.flatnonzero(kind == 1),
                                  np.arange(sim.nbf, sim.nb))
    np.testing.assert_array_equal(np.flatnonzero(kind == 2),
                                  np.arange(sim.nb, sim.np))
    assert "phase" not in steps[-1]["arrays"]
    # the gate rises at its speed while the fixed walls stay
    gate = slice(sim.nbf, sim.nb)
    lift = steps[-1]["points"][gate, 1] - steps[0]["points"][gate, 1]
    assert np.all(lift > 0)
    fixed = slice(0, sim.nbf)
    assert np.array_equal(steps[-1]["points"][fixed],
                          steps[0]["points"][fixed])
    # vorticity: computed at PART steps only; 0 on boundaries as VORT files
    vort = [s["arrays"]["vorticity"] for s in steps]
    assert np.isnan(vort[0]).all()
    for v in vort[1:-1]:
        assert not np.isnan(v).any()
        assert not v[:sim.nb].any() and v[sim.nb:].any()


def test_phases_and_the_granular_fields_of_a_movable_bed(movable_bed):
    sim, folder = movable_bed
    steps = read_steps(folder / "bed.vtkhdf")
    frames = h5_frames(folder / "bed.h5")
    assert len(steps) == len(frames) == 4
    for step, frame in zip(steps, frames):
        assert_step_is_frame(step, frame)
        np.testing.assert_array_equal(step["arrays"]["phase"], sim.phase)
    last = steps[-1]["arrays"]
    water, sand = sim.phase == 1, sim.phase == 2
    assert water.any() and sand.any()
    assert not np.any(sim.phase[:sim.nb]) and np.all(sim.phase[sim.nb:] > 0)
    # the arrays of the last step are the core's fields at the end
    np.testing.assert_array_equal(last["viscosity"], sim.field("eta"))
    np.testing.assert_array_equal(last["effective_pressure"],
                                  sim.p - sim.field("p_back"))
    np.testing.assert_array_equal(last["solid_concentration"],
                                  sim.field("conc"))
    assert np.isnan(steps[0]["arrays"]["solid_concentration"]).all()
    # I = |gamma_dot| d / sqrt(p' / rho_s) on the sand, NaN elsewhere
    g = {k: sim.field(k) for k in ("dudx", "dudz", "dwdx", "dwdz")}
    rate = np.hypot(np.sqrt(2) * np.hypot(g["dudx"], g["dwdz"]),
                    g["dudz"] + g["dwdx"])
    p_eff = sim.p - sim.field("p_back")
    loaded = sand & (p_eff > 0)
    expected = rate[loaded] * 0.00182 / np.sqrt(p_eff[loaded] / 2683.0)
    inertial = last["inertial_number"]
    np.testing.assert_allclose(inertial[loaded], expected, rtol=1e-12)
    assert np.isnan(inertial[~loaded]).all()
    assert expected.max() > 0


def test_one_granular_material_has_no_phase_but_an_inertial_number(tmp_path):
    case = load_case(CASES / "granular_collapse_lajeunesse_coarse.toml")
    sim = case.to_simulation(tmax=0.002, out=0.001)
    sim.writers.append(VtkHdfWriter(tmp_path / "collapse.vtkhdf"))
    sim.run()
    sim.close()
    last = read_steps(tmp_path / "collapse.vtkhdf")[-1]["arrays"]
    assert "phase" not in last and "effective_pressure" not in last
    grains = np.asarray(sim.kind) == 2
    inertial = last["inertial_number"]
    assert np.isnan(inertial[~grains]).all()
    assert np.isfinite(inertial[grains & (sim.p > 0)]).all()
    np.testing.assert_array_equal(last["viscosity"], sim.field("eta"))


def test_readable_while_running_and_after_a_kill(box_run, tmp_path):
    path = tmp_path / "box.vtkhdf"
    sim = box_simulation()
    sim.writers.append(VtkHdfWriter(path))
    sim.run(until=0.006)                 # the initial frame and PART_0001
    first = read_steps(path)
    assert len(first) == 2
    # a viewer in another process holding the file open (with HDF5's file
    # lock, as ParaView does) does not stop the run
    viewer = subprocess.Popen(
        [sys.executable, "-c", "import h5py, sys; "
         "f = h5py.File(sys.argv[1], 'r'); "
         "print(f['VTKHDF/Steps'].attrs['NSteps'], flush=True); "
         "sys.stdin.read()", str(path)],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert viewer.stdout.readline().strip() == "2"
        sim.run(until=0.011)
    finally:
        viewer.stdin.close()
        viewer.wait(timeout=60)
    steps = read_steps(path)
    assert len(steps) == 3
    for a, b in zip(first, steps):
        np.testing.assert_array_equal(a["points"], b["points"])
        np.testing.assert_array_equal(a["arrays"]["pressure"],
                                      b["arrays"]["pressure"])
    # killed here (never finished, never closed), and in the middle of a
    # frame: its particles written, its step not yet counted
    with h5py.File(path, "r+") as f:
        for name in ("VTKHDF/Points", "VTKHDF/PointData/density",
                     "VTKHDF/Vertices/Offsets"):
            d = f[name]
            d.resize(d.shape[0] + 100, axis=0)
    after_kill = read_steps(path)
    assert len(after_kill) == 3
    for a, b in zip(steps, after_kill):
        np.testing.assert_array_equal(a["points"], b["points"])
        np.testing.assert_array_equal(a["arrays"]["density"],
                                      b["arrays"]["density"])
    assert step_count(path) == 3
    # what the cut frame left goes before the next step, which lands right
    sim.run()
    sim.close()
    frames = h5_frames(box_run / "box.h5")
    steps = read_steps(path)
    assert len(steps) == len(frames)
    for step, frame in zip(steps, frames):
        assert_step_is_frame(step, frame)


def test_restart_cuts_the_file_back_and_continues_it(box_run, tmp_path):
    folder = tmp_path / "run"
    sim = box_simulation()
    sim.writers += [VtkHdfWriter(folder / "box.vtkhdf"),
                    CheckpointWriter(folder / CHECKPOINT_NAME)]
    sim.run(until=0.012)                 # initial, PART_0001, PART_0002
    # stopped early as `run --until` does: a last frame where it stopped,
    # and the checkpoint there
    for w in sim.writers:
        w.final(sim)
    sim.close()
    assert step_count(folder / "box.vtkhdf") == 4
    again = Simulation.from_checkpoint(folder / CHECKPOINT_NAME)
    again.writers.append(VtkHdfWriter(folder / "box.vtkhdf"))
    again.run()
    again.close()
    frames = h5_frames(box_run / "box.h5")
    steps = read_steps(folder / "box.vtkhdf")
    # the frame of the stop is gone; the continued run wrote the rest
    assert len(steps) == len(frames)
    for step, frame in zip(steps, frames):
        assert step["time"] == frame["time"]
        assert_step_is_frame(step, frame)


def test_truncate_keeps_the_first_steps(box_run, tmp_path):
    path = tmp_path / "box.vtkhdf"
    shutil.copy(box_run / "box.vtkhdf", path)
    assert truncate(path, 2) == 2
    steps = read_steps(path)
    frames = h5_frames(box_run / "box.h5")
    assert len(steps) == 2
    for step, frame in zip(steps, frames):
        assert_step_is_frame(step, frame)
    assert truncate(path, 10) == 2


# ------------------------------------------------------------------ convert
def test_convert_our_run_from_its_hdf5_file(box_run, tmp_path):
    out = convert_run(box_run, tmp_path / "converted.vtkhdf")
    assert out == tmp_path / "converted.vtkhdf"
    steps = read_steps(out)
    frames = h5_frames(box_run / "box.h5")
    assert len(steps) == len(frames)
    for step, frame in zip(steps, frames):
        assert step["time"] == frame["time"]
        assert_step_is_frame(step, frame)
    assert not list(tmp_path.glob("*.part"))
    # again: the earlier conversion is replaced; the run's own file is not
    assert convert_run(box_run, out) == out
    before = (box_run / "box.vtkhdf").read_bytes()
    with pytest.raises(ValueError, match="box.vtkhdf: written by the run"):
        convert_run(box_run)
    assert (box_run / "box.vtkhdf").read_bytes() == before


def test_convert_a_killed_run_from_its_partial_hdf5_file(tmp_path):
    folder = tmp_path / "killed"
    sim = box_simulation()
    sim.writers.append(Hdf5Writer(folder / "box.h5"))
    sim.run(until=0.011)
    # killed: the file is left as NAME.h5.part, closed by the system
    sim.writers[0]._file.close()
    assert (folder / "box.h5.part").is_file()
    assert not (folder / "box.h5").exists()
    out = convert_run(folder)
    assert out == folder / "box.vtkhdf"
    frames = h5_frames(folder / "box.h5.part")
    steps = read_steps(out)
    assert len(steps) == len(frames) == 3
    for step, frame in zip(steps, frames):
        assert_step_is_frame(step, frame)


def test_convert_our_run_from_its_part_files(box_run, tmp_path):
    folder = tmp_path / "sphysics_only"
    folder.mkdir()
    for p in box_run.iterdir():
        if not p.name.endswith((".h5", ".vtkhdf")):
            shutil.copy(p, folder / p.name)
    out = convert_run(folder)
    assert out == folder / "sphysics_only.vtkhdf"
    steps = read_steps(out)
    frames = h5_frames(box_run / "box.h5")
    # IPART for the initial frame, then the PART files and EPART
    assert len(steps) == len(frames)
    for step, frame in zip(steps[1:], frames[1:]):
        # 8 printed digits in the PART files and in DT
        np.testing.assert_allclose(step["time"], frame["time"], rtol=1e-7)
        np.testing.assert_allclose(step["points"][:, 0], frame["x"],
                                   rtol=1e-7, atol=1e-12)
        np.testing.assert_allclose(step["arrays"]["density"], frame["rho"],
                                   rtol=1e-7)
        np.testing.assert_array_equal(step["arrays"]["kind"], frame["kind"])
        assert "active" not in step["arrays"]
    np.testing.assert_allclose(steps[0]["points"][:, 1], frames[0]["z"],
                               rtol=1e-7, atol=1e-12)
    assert steps[0]["time"] == 0.0


def test_convert_the_part_files_of_a_two_phase_run(movable_bed):
    sim, folder = movable_bed
    assert not (folder / "sphysics" / "INDAT").exists()
    out = convert_run(folder / "sphysics")
    steps = read_steps(out)
    frames = h5_frames(folder / "bed.h5")
    # no IPART (a TOML case writes no generator files): the PART files, EPART
    assert len(steps) == len(frames) - 1
    for step, frame in zip(steps, frames[1:]):
        np.testing.assert_allclose(step["time"], frame["time"], rtol=1e-7)
        np.testing.assert_allclose(step["points"][:, 1], frame["z"],
                                   rtol=1e-7, atol=1e-12)
        np.testing.assert_array_equal(step["arrays"]["phase"], sim.phase)
        np.testing.assert_array_equal(step["arrays"]["kind"], sim.kind)


def test_convert_an_original_sphysics_run(tmp_path):
    case1 = reference("Case1_early")
    out = convert_run(case1, tmp_path / "case1.vtkhdf")
    steps = read_steps(out)
    names = (["IPART.gz"] + [f"PART_{k:04d}.gz" for k in range(1, 12)]
             + ["EPART.gz"])
    assert len(steps) == len(names)
    dt = read_dt(case1 / "DT")
    times = [0.0] + list(dt[:11, 0]) + [dt[-1, 0]]
    for step, name, t in zip(steps, names, times):
        table = read_part_file(case1 / name)
        assert step["fields"]["time"][0] == t
        np.testing.assert_array_equal(step["points"][:, :2], table[:, :2])
        np.testing.assert_array_equal(step["arrays"]["velocity"][:, :2],
                                      table[:, 2:4])
        np.testing.assert_array_equal(step["arrays"]["density"], table[:, 4])
        np.testing.assert_array_equal(step["arrays"]["pressure"], table[:, 5])
        kind = step["arrays"]["kind"]
        assert (kind[:801] == 0).all() and (kind[801:] == 2).all()


def test_without_dt_lines_the_steps_are_numbered(tmp_path):
    case1 = reference("Case1_early")
    folder = tmp_path / "no_dt"
    folder.mkdir()
    for name in ("INDAT", "PART_0001.gz", "PART_0002.gz"):
        shutil.copy(case1 / name, folder / name)
    out = convert_run(folder)
    with h5py.File(out, "r") as f:
        assert "index" in f.attrs["time_source"]
        np.testing.assert_array_equal(f["VTKHDF/Steps/Values"][:], [0.0, 1.0])


def test_nothing_to_convert_names_the_folder(tmp_path):
    empty = tmp_path / "empty_run"
    empty.mkdir()
    with pytest.raises(ValueError, match="empty_run.*nothing to convert"):
        convert_run(empty)
    with pytest.raises(ValueError, match="missing_run"):
        convert_run(tmp_path / "missing_run")
    lone = tmp_path / "no_indat"
    lone.mkdir()
    (lone / "PART_0001").write_text(" 0.1 0.2 0.0 0.0 1000.0 0.0 0.01\n")
    with pytest.raises(ValueError, match="no_indat.*INDAT"):
        convert_run(lone)
    assert not list(tmp_path.rglob("*.vtkhdf*"))
