"""Restarts: our exact checkpoints, and the original's restart from PART files.

An exact restart must give what the uninterrupted run gives, bit for bit:
every field, the clock, and the output files (PART, EPART, DT, ENERGY,
RESTART).  Each scene runs a few tens of steps with the variable time step
and a density filter, and is stopped both between outputs (``step``) and at
an output (the CLI writes its checkpoints there), then runs on past the
checkpoint (as a killed job would have) before it is restored: the restored
run must also cut the files back.  ``test_history_is_needed`` shows that these
comparisons fail when one piece of the history is lost.
"""

from __future__ import annotations

import filecmp
import os
from pathlib import Path

import numpy as np
import pytest

from sphysics2d import cli
from sphysics2d.input.casefile import parse_case_text, read_case_file
from sphysics2d.io.outputs import SphysicsWriter
from sphysics2d.io.restart import (CHECKPOINT_NAME, CheckpointError,
                                save_checkpoint_arrays)
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import read_dt, read_energy, read_part_file
from conftest import REPO

CASES = REPO / "cases"
SCHEMES = {1: "predictor-corrector", 2: "Verlet", 3: "symplectic", 4: "Beeman"}


def edit_case(base: str, changes: dict[str, str]) -> str:
    """The text of case file ``base`` with the lines whose comment contains
    a key of ``changes`` set to its value."""
    lines = (CASES / base).read_text().splitlines(True)
    for key, value in changes.items():
        hits = [k for k, line in enumerate(lines) if key in line]
        assert len(hits) == 1, key
        lines[hits[0]] = f"{value}    {key}\n"
    return "".join(lines)


def dam_break_text(restart_run: int = 0, algorithm: int = 1,
                   tmax: float = 0.03, dx: float = 0.04,
                   detail: bool = True) -> str:
    """Case1 in a small tank at dx 0.04 m (265 particles, about 130 steps):
    MLS filter every 5 steps, DBC update every 3 and Verlet's Euler step
    every 7 (so that the counters can be mid-period at the checkpoints), a
    PART file every 2 ms and a DETPART file every 3 ms."""
    return edit_case("dambreak_box.txt", {
        "start: 0 new run": str(restart_run),
        # (Verlet asks for ndt_VerletPerform next)
        "time stepping: 1 predictor-corrector": (
            str(algorithm) if algorithm != 2 else "2\n7"),
        "tank length and height": "1.0,0.6",
        "particle spacing dx, dz": f"{dx},{dx}",
        "water column, x from / to": f"{dx},0.4",
        "water column, z from / to": f"{dx},0.3",
        "end time and output interval": f"{tmax},0.002",
        "apply the filter every": "5",
        "detailed output: interval, start, end": (
            "0.003,0.0,1.0" if detail else "0.0005,1.0,-1.0"),
        # (the original refuses the DBC correction with Verlet)
        "dynamic boundaries update": "3" if algorithm != 2 else "1"})


def gate_text() -> str:
    """Case2's gate lifted from a reservoir over a wet bed, coarse."""
    return edit_case("dambreak_wet_bed_gate.txt", {
        "density filter: 0 none": "1\n5",
        "tank length and height": "1.0,0.16",
        "particle spacing dx, dz": "0.02,0.02",
        "reservoir, x from / to": "0.02,0.376",
        "reservoir, z from / to": "0.02,0.15",
        "wet bed downstream, x from / to": "0.40,0.98",
        "wet bed downstream, z from / to": "0.02,0.04",
        "end time and output interval": "0.012,0.001"})


#: Case3's kind of scene, small: a piston-flap paddle on a beach, repulsive
#: walls (with their normals), laminar + SPS viscosity, symplectic stepping,
#: Shepard filter every 4 steps (333 particles, about 130 steps).
PADDLE_SPS = """\
0                  start
3                  kernel: cubic spline
3                  time stepping: symplectic
1                  density filter: Shepard
4                  apply the filter every this many steps
0                  kernel correction
3                  viscosity: laminar + SPS
1.0e-6             kinematic viscosity
0                  vorticity files
1                  equation of state: Tait
0.2                depth h_SWL for the sound speed
16                 sound speed coefficient
1                  boundaries: repulsive force
1.0e-5             wall viscosity
2                  geometry: beach
1                  fluid lattice: simple cubic
1.5,0.3            tank length and height LX, LZ (m)
0.02,0.02          particle spacing dx, dz (m)
0.8                length of the flat part
8.0                slope (degrees)
0,0,0              periodic
1                  wavemaker instead of the left wall
0                  obstacle
2                  paddle type: piston-flap
0.13               X_PaddleCentre
0.15               paddle_SWL
0.1344             flap_length
0.0,0.3            ZZMin, ZZmax of the wavemaker
0.0                twavemaker
1                  number of frequencies
0.2422             stroke
0.4                period
0                  phase
0                  twinitial
0                  another wavemaker
0                  gate
0                  wedge
0                  floating body
1                  water in the flat region
0, 0.8             XMin, Xmax
0.02, 0.15         ZMin, Zmax
0                  water in the inclined region
0                  solitary wave
0.03,0.002         tmax and out
0.0                first output
0.0,1.0,-1.0       detailed recording
0.0001,1           dt, variable dt
0.2                CFL
0.92               h coefficient
0                  Riemann solver
1                  compiler
2                  precision of positions: double
"""


