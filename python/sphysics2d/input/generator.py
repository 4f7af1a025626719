"""Particle generator: the SPHYSICSgen_2D step of SPHysics2D.

:func:`generate` turns a parsed case file (:class:`~sphysics2d.input.casefile.SphysicsCase`)
into the initial particles and the values of every file the original
generator writes (INDAT, IPART, NORMALS.init, matlabin, obstacle,
wavemaker, gate, Floating_Bodies.txt, Tsunami_Landslide.txt, ...), equal to
the original's output to the last printed digit.

What is built: BOX and BEACH geometries with dynamic (iBC = 2, two
staggered layers) or repulsive boundary particles (iBC = 1, one layer with
neighbour pointers and normals), periodic flags, SC and BCC lattices, walls,
rectangular obstacles (solid or outline, ndens) and trapezoids, piston,
piston-flap and file-driven wavemakers, gates, the Raichlen sliding wedge,
square floating bodies, fluid fill regions (flat and inclined on a BEACH),
particle sets, drops, the solitary wave, corrected boundary pressure, the
Riemann-solver INDAT lines and the original's position-check stop. The
ideal-gas EoS, the external geometry (INI_POS_VEL) and Antifer bodies raise
:class:`~sphysics2d.input.casefile.UnsupportedFeature` naming the case-file line;
answers whose result in the original is undefined (unset variables) raise
:class:`~sphysics2d.input.casefile.CaseFileError`, and so do counts that its
32-bit INTEGERs cannot hold, divisions by values that are 0 in single
precision and particles its position check cannot place, naming the
case-file line. A scene larger than :func:`sphysics2d.limits.max_particles`
is refused from :func:`estimate_particle_count` before any particle is
made. Each element of the original is one method of :class:`_Builder`.

Arithmetic precision
--------------------
The original is Fortran 77 with implicit typing, so most variables are
default ``REAL`` (float32). Only positions and spacings are ``DOUBLE
PRECISION``: ``xp, zp, dx, dz`` and the fill-region bounds ``XXmin, XXmax,
ZZmin, ZZmax`` (``precision_xz.gen2D``), plus a few locals (``x1, z1`` and
``XXmin_initial`` in fill_part, ``hk`` in boundaries_bottom, ``Xwall`` in
gate and wall, ``XX_extra`` in wavemaker, ``dxW, dzW`` of the wedge). The
rest is REAL: vlx, vlx1, slopes, obstacle spacings dx/ndens, trapezoid
corners, wedge placement, every floating-body value (their particle
positions are computed in REAL and stored in DOUBLE), normals. Mixed
expressions are evaluated left to right, a single-precision partial result
being promoted to double when it meets a double operand. This module
mirrors each expression: :func:`_r4` rounds to float32, single operations
on two float32 values are done in float64 and rounded (exact for ``+``,
``-``, ``*``, ``/``, ``sqrt``), and ``powf``/``tanf``/``cosf``/``sinf``/``coshf``/``pow`` come
from the C math library, as in the original. Values read into ``REAL`` variables are rounded
from the case-file text directly to float32, like gfortran's ``strtof``.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import math
import re
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from .casefile import (CaseFileError, Drop, FillRegion, FloatingBody, Gate,
                       RectangularObstacle, SetParticle, SlidingWedge, SolitaryWave,
                       SphysicsCase, TrapezoidObstacle, UnsupportedFeature, Wall,
                       Wavemaker, _MAX_NUMBER_CHARS, _Answers, _normalise_real,
                       _split_lines, read_text_file)
from ..limits import check_particle_count

__all__ = ["GeneratedCase", "generate", "unsupported_features",
           "estimate_particle_count"]


# --------------------------------------------------------------------------
# Single-precision arithmetic of the original
# --------------------------------------------------------------------------


# from here on a value rounds to inf in float32 (the midpoint between the
# largest float32 and 2**128; ties go to the even 2**128)
_R4_INF_FROM = 2.0**128 - 2.0**103


def _r4(value: float) -> float:
    """Round to float32 (a Fortran ``REAL`` assignment), returned as float."""
    if -_R4_INF_FROM < value < _R4_INF_FROM:
        return float(np.float32(value))
    # an overflow (inf, as the original gets) or NaN, without numpy's warning
    return math.copysign(math.inf, value) if value == value else value


def _real4_from_text(text: str) -> float:
    """Decimal text -> nearest float32 (ties to even), like ``strtof``.

    Going through float64 first could round twice; the exact decimal value
    decides between the float32 neighbours instead.
    """
    value = float(text)
    if value == 0.0 or not abs(value) < _R4_INF_FROM:
        # below half the smallest double (0 in float32 too) or an overflow
        return _r4(value)
    approx = np.float32(value)
    exact = Fraction(text)
    candidates = (np.nextafter(approx, np.float32(-np.inf)), approx,
                  np.nextafter(approx, np.float32(np.inf)))

    def key(c: np.float32) -> tuple[Fraction, int]:
        mantissa_odd = int(np.array(c, dtype=np.float32).view(np.int32)) & 1
        return abs(Fraction(float(c)) - exact), mantissa_odd

    return float(min(candidates, key=key))


def _load_libm() -> Any:
    name = ctypes.util.find_library("m")
    for candidate in (name, "libm.so.6"):
        if not candidate:
            continue
        try:
            lib = ctypes.CDLL(candidate)
        except OSError:
            continue
        for fname, nargs in _LIBM_FUNCTIONS.items():
            function = getattr(lib, fname)
            function.restype = ctypes.c_float
            function.argtypes = (ctypes.c_float,) * nargs
        return lib
    return None


# single-precision C functions that gfortran calls for REAL arguments
_LIBM_FUNCTIONS = {"powf": 2, "tanf": 1, "cosf": 1, "sinf": 1, "coshf": 1}
_NUMPY_FALLBACK = {"powf": np.power, "tanf": np.tan, "cosf": np.cos, "sinf": np.sin,
                   "coshf": np.cosh}
_LIBM = _load_libm()


def _libm(fname: str, *args: float) -> float:
    """A float32 function of the C library, as gfortran calls it."""
    if _LIBM is not None:
        return float(getattr(_LIBM, fname)(*args))
    return float(_NUMPY_FALLBACK[fname](*(np.float32(a) for a in args)))


def _powf(base: float, exponent: float) -> float:
    """``REAL ** REAL`` of the original (C ``powf``)."""
    return _libm("powf", base, exponent)


def _tanf(angle: float) -> float:
    """``tan`` of a ``REAL`` (C ``tanf``)."""
    return _libm("tanf", angle)


class _CountOverflow(ArithmeticError):
    """A count (NINT or INT of a length over a spacing) that the original's
    32-bit INTEGER cannot hold, or of an infinite or NaN value.  The
    builder turns it into a CaseFileError naming the answer it came from."""

    def __init__(self, value: float) -> None:
        super().__init__(value)
        self.value = value


_INT32_LIMIT = 2.0**31


def _nint(value: float) -> int:
    """Fortran ``NINT``: nearest integer, halves away from zero."""
    if not -_INT32_LIMIT <= value < _INT32_LIMIT:
        raise _CountOverflow(value)
    floor = math.floor(value)
    fraction = value - floor
    if fraction > 0.5 or (fraction == 0.5 and value > 0):
        return floor + 1
    return floor


# Constants of the original, all default REAL.
_G = _r4(9.81)
_PI = _r4(4.0 * _r4(math.atan(1.0)))  # pi = 4.0*atan(1.0), folded in single
_ONE_001 = _r4(1.001)
_ZERO_999 = _r4(0.999)
_ZERO_99 = _r4(0.99)
_ONE_1 = _r4(1.1)
_EPS_XSPH = 0.5  # eps of the XSPH correction, fixed in the original


_ONE_01 = _r4(1.01)
_CLEARANCE_BODY = _r4(0.99)     # clearance_factor around floating bodies
_CLEARANCE_TRAPEZOID = _r4(0.75)  # z_clearanceFactor above trapezoids


def _int(value: float) -> int:
    """Fortran ``INT``: truncation towards zero."""
    if not -_INT32_LIMIT < value < _INT32_LIMIT:
        raise _CountOverflow(value)
    return int(value)


def _text_real4(texts: dict[str, str], name: str) -> float:
    return _real4_from_text(texts[name])


# --------------------------------------------------------------------------
# Result
# --------------------------------------------------------------------------


@dataclass
class GeneratedCase:
    """Initial particles and generator outputs of one case.

    Particle arrays are float64 holding exactly the values the original
    stores (float32 ones converted exactly), in the original order: fixed
    boundary particles 1..nbf (walls, floor, obstacles), moving boundary
    particles nbf+1..nb (wavemakers, gates, sliding wedge, then floating
    bodies from nbfm+1), fluid nb+1..np.

    Attributes
    ----------
    case : SphysicsCase
        The parsed case file.
    source : Path
        The case file.
    x, z, u, w, rho, p, mass : ndarray
        The IPART columns.
    np_total, nb, nbf, nbfm : int
        [np, nb, nbf, nbfm] particle counts; nbfm counts the particles
        before floating bodies.
    indat : dict
        The 47 INDAT values under the names of
        :data:`sphysics2d.io.sphysics_io.INDAT_LAYOUT` (``i_periodicOBs`` a
        3-tuple).
    gates : list of dict
        Per gate: ``ngate_ini``, ``ngate_end`` (1-based particle indices),
        ``VXgate``, ``VZgate``, ``tgate`` (the gate file), plus ``x_gate``,
        ``z_min``, ``z_max`` as read.
    matlabin : dict
        np, vlx, vly, vlz, out, nb, nbf.
    iopt_obstacle, iopt_wavemaker, iopt_gate, iopt_floating_bodies,
    iopt_sliding_wedge : int
        First line of the obstacle, wavemaker, gate, Floating_Bodies.txt and
        Tsunami_Landslide.txt files.
    restart : dict or None
        RESTART content (itime, time, ngrab, dt) for i_restartRun = 2.
    h, B, c0, rho0, gamma : float
        Smoothing length, Tait constant, speed of sound, reference density
        and Tait exponent, as the original computes them (float32).
    dtmax_courant, dtmax_viscous : float
        The original's stability estimates of the time step.
    warnings : list of str
        What the original warns about (time step too large, ...).
    normal_x, normal_z : ndarray or None
        Repulsive boundaries (iBC = 1) only: the unit normal of each of the
        nb boundary particles (float32 values), as in NORMALS.init.
    neighbour_prev, neighbour_next : ndarray of int or None
        iBC = 1 only: 1-based indices of the i-1 and i+1 neighbours of each
        boundary particle along its wall (a particle is its own neighbour at
        the end of a wall; the original's indices are kept as they are, even
        where one points past nb, as the last wedge particle does).
    obstacles : list of dict
        Per rectangular obstacle the values of the obstacle file
        (``XXmin, XXmax, YYmin, YYmax, ZZinf, ZZmax, slope`` in radians) and
        its particle range ``first``, ``last``; per trapezoid ``corners``
        (float32) and its particle range.
    wavemakers : list of dict
        Per paddle the wavemaker-file values: ``i_paddleType``,
        ``nwavemaker_ini``, ``nwavemaker_end``, ``X_PaddleCentre``,
        ``X_PaddleStart`` (0.5*stroke), ``paddle_SWL``, ``flap_length``,
        ``stroke``, ``twavemaker``, ``paddle_fileName``, ``Nfreq`` and the
        per-frequency lists ``A_wavemaker``, ``Period``, ``Phase``,
        ``twinitial``; ``X_PaddleStart_3`` is the start position read from
        the paddle file (type 3). The original's wavemaker file holds the
        first paddle only.
    paddle_motion : ndarray or None
        Paddle type 3: the prescribed motion read from the paddle file,
        shape (n, 3): time, x_paddle, u_paddle (float32 values), as the
        solver reads it.
    sliding_wedge : dict or None
        The Raichlen wedge: ``bslope`` (tan of the beach angle, written to
        Tsunami_Landslide.txt), ``x_beach_start``, ``shoreline_position``,
        ``block_top``, ``block_xstart_point``, ``block_xfinish_point``,
        ``block_zstart_point``, block dimensions, ``dxW``, ``dzW``, and its
        particle range ``first``, ``last``.
    wedge_motion : ndarray or None
        Wedge only: ``Benchmark_4_run30.txt`` as the solver reads it, shape
        (n, 2): time (s), x position (m, converted from cm in single
        precision); None when the file is not found (see ``warnings``).
    floating_bodies : list of dict
        Per body the Floating_Bodies.txt values: ``number``, ``mass``,
        ``inertia``, ``x_size``, ``z_size``, ``density``,
        ``specific_weight``, ``friction``, ``x_centre``, ``z_centre``, ``u``,
        ``w``, ``omega``, ``last`` (nb_FB), plus ``first`` and ``angle``
        (radians).
    """

    case: SphysicsCase
    source: Path
    x: np.ndarray
    z: np.ndarray
    u: np.ndarray
    w: np.ndarray
    rho: np.ndarray
    p: np.ndarray
    mass: np.ndarray
    np_total: int
    nb: int
    nbf: int
    nbfm: int
    indat: dict[str, Any]
    gates: list[dict[str, Any]]
    matlabin: dict[str, Any]
    iopt_obstacle: int
    iopt_wavemaker: int
    iopt_gate: int
    iopt_floating_bodies: int
    iopt_sliding_wedge: int
    restart: dict[str, Any] | None
    h: float
    B: float
    c0: float
    rho0: float
    gamma: float
    dtmax_courant: float
    dtmax_viscous: float
    warnings: list[str] = field(default_factory=list)
    normal_x: np.ndarray | None = None
    normal_z: np.ndarray | None = None
    neighbour_prev: np.ndarray | None = None
    neighbour_next: np.ndarray | None = None
    obstacles: list[dict[str, Any]] = field(default_factory=list)
    wavemakers: list[dict[str, Any]] = field(default_factory=list)
    paddle_motion: np.ndarray | None = None
    sliding_wedge: dict[str, Any] | None = None
    wedge_motion: np.ndarray | None = None
    floating_bodies: list[dict[str, Any]] = field(default_factory=list)

    def particle_array(self) -> np.ndarray:
        """The IPART table, shape (np, 7): x z u w rho p mass."""
        return np.column_stack([self.x, self.z, self.u, self.w, self.rho, self.p,
                                self.mass])


# --------------------------------------------------------------------------
# What is not built yet
# --------------------------------------------------------------------------


def unsupported_features(case: SphysicsCase) -> list[UnsupportedFeature]:
    """Every option of ``case`` that :func:`generate` cannot build, in file order."""
    found: list[UnsupportedFeature] = []

    def add(feature: str, line: int | None, detail: str = "") -> None:
        found.append(UnsupportedFeature(feature, case.source, line, detail))

    if case.eos == 2:
        add("ideal-gas equation of state (i_EoS = 2)", case.lines.get("eos"),
            "the original leaves B = 0 and divides by it: infinite densities")
    if case.geometry == 3:
        add("external geometry (i_geometry = 3, INI_POS_VEL)",
            case.lines.get("geometry"),
            "the original computes its pressures with g and expont unset")
    for body in case.floating_bodies:
        if body.body_type == 2:
            add("Antifer floating body", body.lines.get("body_type"))
    found.sort(key=lambda f: f.line or 0)
    return found


def _raise_unsupported(found: list[UnsupportedFeature]) -> None:
    first = found[0]
    detail = first.detail
    if len(found) > 1:
        others = ", ".join(f"{f.feature} (line {f.line})" for f in found[1:])
        detail = "; ".join(filter(None, [detail, f"also not supported: {others}"]))
    error = UnsupportedFeature(first.feature, first.path, first.line, detail)
    error.others = found[1:]  # type: ignore[attr-defined]
    raise error


# --------------------------------------------------------------------------
# Generation
# --------------------------------------------------------------------------


@dataclass
class _Constants:
    """Equation-of-state and run constants (all REAL in the original)."""

    rho0: float
    gamma: float
    expont: float
    B: float
    c0: float
    h_swl: float
    coef: float
    h: float


class _Particles:
    """Particles in the order the original numbers them (``nn``), with the
    neighbour pointers of repulsive boundary particles (0 = not set)."""

    def __init__(self) -> None:
        self.x: list[float] = []
        self.z: list[float] = []
        self.u: list[float] = []
        self.w: list[float] = []
        self.rho: list[float] = []
        self.p: list[float] = []
        self.mass: list[float] = []
        self.prev: list[int] = []
        self.next: list[int] = []

    @property
    def count(self) -> int:
        return len(self.x)

    def add(self, x: float, z: float, u: float = 0.0, w: float = 0.0) -> int:
        """``pos_veloc``: a new particle; returns its 1-based index."""
        self.x.append(x)
        self.z.append(z)
        self.u.append(u)
        self.w.append(w)
        self.rho.append(0.0)
        self.p.append(0.0)
        self.mass.append(0.0)
        self.prev.append(0)
        self.next.append(0)
        return len(self.x)

    def add_fluid(self, x: float, z: float, state: tuple[float, float, float],
                  u: float = 0.0, w: float = 0.0) -> None:
        n = self.add(x, z, u, w)
        self.rho[n - 1], self.p[n - 1], self.mass[n - 1] = state

    def link(self, n: int, prev: int, nxt: int) -> None:
        """Neighbour pointers of boundary particle n (``iBP_Pointer_Info``)."""
        self.prev[n - 1] = prev
        self.next[n - 1] = nxt


def _link_line(parts: _Particles, n: int, position: int, first: int, last: int,
               ascending: bool) -> None:
    """Pointers of the particle at loop index ``position`` of a line of
    boundary particles running from loop index ``first`` to ``last``.

    ``ascending``: the i-1 neighbour is the particle made before (nn-1);
    otherwise the one made after (nn+1), as for walls whose normal would
    else point out of the fluid. A line end is its own neighbour.
    """
    before, after = (n - 1, n + 1) if ascending else (n + 1, n - 1)
    if position == first:
        prev, nxt = (n, n + 1) if ascending else (n + 1, n)
    elif position == last:
        prev, nxt = (n - 1, n) if ascending else (n, n - 1)
    else:
        prev, nxt = before, after
    parts.link(n, prev, nxt)


def _mark_line_ends(parts: _Particles, first: int, last: int) -> None:
    """The end pointers the original rewrites after an object side."""
    parts.link(first, first, first + 1)
    parts.link(last, last - 1, last)


class _Builder:
    """``subroutine box`` / ``subroutine beach`` and what they call.

    Every attribute mirrors a variable of the original; its precision is
    noted where it matters (``REAL`` = float32, else float64).
    """

    def __init__(self, case: SphysicsCase, constants: _Constants,
                 search_dirs: list[Path]) -> None:
        self.case = case
        self.k = constants
        self.search_dirs = search_dirs
        t = case.texts
        self.bc = case.boundary
        self.is_beach = case.geometry == 2
        self.dx = float(t["dx"])      # DOUBLE PRECISION
        self.dz = float(t["dz"])
        self.vlx = _real4_from_text(t["box_lx"])   # REAL
        self.vlz = _real4_from_text(t["box_lz"])
        # vlx1 (REAL, common): the flat length of a BEACH, never set (0) in a BOX
        self.vlx1 = _real4_from_text(t["flat_length"]) if self.is_beach else 0.0
        beta_deg = _real4_from_text(t["slope_deg"])
        self.beta = _r4(_r4(beta_deg * _PI) / 180.0)     # beta_deg*pi/180
        self.tan_beta = _tanf(self.beta)
        self.n_x = _nint(self.vlx / self.dx)              # N
        self.n_z = _nint(self.vlz / self.dz)              # L
        self.n_flat = _nint(self.vlx1 / self.dx)          # N1 (BEACH)
        self.periodic = case.periodic or (0, 0, 0)
        self.lattice = case.lattice or 1
        self.vnorm_mass = 1.0 if self.lattice == 1 else 0.5
        self.particles = _Particles()
        self.gates: list[dict[str, Any]] = []
        self.obstacles: list[dict[str, Any]] = []
        self.wavemakers: list[dict[str, Any]] = []
        self.wedge: dict[str, Any] | None = None
        self.bodies: list[dict[str, Any]] = []
        self.paddle_motion: np.ndarray | None = None
        self.warnings: list[str] = []
        # common variables read back by fill_part
        self.obstacle_shape = 0          # i_obstacleShape of the last obstacle
        self.trapezoids: list[list[tuple[float, float]]] = []
        self.fill_avoids_paddle = False  # iopt_wavemaker = 1 when filling
        self.region: tuple[float, float, float, float] | None = None
        self.correct_pb = False
        self.nbf = self.nbfm = self.nb = 0
        # (first, last particle, answers, field, what) of each element, to
        # name the case-file line of a particle in messages
        self.origins: list[tuple[int, int, _Answers, str, str]] = []

    @contextlib.contextmanager
    def element(self, holder: _Answers, name: str, what: str) -> Any:
        """Build one element of the case; a count too large for the
        original's INTEGER becomes a CaseFileError naming the element's
        largest value (what overflows is a length over a spacing)."""
        first = self.particles.count + 1
        try:
            yield
        except _CountOverflow as exc:
            fields = [k for k in holder.texts if holder is not self.case
                      or holder.lines.get(k) == holder.lines.get(name)]
            culprit = max(fields, key=lambda k: _magnitude(holder.texts[k]),
                          default=name)
            raise CaseFileError(
                f"{what}: {culprit} = {holder.texts.get(culprit)!r} with the spacing "
                f"dx, dz = {self.case.texts['dx']}, {self.case.texts['dz']} needs "
                f"a count of {exc.value:.3g} steps, beyond the 32-bit INTEGER of "
                "the original", self.case.source, holder.lines.get(culprit)) from None
        self.origins.append((first, self.particles.count, holder, name, what))

    def origin(self, n: int) -> tuple[int | None, str, _Answers | None]:
        """Line, description and answers of the element that made particle
        ``n``; the line is that of its largest value (a particle goes astray
        with a coordinate, a spacing or a rate far too large)."""
        for first, last, holder, name, what in self.origins:
            if first <= n <= last:
                if holder is not self.case and holder.texts:
                    name = max(holder.texts, key=lambda k: _magnitude(holder.texts[k]))
                return holder.lines.get(name), what, holder
        return None, "the case", None

    # -- the two geometries -------------------------------------------------

    def build(self) -> None:
        if self.is_beach:
            self.build_beach()
        else:
            self.build_box()

    def build_box(self) -> None:
        case, tan_b = self.case, self.tan_beta
        with self.element(case, "box_lx", "the box walls"):
            if self.periodic[0] != 1:
                self.boundaries_left()
                self.boundaries_right(0, self.n_x, tan_b)
            if self.periodic[2] != 1:
                self.boundaries_bottom(0, self.n_x, tan_b, inclined=self.beta > 0.0)
        for wall in case.walls:
            with self.element(wall, "x_wall", "the wall"):
                self.wall(wall)
        self.add_obstacles()
        self.nbf = self.particles.count
        for paddle in case.wavemakers:
            with self.element(paddle, "paddle_type", "the wavemaker"):
                self.wavemaker(paddle)
        # the BOX wavemaker loop ends with iopt_wavemaker = 0, so fill_part
        # never keeps its fluid off a BOX paddle
        self.fill_avoids_paddle = False
        for gate in case.gates:
            with self.element(gate, "x_gate", "the gate"):
                self.gate(gate)
        self.nbfm = self.particles.count
        for body in case.floating_bodies:
            with self.element(body, "body_type", "the floating body"):
                self.floating_square(body)
        self.nb = self.particles.count
        if case.initial_condition == 1:
            for particle in case.set_particles:
                with self.element(particle, "x", "the set of particles"):
                    self.set_particle(particle)
        elif case.initial_condition == 3:
            assert case.drop is not None
            with self.element(case.drop, "x_centre", "the drop"):
                self.drop(case.drop)
        else:
            self.correct_pb = case.correct_boundary_pressure == 1
            for region in case.fill_regions:
                with self.element(region, "x_min", "the fluid region"):
                    self.fill_region(region, self.beta)
        self.boundary_state()

    def build_beach(self) -> None:
        case, tan_b = self.case, self.tan_beta
        with_paddle = case.wavemaker_replaces_left_wall == 1
        with self.element(case, "box_lx", "the beach walls"):
            if not with_paddle:
                self.boundaries_left()
            self.boundaries_right(self.n_flat, self.n_x, tan_b)
            self.boundaries_bottom(0, self.n_flat, 0.0, inclined=False)
            if self.beta > 0.0:
                self.boundaries_bottom(self.n_flat, self.n_x, tan_b, inclined=True)
        self.add_obstacles()
        self.nbf = self.particles.count
        for paddle in case.wavemakers:
            with self.element(paddle, "paddle_type", "the wavemaker"):
                self.wavemaker(paddle)
        self.fill_avoids_paddle = with_paddle
        for gate in case.gates:
            with self.element(gate, "x_gate", "the gate"):
                self.gate(gate)
        if case.sliding_wedge is not None:
            with self.element(case.sliding_wedge, "top_above_swl", "the sliding wedge"):
                self.sliding_wedge(case.sliding_wedge)
        self.nbfm = self.particles.count
        for body in case.floating_bodies:
            with self.element(body, "body_type", "the floating body"):
                self.floating_square(body)
        self.nb = self.particles.count
        for region in case.fill_regions:
            with self.element(region, "x_min", "the fluid region"):
                self.fill_region(region,
                                 self.beta if region.region == "inclined" else 0.0)
        if case.solitary_wave is not None:
            with self.element(case.solitary_wave, "x_min", "the solitary wave"):
                self.solitary_wave(case.solitary_wave)
        if self.region is None:
            raise CaseFileError(
                "a BEACH without water: the original then corrects the boundary "
                "pressure with an unset fluid region", case.source,
                case.lines.get("inclined_water"))
        self.correct_pb = True   # always for a BEACH
        self.boundary_state()

    # -- fixed boundaries ----------------------------------------------------

    def boundaries_left(self) -> None:
        """Left wall x = 0 from z = 0 to L*dz: two staggered layers for
        dynamic boundaries, one for repulsive ones (normals into +x)."""
        add, dx, dz = self.particles.add, self.dx, self.dz
        if self.bc == 2:
            for k in range(0, self.n_z + 1):
                add(0.0, k * dz)
            for k in range(0, self.n_z + 1):
                add(-0.5 * dx, (k - 0.5) * dz)
            return
        for k in range(0, self.n_z + 1):
            n = add(0.0, k * dz)
            _link_line(self.particles, n, k, 0, self.n_z, ascending=False)

    def boundaries_right(self, n0: int, n: int, tan_b: float) -> None:
        """Right wall x = N*dx, from the floor height there (hk REAL)."""
        add, dx, dz = self.particles.add, self.dx, self.dz
        hk = _r4((n - n0) * dx * tan_b + 0.0)
        k_start = _nint(hk / dz)
        if self.bc == 2:
            for k in range(k_start, self.n_z + 1):
                add(n * dx, k * dz)
            for k in range(k_start, self.n_z + 1):
                add((n + 0.5) * dx, (k - 0.5) * dz)
            return
        for k in range(k_start, self.n_z + 1):
            m = add(n * dx, k * dz)
            _link_line(self.particles, m, k, k_start, self.n_z, ascending=True)

    def boundaries_bottom(self, n0: int, n: int, tan_b: float,
                          inclined: bool) -> None:
        """Floor from i = n0 to n, z = (i - start)*dx*tan(beta) (hk DOUBLE).

        Dynamic BC: inner layer i = n0+1..n-1 (..n if periodic in X), outer
        layer i = n0..n-1 half a cell lower and right. Repulsive BC: one
        layer i = 0..N in a BOX; on a BEACH the flat part is i = 0 ..
        int(vlx1/dx) and the slope starts one dx later (its own hk = 0)."""
        add, dx, dz = self.particles.add, self.dx, self.dz
        if self.bc == 2:
            last_inner = n if self.periodic[0] == 1 else n - 1
            for i in range(n0 + 1, last_inner + 1):
                add(i * dx, (i - n0) * dx * tan_b + 0.0)
            for i in range(n0, n):
                hk = (i - n0) * dx * tan_b + 0.0
                add((i + 0.5) * dx, hk - 0.5 * dz)
            return
        if self.is_beach:
            flat_end = _int(self.vlx1 / dx)
            start, finish = (flat_end + 1, n) if inclined else (0, flat_end)
        else:
            start, finish = 0, n
        for i in range(start, finish + 1):
            m = add(i * dx, (i - start) * dx * tan_b + 0.0)
            _link_line(self.particles, m, i, start, finish, ascending=True)

    def wall(self, wall: Wall) -> None:
        """``subroutine wall``: a column at Xwall from the floor to Zwall and
        a staggered one dx/2 to its right (no neighbour pointers)."""
        t, dx, dz = wall.texts, self.dx, self.dz
        x_wall, z_wall = float(t["x_wall"]), float(t["z_wall"])   # DOUBLE
        hk = _r4(x_wall * self.tan_beta + 0.0)                       # REAL
        for k in range(_nint(hk / dz), _nint(z_wall / dz) + 1):
            self.particles.add(x_wall, k * dz)
            if (k + 0.5) * dz <= z_wall:
                self.particles.add(x_wall + 0.5 * dx, (k + 0.5) * dz)

    # -- obstacles -----------------------------------------------------------------

    def add_obstacles(self) -> None:
        for obstacle in self.case.obstacles:
            if isinstance(obstacle, RectangularObstacle):
                self.obstacle_shape = 1
                with self.element(obstacle, "shape", "the obstacle"):
                    self.rectangular_obstacle(obstacle)
            else:
                self.obstacle_shape = 2
                with self.element(obstacle, "shape", "the trapezoid"):
                    self.trapezoid(obstacle)

    def rectangular_obstacle(self, o: RectangularObstacle) -> None:
        """``subroutine obstacle``: a block on the lattice dx/ndens (dx1,
        dz1 REAL), sides inclined by ``slope``. Dynamic BC: solid (kind 1)
        or its outline (kind 2), two staggered layers; repulsive BC: its
        four faces, one layer each."""
        t = o.texts
        parts = self.particles
        dx1 = _r4(self.dx / o.ndens)
        dz1 = _r4(self.dz / o.ndens)
        xx_min, xx_max = float(t["x_min"]), float(t["x_max"])   # DOUBLE
        zz_min, zz_max = float(t["z_min"]), float(t["z_max"])
        slope = _r4(_r4(_real4_from_text(t["slope_deg"]) * _PI) / 180.0)
        if slope == _r4(_PI / 2.0):
            cot = 0.0
            x_top = _r4(_ONE_01 * xx_max)
        else:
            tan_slope = _tanf(slope)
            cot = _r4(1.0 / tan_slope) if tan_slope != 0.0 else math.inf
            if not math.isfinite(cot):   # (a slope at the end of float32's range)
                raise CaseFileError(
                    f"obstacle slope {t['slope_deg']!r} gives 1/tan(slope) = {cot:g} "
                    "in single precision: sides too close to horizontal for the "
                    "original to place", self.case.source, o.lines.get("slope_deg"))
            k_max = _nint(zz_max / dz1)
            x_top = _r4(_ONE_01 * (xx_max + _r4(_r4(k_max * dx1) * cot)))
        n_ini, n_end = _nint(xx_min / dx1), _nint(xx_max / dx1)
        i0 = _nint(_r4(self.vlx1 / dx1))
        tan_b = self.tan_beta
        first = parts.count + 1

        def column_base(i: int) -> tuple[float, int, int]:
            hk = _r4(_r4((i - i0) * dx1) * tan_b + 0.0)
            zz_inf = _r4(max(zz_min, hk))                 # ZZinf is REAL
            return zz_inf, _nint(_r4(zz_inf / dz1)), _nint(zz_max / dz1)

        def x_at(i: int, k: int, l_ini: int, shift: float = 0.0) -> float:
            # XXmin + (i-N_ini[-0.5])*dx1 + (k-L_ini)*valtan_inv*dx1
            return (xx_min + _r4(_r4(i - n_ini - shift) * dx1)
                    + _r4(_r4((k - l_ini) * cot) * dx1))

        zz_inf = 0.0
        if self.bc == 2:
            for i in range(n_ini, n_end + 1):
                zz_inf, l_ini, l_end = column_base(i)
                ks: range | tuple[int, ...] = range(l_ini, l_end + 1)
                if o.kind == 2 and i not in (n_ini, n_end):
                    # an outline: inside columns keep their two ends only
                    # (the same particles in the same order, without a loop
                    # over the inside that a fine ndens makes long)
                    ks = (ks[0], ks[-1]) if len(ks) > 1 else tuple(ks)
                for k in ks:
                    parts.add(x_at(i, k, l_ini), _r4(zz_inf + _r4((k - l_ini) * dz1)))
                    x1 = x_at(i, k, l_ini, 0.5)
                    z1 = _r4(zz_inf + _r4(_r4(k - l_ini - 0.5) * dz1))
                    if o.kind == 2 or (x1 <= x_top and z1 <= _ONE_01 * zz_max):
                        parts.add(x1, z1)
        else:
            # faces 1 (x = XXmin) and 2 (x = XXmax), bottom-up
            for i, ascending in ((n_ini, True), (n_end, False)):
                zz_inf, l_ini, l_end = column_base(i)
                for k in range(l_ini, l_end + 1):
                    n = parts.add(x_at(i, k, l_ini), _r4(k * dz1))
                    _link_line(parts, n, k, l_ini, l_end, ascending)
            # faces 3 (z = ZZmin) and 4 (z = ZZmax), left to right; their x
            # still uses the L_ini of face 2, as in the original
            for k, ascending in ((_nint(zz_min / dz1), False),
                                 (_nint(zz_max / dz1), True)):
                for i in range(n_ini, n_end + 1):
                    n = parts.add(x_at(i, k, l_ini), _r4(k * dz1))
                    _link_line(parts, n, i, n_ini, n_end, ascending)
        self.obstacles.append({
            "shape": "rectangle", "XXmin": xx_min, "XXmax": xx_max, "YYmin": 0.0,
            "YYmax": 0.0, "ZZinf": zz_inf, "ZZmax": zz_max, "slope": slope,
            "first": first, "last": parts.count})

    def trapezoid(self, o: TrapezoidObstacle) -> None:
        """``subroutine trapezoid``: up-slope, flat top and down-slope faces
        at x = i*dx (x_trapezoid, z_trapezoid, slopes and the face-end
        values z_lastPoint, x_TopFinish are REAL; x1, z1 DOUBLE)."""
        t, dx, dz, parts = o.texts, self.dx, self.dz, self.particles
        xs = [_real4_from_text(t[f"x{i}"]) for i in range(1, 5)]
        zs = [_real4_from_text(t[f"z{i}"]) for i in range(1, 5)]
        self.trapezoids.append(list(zip(xs, zs)))
        first = parts.count + 1

        def face(i_start: int, i_finish: int, height) -> float:
            if i_finish < i_start:
                raise CaseFileError("a trapezoid face with no particle (the original "
                                    "then uses an unset height)", self.case.source,
                                    o.lines.get("shape"))
            start = parts.count + 1
            x1 = z1 = 0.0
            for i in range(i_start, i_finish + 1):
                x1 = i * dx
                z1 = height(x1)
                n = parts.add(x1, z1)
                if self.bc == 1:
                    _link_line(parts, n, i, i_start, i_finish, ascending=True)
                else:
                    parts.add(x1 + 0.5 * dx, z1 + 0.5 * dz)
            if self.bc == 1:
                _mark_line_ends(parts, start, parts.count)
            return x1, z1

        slope_up = self._face_slope(o, xs, zs, 0)
        _, z_end = face(_nint(xs[0] / dx), _nint(xs[1] / dx),
                        lambda x1: zs[0] + (x1 - xs[0]) * slope_up)
        z_last = _r4(z_end)
        x_end, _ = face(_nint(xs[1] / dx), _nint(xs[2] / dx), lambda x1: z_last)
        x_top_finish = _r4(x_end)
        slope_down = self._face_slope(o, xs, zs, 2)
        face(_nint(xs[2] / dx), _nint(xs[3] / dx),
             lambda x1: z_last + (x1 - x_top_finish) * slope_down)
        self.obstacles.append({"shape": "trapezoid", "corners": list(zip(xs, zs)),
                               "first": first, "last": parts.count})

    def _face_slope(self, o: TrapezoidObstacle, xs: list[float], zs: list[float],
                    i: int) -> float:
        """Slope (REAL) of the face from corner i to corner i+1."""
        run = _r4(xs[i + 1] - xs[i])
        if run == 0.0:   # distinct as read, equal in single precision
            raise CaseFileError(
                f"trapezoid corners {i + 1} and {i + 2} have the same x in single "
                f"precision ({o.texts[f'x{i + 1}']!r}, {o.texts[f'x{i + 2}']!r}): "
                "the original divides by their difference", self.case.source,
                o.lines.get(f"x{i + 2}"))
        return _r4(_r4(zs[i + 1] - zs[i]) / run)

    # -- moving boundaries ----------------------------------------------------

    def _find_file(self, name: str, line: int | None) -> Path:
        for folder in self.search_dirs:
            candidate = folder / name
            # (a device or pipe of that name is refused when read)
            if candidate.exists() and not candidate.is_dir():
                return candidate
        where = ", ".join(str(d) for d in self.search_dirs)
        raise CaseFileError(f"paddle motion file {name!r} not found (looked in {where})",
                            self.case.source, line)

    def _read_paddle_file(self, m: Wavemaker) -> float:
        """X_PaddleStart_3 (REAL) from the first line of the paddle file, and
        the whole table as the solver reads it (time, x, u)."""
        assert m.paddle_file is not None
        path = self._find_file(m.paddle_file, m.lines.get("paddle_file"))
        owner = (f"the paddle motion of {self.case.source.name}:"
                 f"{m.lines.get('paddle_file')}")
        records = _motion_records(path, owner)
        rows = [_motion_values(path, line, text, ("time", "x", "u"), owner)
                for line, text in records]
        if not rows:
            raise CaseFileError(f"empty: expected lines of 'time x u' ({owner})",
                                path, 1)
        self.paddle_motion = np.array(rows, dtype=np.float64)
        return rows[0][1]

    def wavemaker(self, m: Wavemaker) -> None:
        """``subroutine wavemaker``: a paddle column from ZZmin to ZZmax at its
        most extended position (XX_extra DOUBLE): piston x = X_PaddleCentre,
        piston-flap X_PaddleCentre + stroke/2*(1 + (z-SWL)/(flap+SWL)), file
        driven x = the file's first position. Dynamic BC adds a staggered
        column."""
        t, dx, dz, parts = m.texts, self.dx, self.dz, self.particles
        centre = _real4_from_text(t["x_paddle_centre"])
        swl = flap = 0.0
        start_3 = 0.0
        file_name = "noPaddleFileName"
        if m.paddle_type == 2:
            swl = _real4_from_text(t["paddle_swl"])
            flap = _real4_from_text(t["flap_length"])
        elif m.paddle_type == 3:
            assert m.paddle_file is not None
            file_name = m.paddle_file[:40]
            start_3 = self._read_paddle_file(m)
            swl = _real4_from_text(t["paddle_swl"])
        zz_min, zz_max = float(t["z_min"]), float(t["z_max"])
        # A_wavemaker is only read for pistons; common (zero) otherwise
        amplitudes, periods, phases, starts = [], [], [], []
        stroke = self.wavemakers[-1]["stroke"] if self.wavemakers else 0.0
        previous_a = self.wavemakers[-1]["A_wavemaker"] if self.wavemakers else []
        for n, f in enumerate(m.frequencies):
            ft = f.texts
            if m.paddle_type == 1:
                amplitude = _real4_from_text(ft["amplitude"])
                stroke = _r4(2.0 * amplitude)
            else:
                amplitude = previous_a[n] if n < len(previous_a) else 0.0
                stroke = _real4_from_text(ft["stroke"])
            amplitudes.append(amplitude)
            periods.append(_real4_from_text(ft["period"]))
            phases.append(_real4_from_text(ft["phase"]))
            starts.append(_real4_from_text(ft["t_initial"]))

        def x_paddle(z: float) -> float:
            if m.paddle_type == 2:
                return centre + 0.5 * (1.0 + (z - swl) / _r4(flap + swl)) * stroke
            if m.paddle_type == 3:
                return start_3
            return centre

        first = parts.count + 1
        l_ini, l_end = _nint(zz_min / dz), _nint(zz_max / dz)
        if self.bc == 2:
            xx_extra: float | None = None
            for k in range(l_ini, l_end + 1):
                if k * dz > zz_min:
                    xx_extra = x_paddle(k * dz)
                    parts.add(xx_extra, k * dz)
                if (k + 0.5) * dz <= zz_max:
                    if xx_extra is None:
                        raise CaseFileError(
                            "wavemaker ZZmin on the dz grid with dynamic boundaries: "
                            "the original places its first staggered particle at an "
                            "unset x (XX_extra)", self.case.source, m.lines.get("z_min"))
                    parts.add(xx_extra + 0.5 * dx, (k + 0.5) * dz)
        else:
            for k in range(l_ini, l_end + 1):
                n = parts.add(x_paddle(k * dz), k * dz)
                _link_line(parts, n, k, l_ini, l_end, ascending=False)
        self.wavemakers.append({
            "i_paddleType": m.paddle_type, "nwavemaker_ini": first,
            "nwavemaker_end": parts.count, "X_PaddleCentre": centre,
            "X_PaddleStart": _r4(0.5 * stroke), "paddle_SWL": swl,
            "flap_length": flap, "stroke": stroke,
            "twavemaker": _real4_from_text(t["t_wavemaker"]),
            "paddle_fileName": file_name, "Nfreq": len(m.frequencies),
            "A_wavemaker": amplitudes, "Period": periods, "Phase": phases,
            "twinitial": starts, "X_PaddleStart_3": start_3})
        if len(self.wavemakers) == 2:
            self.warnings.append(
                "the original writes only the first wavemaker to the wavemaker file "
                "(it closes the file after one paddle)")

    def gate(self, gate: Gate) -> None:
        """``subroutine gate``: a column at Xwall and a staggered one at
        Xwall + dx/2, from nint(ZZmin/dz) to nint(ZZmax/dz)."""
        t = gate.texts
        x_wall = float(t["x_gate"])
        z_min, z_max = float(t["z_min"]), float(t["z_max"])
        first = self.particles.count + 1
        add, dx, dz = self.particles.add, self.dx, self.dz
        for k in range(_nint(z_min / dz), _nint(z_max / dz) + 1):
            add(x_wall, k * dz)
            if (k + 0.5) * dz <= z_max:
                add(x_wall + 0.5 * dx, (k + 0.5) * dz)
        self.gates.append({
            "ngate_ini": first,
            "ngate_end": self.particles.count,
            "VXgate": _real4_from_text(t["vx"]),
            "VZgate": _real4_from_text(t["vz"]),
            "tgate": _real4_from_text(t["t_gate"]),
            "x_gate": x_wall,
            "z_min": z_min,
            "z_max": z_max,
        })

    def sliding_wedge(self, wedge: SlidingWedge) -> None:
        """``RaichlenWedge_Particles``: the wedge's vertical face at its
        start and its top, on the dxW, dzW grid (DOUBLE). Its placement
        (bslope, shoreline, block_* values) is REAL."""
        t, parts, k = wedge.texts, self.particles, self.k
        big_delta = _real4_from_text(t["top_above_swl"])
        length = _real4_from_text(t["length"])
        height = _real4_from_text(t["height"])
        bslope = self.tan_beta
        if not bslope > 0.0:   # (a slope below float32's range)
            raise CaseFileError(
                f"slope of the beach {self.case.texts['slope_deg']!r}: tan(beta) is "
                "0 in single precision, and the wedge is placed along the beach by "
                "dividing by it", self.case.source, self.case.lines.get("slope_deg"))
        x_beach_start = _r4((_int(self.vlx1 / self.dx) + 1) * self.dx)
        shoreline = _r4(x_beach_start + _r4(k.h_swl / bslope))
        block_top = _r4(k.h_swl + big_delta)
        x_start = _r4(shoreline - _r4(_r4(height - big_delta) / bslope))
        x_finish = _r4(x_start + length)
        z_start = _r4(_r4(x_start - x_beach_start) * bslope)
        if self.bc == 1:
            dxw, dzw = float(t["dx_wedge"]), float(t["dz_wedge"])
        else:
            dxw, dzw = self.dx, self.dz
        first = parts.count + 1
        # face 3: x = const, bottom-up
        x1 = _r4(_int(x_start / dxw) + 1) * dxw
        l_start, l_finish = _int(z_start / dzw) + 1, _int(block_top / dzw) + 1
        for kk in range(l_start, l_finish + 1):
            z1 = kk * dzw
            n = parts.add(x1, z1)
            if self.bc == 1:
                _link_line(parts, n, kk, l_start, l_finish, ascending=True)
            else:
                parts.add(x1 + 0.5 * dxw, z1 + 0.5 * dzw)
        k_after = l_finish + 1   # the face-3 loop counter after its loop
        # face 4: the top, left to right. The original tests the face-3
        # counter k (not i) for the ends, so every top particle normally
        # gets nn-1, nn+1 -- the last one points past the wedge.
        z1 = (_int(block_top / dzw) + 1) * dzw
        n_start, n_finish = _int(x_start / dxw) + 1, _int(x_finish / dxw) + 1
        for i in range(n_start, n_finish + 1):
            x1 = i * dxw
            n = parts.add(x1, z1)
            if self.bc == 1:
                _link_line(parts, n, k_after, n_start, n_finish, ascending=True)
            else:
                parts.add(x1 + 0.5 * dxw, z1 + 0.5 * dzw)
        self.wedge = {
            "bslope": bslope, "x_beach_start": x_beach_start,
            "shoreline_position": shoreline, "block_top": block_top,
            "block_xstart_point": x_start, "block_xfinish_point": x_finish,
            "block_zstart_point": z_start, "block_length": length,
            "block_height": height, "block_width": _real4_from_text(t["width"]),
            "specific_weight": _real4_from_text(t["specific_weight"]),
            "bigDelta": big_delta, "dxW": dxw, "dzW": dzw,
            "first": first, "last": parts.count}

    def floating_square(self, body: FloatingBody) -> None:
        """``FloatingSquare_Particles``: the outline of a rectangle (one
        layer, corners made twice), rotated by body_Angle about its centre
        of gravity and moving with U, W, Omega. Everything but x1, z1 is
        REAL."""
        t, dx, dz, parts = body.texts, self.dx, self.dz, self.particles
        r4t = lambda name: _real4_from_text(t[name])  # noqa: E731
        x_size, z_size = r4t("x_size"), r4t("z_size")
        weight = r4t("specific_weight")
        x_bl, z_bl = r4t("x_bottom_left"), r4t("z_bottom_left")
        x_shift, z_shift = r4t("x_cog_shift"), r4t("z_cog_shift")
        big_u, big_w, omega = r4t("u"), r4t("w"), r4t("omega")
        angle = r4t("angle_deg")
        if angle > 180.0:
            angle = _r4(angle - 360.0)
        angle = _r4(_r4(angle * _PI) / 180.0)
        density = _r4(self.k.rho0 * weight)
        mass = _r4(density * _r4(x_size * z_size))
        inertia = _r4(_r4(mass * _r4(_r4(x_size * x_size) + _r4(z_size * z_size)))
                      / 12.0)
        xc = _r4(_r4(x_bl + _r4(0.5 * x_size)) + x_shift)
        zc = _r4(_r4(z_bl + _r4(0.5 * z_size)) + z_shift)
        inertia = _r4(inertia + _r4(mass * _r4(_r4(x_shift * x_shift)
                                               + _r4(z_shift * z_shift))))
        # what the solver integrates must exist in single precision
        for value, quantity, name in ((density, "density rho0 x specific weight",
                                       "specific_weight"),
                                      (mass, "mass", "x_size"),
                                      (inertia, "moment of inertia", "x_size"),
                                      (xc, "centre x", "x_bottom_left"),
                                      (zc, "centre z", "x_bottom_left")):
            if not math.isfinite(value):
                raise CaseFileError(
                    f"the floating body's {quantity} overflows single precision "
                    f"({name} = {t[name]!r})", self.case.source, body.lines.get(name))
        cos_a, sin_a = _libm("cosf", angle), _libm("sinf", angle)
        n_start = _nint(x_bl / dx) + 1
        n_finish = _nint(_r4(x_bl + x_size) / dx) + 1
        l_start = _nint(z_bl / dz) + 1
        l_finish = _nint(_r4(z_bl + z_size) / dz) + 1
        if n_finish <= n_start or l_finish <= l_start:
            # (the original lays its sides on top of each other: no body)
            raise CaseFileError(
                f"the floating body {t['x_size']} x {t['z_size']} does not "
                f"span one particle spacing ({dx:g} x {dz:g}) in x and in z: "
                "its outline would have no inside", self.case.source,
                body.lines.get("x_size"))
        x = _r4((n_start - 1) * dx)
        z = _r4((l_start - 1) * dz)
        if z < z_bl:
            z = z_bl
        first = parts.count + 1

        def place(x: float, z: float, index: int, index_first: int,
                  index_last: int) -> None:
            dxb, dzb = _r4(x - xc), _r4(z - zc)
            x1 = _r4(xc + _r4(_r4(dxb * cos_a) - _r4(dzb * sin_a)))
            z1 = _r4(zc + _r4(_r4(dxb * sin_a) + _r4(dzb * cos_a)))
            u1 = _r4(big_u - omega * (z1 - zc))
            w1 = _r4(big_w + omega * (x1 - xc))
            n = parts.add(x1, z1, u1, w1)
            if self.bc == 1:
                _link_line(parts, n, index, index_first, index_last, ascending=True)

        def side(steps: range, step) -> None:
            start = parts.count + 1
            for index in steps:
                step(index)
            if self.bc == 1:
                _mark_line_ends(parts, start, parts.count)

        coords = {"x": x, "z": _r4(z - dz)}

        def up(index: int) -> None:
            coords["z"] = _r4(coords["z"] + dz)
            place(coords["x"], coords["z"], index, l_start, l_finish)

        def right(index: int) -> None:
            coords["x"] = _r4(coords["x"] + dx)
            place(coords["x"], coords["z"], index, n_start, n_finish)

        def down(index: int) -> None:
            coords["z"] = _r4(coords["z"] - dz)
            place(coords["x"], coords["z"], index, l_start, l_finish)

        def left(index: int) -> None:
            coords["x"] = _r4(coords["x"] - dx)
            place(coords["x"], coords["z"], index, n_start, n_finish)

        side(range(l_start, l_finish + 1), up)          # side 1: x = x1
        coords["x"] = _r4(coords["x"] - dx)
        side(range(n_start, n_finish + 1), right)       # side 2: top
        coords["z"] = _r4(coords["z"] + dz)
        side(range(l_start, l_finish + 1), down)        # side 3: x = x2
        coords["x"] = _r4(coords["x"] + dx)
        side(range(n_start, n_finish + 1), left)        # side 4: bottom
        self.bodies.append({
            "number": len(self.bodies) + 1, "mass": mass, "inertia": inertia,
            "x_size": x_size, "z_size": z_size, "density": density,
            "specific_weight": weight, "friction": r4t("friction"),
            "x_centre": xc, "z_centre": zc, "u": big_u, "w": big_w, "omega": omega,
            "angle": angle, "first": first, "last": parts.count,
            "x_min": x_bl, "z_min": z_bl})

    # -- fluid ------------------------------------------------------------------

    def hydrostatic(self, z: float, z_top: float) -> tuple[float, float, float]:
        """``subroutine pressure``: rho, p, mass of a fluid particle at z
        under a free surface at z_top (ZZmax, DOUBLE)."""
        k = self.k
        rho0_g = _r4(k.rho0 * _G)
        base = 1.0 + rho0_g * (z_top - z) / k.B           # double
        if not base > 0.0:
            case = self.case
            raise CaseFileError(
                f"the sound speed coefficient coef = {case.texts['sound_speed_coef']!r} "
                f"gives B = {k.B:g}: too small for the fluid's depth (the Tait "
                f"density at z = {z:g} under a surface at {z_top:g} is undefined)",
                case.source, case.lines.get("sound_speed_coef"))
        rho = _r4(k.rho0 * math.pow(base, k.expont))
        p = _r4(k.B * _r4(_powf(_r4(rho / k.rho0), k.gamma) - 1.0))
        mass = _r4(_r4(self.vnorm_mass * rho) * self.dx * self.dz)
        return rho, p, mass

    def _outside_objects(self, x1: float, z1: float) -> bool:
        """The object tests of fill_part: no fluid behind a BEACH paddle,
        under the wedge, inside a trapezoid (when the last obstacle is one)
        or inside a floating body (with a 0.99 dx clearance)."""
        dx, dz = self.dx, self.dz
        if self.fill_avoids_paddle:
            paddle = self.wavemakers[-1]
            if paddle["i_paddleType"] == 2:
                xx_extra = _r4(paddle["X_PaddleCentre"] + 0.5 * (
                    1.0 + (z1 - paddle["paddle_SWL"])
                    / _r4(paddle["flap_length"] + paddle["paddle_SWL"]))
                    * paddle["stroke"])
            elif paddle["i_paddleType"] == 3:
                xx_extra = paddle["X_PaddleStart_3"]
            else:
                xx_extra = paddle["X_PaddleCentre"]
            if not x1 > xx_extra + 0.5 * dx:
                return False
        elif self.wedge is not None:
            w = self.wedge
            if (w["block_xstart_point"] - 0.25 * dx <= x1
                    <= w["block_xfinish_point"] + 0.25 * dx
                    and z1 <= w["block_top"] + 0.5 * dz):
                return False
        if self.obstacle_shape > 1:
            for corners in self.trapezoids:
                if self._inside_trapezoid(corners, x1, z1):
                    return False
        for body in self.bodies:
            if self._inside_body(body, x1, z1):
                return False
        return True

    def _inside_trapezoid(self, c: list[tuple[float, float]], x1: float,
                          z1: float) -> bool:
        dz = self.dz
        (x_a, z_a), (x_b, z_b), (x_c, z_c), (x_d, z_d) = c
        if x1 >= x_d:
            return False
        if x1 >= x_c:
            slope = _r4(_r4(z_d - z_c) / _r4(x_d - x_c))
            z_surface = _r4(z_c + (x1 - x_c) * slope)
            return z1 < z_surface + _r4(_CLEARANCE_TRAPEZOID + 0.5) * dz
        if x1 >= x_b:
            z_surface = _r4((_int(z_b / dz) + 1) * dz)
            return z1 < z_surface + _CLEARANCE_TRAPEZOID * dz
        if x1 >= x_a:
            slope = _r4(_r4(z_b - z_a) / _r4(x_b - x_a))
            z_surface = _r4(z_a + (x1 - x_a) * slope)
            return z1 < z_surface + _CLEARANCE_TRAPEZOID * dz
        return False

    def _inside_body(self, body: dict[str, Any], x1: float, z1: float) -> bool:
        dxp = _r4(x1 - body["x_centre"])
        dzp = _r4(z1 - body["z_centre"])
        cos_a, sin_a = _libm("cosf", body["angle"]), _libm("sinf", body["angle"])
        x_tr = _r4(_r4(dxp * cos_a) + _r4(dzp * sin_a))
        z_tr = _r4(_r4(-dxp * sin_a) + _r4(dzp * cos_a))
        half_x, half_z = _r4(0.5 * body["x_size"]), _r4(0.5 * body["z_size"])
        x_min = _r4(-half_x - _CLEARANCE_BODY * self.dx)
        x_max = _r4(half_x + _CLEARANCE_BODY * self.dx)
        z_min = _r4(-half_z - _CLEARANCE_BODY * self.dz)
        z_max = _r4(half_z + _CLEARANCE_BODY * self.dz)
        return x_min < x_tr < x_max and z_min < z_tr < z_max

    def fill_region(self, region: FillRegion, beta: float) -> None:
        """``subroutine fill_part``: a lattice of fluid particles in the
        rectangle, snapped to the dx, dz grid, the free surface capped at
        h_SWL, above a floor of slope beta (0 for a BOX fill and the flat
        part of a BEACH) and clear of the objects, BCC points between the
        SC ones when lattice = 2."""
        t, dx, dz = region.texts, self.dx, self.dz
        xx_min, xx_max = float(t["x_min"]), float(t["x_max"])
        zz_min, zz_max = float(t["z_min"]), float(t["z_max"])
        n_end, n_ini = _nint(xx_max / dx), _nint(xx_min / dx)
        xx_min_initial = xx_min                 # DOUBLE
        xx_max_initial = _r4(xx_max)            # REAL
        zz_max_initial = _r4(zz_max)            # REAL
        vm = self.vnorm_mass
        xx_min = n_ini * dx
        xx_max = n_end * dx
        # the original undoes its own nint snapping of XMin nearly always
        if xx_min > xx_min_initial + _r4(vm * 0.5) * dx:
            xx_min = xx_min_initial
        elif xx_min < xx_min_initial + _r4(_r4(_ZERO_99 * vm) * 0.5) * dx:
            xx_min = xx_min_initial
        l_top = _nint(zz_max / dz)
        zz_max = l_top * dz
        l_bottom = _nint(zz_min / dz)
        zz_min = l_bottom * dz
        if zz_max > self.k.h_swl:
            zz_max = self.k.h_swl
        if self.bc == 1:
            l_bottom -= 1
            zz_min = _r4(l_bottom + 0.5) * dz
        # fill_part changes its arguments: the boundary pressure uses these
        self.region = (xx_min, xx_max, zz_min, zz_max)

        # The lowest fluid level ZZmin_BC1 is only set when the snapped ZMin
        # is above the floor start; otherwise the original reads it unset.
        if not 0.0 < zz_min:
            raise CaseFileError(
                f"fill region ZMin {t['z_min']!r} rounds to z = {zz_min:g} <= 0: "
                "the original generator then uses an unset variable (ZZmin_BC1) "
                "and its particles are undefined; start the fluid at least "
                "half a dz above 0", self.case.source, region.lines.get("z_min"))
        zz_min_bc1 = 0.0

        tan_beta = _tanf(beta)
        lattice, bc = self.lattice, self.bc
        x_lower = _ZERO_999 * xx_min_initial
        x_upper = _r4(_ZERO_999 * xx_max_initial) + 0.5 * dx
        z_upper = _ONE_001 * zz_max
        bcc_x_limit = _ONE_001 * xx_max

        def inside(x1: float, z1: float) -> bool:
            hk2 = _r4((x1 - n_ini * dx) * tan_beta + 0.0)
            return (z1 > _r4(_ONE_001 * hk2) + 0.25 * dz and z1 < z_upper
                    and x_lower < x1 < x_upper)

        for i in range(n_ini, n_end + 1):
            hk = _r4((i - n_ini) * dx * tan_beta + 0.0)
            if i == n_ini and hk < zz_min:
                zz_min_bc1 = hk
            zz_inf = min(zz_min_bc1, hk)
            k_first = int(zz_inf / dz)
            k_last = int(zz_max / dz)
            if k_last * dz < zz_max_initial:
                k_last += 1
            for k in range(k_first, k_last + 1):
                x1 = xx_min + (i - n_ini) * dx
                z1 = zz_inf + (k - k_first) * dz
                if not self._outside_objects(x1, z1):
                    continue
                if inside(x1, z1):
                    self.particles.add_fluid(x1, z1, self.hydrostatic(z1, zz_max))
                if lattice == 2:
                    x1 = xx_min + (i - n_ini + 0.5) * dx
                    z1 = zz_inf + (k - k_first + 0.5) * dz
                    if x1 <= bcc_x_limit and z1 <= z_upper:
                        if bc == 2 or inside(x1, z1):
                            self.particles.add_fluid(
                                x1, z1, self.hydrostatic(z1, zz_max))

    def set_particle(self, s: SetParticle) -> None:
        """``subroutine set``: one particle as given, at rest pressure
        (its own z is the free surface)."""
        t = s.texts
        x, z = float(t["x"]), float(t["z"])        # xp, zp DOUBLE
        u, w = _real4_from_text(t["u"]), _real4_from_text(t["w"])
        self.particles.add_fluid(x, z, self.hydrostatic(z, z), u, w)

    def drop(self, d: Drop) -> None:
        """``subroutine drop``: cell centres within Radius of the centre
        (distance in REAL), hydrostatic under the snapped top of the drop."""
        t, dx, dz = d.texts, self.dx, self.dz
        xc, zc, radius = float(t["x_centre"]), float(t["z_centre"]), float(t["radius"])
        u, w = _real4_from_text(t["u"]), _real4_from_text(t["w"])
        n_ini, n_end = _nint((xc - radius) / dx), _nint((xc + radius) / dx)
        l_end = _nint((zc + radius) / dz)
        zz_max = l_end * dz
        l_ini = _nint((zc - radius) / dz)
        for i in range(n_ini, n_end + 1):
            for k in range(l_ini, l_end + 1):
                xdif = _r4(_r4(i + 0.5) * dx - xc)
                zdif = _r4(_r4(k + 0.5) * dz - zc)
                dist = _r4(math.sqrt(_r4(_r4(xdif * xdif) + _r4(zdif * zdif))))
                if abs(dist) <= radius:
                    z1 = _r4(k + 0.5) * dz
                    self.particles.add_fluid(_r4(i + 0.5) * dx, z1,
                                             self.hydrostatic(z1, zz_max), u, w)
                    if self.lattice == 2:
                        z2 = (k + 1) * dz
                        self.particles.add_fluid((i + 1) * dx, z2,
                                                 self.hydrostatic(z2, zz_max), u, w)

    def solitary_wave(self, s: SolitaryWave) -> None:
        """``subroutine wave``: columns moving with the solitary-wave velocity
        (REAL). The original takes the column top from h before h is set
        (0), so the columns reach z = 0 only."""
        t, dx, dz = s.texts, self.dx, self.dz
        xx_min, xx_max = float(t["x_min"]), float(t["x_max"])
        zz_min = float(t["z_min"])
        depth, amplitude = _real4_from_text(t["depth"]), _real4_from_text(t["amplitude"])
        x0 = _real4_from_text(t["x0"])
        if self.region is None:
            raise CaseFileError("a solitary wave without water before it: the "
                                "original uses an unset ZZmax", self.case.source,
                                s.lines.get("x_min"))
        zz_max = self.region[3]
        d3 = _r4(_r4(depth * depth) * depth)
        vlong = _r4(math.sqrt(_r4(_r4(_r4(0.75) * d3) / amplitude)))
        if not 0.0 < vlong < math.inf:
            raise CaseFileError(
                f"solitary wave depth {t['depth']!r} and amplitude "
                f"{t['amplitude']!r} give a wave length sqrt(0.75 D^3 / A) of "
                f"{vlong:g} in single precision (the original divides by it)",
                self.case.source, s.lines.get("depth"))
        n_ini, n_end = _nint(xx_min / dx), _nint(xx_max / dx)
        l_ini, l_end = _nint(zz_min / dz), 0
        for i in range(n_ini, n_end + 1):
            x = _r4(i * dx)
            arg = _r4(_r4(x - x0) / vlong)
            c = _libm("coshf", arg)
            alt = _r4(amplitude / _r4(c * c))
            vx = _r4(alt * _r4(math.sqrt(_r4(_G / depth))))
            hh = _r4(depth + alt)
            for k in range(l_ini, l_end + 1):
                x1 = xx_min + (i - n_ini) * dx
                z1 = zz_min + (k - l_ini) * dz
                self.particles.add_fluid(x1, z1, self.hydrostatic(z1, hh), vx)
                x1 = xx_min + (i - n_ini + 0.5) * dx
                z1 = zz_min + (k - l_ini + 0.5) * dz
                if x1 <= _ONE_01 * xx_max and z1 <= _ONE_01 * zz_max:
                    self.particles.add_fluid(x1, z1, self.hydrostatic(z1, hh), vx)
        # wave reads into fill_part's XXmin, XXmax, ZZmin: the boundary
        # pressure then uses them with the last fill's ZZmax
        self.region = (xx_min, xx_max, zz_min, zz_max)

    # -- boundary particle state --------------------------------------------------

    def boundary_state(self) -> None:
        """``p_boundaries`` (at rest, rho0) or ``correct_p_boundaries``
        (hydrostatic inside the last fill region, always for a BEACH); mass
        rho*dx*dz, half of it per layer for fixed dynamic boundaries."""
        k, parts = self.k, self.particles
        cell = _r4(self.dx * self.dz)          # dr, REAL
        for n in range(self.nb):
            rho = k.rho0
            if self.correct_pb and self.region is not None:
                x_lo, x_hi, z_lo, z_hi = self.region
                x, z = parts.x[n], parts.z[n]
                if x_lo <= x <= x_hi and z_lo <= z <= z_hi:
                    rho = self.hydrostatic(z, z_hi)[0]
                parts.p[n] = _r4(k.B * _r4(_powf(_r4(rho / k.rho0), k.gamma) - 1.0))
            else:
                parts.p[n] = 0.0
            parts.rho[n] = rho
            if self.bc == 1 or n >= self.nbfm:
                parts.mass[n] = _r4(rho * cell)
            else:
                parts.mass[n] = _r4(_r4(0.5 * rho) * cell)

    # -- normals (repulsive BC) ---------------------------------------------------

    def normals(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``normals_Calc_2D``: the normal of boundary particle i is the
        chord from its i-1 to its i+1 neighbour turned by 90 degrees
        (REAL); a line end mirrors its one neighbour. Particles without
        pointers (gates, walls) take their index neighbours."""
        parts, nb, nbf = self.particles, self.nb, self.nbf
        xs, zs = parts.x, parts.z

        def pos(j: int) -> tuple[float, float]:
            # the original reads past np as zero (common storage)
            return (xs[j - 1], zs[j - 1]) if 1 <= j <= len(xs) else (0.0, 0.0)

        nx, nz = np.zeros(nb), np.zeros(nb)
        prev_arr, next_arr = np.zeros(nb, dtype=np.int64), np.zeros(nb, dtype=np.int64)
        for i in range(1, nb + 1):
            prev, nxt = parts.prev[i - 1], parts.next[i - 1]
            if prev == 0 and nxt == 0:
                if i == 1 or i == nbf + 1:
                    prev, nxt = i, i + 1
                elif i == nbf or i == nb:
                    prev, nxt = i - 1, i
                else:
                    prev, nxt = i - 1, i + 1
            x_d, z_d = pos(i)
            x_i, z_i = _r4(x_d), _r4(z_d)
            if i == prev:
                x_n, z_n = pos(nxt)
                x_prev, z_prev = _r4(x_d - (x_n - x_d)), _r4(z_d - (z_n - z_d))
                x_next, z_next = _r4(x_n), _r4(z_n)
            elif i == nxt:
                x_p, z_p = pos(prev)
                x_prev, z_prev = _r4(x_p), _r4(z_p)
                x_next, z_next = _r4(x_d + (x_d - x_p)), _r4(z_d + (z_d - z_p))
            else:
                (x_p, z_p), (x_n, z_n) = pos(prev), pos(nxt)
                x_prev, z_prev, x_next, z_next = _r4(x_p), _r4(z_p), _r4(x_n), _r4(z_n)
            dxn = _r4(_r4(x_next - x_i) + _r4(x_i - x_prev))
            dzn = _r4(_r4(z_next - z_i) + _r4(z_i - z_prev))
            root = _r4(math.sqrt(_r4(_r4(dxn * dxn) + _r4(dzn * dzn))))
            with np.errstate(divide="ignore", invalid="ignore"):
                nx[i - 1] = float(np.float32(-dzn) / np.float32(root))
                nz[i - 1] = float(np.float32(dxn) / np.float32(root))
            prev_arr[i - 1], next_arr[i - 1] = prev, nxt
        return nx, nz, prev_arr, next_arr


