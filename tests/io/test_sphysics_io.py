"""Fortran formatting, atomic writes and readers of SPHysics2D files."""

from __future__ import annotations

import os
import shutil
import subprocess
import time

import numpy as np
import pytest

from conftest import reference_folder
from sphysics2d.io import sphysics_io
from sphysics2d.io.sphysics_io import (atomic_write_text, format_e16_8, format_es13_7,
                                    format_list_directed_int,
                                    format_list_directed_real4,
                                    format_list_directed_real8, indat_text,
                                    read_dt, read_energy, read_indat,
                                    read_part_file)

f32 = np.float32

# Output of gfortran 12 for these values (write(*,*) of REAL(4)).
REAL4_LIST_DIRECTED = [
    (0.0, "   0.00000000    "),
    (-0.0, "  -0.00000000    "),
    (1.0, "   1.00000000    "),
    (-1.0, "  -1.00000000    "),
    (f32(0.1), "  0.100000001    "),
    (f32(0.099999994), "   9.99999940E-02"),
    (f32(1e-4), "   9.99999975E-05"),
    (f32(280285.719), "   280285.719    "),
    (f32(123456789.0), "   123456792.    "),
    (f32(999999999.0), "   1.00000000E+09"),
    (f32(999999940.0), "   999999936.    "),
    (f32(99999999.0), "   100000000.    "),
    (f32(1e-10), "   1.00000001E-10"),
    (f32(3e38), "   3.00000001E+38"),
    (float(np.finfo(np.float32).max), "   3.40282347E+38"),
    (float(np.float32(1.4e-45)), "   1.40129846E-45"),
    (0.5, "  0.500000000    "),
    (10.0, "   10.0000000    "),
    (f32(12345678.0), "   12345678.0    "),
    (f32(1234567.9), "   1234567.88    "),
    (f32(-0.00123), "  -1.23000005E-03"),
    (f32(-123456789.0), "  -123456792.    "),
    (f32(0.16), "  0.159999996    "),
    (f32(0.3), "  0.300000012    "),
    (f32(2e-3), "   2.00000009E-03"),
    (f32(1e-6), "   9.99999997E-07"),
]

REAL8_LIST_DIRECTED = [
    (0.0, "   0.0000000000000000     "),
    (0.03, "   2.9999999999999999E-002"),
    (1.0, "   1.0000000000000000     "),
    (0.388, "  0.38800000000000001     "),
    (1e100, "   1.0000000000000000E+100"),
    (-1e-100, "  -1.0000000000000000E-100"),
    (0.1, "  0.10000000000000001     "),
    (123456789012345678.0, "   1.2345678901234568E+017"),
    (0.09999999999999999, "   9.9999999999999992E-002"),
    (1e16, "   10000000000000000.     "),
    (1e15, "   1000000000000000.0     "),
]

E16_8_ROWS = [
    ([0.0, -0.0, 0.03, -0.03, 1e100, -1e-100, 1e-99],
     "  0.00000000E+00 -0.00000000E+00  0.30000000E-01 -0.30000000E-01"
     "  0.10000000+101 -0.10000000E-99  0.10000000E-98"),
    ([0.0, np.inf, -np.inf, float(f32(0.44999999)), 0.9999999995, 0.999999994999,
      1e300],
     "  0.00000000E+00        Infinity       -Infinity  0.44999999E+00"
     "  0.10000000E+01  0.99999999E+00  0.10000000+301"),
    ([np.nan, 1000.0, 0.0125, -2.5e-3],
     "             NaN  0.10000000E+04  0.12500000E-01 -0.25000000E-02"),
]

ES13_7 = [(0.03, "3.0000000E-02"), (0.0, "0.0000000E+00"), (0.005, "5.0000000E-03"),
          (-0.005, "*************"), (1e100, "1.0000000+100")]


@pytest.mark.parametrize("value, expected", REAL4_LIST_DIRECTED)
def test_list_directed_real4(value, expected):
    assert format_list_directed_real4(value) == expected


@pytest.mark.parametrize("value, expected", REAL8_LIST_DIRECTED)
def test_list_directed_real8(value, expected):
    assert format_list_directed_real8(value) == expected