def case(text: str, name: str = "small.txt"):
    return parse_case_text(text, name)


def write_case(folder: Path, text: str, name: str = "small.txt") -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / name
    path.write_text(text)
    return path


def uninterrupted(c, outdir: Path, **options) -> Simulation:
    sim = Simulation.from_sphysics_case(c, **options)
    sim.writers.append(SphysicsWriter(outdir))
    sim.run()
    return sim


class Killed(Exception):
    """Stands for a job killed after it wrote its checkpoint."""


def interrupted(c, outdir: Path, split: str, ckpt: Path, **options) -> int:
    """Run until the checkpoint (after 61 steps for ``split`` "step", or
    at the first PART file from the third on whose step is not a multiple of
    the DBC and Verlet periods, for "part"), then a little further, writing
    files; returns the step of the checkpoint."""
    sim = Simulation.from_sphysics_case(c, **options)
    sim.writers.append(SphysicsWriter(outdir))
    if split == "step":
        sim.step(61)
        sim.checkpoint(ckpt)
        at = sim.itime
        sim.step(7)
        return at

    saved_at = []

    def at_part(s, event):
        if event != "part":
            return
        if (not saved_at and s.clock["ngrab"] >= 3 and s.itime % 3
                and s.itime % 7):
            s.checkpoint(ckpt)
            saved_at.append(s.clock["ngrab"])
        elif saved_at and s.clock["ngrab"] == saved_at[0] + 2:
            raise Killed

    with pytest.raises(Killed):
        sim.run(callback=at_part)
    return int(np.load(ckpt)["core/itime"][0])


def restored(ckpt: Path, outdir: Path) -> Simulation:
    sim = Simulation.from_checkpoint(ckpt)
    sim.writers.append(SphysicsWriter(outdir))
    sim.run()
    return sim


FIELDS = ("x", "z", "u", "w", "rho", "p", "mass", "te", "active")


def assert_same_run(a: Simulation, b: Simulation) -> None:
    for key in FIELDS:
        assert np.array_equal(getattr(a, key), getattr(b, key)), key
    for key in ("cs", "ax", "az", "ar"):
        assert np.array_equal(a.field(key), b.field(key)), key
    assert a.clock == b.clock        # time, dt, dt_1, dt_2, counters, ...
    assert a.finished and b.finished


def assert_same_files(dir_a: Path, dir_b: Path) -> None:
    names = sorted(n for n in os.listdir(dir_a)
                   if n.startswith(("PART_", "DETPART_")) or n in
                   ("EPART", "DT", "ENERGY", "RESTART"))
    assert len(names) > 5 and "EPART" in names
    theirs = sorted(n for n in os.listdir(dir_b)
                    if n.startswith(("PART_", "DETPART_")) or n in
                    ("EPART", "DT", "ENERGY", "RESTART"))
    assert names == theirs
    for name in names:
        assert filecmp.cmp(dir_a / name, dir_b / name, shallow=False), name


@pytest.mark.parametrize("split", ["step", "part"])
@pytest.mark.parametrize("algorithm", sorted(SCHEMES), ids=SCHEMES.get)
def test_exact_restart_every_scheme(tmp_path, algorithm, split):
    c = case(dam_break_text(algorithm=algorithm))
    opts = dict(ndt_verlet=7)
    a = uninterrupted(c, tmp_path / "a", **opts)
    ckpt = tmp_path / "b" / CHECKPOINT_NAME
    at = interrupted(c, tmp_path / "b", split, ckpt, **opts)
    assert 0 < at < a.itime - 20
    saved = np.load(ckpt)
    # the test means something only if the history is not trivial there
    if algorithm != 2:
        assert saved["core/nstep_dbc"][0] != 0
    else:
        assert saved["core/nstep_verlet"][0] != 0
    assert saved["core/resume_at"][0] == (1 if split == "part" else 0)
    b = restored(ckpt, tmp_path / "b")
    assert_same_run(a, b)
    assert_same_files(tmp_path / "a", tmp_path / "b")
    assert (tmp_path / "b" / "DETPART_0008").is_file()


def test_exact_restart_of_the_single_precision_core(tmp_path):
    """A checkpoint holds the single core's values as doubles, exactly, and
    names the core, so the restart goes on in single precision."""
    c = case(dam_break_text(algorithm=1))
    a = uninterrupted(c, tmp_path / "a", precision=1)
    ckpt = tmp_path / "b" / CHECKPOINT_NAME
    at = interrupted(c, tmp_path / "b", "step", ckpt, precision=1)
    assert 0 < at < a.itime - 20
    b = restored(ckpt, tmp_path / "b")
    assert b.options["precision"] == 1
    assert_same_run(a, b)
    assert_same_files(tmp_path / "a", tmp_path / "b")


