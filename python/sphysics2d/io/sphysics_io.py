"""Readers and writers of the file formats of the original SPHysics2D.

Formatting follows gfortran 12 byte for byte:

* ``(7e16.8)`` rows of particle files (IPART, PART_nnnn, EPART, ENERGY):
  :func:`format_e16_8`, vectorised;
* list-directed output (``write(u,*)``) of integers, ``REAL(4)`` and
  ``REAL(8)`` values: :func:`format_list_directed_int`,
  :func:`format_list_directed_real4`, :func:`format_list_directed_real8`;
  a record of several items is the concatenation of the items;
* ``(es13.7)`` (INDAT lines 22-24): :func:`format_es13_7`;
* what the original's solver reads back from an ``e16.8`` field into a
  ``REAL*4`` or ``REAL*8`` variable: :func:`as_printed_e16_8`.

Every file is written atomically with :func:`atomic_write_text`, so a reader
never sees half a file and a crash leaves the previous version in place.
"""

from __future__ import annotations

import gzip
import math
import os
import re
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # imported for annotations only; the generator imports us
    from ..input.generator import GeneratedCase

__all__ = [
    "INDAT_LAYOUT",
    "atomic_write_text",
    "format_e16_8",
    "format_es13_7",
    "format_list_directed_int",
    "format_list_directed_real4",
    "format_list_directed_real8",
    "indat_text",
    "ipart_text",
    "matlabin_text",
    "gate_text",
    "obstacle_text",
    "wavemaker_text",
    "floating_bodies_text",
    "tsunami_landslide_text",
    "normals_text",
    "wedge_positions_text",
    "restart_text",
    "generator_file_texts",
    "write_generator_files",
    "read_part_file",
    "read_indat",
    "read_dt",
    "read_energy",
    "read_floating_bodies",
    "floating_bodies_restart_text",
]

