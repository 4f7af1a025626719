"""sphysics2d.run: a case to its end with its outputs, as ``sphysics2d run``."""

from __future__ import annotations

import filecmp
import json

import pytest

import sphysics2d
from sphysics2d import cli
from sphysics2d.runner import FORMATS, CaseRun

SHORT = {"tmax": 0.004, "out": 0.002}


def test_run_writes_what_the_command_writes(tmp_path):
    ours = tmp_path / "api"
    sim = sphysics2d.run("dambreak_box", ours, options=SHORT)
    assert sim.finished and sim.time >= SHORT["tmax"]
    assert cli.main(["run", "dambreak_box", "-o", str(tmp_path / "cli"), "-q",
                     "--set", "tmax=0.004", "--set", "out=0.002"]) == 0
    names = sorted(p.name for p in ours.iterdir())
    assert names == sorted(p.name for p in (tmp_path / "cli").iterdir())
    for name in ("dambreak_box.h5", "dambreak_box.vtkhdf", "checkpoint.npz"):
        assert name in names
    for name in ("IPART", "INDAT", "PART_0001", "EPART", "DT", "ENERGY",
                 "RESTART"):
        assert filecmp.cmp(ours / name, tmp_path / "cli" / name,
                           shallow=False), name
    summary = json.loads((ours / "run_summary.json").read_text())
    assert summary["status"] == "finished"


def test_run_of_a_toml_case_with_settings(tmp_path):
    sim = sphysics2d.run("granular_collapse_lajeunesse_coarse", tmp_path,
                         settings={"run.tmax": 0.0004, "run.out": 0.0002},
                         formats=["hdf5"], checkpoint=False)
    assert sim.finished and sim.case.run.tmax == 0.0004
    names = {p.name for p in tmp_path.iterdir()}
    assert "granular_collapse_lajeunesse_coarse.h5" in names
    assert "checkpoint.npz" not in names and "PART_0001" not in names


def test_a_stopped_run_continues_from_its_checkpoint(tmp_path):
    first = sphysics2d.run("dambreak_box", tmp_path, options=SHORT,
                           until=0.002)
    assert not first.finished
    again = CaseRun.open("dambreak_box", tmp_path, options=SHORT,
                         restart="yes")
    assert again.restarted.startswith("restarted exactly from")
    assert again.sim.time == first.time


def test_an_unknown_format_is_refused(tmp_path):
    case_run = CaseRun.open("dambreak_box", tmp_path, options=SHORT)
    with pytest.raises(ValueError, match=r"unknown output format\(s\) "
                                         r"\['csv'\]; use sphysics, hdf5"):
        case_run.add_writers(["csv", *FORMATS])