@pytest.mark.parametrize("scene", ["gate", "paddle_sps"])
def test_exact_restart_with_moving_objects(tmp_path, scene):
    c = case(gate_text() if scene == "gate" else PADDLE_SPS)
    a = uninterrupted(c, tmp_path / "a")
    moving = slice(a.nbf, a.nb)
    speed = np.hypot(np.asarray(a.u)[moving], np.asarray(a.w)[moving])
    assert a.nb > a.nbf and speed.max() > 0.1
    if scene == "paddle_sps":
        assert a.options["viscosity"] == 3 and a.options["bc"] == 1
    ckpt = tmp_path / "b" / CHECKPOINT_NAME
    interrupted(c, tmp_path / "b", "part", ckpt)
    b = restored(ckpt, tmp_path / "b")
    assert_same_run(a, b)
    assert_same_files(tmp_path / "a", tmp_path / "b")


def test_exact_restart_with_the_wedge(tmp_path):
    """Case4's sliding wedge (its normals stay those of its initial place;
    its table and initial positions drive it), the first 6 ms."""
    from conftest import shipped_case

    c = read_case_file(shipped_case(4))
    opts = dict(tmax=0.006, out=0.0005)
    a = uninterrupted(c, tmp_path / "a", **opts)
    assert len(a._wedges) == 1
    ckpt = tmp_path / "b" / CHECKPOINT_NAME
    interrupted(c, tmp_path / "b", "part", ckpt, **opts)
    b = restored(ckpt, tmp_path / "b")
    assert_same_run(a, b)
    assert_same_files(tmp_path / "a", tmp_path / "b")


@pytest.mark.slow
@pytest.mark.parametrize("number, options", [
    (7, dict(riemann=1)), (7, dict(riemann=2)), (8, {})],
    ids=["case7_vila", "case7_parshikov", "case8_floating_bodies"])
def test_exact_restart_riemann_and_floating_bodies(tmp_path, number, options):
    """Case7's first steps (file-driven piston, TVD): Vila's conserved
    quantities and the lagged gradients travel in the checkpoint; Case8's
    (two floating bodies): the bodies' motion and friction state."""
    from conftest import shipped_case

    c = read_case_file(shipped_case(number))
    opts = dict(tmax=0.012, out=0.002, **options)
    a = uninterrupted(c, tmp_path / "a", **opts)
    ckpt = tmp_path / "b" / CHECKPOINT_NAME
    interrupted(c, tmp_path / "b", "step", ckpt, **opts)
    b = restored(ckpt, tmp_path / "b")
    assert_same_run(a, b)
    assert_same_files(tmp_path / "a", tmp_path / "b")


def _doctored(ckpt: Path, out: Path, entry: str, value) -> Path:
    data = dict(np.load(ckpt))
    data["core/" + entry] = value(data)
    # under a new checksum: the checkpoint is edited on purpose
    return save_checkpoint_arrays(out, data)


#: (scene, entry, what the original's restart would use instead)
LOSSES = [
    ("pc", "nstep_dbc", lambda d: np.zeros(1, np.int64)),
    # a new pair list at the restart: the same pairs, other sums' order
    ("pc", "pair_list_made", lambda d: np.zeros(1, np.int64)),
    ("pc", "dt", lambda d: np.float32(d["core/dt"]).astype(float)),
    ("verlet", "u0", lambda d: d["core/u"]),
    ("verlet", "nstep_verlet", lambda d: np.zeros(1, np.int64)),
    ("beeman", "udoto", lambda d: np.zeros_like(d["core/udoto"])),
    ("paddle_sps", "tau", lambda d: np.zeros_like(d["core/tau"])),
    ("paddle_sps", "wall_xn", lambda d: np.zeros_like(d["core/wall_xn"])),
]


@pytest.mark.parametrize("scene,entry,lost", LOSSES,
                         ids=[f"{s}-{e}" for s, e, _ in LOSSES])
def test_history_is_needed(tmp_path, scene, entry, lost):
    """Each piece of history matters: without it the run differs."""
    text = {"pc": dam_break_text(), "verlet": dam_break_text(algorithm=2),
            "beeman": dam_break_text(algorithm=4),
            "paddle_sps": PADDLE_SPS}[scene]
    c = case(text)
    a = uninterrupted(c, tmp_path / "a", ndt_verlet=7)
    ckpt = tmp_path / CHECKPOINT_NAME
    interrupted(c, tmp_path / "b", "step", ckpt, ndt_verlet=7)
    bad = _doctored(ckpt, tmp_path / "bad.npz", entry, lost)
    b = Simulation.from_checkpoint(bad)
    b.run()
    assert not np.array_equal(a.u, b.u)


