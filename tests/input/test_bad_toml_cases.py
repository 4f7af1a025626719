"""Bad input in a TOML case: always a CaseError that names the file, the
table, the key and the value; never a traceback, never accepted.

Each test takes a bundled case's text, changes one thing and loads it.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import time
from pathlib import Path

import pytest

from sphysics2d.input import case as C
from sphysics2d.input.case import CaseError, load_case, loads_case
from sphysics2d.limits import DEFAULT_MAX_PARTICLES, particle_limit
from conftest import REPO

CASES = REPO / "cases"
FIXED = CASES / "dambreak_fixed_bed_spinewine_coarse.toml"
MOVABLE = CASES / "dambreak_movable_bed_spinewine_coarse.toml"
COLLAPSE = CASES / "granular_collapse_lajeunesse_coarse.toml"
#: the bundled TOML cases (not the sweep files beside them)
BUNDLED = sorted(p for p in CASES.glob("*.toml")
                 if not p.name.startswith("sweep_"))


def changed(source: Path | str, old: str, new: str) -> str:
    """The text of a bundled case (a path) or of a text, with one line
    changed (``old`` is a whole line, so that a comment that mentions it is
    left alone)."""
    text = source.read_text() if isinstance(source, Path) else source
    pattern = re.compile(rf"^{re.escape(old)}(?=\s*(#.*)?$)", re.M)
    assert len(pattern.findall(text)) == 1, f"{old!r} not once"
    return pattern.sub(lambda m: new, text)


def refused(tmp_path: Path, text: str, *parts: str) -> str:
    """Load ``text`` as a file: CaseError, whose message starts with the
    file and holds every one of ``parts``."""
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(CaseError) as err:
        load_case(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: "), msg
    for part in parts:
        assert part in msg, (part, msg)
    return msg


# ------------------------------------------------------- 1. finite values
def test_a_tiny_spacing_is_refused_not_overflowed(tmp_path):
    refused(tmp_path, changed(FIXED, "dx = 0.02", "dx = 1e-320"),
            "[numerics] key 'dx' = 1e-320", "particles")


@pytest.mark.parametrize("old,new", [("x1 = 0.06", "x1 = 1e308"),
                                     ("x0 = 0.0", "x0 = -1e308")])
def test_a_gate_at_1e308_is_refused(tmp_path, old, new):
    text = FIXED.read_text()
    gate = text.index("[[gate]]")
    assert text[gate:].count(old) == 1
    text = text[:gate] + text[gate:].replace(old, new)
    key, value = new.split(" = ")
    refused(tmp_path, text, "[[gate]] 1 ('gate')",
            f"key {key!r} = {float(value)!r}", "coordinate")


def test_an_integer_that_overflows_a_double(tmp_path):
    big = "1" + "0" * 400
    refused(tmp_path, changed(FIXED, "tmax = 1.0", f"tmax = {big}"),
            "[run]", "key 'tmax' = 1000", "overflows a double")


def _real_keys():
    """(dotted override, key) of every real key of every table, on the
    coarse movable-bed case (water and sand) with a wall added."""
    out = []
    for prefix, cls in (("run", C.RunSettings), ("numerics", C.Numerics),
                        ("boundary", C.Boundary), ("interface", C.Interface),
                        ("analysis", C.Analysis), ("block.1", C.Block),
                        ("wall.1", C.Wall), ("gate.gate", C.Gate)):
        out += [(f"{prefix}.{f.name}", f.name) for f in dataclasses.fields(cls)
                if f.metadata.get("kind") is float]
    for f in dataclasses.fields(C.Phase):
        if f.metadata.get("kind") is float:
            phase = "water" if f.name in C.Phase.WATER_KEYS else "sand"
            out.append((f"phase.{phase}.{f.name}", f.name))
    return out


@pytest.fixture(scope="module")
def movable_with_wall():
    text = MOVABLE.read_text() + ("\n[[wall]]\nx0 = 2.0\nx1 = 2.06\n"
                                  "z0 = 0.12\nz1 = 0.2\n")
    return loads_case(text, "movable.toml")


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, 1e300,
                                   -1e300])
@pytest.mark.parametrize("dotted,key", _real_keys())
def test_every_real_key_is_finite_and_bounded(movable_with_wall, dotted, key,
                                              value):
    with pytest.raises(CaseError) as err:
        movable_with_wall.with_overrides({dotted: value})
    msg = str(err.value)
    assert msg.startswith("movable.toml: --set ")
    assert f"key {key!r} = {value!r}" in msg, msg


def test_snapshot_times_are_finite():
    case = load_case(FIXED)
    for times in ([0.1, math.nan], [math.inf], [-0.5], [1e300]):
        with pytest.raises(CaseError, match=r"key 'times' = \["):
            case.with_overrides({"analysis.times": times})


# ----------------------------------------------------- 2. particle count
def test_a_spacing_of_20_microns_is_refused_at_once(tmp_path):
    start = time.perf_counter()
    msg = refused(tmp_path, changed(FIXED, "dx = 0.02", "dx = 2e-5"),
                  "[numerics] key 'dx' = 2e-05", "2,626,059,018 particles",
                  "TiB", f"{DEFAULT_MAX_PARTICLES:,} allowed")
    assert time.perf_counter() - start < 1.0, msg


def test_the_fixed_bed_at_0_2_mm_is_refused(tmp_path):
    refused(tmp_path, changed(FIXED, "dx = 0.02", "dx = 2e-4"),
            "[numerics] key 'dx' = 0.0002", "26,355,918 particles")


def test_a_block_spacing_is_named_when_it_makes_the_particles(tmp_path):
    # a block's own dx is held within [h / 4, h] (h = 0.026 m here) ...
    refused(tmp_path, changed(FIXED, "z1 = 0.47", "z1 = 0.47\ndx = 1e-5"),
            "[[block]] 1: key 'dx' = 1e-05: must be in [h / 4, h]")
    # ... and named when its particles are most of too many
    text = changed(FIXED, "z1 = 0.47", "z1 = 0.47\ndx = 0.007")
    with particle_limit(5000):
        refused(tmp_path, text, "[[block]] 1: key 'dx' = 0.007: the scene "
                "would have")


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_cases_are_counted_exactly_and_allowed(path):
    case = load_case(path)
    assert case.particle_count() == case.particles().np
    assert case.particle_count() <= DEFAULT_MAX_PARTICLES


def test_the_limit_is_honoured_on_loading_and_on_making(tmp_path):
    with particle_limit(100):
        refused(tmp_path, COLLAPSE.read_text(),
                "[numerics] key 'dx' = 0.0025", "1,496 particles",
                "more than the 100 allowed")
    case = load_case(COLLAPSE)
    with particle_limit(1000):
        with pytest.raises(CaseError, match="1,496 particles"):
            case.particles()
        # an override that makes fewer is checked as the new case
        coarser = case.with_overrides({"numerics.dx": 0.004})
        assert coarser.particle_count() <= 1000
        assert coarser.particles().np == coarser.particle_count()


# ---------------------------------------------------- 3. the file itself
def test_a_file_that_is_not_utf8_names_the_byte(tmp_path):
    data = FIXED.read_bytes().replace(b'name = "gate"', b'name = "g\xe9te"')
    path = tmp_path / "latin1.toml"
    path.write_bytes(data)
    offset = data.index(b"\xe9")
    line = data[:offset].count(b"\n") + 1
    with pytest.raises(CaseError) as err:
        load_case(path)
    msg = str(err.value)
    assert msg.startswith(f"{path}: not UTF-8")
    assert f"byte {offset} (line {line})" in msg


def test_a_number_of_5000_digits_names_the_file():
    text = changed(FIXED, "tmax = 1.0", "tmax = 1" + "0" * 5000)
    line = text[:text.index("1" + "0" * 5000)].count("\n") + 1
    with pytest.raises(CaseError) as err:
        loads_case(text, "cases/x.toml")
    msg = str(err.value)
    assert msg.startswith("cases/x.toml: not valid TOML")
    assert f"line {line}" in msg and "digits" in msg
    assert "set_int_max_str_digits" not in msg


def test_a_10_mb_line_is_refused_by_its_size(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text("a = " + "1" * 10_000_000 + "\n" + FIXED.read_text())
    with pytest.raises(CaseError, match=rf"^{re.escape(str(path))}: "
                       r"\d+ bytes, more than the \d+"):
        load_case(path)


def test_a_sparse_file_is_refused_unread(tmp_path):
    path = tmp_path / "sparse.toml"
    with open(path, "wb") as f:
        f.truncate(5 * 2**30)
    start = time.perf_counter()
    with pytest.raises(CaseError, match="bytes, more than"):
        load_case(path)
    assert time.perf_counter() - start < 1.0


def test_a_coordinate_of_1e30_is_refused(tmp_path):
    text = changed(FIXED, "x1 = 0.0", "x1 = 1e30")
    refused(tmp_path, text, "[[block]] 1: key 'x1' = 1e+30: must be <= 1e+06")


@pytest.mark.parametrize("kind", ["folder", "fifo", "device"])
def test_what_is_not_a_regular_file_is_not_read(tmp_path, kind):
    if kind == "folder":
        path = tmp_path / "folder.toml"
        path.mkdir()
    elif kind == "fifo":
        if not hasattr(os, "mkfifo"):
            pytest.skip("no FIFOs here")
        path = tmp_path / "pipe.toml"
        os.mkfifo(path)
    else:
        path = Path("/dev/zero")
        if not path.exists():
            pytest.skip("no /dev/zero here")
    with pytest.raises(CaseError, match=rf"^{re.escape(str(path))}: not a "
                       "regular file"):
        load_case(path)


def test_a_deep_dotted_key_is_refused_before_parsing():
    # tomllib's memory grows as the square of the parts: 10^5 parts would
    # take tens of gigabytes
    text = "a." * 100_000 + "b = 1\n" + FIXED.read_text()
    start = time.perf_counter()
    with pytest.raises(CaseError, match=r"^x\.toml: line 1: a dotted key of "
                       r"100001 parts"):
        loads_case(text, "x.toml")
    assert time.perf_counter() - start < 2.0


def test_dots_in_strings_comments_and_numbers_are_not_keys():
    text = changed(FIXED, 'description = "Spinewine & Zech 2007 flume, dam '
                   'break over a fixed bed (the control of the movable bed), '
                   'dx = 2 cm"',
                   'description = "' + "a." * 50 + '"  # ' + "b." * 50)
    text = changed(text, "times = [0.25, 0.5, 0.75, 1.0]",
                   "times = [" + ", ".join(["0.5"] * 60) + "]")
    case = loads_case(text, "x.toml")
    assert case.run.description.startswith("a.a.")


def test_deep_nesting_is_refused():
    text = "x = " + "[" * 10_000 + "]" * 10_000 + "\n" + FIXED.read_text()
    with pytest.raises(CaseError, match="nested too deeply"):
        loads_case(text, "x.toml")


@pytest.mark.parametrize("value", ['"g\\u0000"', '"two\\nlines"',
                                   '"' + "g" * 2000 + '"'])
def test_labels_are_one_short_line(tmp_path, value):
    refused(tmp_path, changed(FIXED, 'name = "gate"', f"name = {value}"),
            "[[gate]] 1", "key 'name' = ")


def test_too_many_tables(tmp_path):
    block = ('\n[[wall]]\nx0 = 2.0\nx1 = 2.02\nz0 = 0.2\nz1 = 0.22\n')
    refused(tmp_path, FIXED.read_text() + block * (C.MAX_ITEMS + 1),
            f"[[wall]]: {C.MAX_ITEMS + 1} tables, more than the "
            f"{C.MAX_ITEMS}")


# ------------------------------------------------------- 4. sane ranges
@pytest.mark.parametrize("path,old,new,parts", [
    (FIXED, "cfl = 0.2", "cfl = 1e308", ("[run]", "key 'cfl' = 1e+308",
                                          "must be <= 1")),
    (FIXED, "cfl = 0.2", "cfl = 0", ("[run]", "key 'cfl' = 0", "> 0")),
    (FIXED, "eps_xsph = 0.5", "eps_xsph = 1e30",
     ("[numerics]", "key 'eps_xsph' = 1e+30", "must be <= 1")),
    (FIXED, "eps_xsph = 0.5", "eps_xsph = -0.1",
     ("[numerics]", "key 'eps_xsph' = -0.1", "must be >= 0")),
    (FIXED, "tmax = 1.0", "tmax = 1e300", ("key 'tmax' = 1e+300",)),
    (FIXED, "out = 0.05", "out = 0", ("key 'out' = 0", "must be > 0")),
    (FIXED, "cfl = 0.2", "cfl = 0.2\ndt = 2.0",
     ("[run]", "key 'dt' = 2.0", "must be <= tmax = 1.0")),
    (FIXED, "cfl = 0.2", "cfl = 0.2\ndt = 0", ("key 'dt' = 0", "> 0")),
    (FIXED, "gravity = 9.81", "gravity = 1e20", ("key 'gravity' = 1e+20",)),
    (FIXED, "gravity = 9.81", "gravity = -9.81", ("key 'gravity' = -9.81",)),
    (FIXED, "c_nu = 0.125", "c_nu = 0.125\nrho_min_ratio = 1.0",
     ("key 'rho_min_ratio' = 1.0", "must be < 1")),
    (FIXED, "c_nu = 0.125", "c_nu = 0.125\nrho_max_ratio = 1.0",
     ("key 'rho_max_ratio' = 1.0", "must be > 1")),
    (FIXED, "c_nu = 0.125", "c_nu = 0.125\nmax_lost_fraction = 1.5",
     ("key 'max_lost_fraction' = 1.5", "must be <= 1")),
    (FIXED, "c_nu = 0.125", "c_nu = 0.125\ndt_min = -1",
     ("key 'dt_min' = -1", "must be >= 0")),
    (FIXED, "c_nu = 0.125", "c_nu = 2.0", ("key 'c_nu' = 2.0",)),
    (FIXED, "c_nu = 0.125", "c_nu = 0.125\nndt_filter = 1" + "0" * 30,
     ("key 'ndt_filter' = 1000",)),
    (FIXED, "h_factor = 1.3", "h_factor = 1e6", ("key 'h_factor' = 1000000.0",
                                                 "h / dx")),
    (FIXED, "h_factor = 1.3", "h = 1e-9", ("key 'h' = 1e-09",
                                           "[dx, 4 dx]")),
    (FIXED, "layers = 3", "layers = 1000000000",
     ("[boundary]", "key 'layers' = 1000000000")),
    (FIXED, "c0 = 40.0", "c0 = 1e-200", ("[[phase]] 1 ('water')",
                                         "key 'c0' = 1e-200", "sqrt(g H)")),
    (FIXED, "c0 = 40.0", "c0 = 40.0\ngamma = 1e-300",
     ("key 'gamma' = 1e-300", "must be >= 1")),
    (FIXED, "rho0 = 1000.0", "rho0 = 1e-300", ("key 'rho0' = 1e-300",)),
    (FIXED, "nu = 1.0e-6", "nu = 1e10", ("key 'nu' = 10000000000.0",)),
    (MOVABLE, "eta_max = 5000.0", "eta_max = 1e300",
     ("[[phase]] 2 ('sand')", "key 'eta_max' = 1e+300")),
    (MOVABLE, "k = 0.05", "k = 50.0", ("[interface]", "key 'k' = 50.0")),
    (MOVABLE, "rho0 = 1892.0", "rho0 = 900.0",
     ("[[phase]] 2 ('sand')", "key 'rho0' = 900.0", "above the water's")),
    (MOVABLE, "density_diffusion = 0.1", "density_diffusion = 10.0",
     ("key 'density_diffusion' = 10.0", "must be <= 1")),
    (COLLAPSE, "mu_2 = 0.6434683848584607", "mu_2 = 1e300",
     ("key 'mu_2' = 1e+300",)),
    (FIXED, 'removal = "instant"',
     'removal = "lift"\nlift_speed = 1e4',
     ("[[gate]] 1 ('gate')", "key 'lift_speed' = 10000.0",
      "below the sound speed")),
    (FIXED, "times = [0.25, 0.5, 0.75, 1.0]", "times = [0.25, -1.0]",
     ("[analysis]", "key 'times' = [0.25, -1.0]")),
])
def test_values_out_of_range(tmp_path, path, old, new, parts):
    refused(tmp_path, changed(path, old, new), *parts)


def test_range_ends_that_are_allowed():
    case = load_case(FIXED)
    for dotted, value in (("run.cfl", 1.0), ("numerics.eps_xsph", 0.0),
                          ("numerics.eps_xsph", 1.0),
                          ("numerics.rho_min_ratio", 0.0),
                          ("numerics.max_lost_fraction", 1.0),
                          ("run.dt", 1.0), ("numerics.h", 0.02),
                          ("numerics.h", 0.08)):
        table, key = dotted.split(".")
        new = case.with_overrides({dotted: value})
        assert getattr(getattr(new, table), key) == value


@pytest.mark.parametrize("path", BUNDLED, ids=lambda p: p.stem)
def test_bundled_values_stay_allowed(path):
    case = load_case(path)
    again = loads_case(case.to_toml(), str(path))
    assert again == case


def test_scenes_stay_allowed():
    from sphysics2d.input.scenes import granular_column, sediment_bed_dam_break

    granular_column(0.1, 0.05, 0.01, released="right", walls=2.0)
    granular_column(0.0705, 0.0395, 0.0025)
    sediment_bed_dam_break(1.0, 0.05, 0.4, 0.2, 0.01, gate=1.5)
    sediment_bed_dam_break(dx=0.02, flume_height=0.65)


# ------------------------------------------------ 5. inside the domain
@pytest.mark.parametrize("path,old,new,table", [
    (FIXED, "x0 = -3.0\nx1 = 0.0", "x0 = 100.0\nx1 = 101.0", "[[block]] 1"),
    (FIXED, "z0 = 0.12\nz1 = 0.47", "z0 = 100.0\nz1 = 100.47",
     "[[block]] 1"),
    (FIXED, "x0 = 0.0\nx1 = 0.06", "x0 = 100.0\nx1 = 100.06",
     "[[gate]] 1 ('gate')"),
    # the collapse's floor ends at +-0.25 m, without walls
    (COLLAPSE, "x0 = -0.0705\nx1 = 0.0705", "x0 = 0.2\nx1 = 0.3",
     "[[block]] 1"),
])
def test_rectangles_outside_the_box_are_refused(tmp_path, path, old, new,
                                                table):
    text = path.read_text()
    assert text.count(old) == 1
    x0, x1 = (v.split(" = ")[1] for v in new.split("\n"))
    what = "x" if new.startswith("x") else "z"
    msg = refused(tmp_path, text.replace(old, new), f"{table}: ",
                  f"{what}0 = {x0}", f"{what}1 = {x1}", "lies outside")
    assert "x in [" in msg


def test_a_wall_outside_the_box_is_refused(tmp_path):
    text = FIXED.read_text() + ("\n[[wall]]\nx0 = 50.0\nx1 = 51.0\n"
                                "z0 = 0.2\nz1 = 0.3\n")
    refused(tmp_path, text, "[[wall]] 1: x0 = 50.0, x1 = 51.0",
            "lies outside the box of [boundary]")


def test_a_wall_inside_the_box_is_allowed():
    text = FIXED.read_text() + ("\n[[wall]]\nx0 = 2.0\nx1 = 2.06\n"
                                "z0 = 0.12\nz1 = 0.2\n")
    assert len(loads_case(text).walls) == 1


# ------------------------------------------------------ 6. overrides
def test_overrides_are_checked_and_named_as_typed():
    case = load_case(FIXED)
    source = str(FIXED)
    with pytest.raises(CaseError) as err:
        case.with_overrides({"run.tmax": math.nan})
    assert str(err.value) == (f"{source}: --set run.tmax=nan: key 'tmax' = "
                              "nan: must be finite")
    with pytest.raises(CaseError, match=r"--set numerics\.dx=2e-05: "
                       r"\[numerics\] key 'dx' = 2e-05: the scene would"):
        case.with_overrides({"numerics.dx": 2e-5})
    with pytest.raises(CaseError, match=r"--set block\.1\.x0=-100\.0 "
                       r"block\.1\.x1=-99\.0: \[\[block\]\] 1: .*lies "
                       "outside"):
        case.with_overrides({"block.1.x0": -100.0, "block.1.x1": -99.0})
    with pytest.raises(CaseError, match=r"--set run\.variable_dt=yes: key "
                       "'variable_dt' = 'yes': must be true or false"):
        case.with_overrides({"run.variable_dt": "yes"})
    with pytest.raises(CaseError, match=r"--set block\.7\.x0=1\.0: no item"):
        case.with_overrides({"block.7.x0": 1.0})
    # the case itself is unchanged by a refused override
    assert case == load_case(FIXED)


def test_the_command_line_reports_an_override(tmp_path, capsys):
    from sphysics2d import cli

    status = cli.main(["run", str(FIXED), "-o", str(tmp_path / "run"),
                       "--set", "run.tmax=nan"])
    err = capsys.readouterr().err
    assert status == cli.EXIT_BAD_INPUT
    assert "--set run.tmax=nan: key 'tmax' = nan: must be finite" in err
    assert "Traceback" not in err