def _constants(case: SphysicsCase) -> _Constants:
    """Tait constants of the main program (single precision throughout)."""
    text = case.texts
    h_swl = _real4_from_text(text["h_swl"])
    coef = _real4_from_text(text["sound_speed_coef"])
    coef2 = _r4(coef * coef)
    rho0, gamma = 1000.0, 7.0
    expont = _r4(1.0 / gamma)
    b = _r4(_r4(_r4(_r4(coef2 * rho0) * _G) * h_swl) / 7.0)
    c0 = _powf(_r4(_r4(b * 7.0) / rho0), 0.5)
    dx, dz = float(text["dx"]), float(text["dz"])
    coefficient = _real4_from_text(text["h_coefficient"])
    h = _r4(coefficient * math.sqrt(dx * dx + dz * dz))
    # the original divides by B (densities) and by h (its checking grid)
    if not 0.0 < b < math.inf:
        raise CaseFileError(
            f"the sound speed coefficient coef = {text['sound_speed_coef']!r} and "
            f"h_SWL = {text['h_swl']!r} give B = coef^2 rho0 g h_SWL / 7 = {b:g} "
            "in single precision", case.source, case.lines.get("sound_speed_coef"))
    if not 0.0 < h < math.inf:
        raise CaseFileError(
            f"the smoothing length coefficient {text['h_coefficient']!r} and dx, dz "
            f"= {text['dx']}, {text['dz']} give h = {h:g} in single precision",
            case.source, case.lines.get("h_coefficient"))
    return _Constants(rho0=rho0, gamma=gamma, expont=expont, B=b, c0=c0,
                      h_swl=h_swl, coef=coef, h=h)