def test_checkpoint_without_the_pair_list_goes_on_to_round_off(tmp_path):
    """A checkpoint that does not hold the sweep's pair list (a file of an
    earlier format) still restores: the run makes a new list and stays within
    round-off of the uninterrupted one."""
    c = case(dam_break_text())
    a = uninterrupted(c, tmp_path / "a")
    ckpt = tmp_path / CHECKPOINT_NAME
    interrupted(c, tmp_path / "b", "step", ckpt)
    data = dict(np.load(ckpt))
    assert data["core/pair_list_made"][0] == 1     # the list was in use
    at = data["core/pair_list_at"]
    assert at.size == 2 * a.np and np.all(np.isfinite(at))
    del data["core/pair_list_made"], data["core/pair_list_at"]
    b = Simulation.from_checkpoint(save_checkpoint_arrays(
        tmp_path / "old.npz", data))
    b.run()
    assert b.itime == a.itime
    # another order of each particle's sums changes their last bits; over
    # the run's steps that grows by far less than a thousand roundings a step
    tol = 1000 * a.itime * np.finfo(float).eps
    for key in ("x", "z", "u", "w", "rho"):
        va, vb = getattr(a, key), getattr(b, key)
        assert np.abs(va - vb).max() <= tol * np.abs(va).max(), key


def test_restore_keeps_a_later_tmax_and_refuses_other_changes(tmp_path):
    c = case(dam_break_text())
    sim = Simulation.from_sphysics_case(c)
    sim.step(20)
    ckpt = sim.checkpoint(tmp_path / "c.npz")
    longer = Simulation.from_checkpoint(ckpt, tmax=0.05)
    assert longer.options["tmax"] == 0.05 and longer.itime == 20
    with pytest.raises(CheckpointError, match="may change only .* not cfl"):
        Simulation.from_checkpoint(ckpt, cfl=0.3)
    # a checkpoint of another case, or of other options, is refused by name
    other = Simulation.from_sphysics_case(case(dam_break_text(dx=0.05)))
    with pytest.raises(CheckpointError, match=r"particle counts differ \(np = 265"):
        other.restore(ckpt)
    scheme = Simulation.from_sphysics_case(c, algorithm=2)
    with pytest.raises(CheckpointError, match="algorithm = 1 in the checkpoint, 2 here"):
        scheme.restore(ckpt)
    moved = case(dam_break_text().replace("0.04,0.4", "0.08,0.44"))
    with pytest.raises(CheckpointError, match=r"particles\['x'\] differs"):
        Simulation.from_sphysics_case(moved).restore(ckpt)
    ran = Simulation.from_sphysics_case(c)
    ran.step(1)
    with pytest.raises(CheckpointError, match="new Simulation"):
        ran.restore(ckpt)
    (tmp_path / "junk.npz").write_text("not a zip file")
    with pytest.raises(CheckpointError, match="junk.npz: not a readable"):
        Simulation.from_checkpoint(tmp_path / "junk.npz")
    with pytest.raises(FileNotFoundError, match="nothere.npz: no checkpoint"):
        Simulation.from_checkpoint(tmp_path / "nothere.npz")


def test_cli_exact_restart_and_errors(tmp_path, capsys):
    path = write_case(tmp_path, dam_break_text())
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["run", str(path), "-o", str(a), "-q"]) == cli.EXIT_OK
    assert cli.main(["run", str(path), "-o", str(b), "-q", "--max-steps",
                     "50"]) == cli.EXIT_LIMIT
    assert "--restart" in capsys.readouterr().err
    assert cli.main(["run", str(path), "-o", str(b), "--restart"]) == cli.EXIT_OK
    assert "restarted exactly from" in capsys.readouterr().err
    assert_same_files(a, b)
    h5py = pytest.importorskip("h5py")
    with h5py.File(a / "small.h5") as fa, h5py.File(b / "small.h5") as fb:
        assert sorted(fa["frames"]) == sorted(fb["frames"])
        for name in fa["frames"]:
            for key in ("x", "u", "rho", "p"):
                assert np.array_equal(fa["frames"][name][key][()],
                                      fb["frames"][name][key][()])
        assert np.array_equal(fa["energy"][()], fb["energy"][()])
    # --restart without a checkpoint names it; another case's is refused
    assert cli.main(["run", str(path), "-o", str(tmp_path / "none"), "-q",
                     "--restart"]) == cli.EXIT_BAD_INPUT
    assert f"none/{CHECKPOINT_NAME}: no checkpoint" in capsys.readouterr().err
    other = write_case(tmp_path / "o", dam_break_text(dx=0.05))
    assert cli.main(["run", str(other), "-o", str(b), "-q",
                     "--restart"]) == cli.EXIT_BAD_INPUT
    assert "particle counts differ" in capsys.readouterr().err


