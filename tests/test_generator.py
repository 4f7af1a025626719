"""The generator against the outputs of the original SPHYSICSgen_2D."""

from __future__ import annotations

import gzip
import hashlib

import numpy as np
import pytest

from conftest import (CASES_DIR, reference_case_file, reference_folder,
                      shipped_case)
from sphysics2d.casefile import (CaseFileError, UnsupportedFeature,
                                 parse_case_text, read_case_file)
from sphysics2d.generator import generate, unsupported_features
from sphysics2d.sphysics_io import (format_e16_8, generator_file_texts,
                                    read_indat, write_generator_files)

REFERENCE_RUNS = tuple(f"Case{n}{suffix}" for n in (1, 2, 3, 4, 6, 7, 8)
                       for suffix in ("", "_early"))
COUNTS = {"Case1": (5123, 801, 801), "Case2": (8022, 996, 931),
          "Case3": (4063, 418, 387), "Case4": (6608, 317, 281),
          "Case6": (5856, 602, 487), "Case7": (8604, 753, 717),
          "Case8": (5583, 1128, 1054)}
BASE_FILES = {"INDAT", "IPART", "matlabin", "gate", "obstacle", "wavemaker",
              "Floating_Bodies.txt", "Tsunami_Landslide.txt"}
# written by the original but not kept in the reference folders: sha256
# (first 16 hex digits) of the original's file
UNREFERENCED = {"Benchmark_4_initialPositions.dat": "see test_case4_wedge"}


def _generate_reference(name):
    """The reference case, its paddle file taken from the shipped cases."""
    case = read_case_file(reference_case_file(name))
    for paddle in case.wavemakers:
        if paddle.paddle_file and not (CASES_DIR / paddle.paddle_file).is_file():
            pytest.skip(f"paddle file {paddle.paddle_file} not found in {CASES_DIR}")
    return generate(case, search_dirs=[reference_folder(name), CASES_DIR])


@pytest.fixture(scope="module", params=REFERENCE_RUNS)
def generated(request):
    name = request.param
    folder = reference_folder(name)
    return name, folder, _generate_reference(name)


def test_counts(generated):
    name, folder, gen = generated
    expected = COUNTS[name.split("_")[0]]
    assert (gen.np_total, gen.nb, gen.nbf) == expected
    assert len(gen.x) == gen.np_total
    indat = read_indat(folder / "INDAT")
    assert (indat["np"], indat["nb"], indat["nbf"]) == expected


def test_ipart_columns_equal_reference(generated):
    name, folder, gen = generated
    with gzip.open(folder / "IPART.gz", "rt") as handle:
        reference_text = handle.read()
    reference = np.loadtxt(reference_text.splitlines())
    ours = gen.particle_array()
    assert ours.shape == reference.shape
    for column, label in enumerate("x z u w rho p mass".split()):
        np.testing.assert_allclose(ours[:, column], reference[:, column],
                                   rtol=1e-7, atol=0, err_msg=label)
    # the printed 8 significant digits, line by line
    assert format_e16_8(ours).splitlines() == reference_text.splitlines()


def test_generator_files_equal_reference(generated, tmp_path):
    name, folder, gen = generated
    written = write_generator_files(gen, tmp_path)
    expected_names = set(BASE_FILES)
    if gen.indat["iBC"] == 1:
        expected_names.add("NORMALS.init")
    if gen.sliding_wedge is not None:
        expected_names.add("Benchmark_4_initialPositions.dat")
    assert {p.name for p in written} == expected_names
    for path in written:
        if path.name in UNREFERENCED:
            continue
        reference = folder / path.name
        if path.name == "IPART":
            with gzip.open(folder / "IPART.gz", "rb") as handle:
                expected = handle.read()
        else:
            expected = reference.read_bytes()
        assert path.read_bytes().splitlines() == expected.splitlines(), path.name
        assert path.read_bytes() == expected, path.name
    assert not list(tmp_path.glob(".*tmp"))


def test_case2_gate():
    gen = generate(read_case_file(reference_case_file("Case2")))
    (gate,) = gen.gates
    assert (gate["ngate_ini"], gate["ngate_end"]) == (932, 996)
    assert (gate["VXgate"], gate["VZgate"], gate["tgate"]) == (0.0, 1.5, 0.0)
    assert gen.iopt_gate == 1 and gen.nbfm == 996
    # gate particles: a column at x = 0.388 and a staggered one dx/2 right
    gate_x = gen.x[931:996]
    assert set(np.round(gate_x, 6)) == {0.388, 0.3905}
    assert gen.z[931] == 0.0 and gen.z[995] == pytest.approx(0.16)
    assert generator_file_texts(gen)["gate"] == (
        "           1\n         932\n         996\n"
        "   0.00000000       1.50000000    \n   0.00000000    \n")