def _stability_checks(case: SphysicsCase, k: _Constants, dt: float
                      ) -> tuple[float, float, list[str]]:
    """The original's Courant and viscous time-step estimates."""
    dx, dz = float(case.texts["dx"]), float(case.texts["dz"])
    cr = _real4_from_text(case.texts["cfl_number"])
    c_max = _r4(math.sqrt(_r4(_r4(k.B * k.gamma) / k.rho0)))
    v_max = max(_r4(_ONE_1 * c_max), c_max)
    dtmax_courant = _r4(cr * min(dx, dz) / v_max)
    dtmax_viscous = _r4(cr * min(dx, dz) ** 2 / _r4(101.0 * _r4(1.0e-6)))
    warnings = []
    for name, limit in (("Courant", dtmax_courant), ("viscous", dtmax_viscous)):
        if limit < dt:
            warnings.append(f"dt = {dt:.8g} is above the {name} limit "
                            f"{limit:.8g} of the original's stability check")
    return dtmax_courant, dtmax_viscous, warnings


_NPLINK_MAX = 50    # particles per 2h cell the original's check can hold
_NCT_MAX = 400000   # cells of its checking grid


def _magnitude(text: str) -> float:
    """|value| of an answer's text, -1 for one that is not a number."""
    try:
        return abs(float(text))
    except ValueError:
        return -1.0


