"""Bad values on the command line: exit status 2 with a message naming them.

Each value here was once accepted silently or crashed; each must now be
refused before the run starts, with one line that names the option and the
value, and nothing written.
"""

import shlex

import pytest

from conftest import REPO
from sphysics2d.cli import main
from sphysics2d.core import set_threads, threads

CASE = str(REPO / "cases" / "dambreak_box.txt")


def run(args, tmp_path, capsys):
    try:
        rc = main(["run", CASE, "-o", str(tmp_path / "out"), "-q", *args])
    except SystemExit as stop:          # argparse's refusal
        rc = stop.code
    return rc, capsys.readouterr().err


@pytest.mark.parametrize("item", [
    "tmax=nan", "tmax=-1", "tmax=0", "tmax=1e999", "tmax=inf", "nu=-1",
    "eps_xsph=-1", "eps_xsph=1e30", "coef=0", "out=inf", "wall_visc=-1",
    "variable_dt=99", "periodic_x=-1", "dt_min=-1", "trec_ini=-1",
    "rho_min_ratio=-1e308", "cfl=inf", "cfl=1e308", "cfl=11", "cfl=1_0", "gravity=nan",
    "h=inf", "h=0", "kernel=4", "kernel=5.5", "dt=0x10", "dt=", "nosuch=1",
    "tmax"])
def test_set_nonsense_is_refused_naming_it(item, tmp_path, capsys):
    rc, err = run(["--set", item], tmp_path, capsys)
    assert rc == 2
    assert f"--set {item}" in err or f"--set {item!r}" in err, err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("flag,value", [
    ("--until", "-1"), ("--until", "nan"), ("--until", "0"), ("--until", "inf"),
    ("--max-steps", "-1"), ("--max-steps", "0"), ("--max-steps", "1.5"),
    ("--max-wall", "-1"), ("--max-wall", "nan"), ("--max-wall", "inf"),
    ("--threads", "0"), ("--threads", "99999999999999999999"),
    ("--threads", "100000"), ("--max-particles", "0"),
    ("--max-particles", "many")])
def test_command_line_nonsense_is_refused_naming_it(flag, value, tmp_path,
                                                    capsys):
    rc, err = run([flag, value], tmp_path, capsys)
    assert rc == 2
    assert flag in err and value in err, err
    assert not (tmp_path / "out").exists()


def test_the_python_api_refuses_thread_counts_out_of_range():
    before = threads()[0]
    for n in (0, -1, 1025, 10**20, 2.0, True):
        with pytest.raises(ValueError, match="threads"):
            set_threads(n)
    assert threads()[0] == before


@pytest.mark.parametrize("where", ["file", "devnull", "unmakeable", "long"])
def test_an_output_folder_that_cannot_be_is_refused(where, tmp_path, capsys):
    target = {"file": tmp_path / "afile",
              "devnull": "/dev/null",
              "unmakeable": tmp_path / "afile" / "below",
              "long": tmp_path / ("x" * 300)}[where]
    (tmp_path / "afile").write_text("not a folder")
    try:
        rc = main(["run", CASE, "-o", str(target), "-q", "--max-steps", "1"])
    except SystemExit as stop:
        rc = stop.code
    err = capsys.readouterr().err
    assert rc == 2
    assert "-o " in err and str(target)[:40] in err, err
    assert (tmp_path / "afile").read_text() == "not a folder"


def test_h_far_too_small_names_h(tmp_path, capsys):
    rc, err = run(["--set", "h=1e-9", "--max-steps", "1"], tmp_path, capsys)
    assert rc == 2
    assert "'h'" in err and "1e-09" in err and "too small" in err, err


def test_continue_command_quotes_paths(tmp_path, capsys):
    out = tmp_path / "a folder with spaces"
    rc = main(["run", CASE, "-o", str(out), "--max-steps", "2", "--set",
               "cfl=0.1", "-q"])
    assert rc == 4
    err = capsys.readouterr().err
    command = err.split("Continue it exactly with: ")[1].strip()
    words = shlex.split(command)
    assert words[:5] == ["sphysics2d", "run", CASE, "-o", str(out)]
    assert words[-1] == "--restart" and "cfl=0.1" in words


def test_stale_temporaries_are_cleaned_at_start(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    stale = [out / ".checkpoint.npz.abcd1234.tmp", out / ".matlabin.k2j3h4g5.tmp"]
    for p in stale:
        p.write_bytes(b"half")
    keep = out / "notes.tmp"
    keep.write_text("mine")
    rc = main(["run", CASE, "-o", str(out), "--max-steps", "1"])
    assert rc == 4
    assert not any(p.exists() for p in stale)
    assert keep.read_text() == "mine"
    assert "removed 2 temporary file(s)" in capsys.readouterr().err
