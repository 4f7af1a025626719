"""sphysics2d plot and compare: times that have no frame, bad --times and
--case values, boundary particles of a TOML run's PART files, frames matched
by time between runs of different lengths, HDF5-only runs."""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from sphysics2d import cli

pytest.importorskip("matplotlib")
h5py = pytest.importorskip("h5py")

CASE = "dambreak_fixed_bed_spinewine_coarse"   # a bundled TOML case


def _run(folder: Path, tmax: float, *extra: str) -> Path:
    assert cli.main(["run", CASE, "-o", str(folder), "-q", "--set",
                     f"run.tmax={tmax}", "--set", "run.out=0.01",
                     *extra]) == 0
    return folder


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    """PART_0001-0004 every 0.01 s and EPART at about 0.045 s, with its
    HDF5 file (a TOML run writes no INDAT)."""
    return _run(tmp_path_factory.mktemp("runs") / "short", 0.045)


@pytest.fixture(scope="module")
def long_run(tmp_path_factory):
    """The same case to 0.075 s, written only as the HDF5 file."""
    return _run(tmp_path_factory.mktemp("runs") / "long", 0.075,
                "--format", "hdf5", "--no-checkpoint")


def _copy_without(src: Path, dst: Path, *patterns: str) -> Path:
    shutil.copytree(src, dst)
    for pattern in patterns:
        for p in dst.glob(pattern):
            p.unlink()
    return dst


def _h5_times(folder: Path) -> dict[str, float]:
    (path,) = folder.glob("*.h5")
    with h5py.File(path, "r") as f:
        return {str(g.attrs["label"]): float(g.attrs["time"])
                for g in f["frames"].values()}


# ---------------------------------------------------------------- plot


def test_frames_at_keeps_only_frames_within_half_an_interval():
    from sphysics2d.plotting.figures import frames_at

    times = np.array([0.0, 0.01, 0.02, 0.045])
    picks, missing = frames_at(times, [0.012, 0.03, 0.046, 1.0, 0.011], 0.01)
    assert picks == [1, 3]            # 0.011 is frame 1 again, drawn once
    assert missing == [0.03, 1.0]