def _ratio(length: float, step: float) -> float:
    """|length| / step, inf for a step that is 0 (an underflow)."""
    return abs(length) / step if step > 0.0 else math.inf


def _above_floor(columns: float, rows: float, climb: float) -> float:
    """Lattice points of ``columns`` columns of ``rows`` rows above a floor
    that climbs ``climb`` rows a column (from the first column's bottom)."""
    m = columns if not rows / climb < columns else math.ceil(rows / climb)
    return m * rows - climb * m * (m - 1) / 2


def _particle_estimate(case: SphysicsCase) -> list[tuple[float, int | None, str]]:
    """An upper estimate of the particles (and of the generator's loop
    steps) of every element of the case, from its geometry alone:
    (count, case-file line, what)."""
    t = case.texts
    dx, dz = float(t["dx"]), float(t["dz"])
    vlx, vlz = _real4_from_text(t["box_lx"]), _real4_from_text(t["box_lz"])
    beta = _r4(_r4(_real4_from_text(t["slope_deg"]) * _PI) / 180.0)
    tan_b = _tanf(beta)
    layers = 2 if case.boundary == 2 else 1
    lattice = 2 if case.lattice == 2 else 1
    h_swl = _real4_from_text(t["h_swl"])
    nx, nz = _ratio(vlx, dx), _ratio(vlz, dz)
    periodic = case.periodic or (0, 0, 0)
    items: list[tuple[float, int | None, str]] = []

    def add(count: float, holder: _Answers, name: str, what: str) -> None:
        if holder is not case and holder.texts:   # its largest value's line
            name = max(holder.texts, key=lambda k: _magnitude(holder.texts[k]))
        items.append((count, holder.lines.get(name), what))

    def rise(run: float, tan: float) -> float:
        # how many dz the floor climbs (or drops) over ``run`` steps of dx
        return 0.0 if tan == 0.0 else _ratio(run * dx * tan, dz)

    walls = 0.0
    if case.geometry == 2:
        n_flat = _ratio(_real4_from_text(t["flat_length"]), dx)
        if case.wavemaker_replaces_left_wall != 1:
            walls += nz + 1
        walls += nz + rise(nx - n_flat, tan_b) + 2
        walls += n_flat + 2 + abs(nx - n_flat) + 2
    else:
        if periodic[0] != 1:
            walls += (nz + 1) + (nz + rise(nx, tan_b) + 2)
        if periodic[2] != 1:
            walls += nx + 2
    add(walls * layers, case, "box_lx", "the walls of the box")
    for wall in case.walls:
        add(2 * (_ratio(wall.z_wall, dz) + rise(_ratio(wall.x_wall, dx), tan_b) + 2),
            wall, "x_wall", "a wall")
    for o in case.obstacles:
        if isinstance(o, RectangularObstacle):
            dx1, dz1 = _r4(dx / o.ndens), _r4(dz / o.ndens)
            ni = _ratio(o.x_max - o.x_min, dx1) + 2
            nk = _ratio(o.z_max - o.z_min, dz1) + 2
            if case.boundary == 1:
                count = 2 * (ni + nk)
            else:
                count = 2 * ni * nk if o.kind == 1 else 4 * (ni + nk)
            add(count, o, "shape", "an obstacle")
        else:
            xs = [x for x, _ in o.corners]
            add((_ratio(max(xs) - min(xs), dx) + 4) * layers, o, "shape",
                "a trapezoid")
    for m in case.wavemakers:
        add((_ratio(m.z_max - m.z_min, dz) + 2) * layers, m, "z_min", "a wavemaker")
    for g in case.gates:
        add((_ratio(g.z_max - g.z_min, dz) + 2) * 2, g, "z_min", "a gate")
    w = case.sliding_wedge
    if w is not None:
        dxw, dzw = ((w.dx_wedge or 0.0, w.dz_wedge or 0.0) if case.boundary == 1
                    else (dx, dz))
        add((_ratio(w.height, dzw) + _ratio(w.length, dxw) + 6) * layers, w,
            "length", "the sliding wedge")
    for b in case.floating_bodies:
        add(2 * (_ratio(b.x_size or 0.0, dx) + _ratio(b.z_size or 0.0, dz) + 4), b,
            "x_size", "a floating body")
    if case.set_particles:
        add(float(len(case.set_particles)), case, "set_particle_count",
            "the set of particles")
    if case.drop is not None:
        d = case.drop
        add((_ratio(2 * d.radius, dx) + 2) * (_ratio(2 * d.radius, dz) + 2) * lattice,
            d, "radius", "the drop")
    for r in case.fill_regions:
        tan_r = 0.0 if r.region == "flat" else tan_b
        columns = _ratio(r.x_max - r.x_min, dx) + 2
        # rows from the lowest floor (or 0) to the surface, capped at h_SWL
        top = min(r.z_max + dz, h_swl)
        bottom = min(0.0, -rise(columns, tan_r) * dz) if tan_r < 0.0 else 0.0
        rows = _ratio(top - bottom, dz) + 3 if top > bottom else 0.0
        # on a rising floor only the points above it are fluid (all the
        # staggered ones with dynamic boundaries)
        above = _above_floor(columns, rows, rise(1.0, tan_r)) if tan_r > 0.0 else (
            columns * rows)
        staggered = 0.0 if lattice == 1 else (columns * rows if case.boundary == 2
                                              else above)
        add(above + staggered, r, "x_min", "a fluid region")
    sw = case.solitary_wave
    if sw is not None:
        columns = _ratio(sw.x_max - sw.x_min, dx) + 2
        rows = _ratio(min(sw.z_min, 0.0), dz) + 2 if sw.z_min < dz else 0.0
        add(2 * columns * rows, sw, "x_min", "the solitary wave")
    return items