def test_derived_constants_match_generator_log():
    """Values the original prints in generator.log."""
    gen1 = generate(read_case_file(reference_case_file("Case1")))
    assert gen1.h == float(np.float32(3.90322953e-02))
    assert gen1.B == float(np.float32(280285.719))
    assert gen1.c0 == float(np.float32(44.2944679))
    assert gen1.dtmax_courant == float(np.float32(1.23142818e-04))
    assert gen1.dtmax_viscous == float(np.float32(1.78217828))
    assert gen1.warnings == []
    gen2 = generate(read_case_file(reference_case_file("Case2")))
    assert gen2.B == float(np.float32(35526.2188))
    assert gen2.dtmax_courant == float(np.float32(5.76479397e-05))
    assert len(gen2.warnings) == 1 and "Courant" in gen2.warnings[0]
    # boundary particles: rho0, no pressure, half a cell of mass per layer
    assert np.all(gen2.rho[:996] == 1000.0) and np.all(gen2.p[:996] == 0.0)
    assert np.all(gen2.mass[:996] == float(np.float32("0.012499999")))


def test_fluid_is_hydrostatic():
    gen = generate(read_case_file(reference_case_file("Case1")))
    fluid = slice(gen.nb, gen.np_total)
    depth = 2.0 - gen.z[fluid]
    p_hydrostatic = 1000.0 * 9.81 * depth
    np.testing.assert_allclose(gen.p[fluid], p_hydrostatic, rtol=2e-3, atol=5.0)
    assert np.all(gen.u == 0.0) and np.all(gen.w == 0.0)


# -- variants checked against the original, built and run outside the project -----

# sha256 (first 16 hex digits) of the files the original SPHYSICSgen_2D
# (gfortran 12 -O3) wrote for shipped Case1/Case2 files with these edits.
VARIANTS = {
    # name: (case, {line: new answer}, {line: inserted lines}, IPART, INDAT, gate)
    "sc_lattice": (1, {16: "1"}, {}, "63d1aba80b85f6d0", "55c71840ca554c0a",
                   "b8a96985aa2b584a"),
    "floor_up_5deg": (1, {19: "5.0"}, {}, "bbfb4dc411145f97", "15b4e9aec74ebabc",
                      "b8a96985aa2b584a"),
    "floor_down_3deg": (1, {19: "-3.0"}, {}, "7b335c02ead966e4", "0fd7a33f4767ba86",
                        "b8a96985aa2b584a"),
    "periodic_x": (1, {20: "1,0,0"}, {}, "6f88c51bb34dabcf", "5130b57cb0a8b097",
                   "b8a96985aa2b584a"),
    "periodic_z": (1, {20: "0,0,1"}, {}, "feed845bda599df6", "859375b6ff55e0d0",
                   "b8a96985aa2b584a"),
    "periodic_xz_sc": (1, {20: "1,0,1", 16: "1"}, {}, "cbc3a1ef6c04226d",
                       "9b87e5f20a66a194", "b8a96985aa2b584a"),
    "verlet": (1, {3: "2", 14: "1"}, {4: ["7  ndt_VerletPerform"]},
               "93764caacd68e83b", "d5a61c0a7aa07034", "b8a96985aa2b584a"),
    "morris_dbc0": (1, {10: "3", 14: "0"}, {}, "93764caacd68e83b",
                    "acf8fe7310e29ca1", "b8a96985aa2b584a"),
    "odd_grid": (1, {17: "1.37,0.91", 18: "0.02,0.025", 28: "0.0349,0.7771",
                     29: "0.0301,0.6", 11: "0.5", 36: "0.9", 12: "17"}, {},
                 "c2d10e1a7b85b75b", "a43d7c9a7430845b", "b8a96985aa2b584a"),
    "odd_grid_sc_slope": (1, {16: "1", 17: "1.37,0.91", 18: "0.02,0.025",
                              19: "2.5", 28: "0.011,0.7771", 29: "0.0301,0.6",
                              11: "0.5"}, {},
                          "b3def86a2529e451", "da43813fa3b79586", "b8a96985aa2b584a"),
    "two_gates": (2, {28: "1", 24: "0.61", 26: "0.5,-0.3", 27: "0.25"},
                  {29: ["0.8", "0.01,0.1", "0.0,2.0", "0.1", "0"]},
                  "b4c7ef1c1ed30520", "9bc9fd4b5e379c6a", "c2f384a5ff006548"),
    "three_fill_regions": (2, {37: "1"}, {38: ["1.5,1.9", "0.02,0.1", "0"]},
                           "12bd35da3f640456", "9d8496c1db81a8a2", "0a02538ab2745f61"),
    "fill_off_grid": (2, {32: "0.0049,0.3777", 33: "0.0026,0.2"}, {},
                      "1d8d914b69cbfb2c", "40108610ee6c7659", "0a02538ab2745f61"),
    "fill_off_grid_capped": (2, {32: "0.0074,0.3812", 33: "0.0036,0.1449",
                                 10: "0.1431"}, {},
                             "c59e73c8f66af74b", "55245383c1be3dbe", "0a02538ab2745f61"),
}


