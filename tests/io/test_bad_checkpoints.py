"""Bad checkpoints: each is refused with a CheckpointError naming the file and
what is wrong, before any value reaches the core; a run killed with SIGKILL
continues exactly; the temporary files a killed write leaves are cleaned.

The damaged checkpoints are made from a real one (the small dam break of
``tests/io/test_restart.py`` after a few steps).  An edit meant to test the
checks after the checksum is written back with ``save_checkpoint_arrays``
(a new checksum); an edit written with plain ``numpy.savez`` must be caught
by the checksum.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from sphysics2d import cli
from sphysics2d.input.casefile import read_case_file
from sphysics2d.io.outputs import clean_stale_temporaries
from sphysics2d.io.restart import (CHECKPOINT_NAME, VERSION, CheckpointError,
                                read_checkpoint, save_checkpoint_arrays)
from sphysics2d.simulation import Simulation
from sphysics2d.io.sphysics_io import generator_file_texts
from test_restart import (PADDLE_SPS, assert_same_files, case,
                          dam_break_text, write_case)
from conftest import package_env

NAME = CHECKPOINT_NAME.replace(".", r"\.")


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """The case file of the small dam break and the checkpoint of its run
    after 12 steps."""
    folder = tmp_path_factory.mktemp("saved")
    path = write_case(folder, dam_break_text())
    sim = Simulation.from_sphysics_case(read_case_file(path))
    sim.step(12)
    return path, sim.checkpoint(folder / CHECKPOINT_NAME)


@pytest.fixture
def run_dir(tmp_path, saved):
    """A run folder holding a copy of the checkpoint."""
    folder = tmp_path / "run"
    folder.mkdir()
    shutil.copy(saved[1], folder / CHECKPOINT_NAME)
    return folder


def arrays_of(path: Path) -> dict[str, np.ndarray]:
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def resealed(path: Path, change) -> Path:
    """Apply ``change`` to the arrays of checkpoint ``path`` and write them
    back under a new checksum."""
    data = arrays_of(path)
    change(data)
    return save_checkpoint_arrays(path, data)


def set_meta(data: dict, change) -> None:
    meta = json.loads(str(data["meta"]))
    change(meta)
    data["meta"] = np.array(json.dumps(meta))


def set_entry(name: str, index, value):
    def change(data):
        a = data["core/" + name].copy()
        a[index] = value
        data["core/" + name] = a
    return change


def restart(case_path: Path, folder: Path, capsys, how="--restart"):
    rc = cli.main(["run", str(case_path), "-o", str(folder), "-q", how])
    return rc, capsys.readouterr().err


def same_checkpoint(a, b) -> bool:
    return (a.meta == b.meta and a.entries.keys() == b.entries.keys()
            and all(np.array_equal(a.entries[k], b.entries[k])
                    for k in a.entries))


# ---------------------------------------------------------------- the file

def test_empty_file(saved, run_dir, capsys):
    ckpt = run_dir / CHECKPOINT_NAME
    ckpt.write_bytes(b"")
    with pytest.raises(CheckpointError, match=rf"{NAME}: empty \(0 bytes\)"):
        read_checkpoint(ckpt)
    for how in ("--restart", "--restart=auto"):
        rc, err = restart(saved[0], run_dir, capsys, how)
        assert rc == cli.EXIT_BAD_INPUT
        assert f"{ckpt}: empty (0 bytes)" in err


def test_directory_named_like_the_checkpoint(saved, tmp_path, capsys):
    folder = tmp_path / "run"
    ckpt = folder / CHECKPOINT_NAME
    ckpt.mkdir(parents=True)
    with pytest.raises(CheckpointError, match=rf"{NAME}: is a directory, "
                                              "not a file"):
        read_checkpoint(ckpt)
    rc, err = restart(saved[0], folder, capsys)
    assert rc == cli.EXIT_BAD_INPUT and f"{ckpt}: is a directory" in err
    # the writer refuses it before making its temporary file
    with pytest.raises(CheckpointError, match=rf"{NAME}: is a directory"):
        save_checkpoint_arrays(ckpt, arrays_of(saved[1]))
    assert os.listdir(folder) == [CHECKPOINT_NAME] and ckpt.is_dir()


def test_auto_restart_refuses_a_directory_named_like_the_checkpoint(
        saved, tmp_path, capsys):
    folder = tmp_path / "run"
    (folder / CHECKPOINT_NAME).mkdir(parents=True)
    rc, err = restart(saved[0], folder, capsys, "--restart=auto")
    assert rc == cli.EXIT_BAD_INPUT and "is a directory" in err


def test_bit_flips_in_the_zip_directory(saved, tmp_path):
    """Flipped bits in the central directory and its end record: each file
    is refused naming it, or reads back as the checkpoint written (a field
    nobody reads).  The first four are flips that make zipfile itself raise
    NotImplementedError (version needed, strong encryption), RuntimeError
    (encrypted) and zlib.error (compression method 8)."""
    src = saved[1]
    raw = bytearray(src.read_bytes())
    with zipfile.ZipFile(src) as zf:
        cd = zf.start_dir
        first = zf.infolist()[0]
    assert raw[cd:cd + 4] == b"PK\x01\x02"
    ref = read_checkpoint(src)
    named = [(cd + 6, 6), (cd + 8, 6), (cd + 8, 0), (cd + 10, 3)]
    sweep = [(pos, bit) for pos in [*range(cd, cd + 46 + len(first.filename)),
                                    *range(len(raw) - 22, len(raw))]
             for bit in range(8)]
    bad = tmp_path / CHECKPOINT_NAME
    refused = 0
    for pos, bit in named + sweep:
        raw[pos] ^= 1 << bit
        bad.write_bytes(raw)
        raw[pos] ^= 1 << bit
        try:
            got = read_checkpoint(bad)
        except CheckpointError as err:
            assert str(err).startswith(f"{bad}: "), (pos, bit, err)
            refused += 1
            continue
        assert (pos, bit) not in named, (pos, bit)
        assert same_checkpoint(got, ref), (pos, bit)
    assert refused > len(sweep) // 2


@pytest.mark.parametrize("keep", [-1, -22, -1000, 0.5, 100])
def test_truncated_file(saved, tmp_path, keep):
    """Cut to a byte short, without its end record, half, its first 100."""
    raw = saved[1].read_bytes()
    bad = tmp_path / CHECKPOINT_NAME
    bad.write_bytes(raw[:int(keep * len(raw)) if keep == 0.5 else keep])
    with pytest.raises(CheckpointError, match=rf"{NAME}: not a readable"):
        read_checkpoint(bad)


# ------------------------------------------------------------ the metadata

WRONG_TYPE = {"format": 7, "version": "2", "name": ["small"], "np": 265.0,
              "nb": True, "nbf": "113", "options": [], "init": None,
              "started": 1, "finished": "no", "energy_lines": 1.5}


@pytest.mark.parametrize("key", sorted(WRONG_TYPE))
def test_missing_or_mistyped_metadata(run_dir, key):
    ckpt = run_dir / CHECKPOINT_NAME
    resealed(ckpt, lambda d: set_meta(d, lambda m: m.pop(key)))
    with pytest.raises(CheckpointError) as missing:
        read_checkpoint(ckpt)
    assert str(missing.value).startswith(f"{ckpt}: ") and key in str(
        missing.value)
    resealed(ckpt, lambda d: set_meta(d, lambda m: m.update(
        {key: WRONG_TYPE[key]})))
    with pytest.raises(CheckpointError) as mistyped:
        read_checkpoint(ckpt)
    text = str(mistyped.value)
    assert text.startswith(f"{ckpt}: ") and key in text
    assert repr(WRONG_TYPE[key]) in text


def test_metadata_without_init_via_the_cli(saved, run_dir, capsys):
    resealed(run_dir / CHECKPOINT_NAME,
             lambda d: set_meta(d, lambda m: m.pop("init")))
    rc, err = restart(saved[0], run_dir, capsys)
    assert rc == cli.EXIT_BAD_INPUT
    assert f'{run_dir / CHECKPOINT_NAME}: metadata "init" is missing' in err


BAD_META = [
    ("counts", lambda m: m.update(nb=300),
     r'"np" = 265, "nb" = 300, "nbf" = 113: not 0 <= nbf <= nb <= np'),
    ("energy lines", lambda m: m.update(energy_lines=-1),
     r'"energy_lines" = -1 is negative'),
    ("option", lambda m: m["options"].update(cfl="0.2"),
     r'"options" gives cfl = \'0.2\', not a number'),
    ("unknown", lambda m: m.update(extra=1), r'unknown metadata "extra"'),
    ("format", lambda m: m.update(format="other"),
     r"not a sphysics2d-checkpoint file \(format 'other'\)"),
    ("array", lambda m: m["init"]["__dict__"][0][1]["__dict__"][0].__setitem__(
        1, {"__array__": "init/99"}),
     r"\"init\"\['particles'\]\['x'\]: names the array 'init/99', which is "
     "not in the file"),
    ("type", lambda m: m["init"]["__dict__"].append(
        ["gates", {"__dataclass__": "os:path", "fields": {}}]),
     r"names the type 'os:path', not one of sphysics2d's"),
    ("tag", lambda m: m["init"]["__dict__"].append(["nb", {"__set__": []}]),
     r"unknown tag '__set__'"),
    # importing it would run the command
    ("private module", lambda m: m["init"]["__dict__"].append(
        ["gates", {"__dataclass__": "sphysics2d.__main__:X", "fields": {}}]),
     r"names the type 'sphysics2d.__main__:X', not one of sphysics2d's"),
]


@pytest.mark.parametrize("change,message", [b[1:] for b in BAD_META],
                         ids=[b[0] for b in BAD_META])
def test_metadata_values(run_dir, change, message):
    ckpt = run_dir / CHECKPOINT_NAME
    resealed(ckpt, lambda d: set_meta(d, change))
    with pytest.raises(CheckpointError, match=message) as err:
        read_checkpoint(ckpt)
    assert str(err.value).startswith(f"{ckpt}: ")


# -------------------------------------------------------------- the arrays

def drop(key):
    return lambda d: d.pop(key)


BAD_ARRAYS = [
    ("nan density", set_entry("rho", 5, np.nan),
     r'"rho"\[5\] = nan: not a finite number'),
    ("nan dt", set_entry("dt", 0, np.nan), r'"dt"\[0\] = nan'),
    ("zero dt", set_entry("dt", 0, 0.0),
     r'"dt" = 0.0: the time step must be positive'),
    ("infinite speed", set_entry("u", 200, -np.inf), r'"u"\[200\] = -inf'),
    ("negative time", set_entry("time", 0, -1.0),
     r'"time" = -1.0 is negative'),
    ("negative step", set_entry("itime", 0, -5),
     r'"itime"\[0\] = -5: negative'),
    ("output index", set_entry("ngrab", 0, 2**40),
     r'"ngrab"\[0\] = 1099511627776: more than 2147483647'),
    ("flag", set_entry("iflag", 7, 2), r'"iflag"\[7\] = 2: not 0 or 1'),
    ("lost log", set_entry("lost_logged", 0, 3),
     r'"lost_logged" = 3 is more than "lost_count" = 0'),
    ("particles", lambda d: d.update({"core/x": d["core/x"][:-1]}),
     r'"x" has 264 values for 265 particles \(metadata "np"\)'),
    ("shape", lambda d: d.update({"core/z": d["core/z"].reshape(-1, 1)}),
     r'"z" has shape \(265, 1\)'),
    ("dtype", lambda d: d.update(
        {"core/rho": d["core/rho"].astype(np.float32)}),
     r'"rho" has dtype float32; checkpoint entries are float64 or int64'),
    ("integer dtype", lambda d: d.update(
        {"core/itime": d["core/itime"] * 1.0}),
     r'"itime" has dtype float64, not int64'),
    ("missing", drop("core/time"), r'"time" is missing'),
    ("stranger", lambda d: d.update(extra=np.zeros(3)),
     r'holds an array "extra" that is not part of a checkpoint'),
]


@pytest.mark.parametrize("change,message", [b[1:] for b in BAD_ARRAYS],
                         ids=[b[0] for b in BAD_ARRAYS])
def test_arrays_are_checked_on_load(run_dir, change, message):
    ckpt = run_dir / CHECKPOINT_NAME
    resealed(ckpt, change)
    with pytest.raises(CheckpointError, match=message) as err:
        read_checkpoint(ckpt)
    assert str(err.value).startswith(f"{ckpt}: ")


@pytest.mark.parametrize("change,message", [
    (lambda d: d.update({"core/conc": np.zeros(5)}),
     r'"conc" has 5 values, this run 0 or 265'),
    (lambda d: d.update({"core/ax": np.zeros(265, np.int64)}),
     r'"ax" holds int64, this run float64'),
], ids=["resizable size", "dtype of the run"])
def test_arrays_are_checked_against_the_run(saved, run_dir, change, message):
    ckpt = resealed(run_dir / CHECKPOINT_NAME, change)
    sim = Simulation.from_sphysics_case(read_case_file(saved[0]))
    with pytest.raises(CheckpointError, match=message):
        sim.restore(ckpt)
    assert sim.itime == 0 and not sim._started


def test_nan_density_or_dt_never_reach_the_core(saved, run_dir, capsys):
    """A NaN density of a boundary particle crashed the core (segmentation
    fault); so the command runs in a process of its own.  A NaN dt ended in
    "too many cells of side 2h"."""
    ckpt = run_dir / CHECKPOINT_NAME
    resealed(ckpt, set_entry("rho", 5, np.nan))
    env = package_env()
    done = subprocess.run([sys.executable, "-m", "sphysics2d", "run",
                           str(saved[0]), "-o", str(run_dir), "-q",
                           "--restart"], env=env, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == cli.EXIT_BAD_INPUT, done.stderr
    assert f'{ckpt}: "rho"[5] = nan: not a finite number' in done.stderr
    shutil.copy(saved[1], ckpt)
    resealed(ckpt, set_entry("dt", 0, np.nan))
    rc, err = restart(saved[0], run_dir, capsys)
    assert rc == cli.EXIT_BAD_INPUT
    assert f'{ckpt}: "dt"[0] = nan: not a finite number' in err


# ------------------------------------------------------------ the checksum

def test_an_edited_checkpoint_is_refused(saved, run_dir, capsys):
    ckpt = run_dir / CHECKPOINT_NAME
    for name, value in (("time", -1.0), ("time", 0.002), ("itime", -5),
                        ("itime", 11)):
        data = arrays_of(saved[1])
        set_entry(name, 0, value)(data)
        np.savez(ckpt, **data)       # the old checksum kept
        with pytest.raises(CheckpointError, match=rf"{NAME}: has been changed "
                           "or damaged since it was written"):
            read_checkpoint(ckpt)
    rc, err = restart(saved[0], run_dir, capsys)
    assert rc == cli.EXIT_BAD_INPUT
    assert f"{ckpt}: has been changed or damaged since it was written" in err
    # the same edit under a new checksum is read, and restored as edited
    shutil.copy(saved[1], ckpt)
    resealed(ckpt, set_entry("time", 0, 0.002))
    sim = Simulation.from_sphysics_case(read_case_file(saved[0]))
    sim.restore(ckpt)
    assert sim.time == 0.002 and sim.itime == 12


def test_checksum_missing_or_mistyped(run_dir):
    ckpt = run_dir / CHECKPOINT_NAME
    data = arrays_of(ckpt)
    np.savez(ckpt, **{k: v for k, v in data.items() if k != "checksum"})
    with pytest.raises(CheckpointError, match=rf"{NAME}: has no checksum"):
        read_checkpoint(ckpt)
    np.savez(ckpt, **{**data, "checksum": np.array(42)})
    with pytest.raises(CheckpointError, match=r'checksum "checksum" is not a '
                       "SHA-256 hex digest"):
        read_checkpoint(ckpt)


def test_other_versions_are_refused(run_dir):
    ckpt = run_dir / CHECKPOINT_NAME
    data = arrays_of(ckpt)
    # as version 1 wrote them: no checksum
    del data["checksum"]
    set_meta(data, lambda m: m.update(version=1))
    np.savez(ckpt, **data)
    with pytest.raises(CheckpointError, match=rf"{NAME}: a checkpoint of "
                       "format version 1, written by an older sphysics2d; "
                       f"this one reads version {VERSION} only"):
        read_checkpoint(ckpt)
    resealed(ckpt, lambda d: set_meta(d, lambda m: m.update(
        version=VERSION + 1)))
    with pytest.raises(CheckpointError, match=f"format version {VERSION + 1}, "
                       "written by a newer sphysics2d"):
        read_checkpoint(ckpt)


# ------------------------------------------------------ stale temporaries

def _killed_during_write(folder: Path, code: str) -> None:
    """Run ``code`` (a write into ``folder``) in a process that dies, as a
    killed one would, at its os.replace: the temporary file stays."""
    script = ("import os, sys\nfrom pathlib import Path\nimport numpy as np\n"
              "folder = Path(sys.argv[1])\n"
              "os.replace = lambda *a, **k: os._exit(9)\n" + code)
    env = package_env()
    done = subprocess.run([sys.executable, "-c", script, str(folder)],
                          env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 9, done.stderr


def test_clean_stale_temporaries(tmp_path):
    folder = tmp_path / "run"
    folder.mkdir()
    _killed_during_write(folder, "from sphysics2d.io.sphysics_io import "
                         "atomic_write_text\natomic_write_text(folder / "
                         "'matlabin', 'x')\n")
    _killed_during_write(folder, "from sphysics2d.io.restart import "
                         "save_checkpoint_arrays\nsave_checkpoint_arrays("
                         "folder / 'checkpoint.npz', "
                         "{'meta': np.array('{}')})\n")
    left = sorted(os.listdir(folder))
    assert len(left) == 2
    assert left[0].startswith(".checkpoint.npz.") and left[1].startswith(
        ".matlabin.")
    ours = [".PART_0012.k2j_9x0a.tmp", ".DT.abcdefgh.tmp",
            ".Floating_Bodies.RESTART.q1w2e3r4.tmp",
            ".sphysics2d-x8c_2k1p.probe"]
    others = [".notes.abcdefgh.tmp", ".DT.abcdefg.tmp", "DT.abcdefgh.tmp",
              ".DT.abcdefgh.tmp.bak", ".DT.ABCDEFGH.tmp",
              ".PART_12.abcdefgh.tmp", ".sphysics2d-x8c_2k1.probe",
              "small.h5.part", ".accuracy.png.tmp.png", "PART_0012", "DT",
              CHECKPOINT_NAME]
    for name in ours + others:
        (folder / name).write_text("x")
    (folder / ".ENERGY.abcdefgh.tmp").mkdir()
    target = tmp_path / "elsewhere.txt"
    target.write_text("keep")
    (folder / ".RESTART.abcdefgh.tmp").symlink_to(target)
    removed = clean_stale_temporaries(folder)
    assert removed == sorted(folder / n for n in left + ours)
    assert sorted(os.listdir(folder)) == sorted(
        others + [".ENERGY.abcdefgh.tmp", ".RESTART.abcdefgh.tmp"])
    assert target.read_text() == "keep"
    assert clean_stale_temporaries(folder) == []
    assert clean_stale_temporaries(tmp_path / "none") == []


def test_every_generator_file_has_its_temporaries_cleaned(tmp_path):
    """The names the cleaner knows cover the generator's files (NORMALS.init
    of repulsive walls included)."""
    names = set()
    for text in (dam_break_text(), PADDLE_SPS):
        names |= set(generator_file_texts(Simulation.from_sphysics_case(
            case(text)).generated))
    assert "NORMALS.init" in names and "matlabin" in names
    for name in names:
        (tmp_path / f".{name}.abcdefgh.tmp").write_text("x")
    assert len(clean_stale_temporaries(tmp_path)) == len(names)


# ------------------------------------------------------------ killed runs

def _inode(path: Path) -> int | None:
    try:
        return path.stat().st_ino
    except FileNotFoundError:
        return None


def test_sigkill_then_restart_gives_the_uninterrupted_run(tmp_path):
    """Killed with SIGKILL four times after its first checkpoint (just as a
    PART file is replaced, while the DT, RESTART, HDF5 and checkpoint writes
    that follow it run, and a few ms later), each time continued with
    --restart: PART, DETPART, EPART, DT, ENERGY and RESTART are equal byte for
    byte to an uninterrupted run's, and every HDF5 dataset too."""
    h5py = pytest.importorskip("h5py")
    path = write_case(tmp_path, dam_break_text())
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["run", str(path), "-o", str(a), "-q"]) == cli.EXIT_OK
    env = package_env()
    for k, (part, delay) in enumerate([(3, 0.0), (6, 0.003), (9, 0.0),
                                       (12, 0.01)]):
        target = b / f"PART_{part:04d}"
        before = _inode(target)
        proc = subprocess.Popen(
            [sys.executable, "-m", "sphysics2d", "run", str(path), "-o",
             str(b), "-q"] + (["--restart"] if k else []),
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        deadline = time.monotonic() + 300
        while (_inode(target) == before and proc.poll() is None
               and time.monotonic() < deadline):
            time.sleep(0.0005)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        _, err = proc.communicate()
        assert proc.returncode == -signal.SIGKILL, err.decode()
    assert all(p.name.endswith(".tmp") for p in clean_stale_temporaries(b))
    assert cli.main(["run", str(path), "-o", str(b), "-q",
                     "--restart"]) == cli.EXIT_OK
    assert_same_files(a, b)
    with h5py.File(a / "small.h5") as fa, h5py.File(b / "small.h5") as fb:
        assert sorted(fa["frames"]) == sorted(fb["frames"])
        for name in fa["frames"]:
            ga, gb = fa["frames"][name], fb["frames"][name]
            assert sorted(ga) == sorted(gb), name
            for key in ga:
                assert np.array_equal(ga[key][()], gb[key][()]), (name, key)
            assert dict(ga.attrs) == dict(gb.attrs), name
        for key in ("energy", "kind"):
            assert np.array_equal(fa[key][()], fb[key][()]), key
        assert "stopped" not in fb.attrs


def test_unreadable_hdf5_part_file_is_kept_aside_on_restart(tmp_path, capsys):
    """A run killed while HDF5 wrote leaves a NAME.h5.part that h5py may
    not open: the restart keeps it aside as NAME.h5.part.unreadable, says
    so, starts the HDF5 file again at the restart, and ends with the same
    original-format files as an uninterrupted run."""
    h5py = pytest.importorskip("h5py")
    path = write_case(tmp_path, dam_break_text())
    a, b = tmp_path / "a", tmp_path / "b"
    assert cli.main(["run", str(path), "-o", str(a), "-q"]) == cli.EXIT_OK
    assert cli.main(["run", str(path), "-o", str(b), "-q", "--max-steps",
                     "40"]) == cli.EXIT_LIMIT
    # the file a kill mid-write leaves (the stopped run closed small.h5;
    # a restart reopens it as small.h5.part)
    (b / "small.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 64)
    capsys.readouterr()
    assert cli.main(["run", str(path), "-o", str(b), "-q",
                     "--restart"]) == cli.EXIT_OK
    assert "small.h5.part could not be read" in capsys.readouterr().err
    assert (b / "small.h5.part.unreadable").is_file()
    assert_same_files(a, b)
    with h5py.File(b / "small.h5") as f:
        first = f["frames"][sorted(f["frames"])[0]]
        assert first.attrs["label"] == "restart"
        assert len(f["frames"]) >= 2