def test_list_directed_int_and_records():
    assert format_list_directed_int(5) == "           5"
    assert format_list_directed_int(-5) == "          -5"
    assert format_list_directed_int(2147483647) == "  2147483647"
    # a record of several items is their concatenation
    line = (format_list_directed_int(1) + format_list_directed_real4(1.0)
            + format_list_directed_int(2))
    assert line == "           1   1.00000000               2"


@pytest.mark.parametrize("row, expected", E16_8_ROWS)
def test_e16_8_rows(row, expected):
    assert format_e16_8(np.array([row])) == expected + "\n"


def test_e16_8_fast_and_slow_paths_agree():
    rng = np.random.default_rng(3)
    values = (rng.uniform(-1, 1, (500, 7)) * 10.0 ** rng.integers(-30, 30, (500, 7)))
    values[0, 0] = 0.0
    values[1, 1] = -0.0
    fast = format_e16_8(values)
    slow = sphysics_io._format_e16_8_slow(values)
    assert fast == slow
    assert all(len(line) == 7 * 16 for line in fast.splitlines())


@pytest.mark.parametrize("value, expected", ES13_7)
def test_es13_7(value, expected):
    assert format_es13_7(value) == expected


def test_e16_8_speed():
    values = np.random.default_rng(0).normal(size=(10_000, 7))
    values = values.astype(np.float32).astype(np.float64)
    best = min(_timed(format_e16_8, values) for _ in range(3))
    assert best < 0.1, f"10 000 rows took {best:.3f} s"


def _timed(function, *args):
    start = time.perf_counter()
    function(*args)
    return time.perf_counter() - start


@pytest.mark.skipif(shutil.which("gfortran") is None, reason="gfortran not installed")
def test_formatting_matches_gfortran_on_random_values(tmp_path):
    rng = np.random.default_rng(7)
    singles = (rng.uniform(-1, 1, 3000) * 10.0 ** rng.integers(-40, 39, 3000))
    singles = singles.astype(np.float32)
    doubles = rng.uniform(-1, 1, 3000) * 10.0 ** rng.integers(-300, 300, 3000)
    np.savetxt(tmp_path / "bits4.txt", singles.view(np.int32), fmt="%d")
    np.savetxt(tmp_path / "bits8.txt", doubles.view(np.int64), fmt="%d")
    source = tmp_path / "fmt.f90"
    source.write_text("""
program fmt
  implicit none
  integer(4) :: b4
  integer(8) :: b8
  integer :: ios
  open(10, file='bits4.txt'); open(11, file='ld4.txt'); open(12, file='e4.txt')
  do
    read(10, *, iostat=ios) b4
    if (ios /= 0) exit
    write(11, *) transfer(b4, 1.0)
    write(12, '(e16.8)') transfer(b4, 1.0)
  end do
  open(20, file='bits8.txt'); open(21, file='ld8.txt'); open(22, file='e8.txt')
  open(23, file='es8.txt')
  do
    read(20, *, iostat=ios) b8
    if (ios /= 0) exit
    write(21, *) transfer(b8, 1d0)
    write(22, '(e16.8)') transfer(b8, 1d0)
    write(23, '(es13.7)') transfer(b8, 1d0)
  end do
end program
""")
    subprocess.run(["gfortran", "-o", "fmt", "fmt.f90"], cwd=tmp_path, check=True)
    subprocess.run(["./fmt"], cwd=tmp_path, check=True)

    def lines(name):
        return (tmp_path / name).read_text().splitlines()

    assert lines("ld4.txt") == [format_list_directed_real4(v) for v in singles]
    assert lines("e4.txt") == format_e16_8(singles.astype(np.float64)[:, None]).splitlines()
    assert lines("ld8.txt") == [format_list_directed_real8(v) for v in doubles]
    assert lines("e8.txt") == format_e16_8(doubles[:, None]).splitlines()
    assert lines("es8.txt") == [format_es13_7(v) for v in doubles]


# -- atomic writes ----------------------------------------------------------------


def test_atomic_write_creates_and_replaces(tmp_path):
    target = tmp_path / "PART_0001"
    atomic_write_text(target, "first\n")
    atomic_write_text(target, "second\n")
    assert target.read_text() == "second\n"
    assert [p.name for p in tmp_path.iterdir()] == ["PART_0001"]
    assert oct(target.stat().st_mode & 0o777) == "0o644"


