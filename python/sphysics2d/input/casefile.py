"""Reader of original SPHysics2D ``CaseN.txt`` files.

A case file is the sequence of answers that the original generator
(SPHYSICSgen_2D) reads from standard input, one Fortran list-directed
``read(*,*)`` per line: the values first, then free text that the read
ignores. Which question comes next depends on earlier answers (a kernel
choice is always followed by the algorithm, a Verlet algorithm adds its
``ndt_VerletPerform`` line, a gate adds five lines, and so on), so the file
can only be understood by walking the generator's prompt sequence. This
module does that walk, branch by branch, and returns a :class:`SphysicsCase`
holding every answer and the line it came from.

Fortran list-directed input rules mirrored here:

* values are separated by commas and/or blanks (tabs count as blanks);
* a read of ``n`` values takes the first ``n`` values and skips the rest of
  the line, which is where the comments live;
* blank lines before the values are skipped (Fortran moves to the next
  record when a record holds no value);
* ``r*c`` repeats the value ``c`` ``r`` times;
* a real may be written ``1``, ``1.``, ``.5``, ``1e-3``, ``1d-3`` or ``1.0+5``;
  an integer must be written without a decimal point.

Departures, chosen to turn silent misreads into clear errors: a line that
ends before all its values were found raises :class:`CaseFileError` (Fortran
would take the missing values from the next line, which shifts every later
answer); so does a line with more comma-separated numbers than the read
wants, empty values (``1,,2``, also after the last value read) and a ``/``
terminator. Choices are checked against what the original accepts (kernel 1,
2, 3 or 5, ...) and so are the combinations that make the original stop
(Riemann solver with artificial viscosity, ...).

Numbers must be ones the original can hold: a real beyond the double range
(``1e999``), or beyond the single precision (about 3.4e38) for the many
answers the original reads into ``REAL`` variables, is refused, and so is
an integer outside the 32-bit ``INTEGER`` range. Answers with a physical
range (spacings, lengths, periods, slopes, the smoothing-length
coefficient, ...) are checked against it, as the original holds them (a
positive ``REAL`` that rounds to 0 in single precision is not positive).

Lines end at LF (a CR before it is dropped), as the original's Fortran
reads them: a lone CR, a form feed or a NEL (byte 0x85) inside a comment
does not start a new answer. A case file must be a regular file of at most
:data:`MAX_CASE_FILE_BYTES` without NUL bytes.
"""

from __future__ import annotations

import math
import os
import re
import stat
import struct
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any, Iterator, Literal

__all__ = [
    "CaseFileError",
    "UnsupportedFeature",
    "SphysicsCase",
    "Wall",
    "RectangularObstacle",
    "TrapezoidObstacle",
    "WaveFrequency",
    "Wavemaker",
    "Gate",
    "SlidingWedge",
    "FloatingBody",
    "FillRegion",
    "SetParticle",
    "Drop",
    "SolitaryWave",
    "read_case_file",
    "parse_case_text",
    "read_text_file",
    "MAX_CASE_FILE_BYTES",
]


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------


class CaseFileError(ValueError):
    """A case file that the original generator could not (or should not) run.

    The message starts with ``<file name>:<line>:`` when the line is known.

    Attributes
    ----------
    path : str or None
        The case file as given.
    line : int or None
        1-based line number of the offending answer.
    reason : str
        The message without the location prefix.
    """

    def __init__(self, reason: str, path: str | Path | None = None,
                 line: int | None = None) -> None:
        self.path = None if path is None else str(path)
        self.line = line
        self.reason = reason
        super().__init__(f"{_location(path, line)}{reason}")


class UnsupportedFeature(CaseFileError):
    """An option that the case file asks for and this project does not build yet.

    Attributes
    ----------
    feature : str
        Short name of the feature (``"BEACH geometry"``, ``"gate"``, ...).
    detail : str
        Optional explanation, shown in brackets after the feature.
    """

    def __init__(self, feature: str, path: str | Path | None = None,
                 line: int | None = None, detail: str = "") -> None:
        self.feature = feature
        self.detail = detail
        reason = f"{feature} is not supported yet"
        if detail:
            reason += f" ({detail})"
        super().__init__(reason, path, line)


def _location(path: str | Path | None, line: int | None) -> str:
    if path is None:
        return "" if line is None else f"line {line}: "
    # the path as the user gave it: a file of that name may be in many folders
    name = str(path)
    return f"{name}: " if line is None else f"{name}:{line}: "


# --------------------------------------------------------------------------
# The answers
# --------------------------------------------------------------------------


@dataclass(kw_only=True)
class _Answers:
    """Base of every group of answers.

    ``lines`` maps a field name to the 1-based line it was read from and
    ``texts`` maps it to the value as written (after Fortran number
    normalisation, e.g. ``1d-3`` -> ``1e-3``); the generator uses the text
    to round exactly like the original's ``REAL(4)`` reads. Answers that only
    end a loop ("add another gate? 0") are recorded in ``lines`` under
    ``<loop>_end``.
    """

    lines: dict[str, int] = field(default_factory=dict, repr=False, compare=False)
    texts: dict[str, str] = field(default_factory=dict, repr=False, compare=False)

    def line_of(self, name: str) -> int | None:
        """Line number the answer ``name`` came from (``None`` if not read)."""
        return self.lines.get(name)


@dataclass(kw_only=True)
class Wall(_Answers):
    """Vertical wall inside a BOX (``subroutine wall``).

    x_wall : ``Xwall``, its x position; z_wall : ``Zwall``, its top.
    """

    x_wall: float
    z_wall: float


@dataclass(kw_only=True)
class RectangularObstacle(_Answers):
    """Rectangular obstacle (``subroutine obstacle``, i_obstacleShape = 1).

    kind : ``iopt_kind``, 1 solid, 2 with solid walls only.
    ndens : ``ndens``, particle density factor (spacing dx/ndens).
    x_min, x_max, z_min, z_max : ``XXmin, XXmax, ZZmin, ZZmax``.
    slope_deg : ``slope``, inclination of its sides in degrees.
    """

    kind: int
    ndens: int
    x_min: float
    x_max: float
    z_min: float
    z_max: float
    slope_deg: float


@dataclass(kw_only=True)
class TrapezoidObstacle(_Answers):
    """Trapezoid obstacle (``subroutine trapezoid``, i_obstacleShape = 2).

    corners : ``(x_trapezoid(i), z_trapezoid(i))`` for i = 1..4: start, start
    of top, end of top, end.
    """

    corners: list[tuple[float, float]]


@dataclass(kw_only=True)
class WaveFrequency(_Answers):
    """One frequency component of a wavemaker.

    stroke : ``stroke`` (paddle types 2 and 3), None for a piston.
    amplitude : ``A_wavemaker(n)`` (paddle type 1), None otherwise.
    period, phase, t_initial : ``Period(n), Phase(n), twinitial(n)``.
    """

    stroke: float | None
    amplitude: float | None
    period: float
    phase: float
    t_initial: float


@dataclass(kw_only=True)
class Wavemaker(_Answers):
    """Wavemaker paddle (``subroutine wavemaker``).

    paddle_type : ``i_paddleType``, 1 piston, 2 piston-flap, 3 piston with
    prescribed motion. x_paddle_centre : ``X_PaddleCentre``.
    paddle_swl : ``paddle_SWL`` (types 2, 3). flap_length : ``flap_length``
    (type 2). paddle_file : ``paddle_fileName`` (type 3).
    z_min, z_max : ``ZZmin, ZZmax``. t_wavemaker : ``twavemaker``.
    frequencies : the ``Nfreq`` components.
    """

    paddle_type: int
    x_paddle_centre: float
    paddle_swl: float | None = None
    flap_length: float | None = None
    paddle_file: str | None = None
    z_min: float
    z_max: float
    t_wavemaker: float
    frequencies: list[WaveFrequency]


@dataclass(kw_only=True)
class Gate(_Answers):
    """Moving gate (``subroutine gate``).

    x_gate : ``Xwall``. z_min, z_max : ``ZZmin, ZZmax``.
    vx, vz : ``VXgate, VZgate``. t_gate : ``tgate``, start of its motion.
    """

    x_gate: float
    z_min: float
    z_max: float
    vx: float
    vz: float
    t_gate: float


