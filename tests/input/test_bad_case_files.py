"""Bad input in original SPHysics2D case files (and the motion files they
name): refused with a CaseFileError naming the file, the line and the
value, never a traceback from inside the reader or the generator, never
silently accepted."""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import CASE_NUMBERS, CASES_DIR, REPO, package_env, shipped_case
from sphysics2d.input.casefile import (MAX_CASE_FILE_BYTES, CaseFileError,
                                 read_case_file)
from sphysics2d.input.generator import estimate_particle_count, generate
from sphysics2d.limits import particle_limit
from sphysics2d.simulation import Simulation


def _lines(number: int) -> list[bytes]:
    """The shipped case's lines as bytes, each with its CR (CRLF files)."""
    return shipped_case(number).read_bytes().split(b"\n")


def _write(folder: Path, number: int, lines: list[bytes]) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"Case{number}.txt"
    path.write_bytes(b"\n".join(lines))
    return path


def _mutated(folder: Path, number: int, changes: dict[int, str],
             inserts: dict[int, list[str]] | None = None) -> Path:
    """Case<number>.txt in ``folder`` with the answers of the given lines
    replaced (the comment kept after the new answer) and lines inserted
    before the given line numbers."""
    lines = _lines(number)
    for line, answer in changes.items():
        lines[line - 1] = answer.encode() + b"   mutated\r"
    for line, new in sorted((inserts or {}).items(), reverse=True):
        lines[line - 1:line - 1] = [t.encode() + b"\r" for t in new]
    return _write(folder, number, lines)


def _refusal(path: Path, search_dirs=None) -> CaseFileError:
    """The CaseFileError of reading and generating ``path``."""
    with pytest.raises(CaseFileError) as info:
        generate(read_case_file(path), search_dirs=search_dirs or [path.parent])
    return info.value


def _names(err: Exception, name: str, line: int, value: str) -> None:
    text = str(err)
    assert f"{name}:{line}:" in text, text
    assert value in text, text


# -- 1, 6: numbers the original cannot hold ---------------------------------------


@pytest.mark.parametrize("number, line, answer, value", [
    (3, 19, "1e308", "'1e308'"),               # flat length vlx1 (REAL)
    (1, 31, "1e308,0.02", "'1e308'"),          # tmax (REAL)
    (1, 32, "1e308", "'1e308'"),               # first output time trec_ini
    (1, 31, "3.4028236e38,0.02", "'3.4028236e38'"),   # just beyond float32
    (1, 17, "4.0,1d39", "'1d39'"),             # LZ, Fortran D exponent
    (1, 18, "1e999,0.03", "'1e999'"),          # dx is DOUBLE: beyond a double
    (1, 5, "2147483648", "'2147483648'"),      # beyond the 32-bit INTEGER
])
def test_numbers_beyond_the_original_precision_are_refused(tmp_path, number, line,
                                                          answer, value):
    err = _refusal(_mutated(tmp_path, number, {line: answer}))
    _names(err, f"Case{number}.txt", line, value)
    assert err.line == line and Path(err.path).name == f"Case{number}.txt"


def test_largest_single_precision_values_are_kept(tmp_path):
    path = _mutated(tmp_path, 1, {31: "3.4028235e38,0.02", 5: "2147483647"})
    case = read_case_file(path)
    assert case.tmax == 3.4028235e38 and case.ndt_filter_perform == 2**31 - 1


def test_subnormal_spacing_is_refused_where_the_count_is_made(tmp_path):
    start = time.perf_counter()
    err = _refusal(_mutated(tmp_path, 1, {18: "1e-320,0.03"}))
    assert time.perf_counter() - start < 1.0
    _names(err, "Case1.txt", 18, "1e-320")
    assert "particles" in str(err)


def test_count_beyond_the_original_integer_names_the_element(tmp_path):
    # a fluid region 1e12 m away: nint(XMin/dx) overflows a 32-bit INTEGER
    err = _refusal(_mutated(tmp_path, 1, {28: "1e12,1.0000000001e12"}))
    _names(err, "Case1.txt", 28, "'1.0000000001e12'")
    assert "INTEGER" in str(err)