def test_cli_original_restart_after_max_steps(tmp_path, capsys):
    """i_restartRun = 1 after a run stopped by --max-steps: resumes from
    RESTART and the last PART file and writes the PART files that follow;
    they agree with an uninterrupted run to about the 8 printed digits of
    the state it resumed from (measured: x, z 1e-7, u, w 1e-5, p 2e-5 of
    each field's largest magnitude after 85 more steps).  (Without detailed
    output: its clock restarts at the restart, as in the original, so the
    DETPART times after it differ.)"""
    new = write_case(tmp_path, dam_break_text(0, detail=False), "new.txt")
    again = write_case(tmp_path, dam_break_text(1, detail=False), "again.txt")
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["run", str(new), "-o", str(a), "-q"]) == cli.EXIT_OK
    assert cli.main(["run", str(new), "-o", str(b), "-q", "--max-steps",
                     "50", "--no-checkpoint"]) == cli.EXIT_LIMIT
    assert not (b / CHECKPOINT_NAME).exists()
    restart = (b / "RESTART").read_text()
    ngrab = int(restart[24:32])
    assert not (b / f"PART_{ngrab + 1:04d}").exists()
    capsys.readouterr()
    assert cli.main(["run", str(again), "-o", str(b)]) == cli.EXIT_OK
    assert "restarted as SPHysics2D does" in capsys.readouterr().err
    assert "Restarted as SPHysics2D does" in (b / "sph.out").read_text()
    parts = sorted(n for n in os.listdir(a) if n.startswith("PART_"))
    assert parts == sorted(n for n in os.listdir(b) if n.startswith("PART_"))
    assert int(parts[-1][5:]) > ngrab + 3
    limits = np.array([2e-6, 2e-6, 1e-4, 1e-4, 2e-6, 2e-4, 0.0])
    for name in parts + ["EPART"]:
        pa, pb = read_part_file(a / name), read_part_file(b / name)
        rel = np.abs(pa - pb).max(axis=0) / np.abs(pa).max(axis=0)
        if int(name[5:] if name != "EPART" else 10**6) <= ngrab:
            assert np.all(rel == 0), name      # written before the stop
        else:
            assert np.all(rel <= limits), (name, rel)
    # DT: one line per PART file, the same times (printed as REAL*4)
    da, db = read_dt(a / "DT"), read_dt(b / "DT")
    assert da.shape == db.shape
    assert np.allclose(da[:, 0], db[:, 0], rtol=1e-6, atol=0)
    # ENERGY: the lines before the restart kept, one at the restart time (as
    # the original writes), then sampled every `out` from there
    ea, eb = read_energy(a / "ENERGY"), read_energy(b / "ENERGY")
    t_restart = float(restart[8:24])
    before = ea[:, 0] < t_restart
    assert np.array_equal(eb[:before.sum()], ea[before])
    assert eb[before.sum(), 0] == t_restart
    assert len(eb) == len(ea) + 1


def test_original_restart_after_tmax(tmp_path):
    """A finished run continued to a later tmax with i_restartRun = 1."""
    a, b = tmp_path / "a", tmp_path / "b"
    full = uninterrupted(case(dam_break_text(tmax=0.03, detail=False)), a)
    uninterrupted(case(dam_break_text(tmax=0.016, detail=False)), b)
    sim = Simulation.from_sphysics_case(case(dam_break_text(1, tmax=0.03,
                                                           detail=False)))
    assert sim.resume_from_output(b)
    assert 0.014 < sim.time < 0.017 and sim.itime > 50
    sim.writers.append(SphysicsWriter(b))
    sim.run()
    assert sim.itime == pytest.approx(full.itime, abs=1)
    for key, tol in (("x", 2e-6), ("z", 2e-6), ("u", 1e-4), ("rho", 2e-6)):
        va, vb = np.asarray(getattr(full, key)), np.asarray(getattr(sim, key))
        assert np.abs(va - vb).max() <= tol * np.abs(va).max(), key
    # the DT lines of the old EPART and of anything after the restart
    # point are gone: one line per PART file and the new EPART
    assert len(read_dt(b / "DT")) == len(read_dt(a / "DT"))