@dataclass(kw_only=True)
class SlidingWedge(_Answers):
    """Raichlen sliding wedge on a BEACH (``RaichlenWedge_Particles``).

    top_above_swl : ``bigDelta``. specific_weight : ``specificWeight``.
    length, height, width : ``block_length, block_height, block_width``.
    dx_wedge, dz_wedge : ``dxW, dzW`` (repulsive boundaries only).
    """

    top_above_swl: float
    specific_weight: float
    length: float
    height: float
    width: float
    dx_wedge: float | None = None
    dz_wedge: float | None = None


@dataclass(kw_only=True)
class FloatingBody(_Answers):
    """Floating body (``FloatingSquare_Particles`` / ``Antifer_Particles``).

    body_type : ``iopt_FloatingObject_temp``, 1 square, 2 Antifer.
    x_size, z_size : ``XcylinderDimension, ZcylinderDimension`` (square).
    antifer_bottom, antifer_top, antifer_height : Antifer dimensions.
    specific_weight : ``FB_specificWeight``.
    x_bottom_left, z_bottom_left : ``x_BottomLeft, z_BottomLeft``.
    x_cog_shift, z_cog_shift : ``xdiff_CofG, zdiff_CofG``.
    u, w : ``bigU, bigW``. angle_deg, omega : ``body_Angle`` (degrees),
    ``bigOmega``. friction : ``friction_coeff``.
    """

    body_type: int
    x_size: float | None = None
    z_size: float | None = None
    antifer_bottom: float | None = None
    antifer_top: float | None = None
    antifer_height: float | None = None
    specific_weight: float
    x_bottom_left: float
    z_bottom_left: float
    x_cog_shift: float
    z_cog_shift: float
    u: float
    w: float
    angle_deg: float
    omega: float
    friction: float


@dataclass(kw_only=True)
class FillRegion(_Answers):
    """Rectangle filled with fluid (``subroutine fill_part``).

    region : ``"box"`` (BOX, "Cube containing particles" loop), ``"flat"`` or
    ``"inclined"`` (BEACH, ``i_water`` and ``i_water2``).
    x_min, x_max, z_min, z_max : ``XXmin, XXmax, ZZmin, ZZmax`` as read.
    """

    region: Literal["box", "flat", "inclined"]
    x_min: float
    x_max: float
    z_min: float
    z_max: float


@dataclass(kw_only=True)
class SetParticle(_Answers):
    """One particle of initial condition 1 (``subroutine set``): ``xp, zp, up, wp``."""

    x: float
    z: float
    u: float
    w: float


@dataclass(kw_only=True)
class Drop(_Answers):
    """Round drop, initial condition 3 (``subroutine drop``).

    x_centre, z_centre : ``Xcen, Zcen``. radius : ``Radius``.
    u, w : ``uveloc, wveloc``.
    """

    x_centre: float
    z_centre: float
    radius: float
    u: float
    w: float


