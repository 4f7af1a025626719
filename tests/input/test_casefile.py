"""The reader of original SPHysics2D case files."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import CASE_NUMBERS, REPO, shipped_case
from sphysics2d.input.casefile import (CaseFileError, RectangularObstacle,
                                 TrapezoidObstacle, UnsupportedFeature,
                                 parse_case_text, read_case_file)

# Line of the last answer (precision of XZ) of each shipped case file.
LAST_LINE = {1: 39, 2: 46, 3: 54, 4: 46, 6: 81, 7: 60, 8: 64}


@pytest.mark.parametrize("number", CASE_NUMBERS)
def test_every_shipped_case_parses(number):
    case = read_case_file(shipped_case(number))
    assert case.source.name == f"Case{number}.txt"
    assert case.lines["restart_run"] == 1
    assert case.lines["kernel"] == 2
    assert case.lines["xz_precision"] == LAST_LINE[number]
    assert case.compiler == 3
    assert case.eos == 1 and case.h_swl > 0 and case.sound_speed_coef > 0
    assert case.h_coefficient == 0.92


def test_case1_values():
    c = read_case_file(shipped_case(1))
    assert (c.restart_run, c.kernel, c.algorithm) == (0, 5, 1)
    assert (c.density_filter, c.ndt_filter_perform) == (2, 30)
    assert (c.viscosity, c.viscosity_value, c.vorticity) == (1, 0.3, 0)
    assert (c.h_swl, c.sound_speed_coef) == (2.0, 10.0)
    assert (c.boundary, c.ndt_dbc_perform, c.wall_viscosity) == (2, 15, None)
    assert (c.geometry, c.lattice) == (1, 2)
    assert (c.box_lx, c.box_lz, c.dx, c.dz, c.slope_deg) == (4.0, 4.0, 0.03, 0.03, 0.0)
    assert c.periodic == (0, 0, 0)
    assert not (c.walls or c.obstacles or c.wavemakers or c.gates or c.floating_bodies)
    assert (c.initial_condition, c.correct_boundary_pressure) == (2, 0)
    (region,) = c.fill_regions
    assert (region.x_min, region.x_max) == (0.03, 1.0)
    assert (region.z_min, region.z_max) == (0.03, 2.0)
    assert region.lines == {"x_min": 28, "x_max": 28, "z_min": 29, "z_max": 29}
    assert (c.tmax, c.out, c.trec_ini) == (3.0, 0.02, 0.0)
    assert (c.dtrec_det, c.t_sta_det, c.t_end_det) == (0.0005, 1.0, -1.0)
    assert (c.dt, c.variable_dt, c.cfl_number) == (0.0001, 1, 0.2)
    assert (c.riemann_solver, c.tvd, c.beta_lim, c.xz_precision) == (0, 0, 0.0, 1)
    assert c.lines["box_lx"] == 17 and c.lines["dx"] == 18
    assert c.where("ndt_dbc_perform") == f"{c.source}:14"
    assert c.texts["box_lx"] == "4.0"


def test_case2_gate_and_two_fill_regions():
    c = read_case_file(shipped_case(2))
    (gate,) = c.gates
    assert (gate.x_gate, gate.z_min, gate.z_max) == (0.388, 0.0, 0.16)
    assert (gate.vx, gate.vz, gate.t_gate) == (0.0, 1.5, 0.0)
    assert gate.lines["x_gate"] == 24 and gate.lines["t_gate"] == 27
    assert c.lines["gates_end"] == 28
    assert [(r.x_min, r.x_max, r.z_min, r.z_max) for r in c.fill_regions] == [
        (0.005, 0.376, 0.005, 0.15), (0.4, 1.995, 0.005, 0.018)]
    assert c.density_filter == 0 and c.ndt_filter_perform == 0
    assert c.ndt_dbc_perform == 1


def test_case3_beach_with_flap_paddle():
    c = read_case_file(shipped_case(3))
    assert (c.geometry, c.lattice, c.flat_length, c.slope_deg) == (2, 1, 1.0, 4.2364)
    assert (c.boundary, c.wall_viscosity) == (1, 1.0e-5)
    assert c.wavemaker_replaces_left_wall == 1
    (paddle,) = c.wavemakers
    assert (paddle.paddle_type, paddle.x_paddle_centre, paddle.paddle_swl,
            paddle.flap_length) == (2, 0.13, 0.15, 0.1344)
    assert (paddle.z_min, paddle.z_max, paddle.t_wavemaker) == (0.0, 0.3, 0.0)
    (freq,) = paddle.frequencies
    assert (freq.stroke, freq.amplitude, freq.period) == (0.2422, None, 1.4)
    assert (c.flat_water, c.inclined_water, c.add_solitary_wave) == (1, 1, 0)
    assert [r.region for r in c.fill_regions] == ["flat", "inclined"]
    assert c.fill_regions[1].x_min == 1.01
    assert (c.algorithm, c.viscosity, c.viscosity_value) == (3, 3, 1.0e-6)


def test_case4_sliding_wedge():
    c = read_case_file(shipped_case(4))
    w = c.sliding_wedge
    assert w is not None
    assert (w.top_above_swl, w.specific_weight) == (0.3, 2.14)
    assert (w.length, w.height, w.width) == (0.91, 0.455, 0.61)
    assert (w.dx_wedge, w.dz_wedge) == (0.04, 0.04)
    assert w.lines["dx_wedge"] == 29
    assert c.wavemakers == [] and c.wavemaker_replaces_left_wall == 0


def test_case6_floating_bodies_and_riemann():
    c = read_case_file(shipped_case(6))
    assert len(c.floating_bodies) == 3
    third = c.floating_bodies[2]
    assert (third.body_type, third.x_size, third.z_size) == (1, 0.06, 0.06)
    assert (third.x_bottom_left, third.z_bottom_left) == (3.56, 0.22)
    assert (third.angle_deg, third.omega, third.friction) == (0.0, 10.0, 0.2)
    assert c.wall_viscosity == 0.0
    assert (c.riemann_solver, c.tvd, c.beta_lim) == (1, 1, 1.3)
    assert c.lines["tvd"] == 79


def test_case7_trapezoid_and_prescribed_paddle():
    c = read_case_file(shipped_case(7))
    (trapezoid,) = c.obstacles
    assert isinstance(trapezoid, TrapezoidObstacle)
    assert trapezoid.corners == [(9.605, 0.40625), (10.065, 0.6085),
                                 (10.28, 0.6085), (10.62, 0.457)]
    (paddle,) = c.wavemakers
    assert paddle.paddle_type == 3
    assert paddle.paddle_file == "FocusWavePaddle.dat"
    assert (paddle.paddle_swl, paddle.flap_length) == (0.5, None)
    assert paddle.frequencies[0].stroke == 0.0
    assert (c.cfl_number, c.sound_speed_coef) == (0.4, 30.0)


def test_case8_periodic_box_obstacle_bodies():
    c = read_case_file(shipped_case(8))
    assert c.periodic == (1, 0, 0)
    (obstacle,) = c.obstacles
    assert isinstance(obstacle, RectangularObstacle)
    assert (obstacle.kind, obstacle.ndens, obstacle.slope_deg) == (2, 2, 90.0)
    assert (obstacle.x_min, obstacle.x_max, obstacle.z_min, obstacle.z_max) == (
        1.0, 2.0, 0.03, 2.0)
    assert len(c.floating_bodies) == 2
    assert c.floating_bodies[1].friction == 0.0
    assert c.lines["add_obstacle"] == 22


def test_bundled_cases_parse():
    bundled = sorted((REPO / "cases").glob("*.txt"))
    if not bundled:
        pytest.skip("no bundled case files")
    for path in bundled:
        assert read_case_file(path).geometry in (1, 2, 3)


# -- Fortran list-directed details --------------------------------------------


def _case1_text(case_lines) -> list[str]:
    return case_lines(1)


def test_fortran_number_forms_and_layout(case_lines):
    lines = _case1_text(case_lines)
    lines[7] = "3.0d-1 \t\tartificial viscosity in Fortran D notation"
    lines[19] = "3*0   periodic flags written as a repeat count"
    lines[16] = " 4.0 ,\t4.0   blanks around the comma"
    lines.insert(5, "")                    # blank records are skipped
    text = "\r\n".join(lines)
    c = parse_case_text(text, "variant.txt")
    assert c.viscosity_value == 0.3
    assert c.texts["viscosity_value"] == "3.0e-1"
    assert c.periodic == (0, 0, 0)
    assert (c.box_lx, c.box_lz) == (4.0, 4.0)
    assert c.lines["kernel_correction"] == 7  # one line lower after the blank


def test_fortran_exponent_without_letter(case_lines):
    lines = _case1_text(case_lines)
    lines[33] = "1.0+5,1   a Fortran real may drop the exponent letter"
    assert parse_case_text("\n".join(lines), "v.txt").dt == 1.0e5


# -- malformed files -------------------------------------------------------------


def _write(tmp_path: Path, lines: list[str], name: str = "Case1.txt") -> Path:
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def _short(err: CaseFileError) -> str:
    """The message with the case file's folder left out (it names the
    path as given)."""
    msg = str(err)
    folder = str(Path(err.path).parent) + "/" if err.path else ""
    assert not folder or msg.startswith(folder), msg
    return msg[len(folder):]


def _error(tmp_path, lines, name="Case1.txt") -> CaseFileError:
    with pytest.raises(CaseFileError) as info:
        read_case_file(_write(tmp_path, lines, name))
    return info.value


def test_out_of_range_kernel(tmp_path, case_lines):
    lines = case_lines(1)
    lines[1] = "4  kernel"
    err = _error(tmp_path, lines)
    assert _short(err) == ("Case1.txt:2: kernel must be one of 1 (Gaussian), "
                        "2 (quadratic), 3 (cubic spline), 5 (Wendland); got '4'")
    assert (err.line, Path(err.path).name) == (2, "Case1.txt")
    assert isinstance(err, ValueError)
    lines[1] = "7"
    assert "got '7'" in str(_error(tmp_path, lines))


def test_truncated_file(tmp_path, case_lines):
    lines = case_lines(1)[:30]
    err = _error(tmp_path, lines)
    assert _short(err).startswith("Case1.txt:31: unexpected end of file")
    assert "tmax, out" in str(err)


def test_non_number(tmp_path, case_lines):
    lines = case_lines(1)
    lines[17] = "0.03,abc   Spacing dx,dz?"
    err = _error(tmp_path, lines)
    assert _short(err).startswith("Case1.txt:18: dz")
    assert "'abc'" in str(err)


def test_integer_written_as_real(tmp_path, case_lines):
    lines = case_lines(1)
    lines[14] = "1.0   geometry"
    err = _error(tmp_path, lines)
    assert "Case1.txt:15:" in str(err) and "'1.0'" in str(err)
    assert "integer" in str(err)


def test_too_few_values_on_a_line(tmp_path, case_lines):
    lines = case_lines(1)
    lines[16] = "4.0      Box dimension LX only"
    err = _error(tmp_path, lines)
    assert _short(err).startswith("Case1.txt:17: vlz")
    assert "'Box'" in str(err)
    lines[16] = "4.0"
    err = _error(tmp_path, lines)
    assert _short(err).startswith("Case1.txt:17: expected 2 values (vlx, vlz")
    assert "found 1 ('4.0')" in str(err)


def test_too_many_values_on_a_line(tmp_path, case_lines):
    lines = case_lines(1)
    lines[17] = "0.03,0.03,0.03   three spacings"
    err = _error(tmp_path, lines)
    assert _short(err).startswith("Case1.txt:18: expected 2 values (dx, dz")
    assert "more values" in str(err)


def test_negative_spacing(tmp_path, case_lines):
    lines = case_lines(1)
    lines[17] = "-0.03,0.03"
    err = _error(tmp_path, lines)
    assert _short(err) == "Case1.txt:18: spacing dx must be positive; got '-0.03'"


def test_empty_value_and_slash(tmp_path, case_lines):
    lines = case_lines(1)
    lines[19] = "0,,0   periodic"
    assert "empty value" in str(_error(tmp_path, lines))
    lines[19] = "0,0/   periodic"
    assert "'/'" in str(_error(tmp_path, lines))


def test_original_stops_are_errors(tmp_path, case_lines):
    lines = case_lines(1)
    lines[9] = "4   incompressible EoS"
    assert "not available" in str(_error(tmp_path, lines))
    lines = case_lines(1)
    lines[36] = "1  Riemann solver with artificial viscosity"
    err = _error(tmp_path, lines)
    assert err.line == 37 and "artificial viscosity" in str(err)
    lines = case_lines(1)
    lines[19] = "2,0,0"
    assert "periodicity in X must be 0 (no) or 1 (yes); got '2'" in str(
        _error(tmp_path, lines))


def test_missing_file(tmp_path):
    with pytest.raises(CaseFileError, match="cannot read"):
        read_case_file(tmp_path / "nope.txt")


def test_unsupported_feature_is_a_case_file_error():
    err = UnsupportedFeature("BEACH geometry", "Case3.txt", 15)
    assert isinstance(err, CaseFileError)
    assert str(err) == "Case3.txt:15: BEACH geometry is not supported yet"
    assert err.feature == "BEACH geometry"


@pytest.mark.parametrize("number", CASE_NUMBERS)
def test_mangled_files_raise_only_case_file_errors(number, case_lines):
    """Every deletion, truncation or garbling of a line gives a CaseFileError
    (or a valid file), never another exception from inside the parser."""
    lines = [line for line in case_lines(number)]
    used = LAST_LINE[number]
    for index in range(used):
        variants = (lines[:index] + lines[index + 1:],              # line deleted
                    lines[:index],                                   # truncated
                    lines[:index] + ["xyz"] + lines[index + 1:],     # garbled
                    lines[:index] + ["9,9,9,9"] + lines[index + 1:])  # odd count
        for variant in variants:
            try:
                parse_case_text("\n".join(variant), f"Case{number}.txt")
            except CaseFileError as err:
                assert str(err).startswith(f"Case{number}.txt:")


def test_set_of_particles_and_drop(case_lines):
    """Initial conditions 1 (a particle count, then X,Z and U,W per
    particle) and 3 (centre, radius, velocity)."""
    lines = _case1_text(case_lines)
    text = "\n".join(lines[:25] + ["1  set", "2", "0.5,0.5", "0.0,0.1",
                                   "0.7,0.4", "0.2,0.0"] + lines[30:])
    c = parse_case_text(text, "set.txt")
    assert c.initial_condition == 1
    assert [(s.x, s.z, s.u, s.w) for s in c.set_particles] == [
        (0.5, 0.5, 0.0, 0.1), (0.7, 0.4, 0.2, 0.0)]
    assert c.lines["set_particle_count"] == 27 and c.tmax == 3.0
    bad = "\n".join(lines[:25] + ["1", "-1"] + lines[30:])
    with pytest.raises(CaseFileError, match="set.txt:27: number of particles"):
        parse_case_text(bad, "set.txt")
    text = "\n".join(lines[:25] + ["3  drop", "1.0,1.5", "0.4", "0.5,-1.0"]
                     + lines[30:])
    c = parse_case_text(text, "drop.txt")
    d = c.drop
    assert (d.x_centre, d.z_centre, d.radius, d.u, d.w) == (1.0, 1.5, 0.4, 0.5, -1.0)
