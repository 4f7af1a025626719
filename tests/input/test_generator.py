"""The generator against the outputs of the original SPHYSICSgen_2D."""

from __future__ import annotations

import gzip
import hashlib
import re

import numpy as np
import pytest

from conftest import (CASES_DIR, reference_case_file, reference_folder,
                      shipped_case)
from sphysics2d.input.casefile import (CaseFileError, UnsupportedFeature,
                                 parse_case_text, read_case_file)
from sphysics2d.input.generator import generate, unsupported_features
from sphysics2d.io.sphysics_io import (format_e16_8, generator_file_texts,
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
    """A shipped case with answers replaced ("DEL" removes the line) and
    lines inserted before the given line numbers."""
    lines = case_lines(number)
    for line, answer in changes.items():
        lines[line - 1] = answer + "   edited"
    for line, new in sorted(inserts.items(), reverse=True):
        lines[line - 1:line - 1] = new
    lines = [line for line in lines if not line.startswith("DEL")]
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


# Variants of branches the shipped cases do not take (walls, particle sets,
# drops, corrected boundary pressure, pistons, BCC with repulsive
# boundaries, solitary wave, Riemann solver with a filter, rotated and
# shifted bodies, solid and sloping obstacles, repulsive BOX, dynamic
# BEACH with wedge and bodies, several trapezoids): sha256 (first 16 hex
# digits) of every file the original SPHYSICSgen_2D wrote for them.
NEW_VARIANTS = {
    'box_correct_pb_walls': (1, {27: '1', 28: '0.0,1.'}, {},
        {'IPART': 'ce6fcfaef57e49e2', 'INDAT': '311a10a114768897',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'd19ae22a1c664e00',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_correct_pb': (1, {27: '1'}, {},
        {'IPART': '93764caacd68e83b', 'INDAT': 'dedd74b049072915',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'd19ae22a1c664e00',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_drop': (1, {26: '3', 27: '1.0,1.5', 28: '0.4', 29: '0.5,-1.0', 30: 'DEL'}, {},
        {'IPART': '9bd52e8b1de87528', 'INDAT': '7edf32a8d488c23f',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'd19ae22a1c664e00',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_drop_sc': (1, {16: '1', 26: '3', 27: '1.0,1.5', 28: '0.4', 29: '0.5,-1.0', 30: 'DEL'}, {},
        {'IPART': 'e00ccde1c42baf16', 'INDAT': '90b9d53b907b3c68',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'd19ae22a1c664e00',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_flap_dbc_off': (1, {23: '1'}, {24: ['2', '0.1', '1.5', '0.3', '0.02,1.5', '0.0', '1', '0.1', '1.0', '0.0', '0.0', '0']},
        {'IPART': 'bef620783be12375', 'INDAT': 'd842fe1c5a564fb2',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'ea4eeb6315608d6d',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'e63d0a9226e3e5a2',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_piston_dbc_off': (1, {23: '1'}, {24: ['1', '0.1', '0.02,1.5', '0.0', '1', '0.05', '1.0', '0.0', '0.0', '0']},
        {'IPART': '74134222bc4ac681', 'INDAT': 'd842fe1c5a564fb2',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': '3574a054c0948c4e',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'e63d0a9226e3e5a2',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_set': (1, {26: '1', 27: '3', 28: '0.5,0.5', 29: '0.0,0.1', 30: '0.7,0.4'}, {31: ['0.2,0.0', '1.1,0.3', '0.0,-0.5']},
        {'IPART': 'b00cb653069949b1', 'INDAT': '4a4f2bc9497a17b6',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'd19ae22a1c664e00',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_wall': (1, {21: '1'}, {22: ['2.5', '0.8', '0']},
        {'IPART': '062005fbbe6edef8', 'INDAT': '9f682adc443b826d',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': '444b44d9ceaa0c36',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'box_wall_slope': (1, {19: '4.0', 21: '1'}, {22: ['2.5', '0.8', '0']},
        {'IPART': 'c96445209206bc7f', 'INDAT': '24e18884fa4afced',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'd2acd4d03fa96a3c',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case3_bcc': (3, {16: '2'}, {},
        {'IPART': 'cd33a2fe3ab095d0', 'INDAT': '727b98aba9bf66c0',
         'NORMALS.init': '593fc9f67a704ff4', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': '2fd73868e4f19fda', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'ca21eafc17f332ca',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case3_flat_only': (3, {42: '0', 43: 'DEL', 44: 'DEL'}, {},
        {'IPART': '417897f39aa2af56', 'INDAT': 'dbf78e863e64e57a',
         'NORMALS.init': '593fc9f67a704ff4', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': '2fd73868e4f19fda', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'ca21eafc17f332ca',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case3_piston': (3, {24: '1', 26: '0.0,0.3', 27: '0.0', 28: '2', 29: '0.05', 30: '1.4', 31: '0', 32: '0', 33: '0.03', 34: '1.0', 35: '0.5', 36: '0.2'}, {37: ['0', '0']},
        {'IPART': 'a909e561414b494a', 'INDAT': '0d0495b76a0cd7e2',
         'NORMALS.init': '7743d6d0b0c68de5', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': 'e64dae98a75ce810', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'ca21eafc17f332ca',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case3_riemann_filter': (3, {52: '1'}, {53: ['1,1.3']},
        {'IPART': 'ff85f93ac5a67c75', 'INDAT': '44877432dd04aff6',
         'NORMALS.init': '593fc9f67a704ff4', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': '2fd73868e4f19fda', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'ca21eafc17f332ca',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case3_solitary': (3, {45: '1'}, {46: ['1.5,2.5', '0,0', '0.0', '0.15', '0.03', '2.0']},
        {'IPART': '43b2dff23a80d788', 'INDAT': '2cca610e62db2b01',
         'NORMALS.init': '593fc9f67a704ff4', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': '2fd73868e4f19fda', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'ca21eafc17f332ca',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case4_bcc': (4, {16: '2'}, {},
        {'IPART': 'ff7446c6702fb9c7', 'INDAT': '00942dc285ad737e',
         'NORMALS.init': 'b6adc6107c6b234f', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': 'b8a96985aa2b584a', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': '9a76cd21c1e7a28a',
         'Tsunami_Landslide.txt': 'e9227b69b6c3601b'}),
    'case4_dbc': (4, {13: '2', 14: '1', 29: 'DEL'}, {},
        {'IPART': '18ec08f81c1027fd', 'INDAT': '9840de0f407d3436',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': '4a373d43f3856668',
         'Tsunami_Landslide.txt': 'e9227b69b6c3601b'}),
    'case4_no_slope_water': (4, {20: '10.0'}, {},
        {'IPART': '30ed2b2fe19873b8', 'INDAT': '485d9408bb265b1a',
         'NORMALS.init': '3a170e225c4b9a19', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': 'b8a96985aa2b584a', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': '119e7c04e81b86b3',
         'Tsunami_Landslide.txt': '9f3d1a7753545d1c'}),
    'case6_dbc_bcc': (6, {12: '2', 13: '1', 15: '2', 27: '0.005,0.3'}, {},
        {'IPART': '849b430b3d7b8182', 'INDAT': '986245cd3b3e328c',
         'obstacle': 'b8a96985aa2b584a', 'wavemaker': 'caee371ddedb7284',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': 'c6908f8e357421cc',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case6_rotated': (6, {42: '0.01, -0.005', 44: '30.0, 0.5', 60: '200.0, 10.0'}, {},
        {'IPART': 'd0eff00405917c73', 'INDAT': 'ce0865c3f390c117',
         'NORMALS.init': 'b29ed5cb3a11e660', 'obstacle': 'b8a96985aa2b584a',
         'wavemaker': '6ac7c628155b1f34', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'dd21b22d81aaff0f',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case7_rect_last': (7, {28: '1'}, {29: ['1', '2', '1', '11.0,11.4', '0.4,0.6', '90.0', '0']},
        {'IPART': 'bd10be9a0b32d37c', 'INDAT': '27e6298a60cca1c5',
         'NORMALS.init': 'fb162166cda0e377', 'obstacle': 'ec03586e6e17dab3',
         'wavemaker': '8cc11fc1ecf88863', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'f52aeb3944e4689d',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case7_two_trap': (7, {28: '1'}, {29: ['2', '11.0,0.45', '11.2,0.6', '11.4,0.6', '11.8,0.5', '0']},
        {'IPART': '04ca850dbfb7c824', 'INDAT': 'f5d14111a2385b98',
         'NORMALS.init': 'aff41f129cac3526', 'obstacle': '0586a82a1426f7ba',
         'wavemaker': '24b45368c0266e61', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': 'e90c53e775706ab0',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case8_kind2_slope': (8, {25: '1', 28: '75.0'}, {},
        {'IPART': 'e647788039ef0f8e', 'INDAT': '983dbb52f7e7220c',
         'obstacle': 'a04dd3d2ee13a5bb', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': '6785f39a0f0a3657',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case8_repulsive': (8, {13: '1', 14: '1.0e-5'}, {},
        {'IPART': '9357a9975f2692ca', 'INDAT': '0ed47d6ab200d93a',
         'NORMALS.init': '3851b0ca31d3d3fa', 'obstacle': '77f27bf18867a752',
         'wavemaker': 'b8a96985aa2b584a', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': '74a050524cf53959',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case8_repulsive_slope': (8, {13: '1', 14: '1.0e-5', 19: '2.0', 20: '0,0,0'}, {},
        {'IPART': '92a1376529e1c6ac', 'INDAT': 'd570189543ec3727',
         'NORMALS.init': '36a0c7436c2760b1', 'obstacle': 'f504d03de48dd1b8',
         'wavemaker': 'b8a96985aa2b584a', 'gate': 'b8a96985aa2b584a',
         'Floating_Bodies.txt': '0bfa791d23e0a635',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case8_solid_nd1': (8, {24: '1', 25: '1', 28: '60.0'}, {},
        {'IPART': 'c883ccf5d45a3407', 'INDAT': '3316dcf4e4d65b49',
         'obstacle': 'cfd5fdfd4f43fea5', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': '85a5b752f5cd6238',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
    'case8_solid_nd1_90': (8, {24: '1', 25: '1'}, {},
        {'IPART': 'dba882f7650dd0dc', 'INDAT': '3316dcf4e4d65b49',
         'obstacle': '77f27bf18867a752', 'wavemaker': 'b8a96985aa2b584a',
         'gate': 'b8a96985aa2b584a', 'Floating_Bodies.txt': '85a5b752f5cd6238',
         'Tsunami_Landslide.txt': 'b8a96985aa2b584a'}),
}


@pytest.mark.parametrize("name", sorted(NEW_VARIANTS))
def test_more_variants_equal_original(name, case_lines):
    number, changes, inserts, expected = NEW_VARIANTS[name]
    case = parse_case_text(_variant_text(case_lines, number, changes, inserts),
                           f"{name}.txt")
    texts = generator_file_texts(generate(case, search_dirs=[CASES_DIR]))
    ours = {name: _digest(texts[name]) for name in expected if name in texts}
    assert ours == expected
    assert ("NORMALS.init" in texts) == ("NORMALS.init" in expected)


@pytest.mark.parametrize("number, changes, inserts, message", [
    # the original segfaults (piston) or writes an unset x (file paddle)
    (1, {23: "1"}, {24: ["1", "0.1", "0.0,1.5", "0.0", "1", "0.05", "1.0", "0.0",
                         "0.0", "0"]}, "unset x (XX_extra)"),
    (7, {12: "2", 13: "1"}, {}, "unset x (XX_extra)"),
    # the original stops in its position check
    (8, {24: "1", 28: "60.0"}, {}, "more than 50 particles in one cell"),
])
def test_undefined_or_stopping_variants_are_errors(number, changes, inserts,
                                                   message, case_lines):
    case = parse_case_text(_variant_text(case_lines, number, changes, inserts),
                           f"Case{number}.txt")
    with pytest.raises(CaseFileError, match=re.escape(message)):
        generate(case, search_dirs=[CASES_DIR])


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


# -- what the solver gets besides the files ---------------------------------------------


def test_case4_wedge():
    gen = _generate_reference("Case4")
    wedge = gen.sliding_wedge
    assert (wedge["first"], wedge["last"]) == (gen.nbf + 1, gen.nb) == (282, 317)
    assert wedge["bslope"] == float(np.float32("0.499999970"))
    assert wedge["block_top"] == float(np.float32(3.3))
    # the wedge's vertical face at x = (int(7.99/0.04) + 1)*0.04 from
    # z = 72*dzW to 83*dzW, then its top at z = 83*dzW from that x on
    assert np.all(gen.x[281:293] == 200 * 0.04)
    np.testing.assert_array_equal(gen.z[281:293], np.arange(72, 84) * 0.04)
    assert np.all(gen.z[293:317] == 83 * 0.04)
    assert gen.x[293] == 200 * 0.04 and gen.x[316] == 223 * 0.04
    # the original tests the face-3 counter for the ends of the top, so the
    # last wedge particle's i+1 neighbour is the first fluid particle
    assert (gen.neighbour_prev[316], gen.neighbour_next[316]) == (316, 318)
    # Benchmark_4_initialPositions.dat as the original wrote it
    text = generator_file_texts(gen)["Benchmark_4_initialPositions.dat"]
    assert _digest(text) == "f4df213929c8603a"
    if gen.wedge_motion is None:
        pytest.skip("Benchmark_4_run30.txt not found beside the cases")
    assert gen.wedge_motion.shape == (601, 2)
    assert gen.wedge_motion[1, 0] == float(np.float32(0.005))
    assert gen.wedge_motion[1, 1] == float(np.float32(np.float32(0.052307143)
                                                      * np.float32(0.01)))


def test_case7_file_driven_paddle_and_trapezoid():
    gen = _generate_reference("Case7")
    (paddle,) = gen.wavemakers
    assert paddle["i_paddleType"] == 3 and paddle["paddle_fileName"] == "FocusWavePaddle.dat"
    assert (paddle["nwavemaker_ini"], paddle["nwavemaker_end"]) == (718, 753)
    assert paddle["X_PaddleStart_3"] == float(np.float32(0.129365))
    assert np.all(gen.x[717:753] == paddle["X_PaddleStart_3"])
    assert gen.paddle_motion.shape == (20000, 3)
    assert gen.paddle_motion[1].tolist() == [float(np.float32(v))
                                             for v in (0.05, 0.1279, -0.02673)]
    (trapezoid,) = gen.obstacles
    assert trapezoid["shape"] == "trapezoid" and trapezoid["last"] == gen.nbf
    # no fluid inside the trapezoid or behind the paddle
    fluid = slice(gen.nb, gen.np_total)
    x, z = gen.x[fluid], gen.z[fluid]
    top = (x > 10.07) & (x < 10.27)
    assert np.all(z[top] > 0.6085) and np.all(x > 0.129365 + 0.01)


def test_case6_floating_bodies():
    gen = _generate_reference("Case6")
    bodies = gen.floating_bodies
    assert [(b["first"], b["last"]) for b in bodies] == [(519, 546), (547, 574),
                                                         (575, 602)]
    assert gen.nbfm == 518 and gen.nb == 602
    third = slice(574, 602)
    b = bodies[2]
    # a rotating body: u = U - Omega*(z - zc), w = W + Omega*(x - xc) (REAL)
    expected_u = (b["u"] - b["omega"] * (gen.z[third] - b["z_centre"])).astype(np.float32)
    np.testing.assert_array_equal(gen.u[third], expected_u)
    expected_w = (b["w"] + b["omega"] * (gen.x[third] - b["x_centre"])).astype(np.float32)
    np.testing.assert_array_equal(gen.w[third], expected_w)
    assert np.all(gen.u[:574] == 0.0)
    # fluid keeps 0.99 dx clear of the bodies
    fluid = slice(gen.nb, gen.np_total)
    for body in bodies:
        dx = np.abs(gen.x[fluid] - body["x_centre"])
        dz = np.abs(gen.z[fluid] - body["z_centre"])
        assert not np.any((dx < 0.03 + 0.0099) & (dz < 0.03 + 0.0099))


def test_case3_normals():
    gen = _generate_reference("Case3")
    nx, nz = gen.normal_x, gen.normal_z
    assert nx.shape == (gen.nb,) and gen.neighbour_prev.dtype.kind == "i"
    np.testing.assert_allclose(nx ** 2 + nz ** 2, 1.0, rtol=1e-6)
    # the right wall comes first (the paddle replaces the left wall): -x
    right = np.flatnonzero(gen.x[:gen.nb] == 3.75)[:-1]  # the last: slope end
    assert np.all(nx[right] == -1.0) and np.all(nz[right] == 0.0)
    # the flat floor points up, the (inclined) flap paddle into the tank
    flat = (gen.z[:gen.nbf] == 0.0) & (gen.x[:gen.nbf] < 0.99)
    assert flat.sum() == 99 and np.all(nz[:gen.nbf][flat] == 1.0)
    paddle = slice(gen.nbf, gen.nb)
    assert np.all(nx[paddle] > 0.9)
    assert gen.indat["visc_wall"] == float(np.float32(1e-5))


def test_missing_paddle_file_is_an_error(tmp_path):
    case = read_case_file(reference_case_file("Case7"))
    with pytest.raises(CaseFileError, match="FocusWavePaddle.dat' not found"):
        generate(case, search_dirs=[tmp_path])


def test_riemann_solver_switches_the_filter_off(case_lines):
    text = _variant_text(case_lines, 3, {52: "1"}, {53: ["1,1.3"]})
    gen = generate(parse_case_text(text, "r.txt"))
    indat = gen.indat
    assert (indat["iRiemannSolver"], indat["iTVD"], indat["i_densityFilter"],
            indat["ndt_FilterPerform"]) == (1, 1, 0, 30)
    assert indat["beta_lim"] == float(np.float32(1.3))
