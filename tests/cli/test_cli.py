"""The sphysics2d command: run, compare, plot, errors."""

import shutil

import pytest

from refpaths import reference
from sphysics2d import cli
from conftest import REPO

BUNDLED = REPO / "cases"


def test_help_everywhere(capsys):
    for argv in (["--help"], ["run", "--help"], ["compare", "--help"],
                 ["plot", "--help"]):
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        assert e.value.code == 0
        assert "usage" in capsys.readouterr().out


def test_run_and_compare_with_the_original(tmp_path, capsys):
    ref = reference("Case1_early")
    out = tmp_path / "c1e"
    assert cli.main(["run", str(ref / "Case1_early.txt"), "-o", str(out), "-q",
                     "--picture"]) == 0
    for name in ("INDAT", "IPART", "DT", "ENERGY", "EPART", "RESTART",
                 "PART_0001", "Case1_early.h5", "particles.png", "sph.out"):
        assert (out / name).exists(), name
    # generator files equal the original's
    assert (out / "INDAT").read_text() == (ref / "INDAT").read_text()
    assert (out / "gate").read_text() == (ref / "gate").read_text()
    capsys.readouterr()
    assert cli.main(["compare", str(out), str(ref), "--rtol", "1e-4"]) == 0
    assert "SAME within tolerances" in capsys.readouterr().out
    # and a tolerance below round-off reports the difference
    assert cli.main(["compare", str(out), str(ref), "--rtol", "1e-9"]) == 1
    assert "DIFFERENT" in capsys.readouterr().out
    assert cli.main(["plot", str(out), "PART_0001"]) == 0
    assert (out / "PART_0001.png").exists()


def test_compare_detects_a_changed_frame(tmp_path, capsys):
    ref = reference("Case1_early")
    ours = tmp_path / "copy"
    shutil.copytree(ref, ours)
    import gzip

    text = gzip.decompress((ref / "PART_0003.gz").read_bytes()).decode()
    lines = text.splitlines(True)
    lines[4000] = lines[4000][:1] + "0.99999999E+00" + lines[4000][15:]
    (ours / "PART_0003.gz").unlink()
    (ours / "PART_0003").write_text("".join(lines))
    assert cli.main(["compare", str(ours), str(ref)]) == 1
    report = capsys.readouterr().out
    assert "PART_0003" in report and "DIFFERENT" in report


def test_bad_case_file_and_bad_option(tmp_path, capsys):
    bad = tmp_path / "Bad.txt"
    text = (BUNDLED / "dambreak_box.txt").read_text().splitlines(True)
    text[1] = "4  kernel\n"
    bad.write_text("".join(text))
    assert cli.main(["run", str(bad), "-o", str(tmp_path / "o")]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "Bad.txt" in err and ":2" in err and "4" in err
    assert cli.main(["run", str(BUNDLED / "dambreak_box.txt"), "--set", "cfll=0.1"]) \
        == cli.EXIT_BAD_INPUT
    assert "cfll" in capsys.readouterr().err
    assert cli.main(["run", str(tmp_path / "missing.txt")]) == cli.EXIT_BAD_INPUT


def test_cases_lists_the_bundled_cases(capsys):
    assert cli.main(["cases"]) == 0
    out = capsys.readouterr().out
    assert "dambreak_box.txt" in out and "granular_collapse_lajeunesse.toml" in out