def test_plot_names_the_times_without_a_frame(short_run, tmp_path, capsys):
    out = tmp_path / "figs"
    assert cli.main(["plot", str(short_run), "--times", "0.02,5.0",
                     "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "t = 5 s" in err and "no frame" in err and "left out" in err
    assert (out / f"{CASE}_phase.png").is_file()
    # none left: exit 2, nothing drawn
    none = tmp_path / "none"
    assert cli.main(["plot", str(short_run), "--times", "5,7",
                     "-o", str(none)]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "5, 7 s" in err and "0.045" in err
    assert not none.exists()


def test_plot_draws_only_the_frames_asked(short_run, tmp_path, monkeypatch):
    import sphysics2d.plotting.figures as figures

    drawn = []
    real = figures.particle_snapshots

    def spy(frames, *args, **kwargs):
        drawn.append([f["time"] for f in frames])
        return real(frames, *args, **kwargs)

    monkeypatch.setattr(figures, "particle_snapshots", spy)
    times = _h5_times(short_run)
    # 0.021 is within half an interval of PART_0002; -0.5 is far before the
    # first frame (t = 0) and 0.5 far past the end (the last frame is always
    # added)
    assert cli.main(["plot", str(short_run), "--times=-0.5,0.021,0.5",
                     "-o", str(tmp_path)]) == 0
    assert drawn[0] == pytest.approx([times["PART_0002"], times["EPART"]])


@pytest.mark.parametrize("value", ["abc", "0.1,x2", "nan", ","])
def test_plot_bad_times_are_named(short_run, value, capsys):
    assert cli.main(["plot", str(short_run), "--times", value]) \
        == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "--times" in err and "Traceback" not in err
    shown = value.split(",")[-1] if value != "," else "no time"
    assert shown in err


def test_plot_case_by_bundled_name_and_bad_cases(short_run, tmp_path, capsys):
    assert cli.main(["plot", str(short_run), "--case", "no_such_case",
                     "-o", str(tmp_path / "a")]) == cli.EXIT_BAD_INPUT
    assert "--case no_such_case" in capsys.readouterr().err
    # a bundled SPHysics case file has no [analysis] table
    assert cli.main(["plot", str(short_run), "--case", "dambreak_box",
                     "-o", str(tmp_path / "b")]) == cli.EXIT_BAD_INPUT
    assert "TOML" in capsys.readouterr().err
    out = tmp_path / "c"
    assert cli.main(["plot", str(short_run), "--case", CASE,
                     "--times", "0.03", "-o", str(out)]) == 0
    assert (out / f"{CASE}_profiles.png").is_file()


def _spy_pictures(monkeypatch):
    import sphysics2d.plotting.pictures as plot

    seen = []
    real = plot.particle_picture

    def spy(x, z, values, kind, path, **kwargs):
        seen.append((np.asarray(kind).copy(), kwargs.get("title", "")))
        return real(x, z, values, kind, path, **kwargs)

    monkeypatch.setattr(plot, "particle_picture", spy)
    return seen


def test_plot_part_file_of_a_toml_run_draws_the_boundary(short_run, tmp_path,
                                                         monkeypatch, capsys):
    assert not (short_run / "INDAT").exists()
    (h5,) = short_run.glob("*.h5")
    with h5py.File(h5, "r") as f:
        kind = np.asarray(f["kind"])
    assert (kind != 2).sum() > 0
    seen = _spy_pictures(monkeypatch)
    assert cli.main(["plot", str(short_run), "PART_0001", "-o",
                     str(tmp_path)]) == 0
    assert (tmp_path / "PART_0001.png").is_file()
    drawn, title = seen[-1]
    np.testing.assert_array_equal(drawn, kind)
    t = _h5_times(short_run)["PART_0001"]
    assert re.search(r"PART_0001, t = ([0-9.]+) s", title)
    assert float(re.search(r"t = ([0-9.]+) s", title).group(1)) \
        == pytest.approx(t, rel=1e-4)
    # without the HDF5 file: nb from the checkpoint, the time from DT
    bare = _copy_without(short_run, tmp_path / "bare", "*.h5")
    assert cli.main(["plot", str(bare), "EPART"]) == 0
    drawn, title = seen[-1]
    np.testing.assert_array_equal(drawn != 2, kind != 2)
    assert "EPART, t = 0.045" in title
    # without either: said, and all drawn as fluid
    none = _copy_without(short_run, tmp_path / "none", "*.h5",
                         "checkpoint.npz")
    assert cli.main(["plot", str(none), "EPART"]) == 0
    assert "drawn as fluid" in capsys.readouterr().err
    assert (seen[-1][0] == 2).all()


def test_plot_part_files_by_time(short_run, tmp_path, capsys):
    bare = _copy_without(short_run, tmp_path / "bare", "*.h5")
    assert cli.main(["plot", str(bare), "--times", "0.03,9"]) == 0
    cap = capsys.readouterr()
    assert "PART_0003.png" in cap.out and "t = 9 s" in cap.err


# ---------------------------------------------------------------- compare


def _report(capsys):
    return capsys.readouterr().out


def test_compare_runs_of_different_lengths_matches_by_time(short_run,
                                                           long_run, capsys):
    # ours has files (times from its HDF5 file), the reference only HDF5
    assert cli.main(["compare", str(short_run), str(long_run)]) == 0
    report = _report(capsys)
    assert "SAME within tolerances" in report
    assert "compared: 4 frame(s) at the same time" in report
    short, long = _h5_times(short_run), _h5_times(long_run)
    assert f"t = {short['PART_0001']:.6g} to {short['PART_0004']:.6g} s" \
        in report
    # ours' EPART (0.045 s) falls between the reference's frames
    line = next(l for l in report.splitlines()
                if "without partner in the reference" in l)
    assert "EPART" in line and f"{short['EPART']:.6g}" in line
    line = next(l for l in report.splitlines()
                if "without partner in ours" in l)
    for name in ("PART_0005", "PART_0006", "PART_0007", "EPART"):
        assert name in line
    # the energies over the range both cover only
    m = re.search(r"ENERGY over t = ([0-9.e-]+) to ([0-9.e-]+) s, the range "
                  "both runs cover", report)
    assert m and float(m.group(2)) <= short["EPART"] + 1e-9
    assert "(relative)" in report and "(absolute" in report
    # the reference's HDF5 file names its frames: ours as a .h5 file too
    (h5,) = short_run.glob("*.h5")
    assert cli.main(["compare", str(h5), str(long_run)]) == 0
    assert "compared: 4 frame(s)" in _report(capsys)


def test_compare_times_from_dt_and_by_name(short_run, long_run, tmp_path,
                                           capsys):
    bare = _copy_without(short_run, tmp_path / "bare", "*.h5")
    assert cli.main(["compare", str(bare), str(long_run)]) == 0
    report = _report(capsys)
    assert "times from DT" in report and "compared: 4 frame(s)" in report
    # times agree to DT's 8 digits, not to 1e-12 s
    assert cli.main(["compare", str(bare), str(long_run),
                     "--time-tol", "1e-12"]) == 1
    assert "no frame of ours has a partner" in _report(capsys)
    # without DT the times are unknown: matched by name, and said so
    nodt = _copy_without(short_run, tmp_path / "nodt", "*.h5", "DT")
    assert cli.main(["compare", str(nodt), str(bare)]) == 0
    report = _report(capsys)
    assert "of the same name" in report and "times unknown" in report


def _shorter_copy(src: Path, dst: Path, keep: int) -> Path:
    """A copy of run folder src as if it had ended at PART_keep (its EPART,
    PART files, DT and ENERGY lines after it removed; no HDF5 file)."""
    run = _copy_without(src, dst, "*.h5", "EPART")
    for p in run.glob("PART_*"):
        if int(p.name[5:9]) > keep:
            p.unlink()
    dt = (run / "DT").read_text().splitlines(True)
    (run / "DT").write_text("".join(dt[:1 + keep]))
    t_end = float(dt[keep].split()[0])
    lines = [l for l in (run / "ENERGY").read_text().splitlines(True)
             if float(l.split()[0]) <= t_end * (1 + 1e-7)]
    (run / "ENERGY").write_text("".join(lines))
    return run


def _scale_energy(folder: Path, pick, factor: float) -> None:
    """Multiply the fluid kinetic energy of the ENERGY lines pick(t) chooses."""
    out = []
    for line in (folder / "ENERGY").read_text().splitlines():
        v = [float(x) for x in line.split()]
        if pick(v[0]):
            v[1] *= factor
        out.append("".join(f"{x:16.8E}" for x in v) + "\n")
    (folder / "ENERGY").write_text("".join(out))


def test_compare_energy_over_the_common_range(short_run, tmp_path, capsys):
    ours = _shorter_copy(short_run, tmp_path / "ours", 2)
    ref = _copy_without(short_run, tmp_path / "ref", "*.h5")
    t_end = float((ours / "DT").read_text().splitlines()[-1].split()[0])
    # a change of the reference after ours ends is not compared
    _scale_energy(ref, lambda t: t > t_end * 1.001, 3.0)
    assert cli.main(["compare", str(ours), str(ref)]) == 0
    report = _report(capsys)
    assert "compared: 2 frame(s)" in report
    assert re.search(r"without partner in ours: PART_0003 .*PART_0004 .*EPART",
                     report)
    assert "KE_fluid 0.00e+00" in report
    # one inside the common range is
    _scale_energy(ref, lambda t: 0 < t <= t_end * 1.001, 2.0)
    assert cli.main(["compare", str(ours), str(ref)]) == 1
    report = _report(capsys)
    assert "fluid energies differ" in report
    assert re.search(r"fluid energies differ by [0-9.e+-]+ RMS > 0.01 "
                     r"\(t = 0 to [0-9.]+ s\)", report)


def test_compare_bad_runs(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["compare", str(empty), str(empty)]) == cli.EXIT_BAD_INPUT
    assert "no PART_nnnn or EPART file" in capsys.readouterr().err
    assert cli.main(["compare", str(tmp_path / "nope"), str(empty)]) \
        == cli.EXIT_BAD_INPUT
    assert "nope" in capsys.readouterr().err