def _variant_text(case_lines, number, changes, inserts):
    lines = case_lines(number)
    for line, answer in changes.items():
        lines[line - 1] = answer + "   edited"
    for line, new in sorted(inserts.items(), reverse=True):
        lines[line - 1:line - 1] = new
    return "\n".join(lines) + "\n"


def _digest(text: str) -> str:
    return hashlib.sha256(text.encode("ascii")).hexdigest()[:16]


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_variants_equal_original(name, case_lines):
    number, changes, inserts, ipart, indat, gate = VARIANTS[name]
    case = parse_case_text(_variant_text(case_lines, number, changes, inserts),
                           f"{name}.txt")
    texts = generator_file_texts(generate(case))
    assert (_digest(texts["IPART"]), _digest(texts["INDAT"]),
            _digest(texts["gate"])) == (ipart, indat, gate)


def test_restart_file_for_checkpointed_run(case_lines):
    case = parse_case_text(_variant_text(case_lines, 1, {1: "2"}, {}), "r.txt")
    texts = generator_file_texts(generate(case))
    assert texts["RESTART"] == "       0  0.00000000E+00       0  0.99999997E-04\n"


def test_fill_region_at_the_floor_is_rejected(case_lines):
    text = _variant_text(case_lines, 2, {33: "0.0024,0.1"}, {})
    with pytest.raises(CaseFileError) as info:
        generate(parse_case_text(text, "Case2.txt"))
    assert str(info.value).startswith("Case2.txt:33: fill region ZMin '0.0024'")
    assert "ZZmin_BC1" in str(info.value)


# -- what is not built yet -------------------------------------------------------------


def test_shipped_cases_are_all_supported():
    for number in (1, 2, 3, 4, 6, 7, 8):
        assert unsupported_features(read_case_file(shipped_case(number))) == []


UNSUPPORTED_VARIANTS = {
    # name: (case, {line: answer}, {line: inserted lines}, feature, line)
    "ideal_gas": (1, {10: "2", 12: "0.0"}, {},
                  "ideal-gas equation of state (i_EoS = 2)", 10),
    "antifer": (8, {33: "2", 34: "0.2,0.1,0.1"}, {},
                "Antifer floating body", 33),
}


@pytest.mark.parametrize("name", sorted(UNSUPPORTED_VARIANTS))
def test_unsupported_features_name_feature_and_line(name, case_lines):
    number, changes, inserts, feature, line = UNSUPPORTED_VARIANTS[name]
    text = _variant_text(case_lines, number, changes, inserts)
    case = parse_case_text(text, f"Case{number}.txt")
    with pytest.raises(UnsupportedFeature) as info:
        generate(case)
    err = info.value
    assert (err.feature, err.line) == (feature, line)
    assert str(err).startswith(f"Case{number}.txt:{line}: {feature} is not supported yet")


def test_external_geometry_is_unsupported(case_lines):
    lines = case_lines(1)
    # geometry 3 skips the lattice and every BOX question
    text = "\n".join(lines[:14] + ["3   external geometry"] + lines[30:]) + "\n"
    case = parse_case_text(text, "ext.txt")
    found = [(f.feature, f.line) for f in unsupported_features(case)]
    assert found == [("external geometry (i_geometry = 3, INI_POS_VEL)", 15)]