def test_particle_far_outside_the_domain_names_its_element(tmp_path):
    # a gate at x = 1e300 (a DOUBLE): its cell in the original's position
    # check does not exist
    err = _refusal(_mutated(tmp_path, 2, {24: "1e300"}))
    _names(err, "Case2.txt", 24, "gate")
    assert "1e+300" in str(err)


# -- 2: divisions by zero -------------------------------------------------------


@pytest.mark.parametrize("number, line, answer, value", [
    (6, 77, "1e-320", "'1e-320'"),     # h coefficient: 0 in single precision
    (1, 36, "1e-46", "'1e-46'"),
    (8, 28, "0", "'0'"),               # obstacle inclination: 1/tan(0)
    (8, 28, "180", "'180'"),
    (8, 28, "1e-40", "'1e-40'"),       # 1/tan overflows single precision
    (1, 12, "1e-30", "'1e-30'"),       # coef: B = coef^2 ... is 0
])
def test_values_the_original_divides_by_are_refused(tmp_path, number, line,
                                                    answer, value):
    err = _refusal(_mutated(tmp_path, number, {line: answer}))
    _names(err, f"Case{number}.txt", line, value)


# -- 3: the motion files a case names -------------------------------------------------


def _case4(tmp_path: Path, table: bytes) -> Path:
    path = _mutated(tmp_path, 4, {})
    (tmp_path / "Benchmark_4_run30.txt").write_bytes(table)
    return path


@pytest.mark.parametrize("table, line, value", [
    (b"", 1, "empty"),
    (b"\r\n  \r\n", 1, "empty"),
    (b"3\r\n0 0\r\n0.005 q\r\n0.01 0.3\r\n", 3, "'q'"),
    (b"3\r\n0 0\r\n0.005\r\n0.01 0.3\r\n", 3, "'0.005'"),
    (b"3\r\n0 0\r\n0.005 0.05\r\n", 4, "2 of the 3 rows"),
    (b"three\r\n0 0\r\n", 1, "'three'"),
    (b"2\r\n0 0\r\n1e39 1\r\n", 3, "'1e39'"),
])
def test_bad_wedge_motion_file_names_file_line_and_value(tmp_path, table, line, value):
    path = _case4(tmp_path, table)
    with pytest.raises(CaseFileError) as info:
        Simulation.from_sphysics_case(path, search_dirs=[tmp_path])
    _names(info.value, "Benchmark_4_run30.txt", line, value)
    assert "Case4.txt:25" in str(info.value)      # the wedge that needs it


def test_missing_wedge_motion_file_names_the_wedge(tmp_path):
    path = _mutated(tmp_path, 4, {})
    with pytest.raises(CaseFileError) as info:
        Simulation.from_sphysics_case(path, search_dirs=[tmp_path])
    _names(info.value, "Case4.txt", 25, "Benchmark_4_run30.txt")


def test_wedge_motion_file_is_read_as_the_solver_reads_it(tmp_path):
    path = _case4(tmp_path, b"2\r\n0\t0\r\n0.5, 10.0\r\n\r\nnot read\r\n")
    gen = generate(read_case_file(path), search_dirs=[tmp_path])
    # x from cm to m in single precision, as the solver converts it
    metres = float(np.float32(10.0) * np.float32(0.01))
    assert gen.wedge_motion.tolist() == [[0.0, 0.0], [0.5, metres]]


def _case7(tmp_path: Path, table: bytes) -> Path:
    path = _mutated(tmp_path, 7, {})
    (tmp_path / "FocusWavePaddle.dat").write_bytes(table)
    return path


@pytest.mark.parametrize("table, line, value", [
    (b"", 1, "empty"),
    (b"0.00 0.129 -0.03\n0.05 q -0.02\n", 2, "'q'"),
    (b"0.00 0.129 -0.03\n0.05 0.128\n", 2, "'0.05 0.128'"),
    (b"0.00 0.129 -0.03\n0.05 0.128 1e40\n", 2, "'1e40'"),
    (b"0.00 0.129 -0.03\n0.05 0.128 -0.02\x00\n", 2, "NUL"),
])
def test_bad_paddle_motion_file_names_file_line_and_value(tmp_path, table, line,
                                                          value):
    err = _refusal(_case7(tmp_path, table))
    _names(err, "FocusWavePaddle.dat", line, value)