def estimate_particle_count(case: SphysicsCase) -> float:
    """An upper estimate (within about a factor of 2) of the particles
    :func:`generate` makes for ``case``, from its geometry alone; inf when
    a spacing is too fine to count with."""
    return math.fsum(count for count, _, _ in _particle_estimate(case))


def _check_scene_size(case: SphysicsCase) -> None:
    """Refuse at once, before any particle is made, a scene larger than
    :func:`sphysics2d.limits.max_particles` allows."""
    items = _particle_estimate(case)
    total = math.fsum(count for count, _, _ in items)
    t = case.texts
    where = f"{case.where('dx')}: dx, dz = {t['dx']}, {t['dz']}"
    count, line, what = max(items, key=lambda item: (item[0] if item[0] == item[0]
                                                     else math.inf))
    if line is not None and line != case.lines.get("dx") and count > 0.5 * total:
        where += f" ({what}, line {line}, makes most of them)"
    try:
        check_particle_count(total, where)
    except ValueError as exc:
        # the same text, as a CaseFileError naming the dx line
        reason = str(exc)[len(f"{case.where('dx')}: "):]
        raise CaseFileError(reason, case.source, case.lines.get("dx")) from None


def _checking_grid(case: SphysicsCase, h: float) -> tuple[float, float, int]:
    """The cells of side 2h of the original's ``position_check`` (REAL
    arithmetic, grid from -4h): 1/(2h), the grid's start and ncx.  The
    original stops when the domain needs too many of them; that depends on
    h and the box only, so it is checked before any particle is made."""
    vlx = _real4_from_text(case.texts["box_lx"])
    vlz = _real4_from_text(case.texts["box_lz"])
    one_over_2h = _r4(1.0 / _r4(2.0 * h))
    grid_min = _r4(0.0 - _r4(4.0 * h))
    ncx_real = _r4(_r4(vlx - grid_min) * one_over_2h)
    ncz_real = _r4(_r4(vlz - grid_min) * one_over_2h)
    if not ncx_real * ncz_real < _NCT_MAX:
        raise CaseFileError(
            f"the domain needs {ncx_real * ncz_real:.6g} cells of side 2h; the "
            f"original's position check stops above {_NCT_MAX} (h = {h:.6g} from "
            f"the coefficient {case.texts['h_coefficient']!r}, LX, LZ = "
            f"{case.texts['box_lx']}, {case.texts['box_lz']})", case.source,
            case.lines.get("h_coefficient"))
    ncx = _int(ncx_real) + 1
    ncz = _int(ncz_real) + 1
    if ncx * ncz >= _NCT_MAX:
        raise CaseFileError(f"the domain needs {ncx * ncz} cells of side 2h; the "
                            f"original's position check stops above {_NCT_MAX}",
                            case.source, case.lines.get("h_coefficient"))
    return one_over_2h, grid_min, ncx