@dataclass(kw_only=True)
class SolitaryWave(_Answers):
    """Solitary wave on a BEACH (``subroutine wave``).

    x_min, x_max : ``XXmin, XXmax``. y_min, y_max : ``YYmin, YYmax`` (read
    without a prompt). z_min : ``ZZmin``. depth : ``D``. amplitude : ``A``.
    x0 : ``x0``, crest position.
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    z_min: float
    depth: float
    amplitude: float
    x0: float


@dataclass(kw_only=True)
class SphysicsCase(_Answers):
    """Every answer of an SPHysics2D case file, named after its meaning.

    The original variable of each field is given in brackets. Fields of
    branches not taken are ``None`` (scalars) or empty (lists).

    Attributes
    ----------
    source : Path
        The case file.
    restart_run : int
        [i_restartRun] 0 new run, 1 restart, 2 new with checkpointing,
        3 restart with checkpointing.
    kernel : int
        [i_kernel] 1 Gaussian, 2 quadratic, 3 cubic spline, 5 Wendland.
    algorithm : int
        [i_algorithm] 1 predictor-corrector, 2 Verlet, 3 symplectic, 4 Beeman.
    ndt_verlet_perform : int
        [ndt_VerletPerform] read for Verlet only, else 0.
    density_filter : int
        [i_densityFilter] 0 none, 1 Shepard, 2 MLS.
    ndt_filter_perform : int
        [ndt_FilterPerform] read when a filter is used, else 0.
    kernel_correction : int
        [i_kernelcorrection] 0 none, 1 kernel, 2 gradient kernel correction.
    viscosity : int
        [i_viscos] 1 artificial, 2 laminar, 3 laminar + SPS.
    viscosity_value : float
        [viscos_val] alpha (artificial) or kinematic viscosity nu.
    vorticity : int
        [i_vort] 1 prints vorticity.
    eos : int
        [i_EoS] 1 Tait, 2 ideal gas, 3 Morris.
    h_swl : float
        [h_SWL] maximum depth, used for B.
    sound_speed_coef : float or None
        [coef] read for EoS 1 and 3.
    te0 : float or None
        [TE0] initial thermal energy, read for EoS 2.
    boundary : int
        [iBC] 1 repulsive (Monaghan & Kos), 2 dynamic (Dalrymple & Knio).
    wall_viscosity : float or None
        [visc_wall] read for iBC = 1.
    ndt_dbc_perform : int or None
        [ndt_DBCPerform] as read for iBC = 2 (the generator turns 0 into 1).
    geometry : int
        [i_geometry] 1 BOX, 2 BEACH, 3 external geometry (INI_POS_VEL).
    lattice : int or None
        [lattice] 1 SC, 2 BCC (not read for geometry 3).
    box_lx, box_lz : float or None
        [vlx, vlz] domain size.
    dx, dz : float or None
        [dx, dz] particle spacing.
    flat_length : float or None
        [vlx1] BEACH: length of the flat bed.
    slope_deg : float or None
        [beta_deg] BOX: floor inclination; BEACH: beach slope.
    periodic : tuple of 3 int or None
        [i_periodicOBs(1:3)] periodicity in X, Y, Z.
    wavemaker_replaces_left_wall : int or None
        [iopt_wavemaker] BEACH only: 1 adds wavemakers instead of a left wall.
    walls, obstacles, wavemakers, gates, floating_bodies : lists
        The elements added, in the order read.
    sliding_wedge : SlidingWedge or None
        [iopt_RaichlenWedge] BEACH only.
    initial_condition : int or None
        [initial] BOX: 1 particle set, 2 fill regions, 3 drop.
    correct_boundary_pressure : int or None
        [i_correct_pb] BOX with initial condition 2.
    fill_regions : list of FillRegion
        BOX fill loop or BEACH flat / inclined water.
    flat_water, inclined_water : int or None
        [i_water, i_water2] BEACH answers.
    set_particles : list of SetParticle
        Initial condition 1.
    drop : Drop or None
        Initial condition 3.
    add_solitary_wave : int or None
        [i_wave] BEACH answer; solitary_wave holds its data.
    tmax, out : float
        [tmax, out] run length and output interval.
    trec_ini : float
        [trec_ini] first output time.
    dtrec_det, t_sta_det, t_end_det : float
        [dtrec_det, t_sta_det, t_end_det] detailed recording.
    dt : float
        [dt] initial time step.
    variable_dt : int
        [ivar_dt] 1 variable time step.
    cfl_number : float
        [CFL_number].
    h_coefficient : float
        [coefficient] h = coefficient * sqrt(dx**2 + dz**2).
    riemann_solver : int
        [iRiemannSolver] 0 none, 1 Vila (conservative), 2 Parshikov.
    tvd : int
        [iTVD] read with a Riemann solver, else 0.
    beta_lim : float
        [beta_lim] read with a Riemann solver, else 0.
    compiler : int
        [i_compile_opt] 1 gfortran, 2 ifort, 3 Windows ifort, 4 FTN95.
    xz_precision : int
        [i_Precision] 1 single, 2 double precision positions.
    """

    source: Path
    restart_run: int = 0
    kernel: int = 0
    algorithm: int = 0
    ndt_verlet_perform: int = 0
    density_filter: int = 0
    ndt_filter_perform: int = 0
    kernel_correction: int = 0
    viscosity: int = 0
    viscosity_value: float = 0.0
    vorticity: int = 0
    eos: int = 0
    h_swl: float = 0.0
    sound_speed_coef: float | None = None
    te0: float | None = None
    boundary: int = 0
    wall_viscosity: float | None = None
    ndt_dbc_perform: int | None = None
    geometry: int = 0
    lattice: int | None = None
    box_lx: float | None = None
    box_lz: float | None = None
    dx: float | None = None
    dz: float | None = None
    flat_length: float | None = None
    slope_deg: float | None = None
    periodic: tuple[int, int, int] | None = None
    wavemaker_replaces_left_wall: int | None = None
    walls: list[Wall] = field(default_factory=list)
    obstacles: list[RectangularObstacle | TrapezoidObstacle] = field(default_factory=list)
    wavemakers: list[Wavemaker] = field(default_factory=list)
    gates: list[Gate] = field(default_factory=list)
    sliding_wedge: SlidingWedge | None = None
    floating_bodies: list[FloatingBody] = field(default_factory=list)
    initial_condition: int | None = None
    correct_boundary_pressure: int | None = None
    fill_regions: list[FillRegion] = field(default_factory=list)
    flat_water: int | None = None
    inclined_water: int | None = None
    set_particles: list[SetParticle] = field(default_factory=list)
    drop: Drop | None = None
    add_solitary_wave: int | None = None
    solitary_wave: SolitaryWave | None = None
    tmax: float = 0.0
    out: float = 0.0
    trec_ini: float = 0.0
    dtrec_det: float = 0.0
    t_sta_det: float = 0.0
    t_end_det: float = 0.0
    dt: float = 0.0
    variable_dt: int = 0
    cfl_number: float = 0.0
    h_coefficient: float = 0.0
    riemann_solver: int = 0
    tvd: int = 0
    beta_lim: float = 0.0
    compiler: int = 0
    xz_precision: int = 0

    def where(self, name: str, element: _Answers | None = None) -> str:
        """``"<file>:<line>"`` of an answer, for messages.

        Parameters
        ----------
        name : str
            Field name in this case or in ``element``.
        element : optional
            A sub-group (a Gate, a FillRegion, ...) holding the field.
        """
        holder = self if element is None else element
        line = holder.lines.get(name)
        return f"{self.source}:{line}" if line else str(self.source)


# --------------------------------------------------------------------------
# Fortran list-directed tokens
# --------------------------------------------------------------------------

Kind = Literal["int", "real", "str"]

_INT_RE = re.compile(r"[+-]?\d+\Z")
_REAL_RE = re.compile(
    r"(?P<mant>[+-]?(?:\d+\.?\d*|\.\d+))"
    r"(?:(?P<letter>[eEdDqQ])(?P<exp1>[+-]?\d+)|(?P<exp2>[+-]\d+))?\Z")
_REPEAT_RE = re.compile(r"(\d+)\*(.*)\Z", re.S)

#: Variables the original declares DOUBLE PRECISION (``precision_xz.gen2D``
#: and a few locals); every other real answer goes into a default ``REAL``.
_DOUBLE_VARIABLES = frozenset({
    "dx", "dz", "XXmin", "XXmax", "YYmin", "YYmax", "ZZmin", "ZZmax",
    "Xwall", "Zwall", "dxW", "dzW", "xp", "zp", "Xcen", "Zcen", "Radius"})

# Exact bounds of single-precision rounding (nearest, ties to even): from
# the midpoint between the largest float32 and 2**128 on a value becomes
# inf; up to half the smallest subnormal it becomes 0.
_REAL4_OVERFLOW = Fraction(2**128 - 2**103)
_REAL4_ZERO = Fraction(1, 2**150)
_INT32_MIN, _INT32_MAX = -2**31, 2**31 - 1

#: Longest number accepted: far beyond any digits a case file needs, and
#: short enough for exact decimal arithmetic on it (Python's int() refuses
#: more than 4300 digits).
_MAX_NUMBER_CHARS = 1000


def _real4_overflows(text: str, value: float) -> bool:
    """Whether the decimal ``text`` (float64 ``value``) is inf in float32."""
    return abs(value) >= 3.4e38 and abs(Fraction(text)) >= _REAL4_OVERFLOW


def _as_real4(value: float) -> float:
    """``value`` (within the float32 range) rounded to float32."""
    return struct.unpack("f", struct.pack("f", value))[0]


def _real4_is_zero(text: str, value: float) -> bool:
    """Whether the decimal ``text`` (float64 ``value``) rounds to 0 in float32."""
    return value == 0 or (abs(value) < 1e-44 and abs(Fraction(text)) <= _REAL4_ZERO)


def _normalise_real(token: str) -> str | None:
    """Fortran real text -> Python float text, or None if not a real."""
    m = _REAL_RE.match(token)
    if m is None:
        return None
    exponent = m.group("exp1") or m.group("exp2")
    mantissa = m.group("mant")
    return mantissa if exponent is None else f"{mantissa}e{exponent}"


def _is_number(token: str) -> bool:
    rep = _REPEAT_RE.match(token)
    if rep:
        token = rep.group(2)
    return _normalise_real(token) is not None


def _split_record(text: str) -> Iterator[tuple[str, str]]:
    """Yield ``(token, separator_before)`` pairs of a list-directed record.

    ``separator_before`` is ``","`` if a comma preceded the token (since the
    previous token), else ``" "``. An empty token with separator ``","``
    marks a null value; the token ``"/"`` marks a slash terminator.
    """
    i, n = 0, len(text)
    comma_seen = False
    previous_was_value = False
    while i < n:
        ch = text[i]
        if ch in " \t\r\f\v":
            i += 1
            continue
        if ch == ",":
            if comma_seen or not previous_was_value:
                yield "", ","  # null value: nothing between two separators
            comma_seen = True
            previous_was_value = False
            i += 1
            continue
        if ch == "/":
            yield "/", ("," if comma_seen else " ")
            return
        if ch in "'\"":
            end = text.find(ch, i + 1)
            end = n if end < 0 else end
            token = text[i + 1:end]
            i = end + 1
        else:
            j = i
            while j < n and text[j] not in " \t\r\f\v,/":
                j += 1
            token = text[i:j]
            i = j
        yield token, ("," if comma_seen else " ")
        comma_seen = False
        previous_was_value = True


def _split_lines(text: str) -> list[str]:
    """Records as the original's Fortran reads them: ended by LF, one CR
    before it dropped (str.splitlines would also end a record at a lone CR,
    a form feed, NEL or a Unicode line separator inside a comment)."""
    records = text.split("\n")
    if records[-1] == "":
        records.pop()
    return [r[:-1] if r.endswith("\r") else r for r in records]


class _LineReader:
    """Hands out one answer line per Fortran ``read(*,*)``."""

    def __init__(self, text: str, path: Path) -> None:
        self.path = path
        self.records = _split_lines(text)
        self.next_index = 0

    def error(self, reason: str, line: int | None) -> CaseFileError:
        return CaseFileError(reason, self.path, line)

    def read(self, spec: list[tuple[str, Kind]], what: str
             ) -> tuple[list[Any], list[str], int]:
        """Read one answer line holding ``len(spec)`` values.

        Parameters
        ----------
        spec : list of (original name, kind)
            One entry per value; kind is ``"int"``, ``"real"`` or ``"str"``.
        what : str
            What the line answers, for messages.

        Returns
        -------
        values, texts, line
        """
        names = ", ".join(name for name, _ in spec)
        count = len(spec)
        expected = (f"{count} value{'s' if count > 1 else ''} ({names}: {what})")
        # Fortran skips records that hold no value at all.
        while (self.next_index < len(self.records)
               and not self.records[self.next_index].strip(" \t\r\f\v")):
            self.next_index += 1
        if self.next_index >= len(self.records):
            raise self.error(f"unexpected end of file; expected a line with {expected}",
                             len(self.records) + 1 if self.records else 1)
        line_no = self.next_index + 1
        record = self.records[self.next_index]
        self.next_index += 1

        tokens: list[str] = []
        tokens_iter = _split_record(record)
        for token, sep in tokens_iter:
            if len(tokens) >= count:
                # The read is complete; Fortran ignores the rest of the line,
                # but another comma-separated number (or an empty value
                # between commas, as in 1,,2) means a wrong count.
                if sep == "," and (token == "" or _is_number(token)):
                    raise self.error(
                        f"expected {expected}, but the line holds more values"
                        f"{' (an empty one between commas)' if token == '' else ''}"
                        f": {record.strip()!r}", line_no)
                break
            if token == "/":
                raise self.error(
                    f"'/' ends the values early; expected {expected}", line_no)
            if token == "" and sep == ",":
                raise self.error(
                    f"empty value between commas; expected {expected}", line_no)
            rep = _REPEAT_RE.match(token) if spec[len(tokens)][1] != "str" else None
            if rep:
                repeat, value = int(rep.group(1)), rep.group(2)
                if repeat < 1 or value == "":
                    raise self.error(f"bad repeat count {token!r}; expected {expected}",
                                     line_no)
                tokens.extend([value] * repeat)
            else:
                tokens.append(token)
        if len(tokens) < count:
            found = ", ".join(repr(t) for t in tokens) or "nothing"
            raise self.error(
                f"expected {expected}, found {len(tokens)} ({found}); "
                "the original generator would take the missing values from the "
                "next line and misread every later answer", line_no)
        if len(tokens) > count:  # a repeat count overshooting the read
            raise self.error(f"expected {expected}, but the line holds more values",
                             line_no)

        values: list[Any] = []
        texts: list[str] = []
        for (name, kind), token in zip(spec, tokens):
            if kind != "str" and len(token) > _MAX_NUMBER_CHARS:
                raise self.error(
                    f"{name} ({what}) must be a number of at most "
                    f"{_MAX_NUMBER_CHARS} characters; got {token[:40]!r}... "
                    f"({len(token)} characters)", line_no)
            if kind == "int":
                if not _INT_RE.match(token):
                    hint = ("a number without a decimal point"
                            if _normalise_real(token) is not None else "a number")
                    raise self.error(
                        f"{name} ({what}) must be an integer; got {token!r} "
                        f"(expected {hint})", line_no)
                value = int(token)
                if not _INT32_MIN <= value <= _INT32_MAX:
                    raise self.error(
                        f"{name} ({what}) = {token!r} does not fit the original's "
                        f"INTEGER (32 bits, at most {_INT32_MAX})", line_no)
                values.append(value)
                texts.append(token.lstrip("+"))
            elif kind == "real":
                norm = _normalise_real(token)
                if norm is None:
                    raise self.error(
                        f"{name} ({what}) must be a number; got {token!r}", line_no)
                value = float(norm)
                if not math.isfinite(value):
                    raise self.error(
                        f"{name} ({what}) = {token!r} overflows: it is beyond the "
                        "largest double-precision number (about 1.8e308)", line_no)
                if name not in _DOUBLE_VARIABLES and _real4_overflows(norm, value):
                    raise self.error(
                        f"{name} ({what}) = {token!r} overflows the single precision "
                        "(REAL, at most about 3.4e38) the original reads it into",
                        line_no)
                values.append(value)
                texts.append(norm)
            else:
                if len(token) > 40:
                    raise self.error(
                        f"{name} ({what}) is longer than the 40 characters the "
                        f"original keeps; got {token!r}", line_no)
                values.append(token)
                texts.append(token)
        return values, texts, line_no


# --------------------------------------------------------------------------
# The prompt sequence
# --------------------------------------------------------------------------

_RESTART = {0: "new run", 1: "restart", 2: "new run with checkpointing",
            3: "restart with checkpointing"}
_KERNELS = {1: "Gaussian", 2: "quadratic", 3: "cubic spline", 5: "Wendland"}
_ALGORITHMS = {1: "predictor-corrector", 2: "Verlet", 3: "symplectic", 4: "Beeman"}
_FILTERS = {0: "none", 1: "Shepard", 2: "MLS"}
_CORRECTIONS = {0: "none", 1: "kernel correction", 2: "gradient kernel correction"}
_VISCOSITIES = {1: "artificial", 2: "laminar", 3: "laminar + SPS"}
_EOS = {1: "Tait", 2: "ideal gas", 3: "Morris"}
_BOUNDARIES = {1: "repulsive, Monaghan & Kos", 2: "dynamic, Dalrymple & Knio"}
_GEOMETRIES = {1: "BOX", 2: "BEACH", 3: "external geometry"}
_LATTICES = {1: "SC", 2: "BCC"}
_NO_YES = {0: "no", 1: "yes"}
_OBSTACLE_SHAPES = {1: "rectangular", 2: "trapezoid"}
_OBSTACLE_KINDS = {1: "solid", 2: "with solid walls"}
_PADDLES = {1: "piston", 2: "piston-flap", 3: "piston with prescribed motion"}
_BODIES = {1: "square", 2: "Antifer"}
_INITIAL = {1: "set of particles", 2: "fill square regions", 3: "round drop"}
_RIEMANN = {0: "none", 1: "conservative, Vila", 2: "non-conservative, Parshikov"}
_COMPILERS = {1: "gfortran", 2: "ifort", 3: "Windows ifort", 4: "Silverfrost FTN95"}
_PRECISIONS = {1: "single", 2: "double"}

# Array sizes of common.gen2D that the original silently overruns.
_MAX_TRAPEZOIDS = 2
_MAX_FLOATING_BODIES = 40
_MAX_FREQUENCIES = 100


class _CaseParser:
    """Walks the SPHYSICSgen_2D prompt sequence over a case file."""

    def __init__(self, text: str, path: Path) -> None:
        self.reader = _LineReader(text, path)
        self.path = path
        # (id of holder, attribute) of the answers read into a REAL
        self._single: set[tuple[int, str]] = set()

    # -- primitive reads ---------------------------------------------------

    def _read(self, holder: _Answers, fields: list[tuple[str, str, Kind]],
              what: str) -> list[Any]:
        """Read one line into ``holder``; fields are (attribute, original, kind)."""
        values, texts, line = self.reader.read(
            [(orig, kind) for _, orig, kind in fields], what)
        for (attr, orig, kind), value, text in zip(fields, values, texts):
            holder.lines[attr] = line
            holder.texts[attr] = text
            if kind == "real" and orig not in _DOUBLE_VARIABLES:
                self._single.add((id(holder), attr))
        return values

    def _one(self, holder: _Answers, attr: str, orig: str, kind: Kind,
             what: str) -> Any:
        return self._read(holder, [(attr, orig, kind)], what)[0]

    def _choice(self, holder: _Answers, attr: str, orig: str, what: str,
                allowed: dict[int, str]) -> int:
        value = self._one(holder, attr, orig, "int", what)
        if value not in allowed:
            options = [f"{k} ({v})" for k, v in allowed.items()]
            expectation = (" or ".join(options) if len(options) == 2
                           else "one of " + ", ".join(options))
            raise self.reader.error(
                f"{what} must be {expectation}; got {holder.texts[attr]!r}",
                holder.lines[attr])
        return value

    def _flag(self, holder: _Answers, attr: str, orig: str, what: str) -> int:
        return self._choice(holder, attr, orig, what, _NO_YES)

    def _check(self, ok: bool, holder: _Answers, attr: str, what: str,
               expectation: str, note: str = "") -> None:
        if not ok:
            raise self.reader.error(
                f"{what} must be {expectation}; got {holder.texts[attr]!r}{note}",
                holder.lines[attr])

    def _positive(self, holder: _Answers, attr: str, what: str) -> None:
        value = getattr(holder, attr)
        if (value > 0 and (id(holder), attr) in self._single
                and _real4_is_zero(holder.texts[attr], value)):
            # the original holds it as 0 and divides by it
            self._check(False, holder, attr, what, "positive",
                        " (0 in the single precision the original reads it into)")
        self._check(value > 0, holder, attr, what, "positive")

    def _non_negative(self, holder: _Answers, attr: str, what: str) -> None:
        self._check(getattr(holder, attr) >= 0, holder, attr, what, "zero or positive")

    def _pair(self, holder: _Answers, attrs: tuple[str, str], origs: tuple[str, str],
              what: str) -> None:
        values = self._read(holder, [(attrs[0], origs[0], "real"),
                                     (attrs[1], origs[1], "real")], what)
        setattr(holder, attrs[0], values[0])
        setattr(holder, attrs[1], values[1])

    def _range(self, holder: _Answers, lo: str, hi: str, what: str) -> None:
        if getattr(holder, lo) > getattr(holder, hi):
            raise self.reader.error(
                f"{what}: minimum {holder.texts[lo]!r} is above maximum "
                f"{holder.texts[hi]!r}", holder.lines[lo])

    # -- the whole file ------------------------------------------------------

    def parse(self) -> SphysicsCase:
        c = SphysicsCase(source=self.path)
        c.restart_run = self._choice(c, "restart_run", "i_restartRun",
                                     "starting option", _RESTART)
        c.kernel = self._choice(c, "kernel", "i_kernel", "kernel", _KERNELS)
        c.algorithm = self._choice(c, "algorithm", "i_algorithm",
                                   "time-stepping algorithm", _ALGORITHMS)
        if c.algorithm == 2:
            c.ndt_verlet_perform = self._one(c, "ndt_verlet_perform",
                                             "ndt_VerletPerform", "int",
                                             "Verlet correction interval")
            self._positive(c, "ndt_verlet_perform", "ndt_VerletPerform")
        c.density_filter = self._choice(c, "density_filter", "i_densityFilter",
                                        "density filter", _FILTERS)
        if c.density_filter > 0:
            c.ndt_filter_perform = self._one(c, "ndt_filter_perform",
                                             "ndt_FilterPerform", "int",
                                             "density filter interval")
            self._positive(c, "ndt_filter_perform", "ndt_FilterPerform")
        c.kernel_correction = self._choice(c, "kernel_correction",
                                           "i_kernelcorrection",
                                           "kernel correction", _CORRECTIONS)
        c.viscosity = self._choice(c, "viscosity", "i_viscos", "viscosity treatment",
                                   _VISCOSITIES)
        c.viscosity_value = self._one(
            c, "viscosity_value", "viscos_val", "real",
            "artificial viscosity alpha" if c.viscosity == 1
            else "laminar viscosity nu")
        self._non_negative(c, "viscosity_value", "viscos_val")
        c.vorticity = self._flag(c, "vorticity", "i_vort", "vorticity printing")
        self._parse_equation_of_state(c)
        self._parse_boundary_type(c)
        c.geometry = self._choice(c, "geometry", "i_geometry", "geometry of the zone",
                                  _GEOMETRIES)
        if c.geometry != 3:
            c.lattice = self._choice(c, "lattice", "lattice",
                                     "fluid particle lattice", _LATTICES)
        if c.geometry == 1:
            self._parse_box(c)
        elif c.geometry == 2:
            self._parse_beach(c)
        # Geometry 3 reads its particles from INI_POS_VEL, not from the case file.
        self._parse_timing(c)
        self._parse_riemann(c)
        c.compiler = self._choice(c, "compiler", "i_compile_opt", "compiler",
                                  _COMPILERS)
        c.xz_precision = self._choice(c, "xz_precision", "i_Precision",
                                      "precision of XZ variables", _PRECISIONS)
        return c

    def _parse_equation_of_state(self, c: SphysicsCase) -> None:
        c.eos = self._one(c, "eos", "i_EoS", "int", "equation of state")
        if c.eos == 4:
            raise self.reader.error(
                "equation of state 4 (incompressible, Poisson) is not available "
                "in SPHysics2D v2.2 (its generator stops); use 1 (Tait), "
                "2 (ideal gas) or 3 (Morris)", c.lines["eos"])
        if c.eos not in _EOS:
            raise self.reader.error(
                "equation of state must be one of 1 (Tait), 2 (ideal gas), "
                f"3 (Morris); got {c.texts['eos']!r}", c.lines["eos"])
        c.h_swl = self._one(c, "h_swl", "h_SWL", "real", "maximum depth h_SWL")
        self._positive(c, "h_swl", "h_SWL")
        if c.eos in (1, 3):
            c.sound_speed_coef = self._one(c, "sound_speed_coef", "coef", "real",
                                           "coefficient of speed of sound")
            self._positive(c, "sound_speed_coef", "coef")
        else:
            c.te0 = self._one(c, "te0", "TE0", "real", "initial thermal energy")

    def _parse_boundary_type(self, c: SphysicsCase) -> None:
        c.boundary = self._choice(c, "boundary", "iBC", "boundary type", _BOUNDARIES)
        if c.boundary == 1:
            c.wall_viscosity = self._one(c, "wall_viscosity", "visc_wall", "real",
                                         "wall viscosity for repulsive boundaries")
            self._non_negative(c, "wall_viscosity", "visc_wall")
        else:
            c.ndt_dbc_perform = self._one(c, "ndt_dbc_perform", "ndt_DBCPerform",
                                          "int", "Hughes & Graham correction interval")
            self._non_negative(c, "ndt_dbc_perform", "ndt_DBCPerform")
            if c.algorithm == 2 and c.ndt_dbc_perform not in (0, 1):
                raise self.reader.error(
                    "the Hughes & Graham correction (ndt_DBCPerform > 1) does not "
                    "work with the Verlet algorithm (the original stops); got "
                    f"{c.texts['ndt_dbc_perform']!r}", c.lines["ndt_dbc_perform"])

    # -- BOX -------------------------------------------------------------------

    def _parse_domain(self, c: SphysicsCase) -> None:
        self._pair(c, ("box_lx", "box_lz"), ("vlx", "vlz"), "box dimensions LX, LZ")
        self._positive(c, "box_lx", "box dimension LX")
        self._positive(c, "box_lz", "box dimension LZ")
        self._pair(c, ("dx", "dz"), ("dx", "dz"), "particle spacing dx, dz")
        self._positive(c, "dx", "spacing dx")
        self._positive(c, "dz", "spacing dz")
        # a spacing beyond the box leaves no particle on its walls
        self._check(c.dx <= c.box_lx, c, "dx", "spacing dx",
                    f"at most the box length LX = {c.texts['box_lx']!r}")
        self._check(c.dz <= c.box_lz, c, "dz", "spacing dz",
                    f"at most the box height LZ = {c.texts['box_lz']!r}")

    def _floor_slope(self, c: SphysicsCase, what: str) -> None:
        # at 90 degrees (in single precision) tan(beta) is huge and of
        # either sign: the floor is a wall
        self._check(abs(_as_real4(c.slope_deg)) < 90, c, "slope_deg", what,
                    "between -90 and 90 degrees (exclusive)")

    def _parse_periodic(self, c: SphysicsCase) -> None:
        values = self._read(c, [("periodic", "i_periodicOBs(1)", "int"),
                                ("periodic_y", "i_periodicOBs(2)", "int"),
                                ("periodic_z", "i_periodicOBs(3)", "int")],
                            "periodic boundaries in X, Y, Z")
        line = c.lines["periodic"]
        for axis, value in zip("XYZ", values):
            if value not in (0, 1):
                raise self.reader.error(
                    f"periodicity in {axis} must be 0 (no) or 1 (yes); got '{value}'",
                    line)
        c.periodic = (values[0], values[1], values[2])
        c.texts["periodic"] = ",".join(str(v) for v in values)
        del c.lines["periodic_y"], c.lines["periodic_z"]
        del c.texts["periodic_y"], c.texts["periodic_z"]

    def _parse_box(self, c: SphysicsCase) -> None:
        self._parse_domain(c)
        c.slope_deg = self._one(c, "slope_deg", "beta_deg", "real",
                                "inclination of the floor in X (beta)")
        self._floor_slope(c, "inclination of the floor beta")
        self._parse_periodic(c)
        while self._flag(c, "walls_end" if c.walls else "add_wall", "iopt_addwall",
                         "add a wall inside the box") == 1:
            c.walls.append(self._parse_wall())
        self._parse_obstacles(c)
        while self._flag(c, "wavemakers_end" if c.wavemakers else "add_wavemaker",
                         "iopt_wavemaker", "add a wavemaker inside the box") == 1:
            c.wavemakers.append(self._parse_wavemaker())
        self._parse_gates(c)
        self._parse_floating_bodies(c)
        c.initial_condition = self._choice(c, "initial_condition", "initial",
                                           "initial condition", _INITIAL)
        if c.initial_condition == 1:
            count = self._one(c, "set_particle_count", "number", "int",
                              "number of particles")
            # a count, not a field of the case: checked here
            self._check(count >= 0, c, "set_particle_count", "number of particles",
                        "zero or positive")
            for _ in range(count):
                c.set_particles.append(self._parse_set_particle())
        elif c.initial_condition == 2:
            c.correct_boundary_pressure = self._flag(
                c, "correct_boundary_pressure", "i_correct_pb",
                "correct pressure at boundaries")
            while True:
                c.fill_regions.append(self._parse_fill_region("box"))
                if self._flag(c, "fill_regions_end", "iopt_fill_part",
                              "fill a new region") != 1:
                    break
        else:
            c.drop = self._parse_drop()

    def _parse_wall(self) -> Wall:
        w = Wall(x_wall=0.0, z_wall=0.0)
        w.x_wall = self._one(w, "x_wall", "Xwall", "real", "wall position in X")
        w.z_wall = self._one(w, "z_wall", "Zwall", "real", "wall height")
        return w

    def _parse_obstacles(self, c: SphysicsCase) -> None:
        n_trapezoids = 0
        while self._flag(c, "obstacles_end" if c.obstacles else "add_obstacle",
                         "iopt_obst", "add an obstacle") == 1:
            shape_holder = _Answers()
            shape = self._choice(shape_holder, "shape", "i_obstacleShape",
                                 "obstacle shape", _OBSTACLE_SHAPES)
            if shape == 1:
                o = RectangularObstacle(kind=0, ndens=0, x_min=0.0, x_max=0.0,
                                        z_min=0.0, z_max=0.0, slope_deg=0.0)
                o.kind = self._choice(o, "kind", "iopt_kind", "kind of obstacle",
                                      _OBSTACLE_KINDS)
                if c.boundary == 1 and o.kind == 1:
                    raise self.reader.error(
                        "a solid obstacle (kind 1) is invalid with repulsive "
                        "boundaries (the original stops); use 2 (with solid walls)",
                        o.lines["kind"])
                o.ndens = self._one(o, "ndens", "ndens", "int",
                                    "density of points ndens")
                self._positive(o, "ndens", "ndens")
                self._pair(o, ("x_min", "x_max"), ("XXmin", "XXmax"),
                           "obstacle XMin, XMax")
                self._range(o, "x_min", "x_max", "obstacle X range")
                self._pair(o, ("z_min", "z_max"), ("ZZmin", "ZZmax"),
                           "obstacle ZMin, ZMax")
                self._range(o, "z_min", "z_max", "obstacle Z range")
                o.slope_deg = self._one(o, "slope_deg", "slope", "real",
                                        "obstacle slope in X (degrees)")
                # the original places the sides with 1/tan(slope)
                self._check(_as_real4(o.slope_deg) % 180 != 0, o, "slope_deg",
                            "obstacle slope (90 = vertical sides)",
                            "an inclination, not a multiple of 180 degrees "
                            "(horizontal sides: the original divides by "
                            "tan(slope) = 0)")
            else:
                n_trapezoids += 1
                o = TrapezoidObstacle(corners=[])
                if n_trapezoids > _MAX_TRAPEZOIDS:
                    raise self.reader.error(
                        f"at most {_MAX_TRAPEZOIDS} trapezoids fit the original's "
                        "arrays (n_trapezoid_max)", shape_holder.lines["shape"])
                names = ("start", "start of top", "end of top", "end")
                for i, name in enumerate(names, start=1):
                    xz = self._read(o, [(f"x{i}", f"x_trapezoid({i})", "real"),
                                        (f"z{i}", f"z_trapezoid({i})", "real")],
                                    f"(x,z) {name} of trapezoid")
                    o.corners.append((xz[0], xz[1]))
                self._trapezoid_order(o, names)
            o.lines["shape"] = shape_holder.lines["shape"]
            o.texts["shape"] = shape_holder.texts["shape"]
            c.obstacles.append(o)

    def _trapezoid_order(self, o: TrapezoidObstacle, names: tuple[str, ...]) -> None:
        # the slopes of the faces divide by x differences; a face running
        # backwards has no particle
        xs = [_as_real4(x) for x, _ in o.corners]   # REAL in the original
        for i, strict in ((1, True), (2, False), (3, True)):
            if xs[i] > xs[i - 1] or (not strict and xs[i] == xs[i - 1]):
                continue
            relation = "right of" if strict else "at or right of"
            raise self.reader.error(
                f"trapezoid corners: x of the {names[i]} ({o.texts[f'x{i + 1}']!r}) "
                f"must be {relation} x of the {names[i - 1]} "
                f"({o.texts[f'x{i}']!r})", o.lines[f"x{i + 1}"])

    def _parse_wavemaker(self) -> Wavemaker:
        m = Wavemaker(paddle_type=0, x_paddle_centre=0.0, z_min=0.0, z_max=0.0,
                      t_wavemaker=0.0, frequencies=[])
        m.paddle_type = self._choice(m, "paddle_type", "i_paddleType",
                                     "paddle type", _PADDLES)
        m.x_paddle_centre = self._one(m, "x_paddle_centre", "X_PaddleCentre", "real",
                                      "wavemaker centre position in X")
        if m.paddle_type == 2:
            m.paddle_swl = self._one(m, "paddle_swl", "paddle_SWL", "real",
                                     "paddle still water level")
            m.flap_length = self._one(m, "flap_length", "flap_length", "real",
                                      "flap length (pivot depth under the bed)")
            # the flap's motion divides by the pivot's depth below the SWL
            if not _as_real4(m.flap_length) + _as_real4(m.paddle_swl) > 0:
                raise self.reader.error(
                    "flap_length + paddle_SWL (the depth of the flap's pivot "
                    f"below the still water) must be positive; got "
                    f"{m.texts['flap_length']!r} + {m.texts['paddle_swl']!r}",
                    m.lines["flap_length"])
        elif m.paddle_type == 3:
            m.paddle_file = self._one(m, "paddle_file", "paddle_fileName", "str",
                                      "file of the prescribed paddle motion")
            m.paddle_swl = self._one(m, "paddle_swl", "paddle_SWL", "real",
                                     "paddle still water level")
        self._pair(m, ("z_min", "z_max"), ("ZZmin", "ZZmax"), "wavemaker ZMin, ZMax")
        self._range(m, "z_min", "z_max", "wavemaker Z range")
        m.t_wavemaker = self._one(m, "t_wavemaker", "twavemaker", "real",
                                  "start time of the wavemaker")
        n_freq = self._one(m, "n_freq", "Nfreq", "int", "number of frequencies")
        self._check(1 <= n_freq <= _MAX_FREQUENCIES, m, "n_freq",
                    "number of frequencies", f"between 1 and {_MAX_FREQUENCIES}")
        for _ in range(n_freq):
            f = WaveFrequency(stroke=None, amplitude=None, period=0.0, phase=0.0,
                              t_initial=0.0)
            if m.paddle_type == 1:
                f.amplitude = self._one(f, "amplitude", "A_wavemaker", "real",
                                        "wavemaker amplitude")
            else:
                f.stroke = self._one(f, "stroke", "stroke", "real",
                                     "wavemaker stroke = 2*amplitude")
            f.period = self._one(f, "period", "Period", "real", "wave period")
            if m.paddle_type in (1, 2):   # (a prescribed motion has none)
                self._positive(f, "period", "wave period")
            f.phase = self._one(f, "phase", "Phase", "real", "wave phase")
            f.t_initial = self._one(f, "t_initial", "twinitial", "real",
                                    "start time of the frequency")
            m.frequencies.append(f)
        return m

    def _parse_gates(self, c: SphysicsCase) -> None:
        while self._flag(c, "gates_end" if c.gates else "add_gate", "iopt_gate",
                         "add a gate") == 1:
            g = Gate(x_gate=0.0, z_min=0.0, z_max=0.0, vx=0.0, vz=0.0, t_gate=0.0)
            g.x_gate = self._one(g, "x_gate", "Xwall", "real", "gate position in X")
            self._pair(g, ("z_min", "z_max"), ("ZZmin", "ZZmax"),
                       "start and end of the gate in Z")
            self._range(g, "z_min", "z_max", "gate Z range")
            self._pair(g, ("vx", "vz"), ("VXgate", "VZgate"), "gate velocity Vx, Vz")
            g.t_gate = self._one(g, "t_gate", "tgate", "real",
                                 "start time of the gate movement")
            c.gates.append(g)

    def _parse_floating_bodies(self, c: SphysicsCase) -> None:
        while self._flag(c, "floating_bodies_end" if c.floating_bodies
                         else "add_floating_body", "iopt_FloatingBodies",
                         "add a floating body") == 1:
            b = FloatingBody(body_type=0, specific_weight=0.0, x_bottom_left=0.0,
                             z_bottom_left=0.0, x_cog_shift=0.0, z_cog_shift=0.0,
                             u=0.0, w=0.0, angle_deg=0.0, omega=0.0, friction=0.0)
            b.body_type = self._one(b, "body_type", "iopt_FloatingObject_temp", "int",
                                    "type of floating object")
            if b.body_type not in _BODIES:
                note = (" (3, a tetrapod, is not coded in the original)"
                        if b.body_type == 3 else "")
                raise self.reader.error(
                    "type of floating object must be 1 (square) or 2 (Antifer); "
                    f"got {b.texts['body_type']!r}{note}", b.lines["body_type"])
            if len(c.floating_bodies) >= _MAX_FLOATING_BODIES:
                raise self.reader.error(
                    f"at most {_MAX_FLOATING_BODIES} floating bodies fit the "
                    "original's arrays (num_FB_max)", b.lines["body_type"])
            if b.body_type == 1:
                self._pair(b, ("x_size", "z_size"),
                           ("XcylinderDimension", "ZcylinderDimension"),
                           "square cylinder X and Z dimensions")
                self._positive(b, "x_size", "floating body X dimension")
                self._positive(b, "z_size", "floating body Z dimension")
            else:
                values = self._read(b, [("antifer_bottom", "antiferBottom", "real"),
                                        ("antifer_top", "antiferTop", "real"),
                                        ("antifer_height", "antiferHeight", "real")],
                                    "Antifer bottom, top and height lengths")
                b.antifer_bottom, b.antifer_top, b.antifer_height = values
                self._positive(b, "antifer_bottom", "Antifer bottom length")
            b.specific_weight = self._one(b, "specific_weight", "FB_specificWeight",
                                          "real", "specific weight")
            self._positive(b, "specific_weight", "specific weight")
            self._pair(b, ("x_bottom_left", "z_bottom_left"),
                       ("x_BottomLeft", "z_BottomLeft"), "bottom left corner x, z")
            self._pair(b, ("x_cog_shift", "z_cog_shift"), ("xdiff_CofG", "zdiff_CofG"),
                       "shift of the centre of gravity")
            self._pair(b, ("u", "w"), ("bigU", "bigW"), "initial velocity U, W")
            self._pair(b, ("angle_deg", "omega"), ("body_Angle", "bigOmega"),
                       "initial angle (degrees) and rotation rate")
            b.friction = self._one(b, "friction", "friction_coeff", "real",
                                   "coefficient of friction")
            self._non_negative(b, "friction", "coefficient of friction")
            c.floating_bodies.append(b)

    def _parse_fill_region(self, region: Literal["box", "flat", "inclined"]
                           ) -> FillRegion:
        r = FillRegion(region=region, x_min=0.0, x_max=0.0, z_min=0.0, z_max=0.0)
        self._pair(r, ("x_min", "x_max"), ("XXmin", "XXmax"),
                   "cube containing particles XMin, XMax")
        self._range(r, "x_min", "x_max", "fill region X range")
        self._pair(r, ("z_min", "z_max"), ("ZZmin", "ZZmax"),
                   "cube containing particles ZMin, ZMax")
        self._range(r, "z_min", "z_max", "fill region Z range")
        return r

    def _parse_set_particle(self) -> SetParticle:
        s = SetParticle(x=0.0, z=0.0, u=0.0, w=0.0)
        self._pair(s, ("x", "z"), ("xp", "zp"), "particle position X, Z")
        self._pair(s, ("u", "w"), ("up", "wp"), "particle velocity X, Z")
        return s

    def _parse_drop(self) -> Drop:
        d = Drop(x_centre=0.0, z_centre=0.0, radius=0.0, u=0.0, w=0.0)
        self._pair(d, ("x_centre", "z_centre"), ("Xcen", "Zcen"),
                   "centre of the drop Xcen, Zcen")
        d.radius = self._one(d, "radius", "Radius", "real", "drop radius")
        self._positive(d, "radius", "drop radius")
        self._pair(d, ("u", "w"), ("uveloc", "wveloc"), "drop velocity in X, Z")
        return d

    # -- BEACH -------------------------------------------------------------------

    def _parse_beach(self, c: SphysicsCase) -> None:
        self._parse_domain(c)
        c.flat_length = self._one(c, "flat_length", "vlx1", "real",
                                  "length of the flat bed before the beach")
        self._non_negative(c, "flat_length", "flat bed length vlx1")
        # (both REAL) the flat bed ends inside the tank, where the beach starts
        self._check(_as_real4(c.flat_length) <= _as_real4(c.box_lx), c, "flat_length",
                    "flat bed length vlx1", f"at most the length LX = "
                    f"{c.texts['box_lx']!r}")
        c.slope_deg = self._one(c, "slope_deg", "beta_deg", "real",
                                "slope of the beach in degrees (beta)")
        self._floor_slope(c, "slope of the beach beta")
        self._parse_periodic(c)
        assert c.periodic is not None
        if c.periodic[0] == 1 or c.periodic[2] == 1:
            raise self.reader.error(
                "periodic boundaries in X or Z are not available with BEACH "
                f"geometry (the original stops); got {c.texts['periodic']!r}",
                c.lines["periodic"])
        c.wavemaker_replaces_left_wall = self._flag(
            c, "wavemaker_replaces_left_wall", "iopt_wavemaker",
            "wavemaker instead of the left wall")
        self._parse_obstacles(c)
        if c.wavemaker_replaces_left_wall == 1:
            while True:
                c.wavemakers.append(self._parse_wavemaker())
                if self._flag(c, "wavemakers_end", "iopt_wavemaker_temp",
                              "add another wavemaker") != 1:
                    break
        self._parse_gates(c)
        wedge = self._flag(c, "add_sliding_wedge", "iopt_RaichlenWedge",
                           "add a sliding wedge")
        if wedge == 1:
            if c.wavemaker_replaces_left_wall == 1:
                raise self.reader.error(
                    "a sliding wedge cannot be combined with a wavemaker (the "
                    "original stops)", c.lines["add_sliding_wedge"])
            c.sliding_wedge = self._parse_wedge(c)
        self._parse_floating_bodies(c)
        c.flat_water = self._flag(c, "flat_water", "i_water",
                                  "add water in the flat region")
        if c.flat_water == 1:
            c.fill_regions.append(self._parse_fill_region("flat"))
        c.inclined_water = self._flag(c, "inclined_water", "i_water2",
                                      "add water in the inclined region")
        if c.inclined_water == 1:
            c.fill_regions.append(self._parse_fill_region("inclined"))
        c.add_solitary_wave = self._flag(c, "add_solitary_wave", "i_wave",
                                         "add a solitary wave")
        if c.add_solitary_wave == 1:
            c.solitary_wave = self._parse_solitary_wave()

    def _parse_wedge(self, c: SphysicsCase) -> SlidingWedge:
        w = SlidingWedge(top_above_swl=0.0, specific_weight=0.0, length=0.0,
                         height=0.0, width=0.0)
        w.top_above_swl = self._one(w, "top_above_swl", "bigDelta", "real",
                                    "block-top elevation above SWL")
        w.specific_weight = self._one(w, "specific_weight", "specificWeight", "real",
                                      "specific weight of the wedge")
        self._positive(w, "specific_weight", "specific weight of the wedge")
        values = self._read(w, [("length", "block_length", "real"),
                                ("height", "block_height", "real"),
                                ("width", "block_width", "real")],
                            "block length, height, width")
        w.length, w.height, w.width = values
        self._positive(w, "length", "block length")
        self._positive(w, "height", "block height")
        if c.boundary == 1:
            self._pair(w, ("dx_wedge", "dz_wedge"), ("dxW", "dzW"),
                       "wedge discretisation dxW, dzW")
            self._positive(w, "dx_wedge", "wedge spacing dxW")
            self._positive(w, "dz_wedge", "wedge spacing dzW")
        # the wedge is placed along the beach with divisions by tan(beta)
        if not _as_real4(c.slope_deg) > 0:
            raise self.reader.error(
                "a sliding wedge slides down the beach: the slope of the beach "
                f"must be positive; got {c.texts['slope_deg']!r} (the wedge is "
                f"added on line {c.lines['add_sliding_wedge']})", c.lines["slope_deg"])
        return w

    def _parse_solitary_wave(self) -> SolitaryWave:
        s = SolitaryWave(x_min=0.0, x_max=0.0, y_min=0.0, y_max=0.0, z_min=0.0,
                         depth=0.0, amplitude=0.0, x0=0.0)
        self._pair(s, ("x_min", "x_max"), ("XXmin", "XXmax"),
                   "solitary wave XMin, XMax")
        self._pair(s, ("y_min", "y_max"), ("YYmin", "YYmax"),
                   "solitary wave YMin, YMax (read without a prompt)")
        s.z_min = self._one(s, "z_min", "ZZmin", "real", "solitary wave ZMin")
        s.depth = self._one(s, "depth", "D", "real", "solitary wave depth")
        self._positive(s, "depth", "solitary wave depth")
        s.amplitude = self._one(s, "amplitude", "A", "real", "solitary wave amplitude")
        self._positive(s, "amplitude", "solitary wave amplitude")
        s.x0 = self._one(s, "x0", "x0", "real", "solitary wave crest position x0")
        return s

    # -- timing and solver options ------------------------------------------------

    def _parse_timing(self, c: SphysicsCase) -> None:
        self._pair(c, ("tmax", "out"), ("tmax", "out"), "tmax and output interval")
        self._positive(c, "tmax", "tmax")
        self._positive(c, "out", "output interval out")
        c.trec_ini = self._one(c, "trec_ini", "trec_ini", "real",
                               "initial recording time")
        self._non_negative(c, "trec_ini", "initial recording time")
        values = self._read(c, [("dtrec_det", "dtrec_det", "real"),
                                ("t_sta_det", "t_sta_det", "real"),
                                ("t_end_det", "t_end_det", "real")],
                            "detailed recording step, start, end")
        c.dtrec_det, c.t_sta_det, c.t_end_det = values
        values = self._read(c, [("dt", "dt", "real"), ("variable_dt", "ivar_dt", "int")],
                            "initial dt and variable time step flag")
        c.dt, c.variable_dt = values
        self._positive(c, "dt", "time step dt")
        self._check(c.variable_dt in (0, 1), c, "variable_dt",
                    "variable time step flag ivar_dt", "0 (no) or 1 (yes)")
        c.cfl_number = self._one(c, "cfl_number", "CFL_number", "real", "CFL number")
        self._positive(c, "cfl_number", "CFL number")
        c.h_coefficient = self._one(c, "h_coefficient", "coefficient", "real",
                                    "coefficient of h = coefficient*sqrt(dx*dx+dz*dz)")
        self._positive(c, "h_coefficient", "smoothing length coefficient")

    def _parse_riemann(self, c: SphysicsCase) -> None:
        c.riemann_solver = self._choice(c, "riemann_solver", "iRiemannSolver",
                                        "Riemann solver", _RIEMANN)
        if c.riemann_solver > 0:
            if c.viscosity == 1:
                raise self.reader.error(
                    "a Riemann solver cannot be combined with artificial viscosity "
                    "(i_viscos = 1, the original stops)", c.lines["riemann_solver"])
            values = self._read(c, [("tvd", "iTVD", "int"),
                                    ("beta_lim", "beta_lim", "real")],
                                "use TVD, slope limiter beta_lim")
            c.tvd, c.beta_lim = values
            self._check(c.tvd in (0, 1), c, "tvd", "TVD flag iTVD", "0 (no) or 1 (yes)")


#: Largest case file read. The original's case files are 2 to 5 kB; this
#: holds a hand-made case of some 100 000 particles of initial condition 1
#: (two short lines each), and refuses at once a device, a log or a data
#: file given by mistake (/dev/zero would otherwise be read for ever).
MAX_CASE_FILE_BYTES = 4 * 2**20


def _size_text(n: int) -> str:
    return f"{n / 2**20:.3g} MiB" if n >= 2**20 else f"{n / 1024:.3g} KiB"


def read_text_file(path: str | Path, max_bytes: int, what: str) -> str:
    """The text of a small input file, read as the original reads it.

    Refuses (:class:`CaseFileError` naming the file) what is not a regular
    file, a file of more than ``max_bytes`` (reading no more than that) and
    NUL bytes (a binary or UTF-16 file). UTF-8 is decoded, other bytes as
    Latin-1 (old Windows files): only ASCII matters to the values.

    Parameters
    ----------
    path : str or Path
    max_bytes : int
    what : str
        What the file is, for messages ("case file", ...).
    """
    path = Path(path)
    try:
        info = os.stat(path)
        if not stat.S_ISREG(info.st_mode):
            mode = info.st_mode
            kind = ("a directory" if stat.S_ISDIR(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                    else "a pipe or socket")
            raise CaseFileError(f"the {what} is not a regular file ({kind})", path)
        if info.st_size > max_bytes:
            raise CaseFileError(
                f"the {what} is too large: {_size_text(info.st_size)} (at most "
                f"{_size_text(max_bytes)})", path)
        with open(path, "rb") as handle:
            # the size may be unknown (/proc) or grow: read one byte more
            raw = handle.read(max_bytes + 1)
    except OSError as exc:
        raise CaseFileError(f"cannot read the {what}: {exc.strerror or exc}",
                            path) from exc
    if len(raw) > max_bytes:
        raise CaseFileError(f"the {what} is too large: more than "
                            f"{_size_text(max_bytes)}", path)
    nul = raw.find(b"\0")
    if nul >= 0:
        line = raw.count(b"\n", 0, nul) + 1
        column = nul - (raw.rfind(b"\n", 0, nul) + 1) + 1
        raise CaseFileError(
            f"NUL byte (0x00) at column {column}: not a text file (a binary "
            "file, or UTF-16 text: save it as ASCII or UTF-8)", path, line)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        return raw.decode("latin-1")


def parse_case_text(text: str, source: str | Path = "<case>") -> SphysicsCase:
    """Parse the text of a case file.

    Parameters
    ----------
    text : str
        The whole file.
    source : str or Path
        Name used in messages and stored as ``SphysicsCase.source``.

    Returns
    -------
    SphysicsCase

    Raises
    ------
    CaseFileError
        If the file is malformed or asks for something the original rejects.
    """
    nul = text.find("\0")
    if nul >= 0:
        raise CaseFileError("NUL character: not a text file", source,
                            text.count("\n", 0, nul) + 1)
    if "\r" in text and "\n" not in text:
        # (it would be read as one line, its first answer only)
        raise CaseFileError("lines end in CR only (old Mac text): the original "
                            "reads lines ending in LF or CR LF", source, 1)
    return _CaseParser(text, Path(source)).parse()


def read_case_file(path: str | Path) -> SphysicsCase:
    """Read and parse an original SPHysics2D case file (``CaseN.txt``).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    SphysicsCase

    Raises
    ------
    CaseFileError
        If the file cannot be read, is not a regular text file of at most
        :data:`MAX_CASE_FILE_BYTES`, is malformed, or asks for an option the
        original generator rejects.
    """
    path = Path(path)
    return parse_case_text(read_text_file(path, MAX_CASE_FILE_BYTES, "case file"),
                           path)
