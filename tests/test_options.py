"""The option table: every route refuses the same values, and says so.

The table (``sphysics2d.options``) is read by ``--set``, by the Simulation
constructor, and by the compiled core, whose checks are generated from it.
For every option a value just inside and just outside its range is tried
on each of them; a core built from another table would fail here.
"""

import math

import pytest

from sphysics2d import core
from sphysics2d.cli import main
from sphysics2d.options import (OPTIONS, PHASE_OPTIONS, OptionError,
                                check_option, markdown_table, parse_number,
                                parse_option)
from conftest import REPO


def inside_and_outside(opt):
    """Values the option takes, and values it refuses."""
    if opt.choices:
        bad = [v for v in range(min(opt.choices) - 2, max(opt.choices) + 3)
               if v not in opt.choices and v not in opt.special]
        return list(opt.choices), bad
    good, bad = [], []
    lo, hi = opt.lo, opt.hi
    if opt.kind is int:
        good.append(int(lo) if lo != -math.inf else 0)
        if lo != -math.inf:
            bad.append(int(lo) - 1 if not opt.special or int(lo) - 1 not in
                       opt.special else int(lo) - 2)
        if hi != math.inf:
            good.append(int(hi))
            bad.append(int(hi) + 1)
        return good, bad
    for end, open_, step in ((lo, opt.lo_open, -1), (hi, opt.hi_open, 1)):
        if math.isinf(end):
            continue
        near = end - step * max(abs(end), 1.0) * 1e-9
        (bad if open_ else good).append(end)
        bad.append(end + step * max(abs(end), 1.0) * 1e-9)
        good.append(near)
    bad = [b for b in bad if b not in opt.special]
    bad += [math.nan, math.inf, -math.inf]
    if not good:
        good.append(0.0)
    return good, bad


@pytest.mark.parametrize("name", list(OPTIONS))
def test_python_and_core_refuse_the_same_values(name):
    opt = OPTIONS[name]
    good, bad = inside_and_outside(opt)
    handle = core.CoreHandle(4, 0, 0)
    for v in good:
        assert check_option(name, v) == v
        handle.set_option(name, int(v) if opt.kind is int else float(v))
    for v in bad:
        with pytest.raises(OptionError, match=name):
            check_option(name, v)
        with pytest.raises(core.SPHError, match=f"option {name} = "):
            handle.set_option(name, int(v) if opt.kind is int else float(v))


@pytest.mark.parametrize("name", list(PHASE_OPTIONS))
def test_phase_options_follow_the_table(name):
    opt = PHASE_OPTIONS[name]
    good, bad = inside_and_outside(opt)
    handle = core.CoreHandle(4, 0, 0)
    for v in good:
        handle.set_phase_option(1, name, int(v) if opt.kind is int else float(v))
    for v in bad:
        with pytest.raises(core.SPHError, match=f"option {name} = "):
            handle.set_phase_option(1, name,
                                    int(v) if opt.kind is int else float(v))


@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "1_0", "0x10", "1e999",
                                  "", " ", "1.2.3", "1e", "--1", "1" * 100,
                                  "٣", "1,5"])
def test_strict_number_text_is_refused(text):
    with pytest.raises(OptionError, match="--set cfl="):
        parse_option("cfl", text)


@pytest.mark.parametrize("text,value", [("0.1", 0.1), ("1e-1", 0.1), ("1.", 1.0),
                                        (".5", 0.5), ("1d-1", 0.1), (" 0.2 ", 0.2)])
def test_ordinary_number_text_is_read(text, value):
    assert parse_option("cfl", text) == value


def test_integer_option_text():
    assert parse_option("kernel", "5") == 5
    for text in ("5.0", "5e0", "99999999999999999999"):
        with pytest.raises(OptionError, match="kernel"):
            parse_option("kernel", text)
    assert parse_number("-3", int, "x") == -3


def test_docs_option_list_is_the_table():
    page = (REPO / "docs" / "options.md").read_text()
    assert markdown_table() in page, ("docs/options.md is not the option "
        "table: rewrite it with python -m sphysics2d.options docs/options.md")


def test_a_core_error_names_the_set_that_caused_it(tmp_path, capsys):
    rc = main(["run", str(REPO / "cases" / "dambreak_box.txt"), "-o",
               str(tmp_path / "r"), "--set", "riemann=1", "-q"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "Riemann" in err and "--set riemann=1" in err


@pytest.mark.parametrize("name,word,code", [
    ("kernel", "wendland", 5), ("kernel", "Cubic", 3),
    ("algorithm", "predictor-corrector", 1), ("algorithm", "symplectic", 3),
    ("viscosity", "SPS", 3), ("bc", "dynamic", 2), ("density_filter", "mls", 2),
    ("eos", "tait", 1), ("riemann", "vila", 1), ("kernel_correction", "kgc", 2)])
def test_names_stand_for_codes(name, word, code):
    assert parse_option(name, word) == code


def test_an_unknown_name_lists_the_names():
    with pytest.raises(OptionError, match="wendland"):
        parse_option("kernel", "spline")


def test_options_command_lists_every_option_and_the_case_values(capsys):
    assert main(["options", str(REPO / "cases" / "dambreak_box.txt")]) == 0
    out = capsys.readouterr().out
    for name in OPTIONS:
        assert f"\n{name}" in "\n" + out
    assert "kernel = 5" in out and "cfl = 0.2" in out


def test_version(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    assert capsys.readouterr().out.startswith("sphysics2d 0.1.0")