# --------------------------------------------------------------------------
# Atomic writes
# --------------------------------------------------------------------------


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` so that the file is complete or untouched.

    The text goes to a temporary file in the same folder, which is flushed,
    fsync'ed and then renamed over ``path`` (``os.replace`` is atomic on
    POSIX and Windows within one file system).

    Parameters
    ----------
    path : str or Path
    text : str
        Written as ASCII/UTF-8 with ``\\n`` line ends, unchanged.

    Returns
    -------
    Path
        The path written.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                                    dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp_name, 0o644)  # mkstemp creates 0600; keep results readable
        os.replace(tmp_name, path)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    _fsync_folder(folder)
    return path


def _fsync_folder(folder: Path) -> None:
    """Make the rename durable where the OS allows syncing a directory."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


# --------------------------------------------------------------------------
# Fortran formatting
# --------------------------------------------------------------------------


def _special(value: float, width: int) -> str | None:
    """gfortran's text for NaN and infinities in a field of ``width``."""
    if math.isnan(value):
        return "NaN".rjust(width)
    if math.isinf(value):
        text = "Infinity" if width >= 9 else "Inf"
        return ("-" + text if value < 0 else text).rjust(width)
    return None


def _negative(value: float) -> bool:
    return math.copysign(1.0, value) < 0.0  # includes -0.0, which gfortran signs


def _e_field(value: float, digits: int, width: int) -> str:
    """Fortran ``Ew.d`` of one value: ``0.dddE+ee`` (``0.ddd+eee`` if |e| > 99)."""
    special = _special(value, width)
    if special is not None:
        return special
    mantissa, exponent = (f"{abs(value):.{digits - 1}e}").split("e")
    exp10 = 0 if value == 0.0 else int(exponent) + 1
    exp_text = f"E{exp10:+03d}" if abs(exp10) <= 99 else f"{exp10:+04d}"
    text = ("-" if _negative(value) else "") + "0." + mantissa.replace(".", "") + exp_text
    return ("*" * width) if len(text) > width else text.rjust(width)


def format_e16_8(values: Any) -> str:
    """Rows of Fortran ``(7e16.8)`` output (any number of columns per row).

    Parameters
    ----------
    values : array_like, shape (n_rows, n_columns) or (n_columns,)
        Values to print; float32 data should be passed converted to float64
        (the conversion is exact), as gfortran prints the exact binary value.

    Returns
    -------
    str
        One line per row, each ending in ``\\n``, every value in 16
        characters: ``  0.30000000E-01``, `` -0.12500000E+04``.

    Notes
    -----
    Vectorised: the digits come from one C-level ``%``-format call (correct
    rounding, like gfortran's ``snprintf``) and are rearranged with numpy.
    Values needing a 3-digit exponent, NaN or infinities take a slow path.
    """
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array.reshape(1, -1)
    if array.ndim != 2:
        raise ValueError(f"format_e16_8 expects a 2-D array, got shape {array.shape}")
    n_rows, n_cols = array.shape
    if array.size == 0:
        return "\n" * n_rows if n_cols == 0 else ""
    flat = array.ravel()
    count = flat.size
    text = ("%+.7e" * count) % tuple(flat.tolist())
    if len(text) != 14 * count:
        return _format_e16_8_slow(array)
    digits = np.frombuffer(text.encode("ascii"), dtype=np.uint8).reshape(count, 14)
    # digits columns: sign, d, '.', 7 d, 'e', exponent sign, 2 exponent digits
    exponent = (digits[:, 12].astype(np.int64) - 48) * 10 + (digits[:, 13] - 48)
    exponent = np.where(digits[:, 11] == ord("-"), -exponent, exponent) + 1
    exponent[flat == 0.0] = 0
    if np.any(np.abs(exponent) > 99):
        return _format_e16_8_slow(array)
    out = np.empty((count, 16), dtype=np.uint8)
    out[:, 0] = ord(" ")
    out[:, 1] = np.where(digits[:, 0] == ord("-"), ord("-"), ord(" "))
    out[:, 2] = ord("0")
    out[:, 3] = ord(".")
    out[:, 4] = digits[:, 1]
    out[:, 5:12] = digits[:, 3:10]
    out[:, 12] = ord("E")
    out[:, 13] = np.where(exponent < 0, ord("-"), ord("+"))
    magnitude = np.abs(exponent)
    out[:, 14] = 48 + magnitude // 10
    out[:, 15] = 48 + magnitude % 10
    lines = np.empty((n_rows, n_cols * 16 + 1), dtype=np.uint8)
    lines[:, :-1] = out.reshape(n_rows, n_cols * 16)
    lines[:, -1] = ord("\n")
    return lines.tobytes().decode("ascii")


def _format_e16_8_slow(array: np.ndarray) -> str:
    return "".join("".join(_e_field(float(v), 8, 16) for v in row) + "\n"
                   for row in array)


def as_printed_e16_8(values, real8: bool = False) -> np.ndarray:
    """Values as written by ``e16.8`` and read back into REAL*4 (or REAL*8
    with ``real8``), as float64."""
    arr = np.asarray(values, dtype=np.float64)
    printed = np.array([float(f"{v:.7e}") for v in arr.ravel()])
    if real8:
        return printed.reshape(arr.shape)
    return printed.astype(np.float32).astype(np.float64).reshape(arr.shape)


def format_es13_7(value: float) -> str:
    """Fortran ``(es13.7)`` of one value, e.g. ``3.0000000E-02``.

    Negative values do not fit 13 characters and print as 13 ``*`` as in
    gfortran.
    """
    value = float(value)
    special = _special(value, 13)
    if special is not None:
        return special
    mantissa, exponent = f"{abs(value):.7e}".split("e")
    exp10 = int(exponent)
    exp_text = f"E{exp10:+03d}" if abs(exp10) <= 99 else f"{exp10:+04d}"
    text = ("-" if _negative(value) else "") + mantissa + exp_text
    return ("*" * 13) if len(text) > 13 else text.rjust(13)


def format_list_directed_int(value: int) -> str:
    """gfortran list-directed output of a default INTEGER: a blank + ``I11``."""
    return f"{int(value):12d}"


def _list_directed_real(value: float, significant: int, f_width: int,
                        f_trailing: int, e_width: int, exp_digits: int) -> str:
    special = _special(value, e_width)
    if special is not None:
        return " " + special
    sign = "-" if _negative(value) else ""
    magnitude = abs(value)
    if magnitude == 0.0:
        exp10 = 0
    else:
        exp10 = int(f"{magnitude:.{significant - 1}e}".split("e")[1])
    if -1 <= exp10 < significant:
        # F editing when 0.1 <= |value| < 10**d after rounding to d digits
        decimals = significant - 1 - exp10
        body = sign + f"{magnitude:#.{decimals}f}"
        return " " + body.rjust(f_width) + " " * f_trailing
    mantissa = f"{magnitude:.{significant - 1}e}".split("e")[0]
    body = f"{sign}{mantissa}E{exp10:+0{exp_digits + 1}d}"
    return " " + body.rjust(e_width)


def format_list_directed_real4(value: float) -> str:
    """gfortran list-directed output of a ``REAL(4)`` value (17 characters).

    Nine significant digits; F form with four trailing blanks when
    ``0.1 <= |x| < 1e9`` after rounding, else E form:
    ``   2.00000000    ``, ``  0.300000012    ``, ``   9.99999975E-05``.

    Parameters
    ----------
    value : float
        A float32 value (``np.float32`` or its exact float64 conversion);
        other floats are first rounded to float32 as a REAL(4) would be.
    """
    return _list_directed_real(float(np.float32(value)), 9, 12, 4, 16, 2)


def format_list_directed_real8(value: float) -> str:
    """gfortran list-directed output of a ``REAL(8)`` value (26 characters).

    Seventeen significant digits, F form with five trailing blanks when
    ``0.1 <= |x| < 1e17``, else E form with a 3-digit exponent:
    ``   1.0000000000000000     ``, ``   2.9999999999999999E-002``.
    """
    return _list_directed_real(float(value), 17, 20, 5, 25, 3)


# --------------------------------------------------------------------------
# Generator files
# --------------------------------------------------------------------------

#: The 47 INDAT lines: (name, kind) with kind "int", "real4" (list-directed
#: REAL(4)), "es13.7" (lines 22-24) or "int3" (i_periodicOBs, three lines).
INDAT_LAYOUT: tuple[tuple[str, str], ...] = (
    ("i_kernel", "int"), ("i_algorithm", "int"), ("i_densityFilter", "int"),
    ("i_viscos", "int"), ("iBC", "int"), ("i_periodicOBs", "int3"),
    ("lattice", "int"), ("i_EoS", "int"), ("h_SWL", "real4"), ("B", "real4"),
    ("gamma", "real4"), ("coef", "real4"), ("eps", "real4"), ("rho0", "real4"),
    ("viscos_val", "real4"), ("visc_wall", "real4"), ("vlx", "real4"),
    ("vly", "real4"), ("vlz", "real4"), ("dx", "es13.7"), ("dy", "es13.7"),
    ("dz", "es13.7"), ("h", "real4"), ("np", "int"), ("nb", "int"),
    ("nbf", "int"), ("ivar_dt", "int"), ("dt", "real4"), ("tmax", "real4"),
    ("out", "real4"), ("trec_ini", "real4"), ("dtrec_det", "real4"),
    ("t_sta_det", "real4"), ("t_end_det", "real4"), ("i_restartRun", "int"),
    ("CFL_number", "real4"), ("TE0", "real4"), ("i_kernelcorrection", "int"),
    ("iRiemannSolver", "int"), ("iTVD", "int"), ("beta_lim", "real4"),
    ("i_vort", "int"), ("ndt_VerletPerform", "int"), ("ndt_FilterPerform", "int"),
    ("ndt_DBCPerform", "int"),
)


def indat_text(indat: dict[str, Any]) -> str:
    """Text of INDAT (47 lines) from the ordered INDAT values.

    Parameters
    ----------
    indat : dict
        Keys of :data:`INDAT_LAYOUT`; ``i_periodicOBs`` holds three integers.
    """
    lines = []
    for name, kind in INDAT_LAYOUT:
        value = indat[name]
        if kind == "int":
            lines.append(format_list_directed_int(value))
        elif kind == "int3":
            lines.extend(format_list_directed_int(v) for v in value)
        elif kind == "real4":
            lines.append(format_list_directed_real4(value))
        else:
            lines.append(format_es13_7(value))
    return "\n".join(lines) + "\n"


def ipart_text(gen: "GeneratedCase") -> str:
    """Text of IPART: np rows ``(7e16.8)`` of x z u w rho p mass."""
    return format_e16_8(gen.particle_array())


def matlabin_text(gen: "GeneratedCase") -> str:
    """Text of matlabin: np, vlx, vly, vlz, out, nb, nbf."""
    m = gen.matlabin
    return "".join([
        format_list_directed_int(m["np"]) + "\n",
        format_list_directed_real4(m["vlx"]) + "\n",
        format_list_directed_real4(m["vly"]) + "\n",
        format_list_directed_real4(m["vlz"]) + "\n",
        format_list_directed_real4(m["out"]) + "\n",
        format_list_directed_int(m["nb"]) + "\n",
        format_list_directed_int(m["nbf"]) + "\n",
    ])


def gate_text(gen: "GeneratedCase") -> str:
    """Text of the gate file: iopt_gate, then per gate its particle range,
    velocity (VXgate VZgate) and start time tgate."""
    parts = [format_list_directed_int(gen.iopt_gate) + "\n"]
    for gate in gen.gates:
        parts.append(format_list_directed_int(gate["ngate_ini"]) + "\n")
        parts.append(format_list_directed_int(gate["ngate_end"]) + "\n")
        parts.append(format_list_directed_real4(gate["VXgate"])
                     + format_list_directed_real4(gate["VZgate"]) + "\n")
        parts.append(format_list_directed_real4(gate["tgate"]) + "\n")
    return "".join(parts)


def obstacle_text(gen: "GeneratedCase") -> str:
    """Text of the obstacle file: iopt_obst, then per rectangular obstacle
    1, XXmin, XXmax (REAL(8)), YYmin, YYmax, ZZinf (REAL(4)), ZZmax
    (REAL(8)) and its slope in radians (REAL(4)); trapezoids write nothing."""
    i4, r4, r8 = (format_list_directed_int, format_list_directed_real4,
                  format_list_directed_real8)
    parts = [i4(gen.iopt_obstacle) + "\n"]
    for o in gen.obstacles:
        if o["shape"] != "rectangle":
            continue
        parts += [i4(1), r8(o["XXmin"]), r8(o["XXmax"]), r4(o["YYmin"]),
                  r4(o["YYmax"]), r4(o["ZZinf"]), r8(o["ZZmax"]), r4(o["slope"])]
        parts[-8:] = [line + "\n" for line in parts[-8:]]
    return "".join(parts)


def wavemaker_text(gen: "GeneratedCase") -> str:
    """Text of the wavemaker file: iopt_wavemaker, then the first paddle
    (the original closes the file after writing one): type, particle
    range, X_PaddleCentre, X_PaddleStart, paddle_SWL, flap_length, stroke,
    twavemaker, the file name (CHARACTER(40)), Nfreq and per frequency
    A_wavemaker, Period, Phase, twinitial."""
    i4, r4 = format_list_directed_int, format_list_directed_real4
    lines = [i4(gen.iopt_wavemaker)]
    if gen.iopt_wavemaker == 1 and gen.wavemakers:
        m = gen.wavemakers[0]
        lines += [i4(m["i_paddleType"]), i4(m["nwavemaker_ini"]),
                  i4(m["nwavemaker_end"]), r4(m["X_PaddleCentre"]),
                  r4(m["X_PaddleStart"]), r4(m["paddle_SWL"]), r4(m["flap_length"]),
                  r4(m["stroke"]), r4(m["twavemaker"]),
                  " " + str(m["paddle_fileName"])[:40].ljust(40), i4(m["Nfreq"])]
        for n in range(m["Nfreq"]):
            lines += [r4(m["A_wavemaker"][n]), r4(m["Period"][n]), r4(m["Phase"][n]),
                      r4(m["twinitial"][n])]
    return "\n".join(lines) + "\n"


def floating_bodies_text(gen: "GeneratedCase") -> str:
    """Text of Floating_Bodies.txt: iopt_FloatingBodies and nbfm, then per
    body its number, mass, inertia, X Z dimensions, density, specific
    weight, friction, centre, U W Omega and last particle index."""
    i4, r4 = format_list_directed_int, format_list_directed_real4
    lines = [i4(gen.iopt_floating_bodies), i4(gen.nbfm)]
    for b in gen.floating_bodies:
        lines += [i4(b["number"]), r4(b["mass"]), r4(b["inertia"]),
                  r4(b["x_size"]) + r4(b["z_size"]), r4(b["density"]),
                  r4(b["specific_weight"]), r4(b["friction"]),
                  r4(b["x_centre"]) + r4(b["z_centre"]),
                  r4(b["u"]) + r4(b["w"]) + r4(b["omega"]), i4(b["last"])]
    return "\n".join(lines) + "\n"


def tsunami_landslide_text(gen: "GeneratedCase") -> str:
    """Text of Tsunami_Landslide.txt: iopt_RaichlenWedge, then the wedge's
    slope bslope = tan(beta)."""
    text = format_list_directed_int(gen.iopt_sliding_wedge) + "\n"
    if gen.sliding_wedge is not None:
        text += format_list_directed_real4(gen.sliding_wedge["bslope"]) + "\n"
    return text


def normals_text(gen: "GeneratedCase") -> str:
    """Text of NORMALS.init (repulsive boundaries): per boundary particle
    ``(2(e16.8,' '),4(i6,' '),4(e16.8,' '))`` of the normal, its index,
    rank 0, its i-1 and i+1 neighbours, x and z (REAL(4)); the format stops
    after the sixth item's trailing blank."""
    assert gen.normal_x is not None and gen.normal_z is not None
    assert gen.neighbour_prev is not None and gen.neighbour_next is not None
    rows = []
    for i in range(gen.nb):
        x, z = float(np.float32(gen.x[i])), float(np.float32(gen.z[i]))
        ints = (i + 1, 0, int(gen.neighbour_prev[i]), int(gen.neighbour_next[i]))
        rows.append(_e_field(float(gen.normal_x[i]), 8, 16) + " "
                    + _e_field(float(gen.normal_z[i]), 8, 16) + " "
                    + "".join(_i6(v) + " " for v in ints)
                    + _e_field(x, 8, 16) + " " + _e_field(z, 8, 16) + " \n")
    return "".join(rows)


def _i6(value: int) -> str:
    text = f"{value:6d}"
    return "*" * 6 if len(text) > 6 else text


def wedge_positions_text(gen: "GeneratedCase") -> str:
    """Text of Benchmark_4_initialPositions.dat: ``(3e18.10)`` records of
    the wedge particles' x, z (two items per record)."""
    assert gen.sliding_wedge is not None
    w = gen.sliding_wedge
    return "".join(_e_field(float(gen.x[i]), 10, 18) + _e_field(float(gen.z[i]), 10, 18)
                   + "\n" for i in range(w["first"] - 1, w["last"]))


def restart_text(gen: "GeneratedCase") -> str:
    """Text of the RESTART file written for a new checkpointed run
    (i_restartRun = 2): ``(i8,e16.8,i8,e16.8)`` of 0, 0.0, 0, dt."""
    assert gen.restart is not None
    r = gen.restart
    return (f"{r['itime']:8d}{_e_field(r['time'], 8, 16)}{r['ngrab']:8d}"
            f"{_e_field(r['dt'], 8, 16)}\n")


def generator_file_texts(gen: "GeneratedCase") -> dict[str, str]:
    """Name -> text of every file the original generator writes for ``gen``
    (the makefile and precision_kind.2D for the Fortran build excepted)."""
    files = {
        "INDAT": indat_text(gen.indat),
        "IPART": ipart_text(gen),
        "matlabin": matlabin_text(gen),
        "obstacle": obstacle_text(gen),
        "wavemaker": wavemaker_text(gen),
        "gate": gate_text(gen),
        "Tsunami_Landslide.txt": tsunami_landslide_text(gen),
        "Floating_Bodies.txt": floating_bodies_text(gen),
    }
    if gen.normal_x is not None:
        files["NORMALS.init"] = normals_text(gen)
    if gen.sliding_wedge is not None:
        files["Benchmark_4_initialPositions.dat"] = wedge_positions_text(gen)
    if gen.restart is not None:
        files["RESTART"] = restart_text(gen)
    return files


def write_generator_files(gen: "GeneratedCase", outdir: str | Path) -> list[Path]:
    """Write INDAT, IPART, matlabin, gate, obstacle, wavemaker,
    Floating_Bodies.txt, Tsunami_Landslide.txt (and NORMALS.init for
    repulsive boundaries, Benchmark_4_initialPositions.dat for a sliding
    wedge, RESTART for a new checkpointed run) into ``outdir``, each
    atomically.

    Returns
    -------
    list of Path
        The files written, in the order above.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    return [atomic_write_text(outdir / name, text)
            for name, text in generator_file_texts(gen).items()]


# --------------------------------------------------------------------------
# Readers
# --------------------------------------------------------------------------

_EXPONENT_WITHOUT_E = re.compile(r"(?<=[0-9.])([+-]\d{3})")


def _read_text(path: str | Path) -> str:
    path = Path(path)
    if path.suffix == ".gz":
        with gzip.open(path, "rt", encoding="ascii") as handle:
            return handle.read()
    return path.read_text(encoding="ascii")


def _parse_table(text: str, source: str | Path) -> np.ndarray:
    lines = text.splitlines()
    rows = [line for line in lines if line.strip()]
    if not rows:
        return np.empty((0, 0))
    n_cols = len(rows[0].split())
    body = "\n".join(rows)
    try:
        flat = np.array(body.split(), dtype=np.float64)
    except ValueError:
        # Fortran drops the E of 3-digit exponents: 0.10000000+101
        flat = np.array(_EXPONENT_WITHOUT_E.sub(r"E\1", body).split(),
                        dtype=np.float64)
    if flat.size != n_cols * len(rows):
        raise ValueError(f"{source}: rows do not all have {n_cols} values")
    return flat.reshape(len(rows), n_cols)


def read_part_file(path: str | Path) -> np.ndarray:
    """Read IPART, PART_nnnn, EPART (plain or ``.gz``).

    Returns
    -------
    ndarray, shape (np, 7)
        Columns x, z, u, w, rho, p, mass.
    """
    return _parse_table(_read_text(path), path)


def read_energy(path: str | Path) -> np.ndarray:
    """Read ENERGY.

    Returns
    -------
    ndarray, shape (n, 7)
        Columns time, kinetic, potential and thermal energy of the fluid,
        then kinetic, potential and thermal energy of the boundary particles.
    """
    return _parse_table(_read_text(path), path)


def read_dt(path: str | Path) -> np.ndarray:
    """Read DT (a header line, then time dt1 dt2 dt_new per output).

    Returns
    -------
    ndarray, shape (n, 4)
        Columns time, dt1 (force criterion), dt2 (sound speed and viscosity
        criterion), dt_new (next step).
    """
    text = _read_text(path)
    lines = text.splitlines()
    if lines and not _looks_numeric(lines[0]):
        lines = lines[1:]
    return _parse_table("\n".join(lines), path)


def _looks_numeric(line: str) -> bool:
    try:
        [float(token) for token in line.split()]
    except ValueError:
        return False
    return True


def read_indat(path: str | Path) -> dict[str, Any]:
    """Read INDAT into a dict with the names of :data:`INDAT_LAYOUT`.

    Integers become ``int``, reals ``float`` (the float64 of the printed
    decimal; ``np.float32`` of it recovers the REAL(4) value exactly), and
    ``i_periodicOBs`` a tuple of three ints.
    """
    lines = [line.strip() for line in _read_text(path).splitlines()]
    needed = sum(3 if kind == "int3" else 1 for _, kind in INDAT_LAYOUT)
    if len(lines) < needed:
        raise ValueError(f"{path}: INDAT has {len(lines)} lines, {needed} expected")
    values: dict[str, Any] = {}
    index = 0
    for name, kind in INDAT_LAYOUT:
        try:
            if kind == "int3":
                values[name] = tuple(int(lines[index + k]) for k in range(3))
                index += 3
                continue
            token = lines[index]
            values[name] = int(token) if kind == "int" else float(token)
        except ValueError:
            raise ValueError(f"{path}:{index + 1}: {name}: cannot read "
                             f"{lines[index]!r}") from None
        index += 1
    return values



# --------------------------------------------------------------------------
# Floating bodies: Floating_Bodies.txt (generator) and .RESTART (solver)
# --------------------------------------------------------------------------

#: Records of one body in Floating_Bodies.txt, as the original solver reads
#: them (one ``read(77,*)`` each): name, the fields it holds.
_BODY_RECORDS = (("number", ("number",)), ("mass", ("mass",)),
                 ("inertia", ("inertia",)),
                 ("dimensions", ("x_size", "z_size")),
                 ("density", ("density",)),
                 ("specific weight", ("specific_weight",)),
                 ("friction", ("friction",)),
                 ("centre", ("x_centre", "z_centre")),
                 ("velocity", ("u", "w", "omega")),
                 ("last particle", ("last",)))


def read_floating_bodies(source: str | Path, text: str | None = None, *,
                         nbf: int | None = None, nb: int | None = None,
                         double_centre: bool = False,
                         lines_of: dict | None = None) -> tuple[int, list[dict]]:
    """Read Floating_Bodies.txt (or .RESTART) as the original solver does.

    Returns ``(nbfm, bodies)``: the particles before the first body and, per
    body, ``number, mass, inertia, x_size, z_size, density,
    specific_weight, friction, x_centre, z_centre, u, w, omega, first,
    last``.  Reals are the REAL(4) values the original reads, the centre a
    REAL(8) of the printed decimal when ``double_centre`` (the original's
    double-precision positions).  ``nbf`` and ``nb`` (the fixed and all
    boundary particles) are checked against when given.  ``lines_of``, a
    dict, receives the line of each value: ``lines_of["nbfm"]`` and
    ``lines_of[k, name]`` for body ``k`` (0-based) and a key above.

    Raises
    ------
    CaseFileError
        Naming the file, the line and the value that is wrong: a missing or
        unreadable value, bodies out of order, a particle range that is
        empty or outside nbf+1..nb, a mass or inertia that is not positive,
        a negative friction coefficient.
    """
    from ..input.casefile import CaseFileError

    if text is None:
        text = _read_text(source)
    lines = text.splitlines()
    pos = 0

    def record(what: str, count: int, kind=float):
        nonlocal pos
        while pos < len(lines) and not lines[pos].strip():
            pos += 1
        if pos >= len(lines):
            raise CaseFileError(f"the file ends before the {what}", source,
                                len(lines) or None)
        tokens = lines[pos].replace(",", " ").split()
        pos += 1
        if len(tokens) < count:
            raise CaseFileError(f"{what}: {count} value(s) expected, got "
                                f"{lines[pos - 1].strip()!r}", source, pos)
        try:
            if kind is int:
                return [int(t) for t in tokens[:count]], pos
            return [float(_EXPONENT_WITHOUT_E.sub(r"E\1", t).replace("d", "e")
                          .replace("D", "e")) for t in tokens[:count]], pos
        except ValueError:
            raise CaseFileError(f"{what}: cannot read {lines[pos - 1].strip()!r}",
                                source, pos) from None

    (iopt,), _ = record("iopt_FloatingBodies", 1, int)
    if iopt != 1:
        return 0, []
    (nbfm,), line = record("nbfm (particles before the first body)", 1, int)
    if lines_of is not None:
        lines_of["nbfm"] = line
    if nbfm < 0 or (nbf is not None and nbfm < nbf) or (nb is not None
                                                        and nbfm >= nb):
        raise CaseFileError(
            f"nbfm = {nbfm}: the bodies must start after the fixed boundary "
            f"particles (nbf = {nbf}) and before the fluid (nb = {nb})",
            source, line)
    bodies: list[dict] = []
    first = nbfm + 1
    while True:
        while pos < len(lines) and not lines[pos].strip():
            pos += 1
        if pos >= len(lines):
            break
        body: dict[str, Any] = {}
        line_of: dict[str, int] = {}
        for what, names in _BODY_RECORDS:
            kind = int if what in ("number", "last particle") else float
            values, line = record(f"body {len(bodies) + 1}: {what}", len(names),
                                  kind)
            for name, value in zip(names, values):
                body[name] = value
                line_of[name] = line
                if lines_of is not None:
                    lines_of[len(bodies), name] = line
        k = len(bodies) + 1
        if body["number"] != k:
            raise CaseFileError(f"body number {body['number']}: body {k} "
                                "expected (bodies are numbered in order)",
                                source, line_of["number"])
        last = body["last"]
        top = nb if nb is not None else last
        if not first < last <= top:
            raise CaseFileError(
                f"body {k} ends at particle {last}: its particles must be "
                f"{first}..{last} with at least two of them, within the "
                f"boundary particles (nb = {nb})", source, line_of["last"])
        for name in ("mass", "inertia"):
            if not body[name] > 0:
                raise CaseFileError(f"body {k}: the {name} must be positive; "
                                    f"got {body[name]!r}", source, line_of[name])
        if not body["friction"] >= 0:
            raise CaseFileError(f"body {k}: the friction coefficient must be "
                                f">= 0; got {body['friction']!r}", source,
                                line_of["friction"])
        for name in ("mass", "inertia", "x_size", "z_size", "density",
                     "specific_weight", "friction", "u", "w", "omega"):
            body[name] = float(np.float32(body[name]))
        if not double_centre:
            for name in ("x_centre", "z_centre"):
                body[name] = float(np.float32(body[name]))
        body["first"] = first
        first = last + 1
        bodies.append(body)
    if not bodies:
        raise CaseFileError("iopt_FloatingBodies = 1 but no body follows",
                            source, line)
    return nbfm, bodies


def floating_bodies_restart_text(nbfm: int, bodies, double_centre: bool) -> str:
    """Text of Floating_Bodies.RESTART (``poute``): the records of
    Floating_Bodies.txt with the bodies' current centre, velocity and
    rotation rate, list-directed; the centre as REAL(8) in a run with
    double-precision positions, everything else as REAL(4)."""
    i4, r4 = format_list_directed_int, format_list_directed_real4
    rc = format_list_directed_real8 if double_centre else r4
    if not bodies:
        return i4(0) + "\n" + i4(0) + "\n"
    lines = [i4(1), i4(nbfm)]
    for k, b in enumerate(bodies, start=1):
        lines += [i4(k), r4(b["mass"]), r4(b["inertia"]),
                  r4(b["x_size"]) + r4(b["z_size"]), r4(b["density"]),
                  r4(b["specific_weight"]), r4(b["friction"]),
                  rc(b["x_centre"]) + rc(b["z_centre"]),
                  r4(b["u"]) + r4(b["w"]) + r4(b["omega"]), i4(b["last"])]
    return "\n".join(lines) + "\n"