def test_original_restart_needs_its_files(tmp_path, capsys):
    again = write_case(tmp_path, dam_break_text(restart_run=1), "again.txt")
    empty = tmp_path / "empty"
    assert cli.main(["run", str(again), "-o", str(empty),
                     "-q"]) == cli.EXIT_BAD_INPUT
    assert f"{empty}/RESTART: no such file" in capsys.readouterr().err
    # RESTART names a PART file the folder does not have
    empty.mkdir(exist_ok=True)
    (empty / "RESTART").write_text("      44  0.10288456E-01       5  "
                                   "0.23415888E-03\n")
    assert cli.main(["run", str(again), "-o", str(empty),
                     "-q"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert f"{empty}/PART_0005: no such file" in err and "step 44" in err
    # a PART file of another case
    other = Simulation.from_sphysics_case(case(dam_break_text(dx=0.05)))
    other.writers.append(SphysicsWriter(empty))
    other.run(until=0.011)
    assert cli.main(["run", str(again), "-o", str(empty),
                     "-q"]) == cli.EXIT_BAD_INPUT
    assert "this case has 265 particles" in capsys.readouterr().err
    # RESTART of a checkpointed new run (step 0): a new run, as the original
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    (fresh / "RESTART").write_text("       0  0.00000000E+00       0  "
                                   "0.99999997E-04\n")
    assert cli.main(["run", str(again), "-o", str(fresh)]) == cli.EXIT_OK
    assert "records no step yet: a new run" in capsys.readouterr().err


def test_checkpointing_run_is_continued_when_launched_again(tmp_path, capsys):
    """i_restartRun = 2 (a cluster job launched again and again): the
    first launch is a new run; a later one resumes from RESTART."""
    path = write_case(tmp_path, dam_break_text(restart_run=2))
    out = tmp_path / "run"
    assert cli.main(["run", str(path), "-o", str(out), "-q", "--max-steps",
                     "40"]) == cli.EXIT_LIMIT
    assert "restarted" not in capsys.readouterr().err
    assert cli.main(["run", str(path), "-o", str(out)]) == cli.EXIT_OK
    assert "restarted as SPHysics2D does" in capsys.readouterr().err


@pytest.mark.parametrize("name,sets", [
    ("dambreak_movable_bed_spinewine_coarse",
     ["run.out=0.001", "run.tmax=0.008"]),
    ("granular_collapse_lajeunesse_coarse",
     ["run.out=0.001", "run.tmax=0.006"]),
])
def test_toml_case_exact_restart(tmp_path, capsys, name, sets):
    """Our TOML cases (granular viscosity lagged one evaluation, and the
    collapse's implicit viscous step: its first guesses, the strain rates and
    the lagged eta grad v^T, about 60 steps of 1e-4 s; the movable bed: two
    phases, backpressure, the concentration lagged, a gate)."""
    path = CASES / f"{name}.toml"
    args = [a for s in sets for a in ("--set", s)]
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["run", str(path), "-o", str(a), "-q",
                     "--format", "sphysics", *args]) == cli.EXIT_OK
    assert cli.main(["run", str(path), "-o", str(b), "-q", "--format",
                     "sphysics", "--max-steps", "30", *args]) == cli.EXIT_LIMIT
    # the case file's own key does what --restart does
    assert cli.main(["run", str(path), "-o", str(b), "--format", "sphysics",
                     *args, "--set", "run.restart=\"yes\""]) == cli.EXIT_OK
    assert "restarted exactly" in capsys.readouterr().err
    assert_same_files(a, b)
    # "auto": continue if there is a checkpoint, else a new run
    c = tmp_path / "c"
    assert cli.main(["run", str(path), "-o", str(c), "-q", "--format",
                     "sphysics", *args, "--restart=auto"]) == cli.EXIT_OK
    assert_same_files(a, c)


@pytest.mark.slow
def test_original_restart_of_vila(tmp_path):
    """Case7 (Vila: the PART files' mass column is V rho, which evolves)
    restarts from its PART file and runs on close to the uninterrupted run."""
    from conftest import shipped_case

    c7 = read_case_file(shipped_case(7))
    opts = dict(tmax=0.006, out=0.002)
    a = uninterrupted(c7, tmp_path / "a", **opts)
    first = Simulation.from_sphysics_case(c7, **dict(opts, tmax=0.0041))
    first.writers.append(SphysicsWriter(tmp_path / "b"))
    first.run()
    b = Simulation.from_sphysics_case(c7, **opts)
    assert b.resume_from_output(tmp_path / "b")
    b.run()
    # (the original's reader starts the TVD gradients from zero: the first
    # evaluation after the restart is first order; seen 4.6e-3 of max |u|)
    scale = np.abs(np.asarray(a.u)).max()
    assert np.abs(np.asarray(b.u) - np.asarray(a.u)).max() < 1e-2 * scale


#: Largest difference of each PART column (x z u w rho p) from the
#: uninterrupted run, relative to its largest value, after a restart from
#: PART files: Case8's, as the dam break's of
#: test_cli_original_restart_after_max_steps (seen: 1.7e-7, 1.5e-7, 3.2e-5,
#: 4.1e-5, 1.0e-7, 3.9e-5); Case6's fluid as Case7's, Vila's TVD gradients
#: restarting from zero (seen 9e-8, 4e-6, 2.5e-3, 2.0e-2 where the waves
#: have hardly started, 4.3e-6, 1.0e-3).
BODY_CASE_LIMITS = {8: [2e-6, 2e-6, 1e-4, 1e-4, 2e-6, 2e-4],
                    6: [2e-6, 2e-5, 1e-2, 5e-2, 2e-5, 5e-3]}
#: ... and of the bodies' velocities and rotation rates, relative to their
#: largest speed (seen: Case8 3.2e-5; Case6 2.6e-4, its bodies in that fluid)
BODY_SPEED_LIMITS = {8: 1e-4, 6: 1e-3}


def body_restart_runs(tmp_path, number, tmax=0.012, stop=0.007):
    """Case ``number`` run to ``tmax`` without a break (in ``a``), and run
    to ``stop`` (a finished run: its EPART after its last PART file) then
    restarted from its PART, RESTART and Floating_Bodies.RESTART files and
    run on to ``tmax`` (in ``b``)."""
    from conftest import shipped_case

    c = read_case_file(shipped_case(number))
    a = uninterrupted(c, tmp_path / "a", tmax=tmax, out=0.002)
    first = uninterrupted(c, tmp_path / "b", tmax=stop, out=0.002)
    b = Simulation.from_sphysics_case(c, tmax=tmax, out=0.002)
    assert b.resume_from_output(tmp_path / "b")
    assert 0 < b.itime < first.itime and b.time < stop
    ngrab = b.clock["ngrab"]
    b.writers.append(SphysicsWriter(tmp_path / "b"))
    b.run()
    return a, b, ngrab


def body_file_differences(dir_a: Path, dir_b: Path, ngrab: int,
                          skip: int = 0) -> np.ndarray:
    """The largest relative difference of each PART column over the files
    written after the restart (index above ``ngrab``) and EPART, the first
    ``skip`` particles left out."""
    names = sorted(n for n in os.listdir(dir_a) if n.startswith("PART_"))
    assert names == sorted(n for n in os.listdir(dir_b)
                           if n.startswith("PART_"))
    after = [n for n in names if int(n[5:]) > ngrab] + ["EPART"]
    assert len(after) >= 3
    worst = np.zeros(6)
    for name in after:
        pa = read_part_file(dir_a / name)[skip:, :6]
        pb = read_part_file(dir_b / name)[skip:, :6]
        worst = np.maximum(worst, np.abs(pa - pb).max(axis=0)
                           / np.abs(pa).max(axis=0))
    return worst


@pytest.mark.parametrize("number", [8, 6], ids=["case8", "case6"])
def test_original_restart_with_floating_bodies(tmp_path, number):
    """i_restartRun with floating bodies: Case8 (two bodies, dynamic walls,
    periodic, predictor-corrector, single-precision positions) and Case6
    (three bodies, repulsive walls, symplectic, Vila, double precision)
    restarted from a finished run's last PART file and its
    Floating_Bodies.RESTART give the PART files of the uninterrupted run to
    about their printed digits (BODY_CASE_LIMITS), the bodies' particles
    included, and bodies within 1e-6 m and BODY_SPEED_LIMITS of their
    speeds."""
    a, b, ngrab = body_restart_runs(tmp_path, number)
    worst = body_file_differences(tmp_path / "a", tmp_path / "b", ngrab)
    assert np.all(worst <= BODY_CASE_LIMITS[number]), worst
    # the body particles alone, against the bodies' own velocity scale
    nbfm, nb = a.nbfm, a.nb
    pa = read_part_file(tmp_path / "a" / "EPART")[nbfm:nb]
    pb = read_part_file(tmp_path / "b" / "EPART")[nbfm:nb]
    assert np.abs(pa[:, :2] - pb[:, :2]).max() <= 1e-6
    vscale = np.abs(pa[:, 2:4]).max()
    assert np.abs(pa[:, 2:4] - pb[:, 2:4]).max() <= \
        BODY_SPEED_LIMITS[number] * vscale
    for ba, bb in zip(a.bodies, b.bodies):
        assert bb["x_centre"] == pytest.approx(ba["x_centre"], abs=1e-6)
        assert bb["z_centre"] == pytest.approx(ba["z_centre"], abs=1e-6)
        r = np.hypot(ba["x_size"], ba["z_size"])
        speed = max(abs(ba["u"]), abs(ba["w"]), abs(ba["omega"]) * r)
        for key, length in (("u", 1), ("w", 1), ("omega", r)):
            assert abs(bb[key] - ba[key]) * length <= \
                BODY_SPEED_LIMITS[number] * speed, key
    text_a = (tmp_path / "a" / "Floating_Bodies.RESTART").read_text()
    text_b = (tmp_path / "b" / "Floating_Bodies.RESTART").read_text()
    assert [len(l) for l in text_a.splitlines()] == \
        [len(l) for l in text_b.splitlines()]


def test_original_restart_needs_the_bodies_state(tmp_path, monkeypatch):
    """Left at their start (the state of Floating_Bodies.RESTART not set),
    Case8's bodies end far from the uninterrupted run's: the comparison of
    test_original_restart_with_floating_bodies fails without it."""
    from sphysics2d import core

    monkeypatch.setattr(core.CoreHandle, "set_floating_body",
                        lambda self, k, body: None)
    a, b, ngrab = body_restart_runs(tmp_path, 8)
    worst = body_file_differences(tmp_path / "a", tmp_path / "b", ngrab,
                                  skip=a.nbf)
    # (seen: z 1.5e-4, u 0.12, w 0.22 of their largest values)
    assert np.all(worst[1:4] > 50 * np.array(BODY_CASE_LIMITS[8][1:4])), worst
    assert abs(b.bodies[1]["z_centre"] - a.bodies[1]["z_centre"]) > 1e-4


def _copy_reference_run(folder: Path, to: Path, names) -> Path:
    to.mkdir()
    for src, dst in names:
        (to / dst).write_bytes((folder / src).read_bytes())
    return next(folder.glob("Case*.txt"))


def test_original_restart_from_the_originals_files(tmp_path):
    """The original's own files: its Case8 run's final state (EPART, with
    Floating_Bodies.RESTART of the same time) restarts and runs on from
    the bodies it records; a PART file of t = 2.8 s with that
    Floating_Bodies.RESTART (t = 3.0 s: the original's last RESTART names
    PART_0149, at 2.98 s, not kept here) is refused, the line and the way
    out named."""
    from conftest import reference_folder

    folder = reference_folder("Case8")
    case_file = _copy_reference_run(folder, tmp_path / "end", [
        ("EPART.gz", "PART_0150.gz"),
        ("Floating_Bodies.RESTART", "Floating_Bodies.RESTART")])
    # (step and dt of EPART from the original's sph.out and DT)
    (tmp_path / "end" / "RESTART").write_text(
        "   35698  0.30000586E+01     150  0.85871863E-04\n")
    sim = Simulation.from_sphysics_case(case_file, tmax=3.0015)
    assert sim.resume_from_output(tmp_path / "end")
    from sphysics2d.io.sphysics_io import read_floating_bodies
    _, ref = read_floating_bodies(folder / "Floating_Bodies.RESTART")
    for ours, theirs in zip(sim.bodies, ref):
        for key in ("x_centre", "z_centre", "u", "w", "omega"):
            assert ours[key] == theirs[key], key
    t0 = sim.time
    sim.run()
    assert sim.itime > 35698 + 10
    for ours, theirs in zip(sim.bodies, ref):
        dt = sim.time - t0
        assert ours["z_centre"] == pytest.approx(
            theirs["z_centre"] + theirs["w"] * dt, abs=0.1 * abs(theirs["w"]) * dt
            + 1e-6)
    _copy_reference_run(folder, tmp_path / "last", [
        ("PART_0140.gz", "PART_0140.gz"),
        ("Floating_Bodies.RESTART", "Floating_Bodies.RESTART")])
    (tmp_path / "last" / "RESTART").write_text(
        "   33370  0.28000972E+01     140  0.86256587E-04\n")
    again = Simulation.from_sphysics_case(case_file, tmax=3.0015)
    with pytest.raises(CheckpointError, match=r"Floating_Bodies.RESTART:1[01]: "
                       r"body 1 .* written at another time .* --restart"):
        again.resume_from_output(tmp_path / "last")


def test_original_restart_refuses_bad_body_files(tmp_path):
    """A missing Floating_Bodies.RESTART, another case's bodies, a body
    away from its particles and an unreadable value are named with the file
    and line."""
    from conftest import shipped_case

    c8 = read_case_file(shipped_case(8))
    run = tmp_path / "run"
    uninterrupted(c8, run, tmax=0.0041, out=0.002)
    path = run / "Floating_Bodies.RESTART"
    good = path.read_text()
    lines = good.splitlines(keepends=True)

    def again():
        return Simulation.from_sphysics_case(c8, tmax=0.006, out=0.002)

    path.unlink()
    with pytest.raises(FileNotFoundError,
                       match=r"Floating_Bodies.RESTART: no such file.*PART_0002"):
        again().resume_from_output(run)
    # body 2's mass (line 2 + 10 + 2)
    path.write_text("".join(lines[:13] + ["   50.0000000    \n"] + lines[14:]))
    with pytest.raises(CheckpointError, match=r"RESTART:14: body 2 has mass 50,"
                       r" the case gives 62.5"):
        again().resume_from_output(run)
    # a third body the case does not have
    extra = lines[12:22]
    extra[0] = "           3\n"
    path.write_text("".join(lines[:21] + ["        1126\n"]) + "".join(extra))
    with pytest.raises(CheckpointError, match=r"RESTART:2: 3 bodies after "
                       r"particle 1054; this case has 2 after particle 1054"):
        again().resume_from_output(run)
    # body 1 (falling, not turning) 1 cm above where its particles are
    from sphysics2d.io.sphysics_io import format_list_directed_real4 as r4
    x1, z1 = (float(v) for v in lines[9].split())
    path.write_text("".join(lines[:9] + [r4(x1) + r4(z1 + 0.01) + "\n"]
                            + lines[10:]))
    with pytest.raises(CheckpointError, match=r"RESTART:10: body 1 centred at "
                       r"\(3.625, 0.63.*\) puts its particle .* from the centre"):
        again().resume_from_output(run)
    path.write_text(good.replace("1090", "10x0"))
    with pytest.raises(ValueError, match=r"RESTART:12: body 1: last particle"):
        again().resume_from_output(run)