def test_paddle_motion_file_of_fortran_numbers(tmp_path):
    gen = generate(read_case_file(_case7(tmp_path, b"0.0 1.5d-1 0\n1.0,0.2e0,1.0+1\n")),
                   search_dirs=[tmp_path])
    assert gen.paddle_motion.tolist() == [[0.0, 0.15000000596046448, 0.0],
                                          [1.0, 0.20000000298023224, 10.0]]


def test_motion_file_that_is_not_a_regular_file(tmp_path):
    path = _mutated(tmp_path, 7, {})
    os.mkfifo(tmp_path / "FocusWavePaddle.dat")
    err = _refusal(path)
    assert "FocusWavePaddle.dat" in str(err) and "not a regular file" in str(err)


# -- 4: too many particles, refused before any is made ------------------------------


def test_too_fine_spacing_is_refused_at_once(tmp_path):
    path = _mutated(tmp_path, 1, {18: "1e-4,1e-4"})
    start = time.perf_counter()
    err = _refusal(path)
    assert time.perf_counter() - start < 0.5
    _names(err, "Case1.txt", 18, "1e-4")
    assert "particles" in str(err) and "--max-particles" in str(err)


def test_particle_limit_is_honoured():
    case = read_case_file(shipped_case(1))
    with particle_limit(100):
        with pytest.raises(CaseFileError) as info:
            generate(case)
    _names(info.value, "Case1.txt", 18, "0.03")
    assert generate(case).np_total == 5123


@pytest.mark.parametrize("number", CASE_NUMBERS)
def test_estimate_bounds_the_count_within_a_factor_of_two(number):
    case = read_case_file(shipped_case(number))
    count = generate(case, search_dirs=[CASES_DIR]).np_total
    assert count <= estimate_particle_count(case) <= 2 * count


# -- 5: what is not a small text file -----------------------------------------------


def test_device_is_not_read(tmp_path):
    if not Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    start = time.perf_counter()
    with pytest.raises(CaseFileError, match=r"zero: the case file is not a regular "
                                            r"file \(a device\)"):
        read_case_file("/dev/zero")
    assert time.perf_counter() - start < 0.5


def test_fifo_and_folder_are_not_read(tmp_path):
    os.mkfifo(tmp_path / "Case1.txt")
    with pytest.raises(CaseFileError, match="Case1.txt: .*not a regular file"):
        read_case_file(tmp_path / "Case1.txt")
    with pytest.raises(CaseFileError, match="not a regular file"):
        read_case_file(tmp_path)


def test_large_file_is_refused(tmp_path):
    path = tmp_path / "Case1.txt"
    text = shipped_case(1).read_bytes()
    path.write_bytes(text + b" " * (MAX_CASE_FILE_BYTES - len(text) + 1))
    with pytest.raises(CaseFileError, match="Case1.txt: the case file is too large"):
        read_case_file(path)
    path.write_bytes(text + b" " * (MAX_CASE_FILE_BYTES - len(text)))
    assert read_case_file(path).xz_precision == 1


def test_nul_byte_is_refused(tmp_path):
    lines = _lines(1)
    lines[4] = lines[4].replace(b"ndt", b"n\x00dt")
    err = _refusal(_write(tmp_path, 1, lines))
    _names(err, "Case1.txt", 5, "NUL")


# -- 7: an empty value after the values read -------------------------------------


@pytest.mark.parametrize("line, answer", [(30, "1,,2"), (30, "0,,"), (18, "0.03,0.03,,")])
def test_empty_value_after_the_values_is_refused(tmp_path, line, answer):
    err = _refusal(_mutated(tmp_path, 1, {line: answer}))
    _names(err, "Case1.txt", line, answer)
    assert "empty" in str(err)


def test_comment_after_a_comma_is_still_a_comment(tmp_path):
    case = read_case_file(_mutated(tmp_path, 1, {30: "0, no new region"}))
    assert case.lines["fill_regions_end"] == 30


# -- 8: lines end at LF only -------------------------------------------------------