def _position_check(case: SphysicsCase, builder: _Builder, h: float) -> None:
    """``position_check``: the original bins every particle into cells of
    side 2h and stops, after writing INDAT but before IPART, when a cell
    would hold more than 50 particles or a particle lies left of or below
    the grid."""
    one_over_2h, grid_min, ncx = _checking_grid(case, h)
    parts = builder.particles

    def refuse(n: int, x: float, z: float, reason: str,
               dense: bool = False) -> CaseFileError:
        line, what, holder = builder.origin(n)
        if dense and isinstance(holder, RectangularObstacle):
            line = holder.lines.get("ndens")   # what makes it dense
        return CaseFileError(f"particle {n} of {what} at ({x:g}, {z:g}) {reason}",
                             case.source, line)

    counts: dict[int, int] = {}
    for n, (x, z) in enumerate(zip(parts.x, parts.z), start=1):
        try:
            icell = _int(_r4(_r4(x - grid_min) * one_over_2h)) + 1
            kcell = _int(_r4(_r4(z - grid_min) * one_over_2h)) + 1
        except _CountOverflow:
            raise refuse(n, x, z, "is too far from the domain for the original's "
                         "checking grid (its cell number overflows)") from None
        cell = icell + (kcell - 1) * ncx
        if cell < 1:
            raise refuse(n, x, z, "is outside the original's checking grid (it "
                         "stops)")
        counts[cell] = counts.get(cell, 0) + 1
        if counts[cell] > _NPLINK_MAX:
            raise refuse(n, x, z, f"makes more than {_NPLINK_MAX} particles in one "
                         "cell of side 2h: the original stops in its position "
                         "check (nplink_max); use a coarser obstacle (ndens)",
                         dense=True)