@pytest.mark.parametrize("failing", ["replace", "fsync"])
def test_atomic_write_failure_leaves_old_file_and_no_partial(tmp_path, monkeypatch,
                                                             failing):
    target = tmp_path / "INDAT"
    target.write_text("old\n")

    def boom(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(os, failing, boom)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_text(target, "new content that must not appear\n")
    monkeypatch.undo()
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["INDAT"]


# -- readers -------------------------------------------------------------------------


def test_read_part_file_gz_and_plain(tmp_path):
    folder = reference_folder("Case1")
    parts = read_part_file(folder / "IPART.gz")
    assert parts.shape == (5123, 7)
    np.testing.assert_array_equal(parts, np.loadtxt(folder / "IPART.gz"))
    plain = tmp_path / "PART_0001"
    atomic_write_text(plain, format_e16_8(parts))
    np.testing.assert_array_equal(read_part_file(plain), parts)


def test_read_part_file_three_digit_exponents(tmp_path):
    values = np.array([[1e100, -1e-100, 0.5, 0.0, 1e-99, 2.0, -3.0]])
    path = tmp_path / "PART_0002"
    path.write_text(format_e16_8(values))
    np.testing.assert_allclose(read_part_file(path), values, rtol=1e-8)


def test_read_indat_round_trip():
    folder = reference_folder("Case2")
    indat = read_indat(folder / "INDAT")
    assert len(indat) == 45  # 47 lines, i_periodicOBs holds three
    assert indat["i_periodicOBs"] == (0, 0, 0)
    assert (indat["i_kernel"], indat["np"], indat["nb"], indat["nbf"]) == (3, 8022, 996,
                                                                           931)
    assert indat["dx"] == 0.005 and np.float32(indat["h"]) == np.float32(6.50538271e-03)
    assert indat_text(indat) == (folder / "INDAT").read_text()


def test_read_dt_and_energy():
    folder = reference_folder("Case1")
    dt = read_dt(folder / "DT")
    assert dt.shape == (150, 4)
    np.testing.assert_allclose(dt[0], [2.03292146e-02, 2.04347335e-02,
                                       8.49752745e-04, 1.69950552e-04])
    energy = read_energy(folder / "ENERGY")
    assert energy.shape == (149, 7)
    assert energy[0, 0] == 0.0 and energy[0, 2] == pytest.approx(19237.682)


def test_object_file_writers():
    """NORMALS.init rows, the wavemaker file name field and the obstacle
    block, on a hand-made generator result."""
    from types import SimpleNamespace

    gen = SimpleNamespace(
        nb=1, x=np.array([3.75]), z=np.array([0.2]),
        normal_x=np.array([-1.0]), normal_z=np.array([-0.0]),
        neighbour_prev=np.array([1]), neighbour_next=np.array([1234567]),
        iopt_obstacle=1,
        obstacles=[{"shape": "rectangle", "XXmin": 1.0, "XXmax": 2.0, "YYmin": 0.0,
                    "YYmax": 0.0, "ZZinf": float(np.float32(0.03)), "ZZmax": 2.0,
                    "slope": float(np.float32(1.57079637))},
                   {"shape": "trapezoid", "corners": []}],
        iopt_wavemaker=1,
        wavemakers=[{"i_paddleType": 3, "nwavemaker_ini": 7, "nwavemaker_end": 9,
                     "X_PaddleCentre": 0.0, "X_PaddleStart": 0.0, "paddle_SWL": 0.5,
                     "flap_length": 0.0, "stroke": 0.0, "twavemaker": 0.0,
                     "paddle_fileName": "FocusWavePaddle.dat", "Nfreq": 1,
                     "A_wavemaker": [0.0], "Period": [0.0], "Phase": [0.0],
                     "twinitial": [0.0]}])
    assert sphysics_io.normals_text(gen) == (
        " -0.10000000E+01  -0.00000000E+00      1      0      1 ****** "
        "  0.37500000E+01   0.20000000E+00 \n")
    wavemaker = sphysics_io.wavemaker_text(gen).splitlines()
    assert wavemaker[10] == " FocusWavePaddle.dat" + " " * 21
    assert len(wavemaker) == 16
    assert sphysics_io.obstacle_text(gen) == (
        "           1\n           1\n   1.0000000000000000     \n"
        "   2.0000000000000000     \n   0.00000000    \n   0.00000000    \n"
        "   2.99999993E-02\n   2.0000000000000000     \n   1.57079637    \n")