@pytest.mark.parametrize("character", [b"\r", b"\x0c", b"\x85"])
@pytest.mark.parametrize("number, line", [(1, 21), (4, 26), (7, 31)])
def test_control_characters_in_comments_do_not_split_lines(tmp_path, number, line,
                                                           character):
    clean = read_case_file(_write(tmp_path / "clean", number, _lines(number)))
    lines = _lines(number)
    # the rest of the comment would be read as the next answer: "1"
    head, _, comment = lines[line - 1].partition(b"\t")
    lines[line - 1] = head + b"\t" + character + b"1 " + comment
    case = read_case_file(_write(tmp_path / "dirty", number, lines))
    assert case == dataclasses.replace(clean, source=case.source)
    assert case.lines == clean.lines and case.texts == clean.texts


def test_lines_ended_by_cr_only_are_refused(tmp_path):
    path = tmp_path / "Case1.txt"
    path.write_bytes(shipped_case(1).read_bytes().replace(b"\r\n", b"\r"))
    with pytest.raises(CaseFileError, match="Case1.txt:1: lines end in CR only"):
        read_case_file(path)


# -- 9: values with a physical range -----------------------------------------------


@pytest.mark.parametrize("number, changes, inserts, line, value", [
    # spacing beyond the box
    (1, {18: "5.0,0.03"}, {}, 18, "'5.0'"),
    # a flat bed longer than the tank
    (3, {19: "3.8"}, {}, 19, "'3.8'"),
    # floor or beach slope of 90 degrees: a wall
    (1, {19: "90"}, {}, 19, "'90'"),
    (3, {20: "-90.0"}, {}, 20, "'-90.0'"),
    # piston-flap: a period of 0, a pivot at the still water level
    (3, {32: "0"}, {}, 32, "'0'"),
    (3, {27: "-0.15"}, {}, 27, "'-0.15'"),
    # sliding wedge: its spacing, size, weight and the beach it slides on
    (4, {29: "0, 0.04"}, {}, 29, "'0'"),
    (4, {28: "0.91, 0, 0.61"}, {}, 28, "'0'"),
    (4, {27: "-2.14"}, {}, 27, "'-2.14'"),
    (4, {20: "0"}, {}, 20, "'0'"),
    # trapezoid corners that do not run left to right
    (7, {25: "9.605,0.6085"}, {}, 25, "'9.605'"),
    (7, {27: "10.28,0.457"}, {}, 27, "'10.28'"),
    # a floating body of no size in single precision
    (6, {39: "1e-50, 0.06"}, {}, 39, "'1e-50'"),
    # a solitary wave whose length underflows (depth^3 is 0 in REAL)
    (3, {45: "1"}, {46: ["1.5,2.5", "0,0", "0.0", "1e-20", "0.03", "2.0"]}, 49,
     "'1e-20'"),
])
def test_values_outside_their_physical_range_are_refused(tmp_path, number, changes,
                                                         inserts, line, value):
    err = _refusal(_mutated(tmp_path, number, changes, inserts), [tmp_path, CASES_DIR])
    _names(err, f"Case{number}.txt", line, value)


# -- what stays valid ---------------------------------------------------------------


@pytest.mark.parametrize("number, changes", [
    (1, {19: "-3.0"}),             # a floor sloping down
    (8, {28: "135.0"}),            # obstacle sides leaning left
    (8, {28: "-45.0"}),
    (3, {19: "3.75"}),             # a flat bed as long as the tank
])
def test_unusual_but_valid_answers_still_generate(tmp_path, number, changes):
    assert generate(read_case_file(_mutated(tmp_path, number, changes))).np_total > 0


def test_bundled_cases_still_generate():
    for path in sorted((REPO / "cases").glob("*.txt")):
        assert generate(read_case_file(path)).np_total > 0


# -- the command line ---------------------------------------------------------------


def test_cli_reports_bad_input_with_exit_2(tmp_path):
    path = _mutated(tmp_path, 1, {31: "1e308,0.02"})
    env = package_env()
    result = subprocess.run(
        [sys.executable, "-m", "sphysics2d", "run", str(path), "-o",
         str(tmp_path / "out")], capture_output=True, text=True, env=env,
        timeout=120)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    _names(result.stderr, "Case1.txt", 31, "'1e308'")