#: Largest motion table read: FocusWavePaddle.dat (Case7, 20 000 rows) is
#: 0.5 MB; a table a hundred times longer still fits.
MAX_MOTION_FILE_BYTES = 64 * 2**20


def _motion_records(path: Path, owner: str) -> list[tuple[int, str]]:
    """The non-blank lines (number, text) of a motion table; lines end at
    LF, as the original's Fortran reads them."""
    text = read_text_file(path, MAX_MOTION_FILE_BYTES, f"motion file of {owner}")
    return [(n, line) for n, line in enumerate(_split_lines(text), start=1)
            if line.strip(" \t\r\f\v")]


def _motion_values(path: Path, line: int, text: str, names: tuple[str, ...],
                   owner: str) -> list[float]:
    """The first ``len(names)`` values of a list-directed record, as REAL;
    what the original's read would misread or fail on is refused, naming
    the file, the line and the value."""
    tokens = text.replace(",", " ").split()
    expected = f"{len(names)} numbers ({', '.join(names)})"
    if len(tokens) < len(names):
        raise CaseFileError(f"expected {expected}, found {len(tokens)}: "
                            f"{text.strip()!r} ({owner})", path, line)
    values = []
    for name, token in zip(names, tokens):
        norm = (_normalise_real(token) if len(token) <= _MAX_NUMBER_CHARS
                else None)
        if norm is None:
            raise CaseFileError(f"{name} must be a number; got {token[:40]!r} "
                                f"({owner})", path, line)
        value = _real4_from_text(norm)
        if not math.isfinite(value):
            raise CaseFileError(f"{name} = {token!r} overflows the single precision "
                                f"(REAL) the original reads it into ({owner})",
                                path, line)
        values.append(value)
    return values


def _read_wedge_motion(case: SphysicsCase, search_dirs: list[Path]
                       ) -> np.ndarray | None:
    """``Benchmark_4_run30.txt`` as the solver reads it: a count, then
    "time x" with x in cm, converted to m in REAL; None if not found."""
    for folder in search_dirs:
        path = folder / "Benchmark_4_run30.txt"
        if path.exists() and not path.is_dir():
            break
    else:
        return None
    owner = (f"the sliding wedge of {case.source.name}:"
             f"{case.lines.get('add_sliding_wedge')}")
    records = _motion_records(path, owner)
    if not records:
        raise CaseFileError(f"empty: expected the number of rows on the first line "
                            f"({owner})", path, 1)
    line, text = records[0]
    token = (text.replace(",", " ").split() or [""])[0]
    count = int(token) if re.fullmatch(r"[+-]?\d{1,10}", token) else 0
    if count < 1:
        raise CaseFileError(f"the number of rows must be a whole number >= 1; "
                            f"got {token!r} ({owner})", path, line)
    if len(records) - 1 < count:
        last = records[-1][0]
        raise CaseFileError(f"the file ends after {len(records) - 1} of the "
                            f"{count} rows its line {line} announces ({owner})",
                            path, last + 1)
    values = [_motion_values(path, n, row, ("time", "x"), owner)
              for n, row in records[1:1 + count]]
    table = np.array(values, dtype=np.float64).reshape(-1, 2)
    hundredth = _r4(0.01)
    table[:, 1] = [_r4(x * hundredth) for x in table[:, 1]]
    return table


def generate(case: SphysicsCase,
             search_dirs: list[str | Path] | None = None) -> GeneratedCase:
    """Generate the initial particles of a case, as SPHYSICSgen_2D does.

    Parameters
    ----------
    case : SphysicsCase
        From :func:`sphysics2d.input.casefile.read_case_file`.
    search_dirs : list of path, optional
        Folders searched, in order, for the files a case names (the paddle
        motion file of paddle type 3, ``Benchmark_4_run30.txt`` of the
        sliding wedge). Default: the case file's folder, then the current
        folder.

    Returns
    -------
    GeneratedCase

    Raises
    ------
    UnsupportedFeature
        For the first option (in file order) not built yet; its message
        lists the others.
    CaseFileError
        For answers whose result in the original is undefined, for a scene
        of more particles than :func:`sphysics2d.limits.max_particles`
        (refused before any is made), and for a missing or malformed motion
        file (naming its line).
    """
    found = unsupported_features(case)
    if found:
        _raise_unsupported(found)
    if search_dirs is None:
        dirs = [Path(case.source).parent, Path.cwd()]
    else:
        dirs = [Path(d) for d in search_dirs]
    _check_scene_size(case)
    k = _constants(case)
    _checking_grid(case, k.h)
    try:
        builder = _Builder(case, k, dirs)
        builder.build()
    except _CountOverflow as exc:   # (each element names its own line)
        raise CaseFileError(
            f"dx, dz = {case.texts['dx']}, {case.texts['dz']}: a count of "
            f"{exc.value:.3g} spacings does not fit the 32-bit INTEGER of the "
            "original", case.source, case.lines.get("dx")) from None
    parts = builder.particles
    n_total = parts.count
    warnings = list(builder.warnings)
    _position_check(case, builder, k.h)

    def real4(name: str) -> float:
        return _real4_from_text(case.texts[name])

    dt = real4("dt")
    dtmax_courant, dtmax_viscous, stability = _stability_checks(case, k, dt)
    warnings[:0] = stability
    # the original turns ndt_DBCPerform = 0 into 1 (no correction) and
    # writes 0 for repulsive boundaries
    ndt_dbc = max(case.ndt_dbc_perform or 0, 1) if case.boundary == 2 else 0
    riemann = case.riemann_solver > 0
    # with a Riemann solver the original switches the density filter off
    # (ndt_FilterPerform keeps its value)
    density_filter = 0 if riemann else case.density_filter
    indat: dict[str, Any] = {
        "i_kernel": case.kernel,
        "i_algorithm": case.algorithm,
        "i_densityFilter": density_filter,
        "i_viscos": case.viscosity,
        "iBC": case.boundary,
        "i_periodicOBs": tuple(builder.periodic),
        "lattice": builder.lattice,
        "i_EoS": case.eos,
        "h_SWL": k.h_swl,
        "B": k.B,
        "gamma": k.gamma,
        "coef": k.coef,
        "eps": _EPS_XSPH,
        "rho0": k.rho0,
        "viscos_val": real4("viscosity_value"),
        "visc_wall": real4("wall_viscosity") if case.boundary == 1 else 0.0,
        "vlx": builder.vlx,
        "vly": 0.0,
        "vlz": builder.vlz,
        "dx": builder.dx,
        "dy": 0.0,
        "dz": builder.dz,
        "h": k.h,
        "np": n_total,
        "nb": builder.nb,
        "nbf": builder.nbf,
        "ivar_dt": case.variable_dt,
        "dt": dt,
        "tmax": real4("tmax"),
        "out": real4("out"),
        "trec_ini": real4("trec_ini"),
        "dtrec_det": real4("dtrec_det"),
        "t_sta_det": real4("t_sta_det"),
        "t_end_det": real4("t_end_det"),
        "i_restartRun": case.restart_run,
        "CFL_number": real4("cfl_number"),
        "TE0": 0.0,
        "i_kernelcorrection": case.kernel_correction,
        "iRiemannSolver": case.riemann_solver,
        "iTVD": case.tvd if riemann else 0,
        "beta_lim": real4("beta_lim") if riemann else 0.0,
        "i_vort": case.vorticity,
        "ndt_VerletPerform": case.ndt_verlet_perform,
        "ndt_FilterPerform": case.ndt_filter_perform,
        "ndt_DBCPerform": ndt_dbc,
    }
    matlabin = {"np": n_total, "vlx": builder.vlx, "vly": 0.0, "vlz": builder.vlz,
                "out": indat["out"], "nb": builder.nb, "nbf": builder.nbf}
    restart = ({"itime": 0, "time": 0.0, "ngrab": 0, "dt": dt}
               if case.restart_run == 2 else None)
    normals = builder.normals() if case.boundary == 1 else (None,) * 4
    wedge_motion = None
    if builder.wedge is not None:
        wedge_motion = _read_wedge_motion(case, dirs)
        if wedge_motion is None:
            warnings.append("Benchmark_4_run30.txt (the wedge motion the solver reads) "
                            "was not found in " + ", ".join(map(str, dirs)))
    if case.geometry == 2:
        iopt_wavemaker = case.wavemaker_replaces_left_wall or 0
    else:
        iopt_wavemaker = 1 if case.wavemakers else 0
    columns = {key: np.array(getattr(parts, key), dtype=np.float64)
               for key in ("x", "z", "u", "w", "rho", "p", "mass")}
    for key, values in columns.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:   # (a velocity, pressure or mass beyond single precision)
            line, what, _ = builder.origin(int(bad[0]) + 1)
            raise CaseFileError(f"particle {bad[0] + 1} of {what} would have "
                                f"{key} = {values[bad[0]]:g}", case.source, line)
    return GeneratedCase(
        case=case, source=case.source, **columns,
        np_total=n_total, nb=builder.nb, nbf=builder.nbf, nbfm=builder.nbfm,
        indat=indat, gates=builder.gates, matlabin=matlabin,
        iopt_obstacle=1 if case.obstacles else 0,
        iopt_wavemaker=iopt_wavemaker,
        iopt_gate=1 if builder.gates else 0,
        iopt_floating_bodies=1 if builder.bodies else 0,
        iopt_sliding_wedge=1 if builder.wedge is not None else 0,
        restart=restart,
        h=k.h, B=k.B, c0=k.c0, rho0=k.rho0, gamma=k.gamma,
        dtmax_courant=dtmax_courant, dtmax_viscous=dtmax_viscous,
        warnings=warnings,
        normal_x=normals[0], normal_z=normals[1],
        neighbour_prev=normals[2], neighbour_next=normals[3],
        obstacles=builder.obstacles, wavemakers=builder.wavemakers,
        paddle_motion=builder.paddle_motion, sliding_wedge=builder.wedge,
        wedge_motion=wedge_motion, floating_bodies=builder.bodies)
